//! Sleeping ice (`numerics.sleep`): ice that the propeller cannot reach soon is not
//! stepped; it is held at rest.
//!
//! # The rule
//! Every `interval` of simulated time (a *rebuild*, at the first step at or after its
//! time), the propeller's *reach* over the coming $[t, t + 2\,T]$ ($T$ the interval) is
//! bounded by one cylinder per part (each blade, the hub) about the propeller's axis: the
//! part's axial extent in its own frame, swept by the advance over the span, and its
//! largest radius (the rotation turns a part inside that cylinder). A live hex is
//! **awake** when one of its nodes lies within `look_ahead` of the reach, or carries a
//! prescribed velocity; otherwise it **sleeps**. A node is **held** when a hex it belongs
//! to sleeps: it is a fixed node (velocity zero, position kept) until a rebuild wakes it;
//! with tied copies a group with a held copy is held whole (`ties`).
//!
//! # The bound
//! A node within the reach of a blade at any time before the next rebuild is within
//! distance 0 of the swept reach, so every hex around it is awake and it is not held:
//! no node that a blade can touch before the next rebuild is asleep. Held nodes do not
//! move, so the distances measured at the rebuild hold for them until the next one; a
//! rebuild always comes before $t + 2\,T$ as long as the step is below $T$ (else every
//! step rebuilds).
//!
//! # What sleeping does to the live region
//! The held nodes around the awake ice are a fixed boundary, as the block's lateral
//! ends are: the elastic wave that milling sends into the far ice reflects there instead
//! of running on, and the far ice's own deformation is left out. The ice that the disc
//! has passed and left behind falls asleep by the same rule. A sleeping hex keeps its
//! state (stress, plastic strain, damage of its faces) and takes it up again when it
//! wakes.
//!
//! # Cost
//! The bulk pass skips each batch of [`LANES`] hexes that sleep (or are eroded) whole,
//! the node pass each chunk of nodes that are all held (with tied copies, each chunk of
//! groups that are all held; a cut at a grid point marks its groups' chunk live again
//! until the next rebuild); the ice-ice contact's broad phase leaves out the pairs of
//! held ice that do not touch (`ice_contact`); the propeller contact and the extrinsic
//! activation check see held nodes and sleeping hexes as before. With intrinsic fracture the cohesive pass still
//! runs over the faces between sleeping hexes (they do not open: nothing changes).
//!
//! # The ledger
//! A node that falls asleep gives up its kinetic energy $\tfrac12 m v^2$, booked as
//! $E_{slept}$ with the energies the system holds or has dissipated (`slept_J`); held
//! nodes do no work. A hex that falls asleep drops its bulk-viscosity and hourglass
//! terms carried to the next step (their second half would be booked with velocity zero).
//!
//! # Determinism
//! The rule reads positions and the propeller's pose at the rebuild only, in a fixed
//! order; the sleeping hexes, the next rebuild's time and $E_{slept}$ are kept in the
//! checkpoint, so a resumed run holds the same nodes as one never stopped.

use super::*;

/// Nodes per chunk of the node pass.
pub(super) const NODE_CHUNK: usize = 256;
/// Nodes (or tied groups) per block that the node pass skips when all are held: with
/// fracture, the nodes of one bulk batch. It divides [`NODE_CHUNK`].
pub(super) const SKIP_BLOCK: usize = 8 * LANES;

/// The sleeping state of the ice (see the module's doc).
#[derive(Debug, Clone)]
pub(crate) struct Sleep {
    /// Distance from the reach within which ice stays awake (m).
    pub(crate) look_ahead: Real,
    /// Simulated time between rebuilds (s).
    pub(crate) interval: Real,
    /// Time of the next rebuild.
    pub(crate) next: Real,
    /// Per hex: sleeping.
    pub(crate) asleep: Vec<bool>,
    /// Per bulk batch of LANES hexes: all asleep or eroded.
    pub(crate) batch_skip: Vec<bool>,
    /// Per block of SKIP_BLOCK nodes: all held.
    pub(crate) node_skip: Vec<bool>,
    /// The nodes' own boundary conditions (the scene's), under the held ones.
    pub(crate) bc_base: Vec<NodeBc>,
    /// Kinetic energy taken from nodes as they fell asleep (J).
    pub(crate) slept: Real,
    /// Sleeping hexes and held nodes after the last rebuild; rebuilds so far.
    pub(crate) sleeping: usize,
    pub(crate) held: usize,
    pub(crate) rebuilds: u64,
    /// Fewest sleeping hexes after a rebuild (the largest live region) since the start of
    /// the run (kept by the checkpoint, as the rebuilds' count).
    pub(crate) min_sleeping: usize,
    /// Per node: held (after a rebuild; during one, near the reach first).
    pub(crate) held_mask: Vec<bool>,
    /// Scratch: per part, its swept cylinder.
    cylinders: Vec<[Real; 3]>,
}

impl Sleep {
    fn new(look_ahead: Real, interval: Real, model: &Model) -> Self {
        let ne = model.hexes.state.len();
        let nn = model.nodes.x.len();
        Sleep {
            look_ahead,
            interval,
            next: 0.0,
            asleep: vec![false; ne],
            batch_skip: vec![false; ne.div_ceil(LANES)],
            node_skip: vec![false; nn.div_ceil(SKIP_BLOCK)],
            bc_base: model.nodes.bc.clone(),
            slept: 0.0,
            sleeping: 0,
            held: 0,
            rebuilds: 0,
            min_sleeping: usize::MAX,
            held_mask: vec![false; nn],
            cylinders: Vec::new(),
        }
    }
}

/// The rebuild interval for a look-ahead `l` (m) and a propeller advancing at `advance`
/// (m/s): the time to advance l / 20 (so the sweep widens the live region by a tenth of
/// the look-ahead), within [10 us, 10 ms].
pub fn rebuild_interval(look_ahead: Real, advance: Real) -> Real {
    (look_ahead / (20.0 * advance.abs().max(1e-3))).clamp(1e-5, 1e-2)
}

/// The propeller's reach over [t, t + span] into `out`: per part (each blade, the hub),
/// [axial lo, axial hi, radius] about the x axis, the part's axial extent in its own
/// frame swept by the advance (the centre moves along x only) and its largest radius.
pub(crate) fn reach_cylinders(
    prop: &crate::solve::contact::Propeller,
    t: Real,
    span: Real,
    out: &mut Vec<[Real; 3]>,
) {
    let (_, c0) = prop.pose(t);
    let (_, c1) = prop.pose(t + span);
    let (lo, hi) = (c0[0].min(c1[0]), c0[0].max(c1[0]));
    out.clear();
    for b in &prop.part_boxes {
        let mut r: Real = 0.0;
        for y in [b[0][1], b[1][1]] {
            for z in [b[0][2], b[1][2]] {
                r = r.max((y * y + z * z).sqrt());
            }
        }
        out.push([b[0][0] + lo, b[1][0] + hi, r.min(prop.radius)]);
    }
}

/// The mean share of `ice`'s hexes that are awake over [0, `end`] with the propeller
/// `prop` and a look-ahead `look_ahead` (m), for the cost estimate: at 32 times, the hexes
/// whose centre lies within the look-ahead plus half the hex's diagonal of the reach (the
/// rule's test on the hex's nodes, at rest; erosion and deformation left out).
pub fn mean_awake_share(
    prop: &crate::solve::contact::Propeller,
    ice: &crate::mesh::ice::IceMesh,
    look_ahead: Real,
    end: Real,
) -> Real {
    const SAMPLES: usize = 32;
    let span = 2.0 * rebuild_interval(look_ahead, prop.advance);
    let h = ice.h;
    let reach = look_ahead + 0.5 * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let centres: Vec<Vec3> = ice
        .hexes
        .iter()
        .map(|c| {
            let mut m = [0.0; 3];
            for &n in c {
                for k in 0..3 {
                    m[k] += 0.125 * ice.nodes[n as usize][k];
                }
            }
            m
        })
        .collect();
    let mut cylinders = Vec::new();
    let mut awake = 0usize;
    for i in 0..SAMPLES {
        let t = end * (i as Real + 0.5) / SAMPLES as Real;
        reach_cylinders(prop, t, span, &mut cylinders);
        awake += centres
            .par_iter()
            .filter(|&&p| distance2(p, &cylinders) <= reach * reach)
            .count();
    }
    awake as Real / (SAMPLES * centres.len().max(1)) as Real
}

/// Distance squared from `p` to the nearest of `cylinders` ([axial lo, axial hi, radius]
/// about the x axis).
#[inline]
fn distance2(p: Vec3, cylinders: &[[Real; 3]]) -> Real {
    let r = (p[1] * p[1] + p[2] * p[2]).sqrt();
    let mut best = Real::INFINITY;
    for c in cylinders {
        let dx = (c[0] - p[0]).max(p[0] - c[1]).max(0.0);
        let dr = (r - c[2]).max(0.0);
        best = best.min(dx * dx + dr * dr);
    }
    best
}

/// Per node of `m`, whether a hex it belongs to sleeps (`asleep`), into `held`.
fn held_nodes(m: &Model, asleep: &[bool], held: &mut [bool]) {
    if m.hexes.disjoint {
        held.par_iter_mut()
            .enumerate()
            .for_each(|(n, h)| *h = asleep[n / 8]);
    } else {
        let (start, corners) = (&m.hexes.node_corner_start, &m.hexes.node_corners);
        held.par_iter_mut().enumerate().for_each(|(n, h)| {
            *h = corners[start[n] as usize..start[n + 1] as usize]
                .iter()
                .any(|&c| asleep[c as usize / 8]);
        });
    }
}

impl Model {
    /// Let the ice that the propeller cannot reach sleep (see `model::sleep`): call after
    /// the boundary conditions and the propeller are set. Without a propeller nothing
    /// would be awake, so it is refused.
    pub fn enable_sleep(&mut self, look_ahead: Real) {
        let prop = self
            .contacts
            .propeller
            .as_ref()
            .expect("sleeping ice needs the propeller (its reach decides what sleeps)");
        let interval = rebuild_interval(look_ahead, prop.advance);
        self.sleep = Some(Sleep::new(look_ahead, interval, self));
    }

    /// Sleeping hexes after the last rebuild (0 without sleeping).
    pub fn sleeping_hexes(&self) -> usize {
        self.sleep.as_ref().map_or(0, |s| s.sleeping)
    }

    /// Per hex, whether it sleeps (after the last rebuild); `None` without sleeping.
    pub fn asleep(&self) -> Option<&[bool]> {
        self.sleep.as_ref().map(|s| s.asleep.as_slice())
    }

    /// Whether node `n` is held at rest by sleeping ice.
    pub fn is_held(&self, n: usize) -> bool {
        self.sleep
            .as_ref()
            .is_some_and(|s| self.nodes.bc[n] == NodeBc::Fixed && s.bc_base[n] != NodeBc::Fixed)
    }

    /// Whether a rebuild is due at the start of this step.
    pub(super) fn sleep_due(&self) -> bool {
        self.sleep
            .as_ref()
            .is_some_and(|s| self.clock.time >= s.next || self.clock.dt_prev >= s.interval)
    }

    /// Decide which hexes sleep from the positions and the propeller's reach now.
    pub(super) fn sleep_rebuild(&mut self) {
        let Some(mut s) = self.sleep.take() else {
            return;
        };
        let prop = self
            .contacts
            .propeller
            .as_ref()
            .expect("sleeping needs the propeller");
        reach_cylinders(prop, self.clock.time, 2.0 * s.interval, &mut s.cylinders);
        let l2 = s.look_ahead * s.look_ahead;
        {
            let (x, cyl) = (&self.nodes.x, &s.cylinders);
            s.held_mask
                .par_iter_mut()
                .enumerate()
                .for_each(|(n, near)| *near = distance2(x[n], cyl) <= l2);
        }
        {
            let (near, base, conn, hex) = (
                &s.held_mask,
                &s.bc_base,
                &self.hexes.conn,
                &self.hexes.state,
            );
            s.asleep.par_iter_mut().enumerate().for_each(|(e, a)| {
                *a = hex[e].alive
                    && !conn[e]
                        .iter()
                        .any(|&n| near[n as usize] || base[n as usize] == NodeBc::Velocity);
            });
        }
        // Held nodes (reuse `near`): a node of a sleeping hex.
        held_nodes(self, &s.asleep, &mut s.held_mask);
        for (n, bc) in self.nodes.bc.iter_mut().enumerate() {
            *bc = if s.held_mask[n] {
                NodeBc::Fixed
            } else {
                s.bc_base[n]
            };
        }
        self.refresh_tie_bc();
        // Nodes that stop: their kinetic energy leaves (in node order, one thread).
        let ties = self.cohesive.as_ref().and_then(|c| c.ties.as_ref());
        for n in 0..self.nodes.v.len() {
            let held = match ties {
                Some(t) => t.group_bc(n as u32).unwrap_or(NodeBc::Fixed) == NodeBc::Fixed,
                None => self.nodes.bc[n] == NodeBc::Fixed,
            };
            if held {
                // Held nodes' forces are not read (their batch is skipped).
                self.nodes.f[n] = [0.0; 3];
            }
            let w = self.nodes.v[n];
            if held && w != [0.0; 3] {
                s.slept += 0.5 * self.nodes.mass[n] * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
                self.nodes.v[n] = [0.0; 3];
            }
        }
        // A sleeping hex's terms carried to the next step would be booked at velocity 0.
        for (h, _) in self
            .hexes
            .state
            .iter_mut()
            .zip(&s.asleep)
            .filter(|(_, a)| **a)
        {
            h.bv_qv = 0.0;
            h.bv_ev = 0.0;
            h.hg_power = 0.0;
        }
        s.sleeping = s.asleep.iter().filter(|&&a| a).count();
        s.held = s.held_mask.iter().filter(|&&h| h).count();
        s.min_sleeping = s.min_sleeping.min(s.sleeping);
        s.rebuilds += 1;
        s.next = self.clock.time + s.interval;
        self.sleep = Some(s);
        self.refresh_sleep_skips();
        // The ice-ice contact's broad phase again, with every held pair once (its last
        // evaluation was made before these nodes were held).
        if let Some(ic) = &mut self.contacts.ice {
            ic.stale = true;
            ic.after_sleep = true;
        }
    }

    /// After a checkpoint is read: the sleeping hexes, the next rebuild and the slept
    /// energy, and what follows from them (held nodes, skip flags). Call before the tied
    /// groups are rebuilt; [`Model::refresh_sleep_skips`] after.
    pub(crate) fn restore_sleep(&mut self, asleep: &[bool], next: Real, slept: Real) {
        let Some(mut s) = self.sleep.take() else {
            return;
        };
        s.asleep.copy_from_slice(asleep);
        s.next = next;
        s.slept = slept;
        held_nodes(self, asleep, &mut s.held_mask);
        for n in 0..self.nodes.bc.len() {
            self.nodes.bc[n] = if s.held_mask[n] {
                NodeBc::Fixed
            } else {
                s.bc_base[n]
            };
        }
        s.sleeping = asleep.iter().filter(|&&a| a).count();
        s.held = s.held_mask.iter().filter(|&&h| h).count();
        self.sleep = Some(s);
        self.refresh_tie_bc();
    }

    /// The skip flags from the sleeping hexes and held nodes (after a checkpoint is read
    /// and the groups rebuilt).
    pub(crate) fn refresh_sleep_skips(&mut self) {
        let Some(s) = self.sleep.as_mut() else {
            return;
        };
        let hex = &self.hexes.state;
        for (k, skip) in s.batch_skip.iter_mut().enumerate() {
            let r = LANES * k..(LANES * (k + 1)).min(hex.len());
            *skip = r.clone().all(|e| s.asleep[e] || !hex[e].alive);
        }
        for (c, skip) in s.node_skip.iter_mut().enumerate() {
            let r = SKIP_BLOCK * c..(SKIP_BLOCK * (c + 1)).min(self.nodes.bc.len());
            *skip = self.nodes.bc[r].iter().all(|&b| b == NodeBc::Fixed);
        }
        if let Some(t) = self.cohesive.as_mut().and_then(|c| c.ties.as_mut()) {
            t.refresh_skip(&self.nodes.x);
        }
        if std::env::var("ICEMILL_DEBUG_SLEEP").is_ok() {
            if let Some(t) = self.cohesive.as_ref().and_then(|c| c.ties.as_ref()) {
                eprintln!("sleep: groups {}", t.skip_summary());
            }
            eprintln!(
                "sleep: batches {}/{} skipped, node blocks {}/{}, asleep {}",
                s.batch_skip.iter().filter(|&&b| b).count(),
                s.batch_skip.len(),
                s.node_skip.iter().filter(|&&b| b).count(),
                s.node_skip.len(),
                s.asleep.iter().filter(|&&b| b).count()
            );
        }
    }
}
