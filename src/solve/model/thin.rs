//! The step of thin ice: the highest frequency of a sliver, a rod or a small fragment,
//! estimated on its own patch of the mesh.
//!
//! # Why the hexes' estimate is not enough there
//! Each hex's stable frequency, $\omega = 2c/l$ (with the bulk viscosity's factor), is that
//! of a hex among neighbours that share its nodes, and it is what LS-DYNA takes
//! ($\Delta t = L_e/c$). It holds where the ice is thick: the highest mode of a free block of
//! 6 x 6 x 6 hexes has $\omega\Delta t/2 = 0.92$ at the 0.9 safety factor, of 2 x 2 x 2 0.96. It
//! does not where the ice is one hex thin, because the nodes there carry the mass of fewer
//! hexes. Measured at the hexes' step by power iteration on the model's own step (fully
//! integrated hex, no bulk viscosity, cubes of SPEC's ice; unstable above 1):
//!
//! | free block (hexes) | 1 x 1 x 1 | 1 x 1 x 2 | 1 x 1 x 8 | 1 x 2 x 2 | 1 x 3 x 3 | 1 x 8 x 8 | 2 x 2 x 2 |
//! |---|---:|---:|---:|---:|---:|---:|---:|
//! | $\omega\Delta t/2$ | 1.23 | 1.14 | 1.11 | 1.03 | 1.03 | 1.00 | 0.96 |
//!
//! and a rod of one hex's section standing on a fixed base, 2 to 4 hexes tall, 1.09 to
//! 1.11. The single hex is the element bound, $\omega^2 = r\,(2c/l)^2$ with
//! $r = 3K/(\lambda + 2G)$ (its breathing mode), which no mesh of such cubes exceeds; the rod's lateral
//! breathing is in phase along it, so it keeps most of that. With the default bulk
//! viscosity the rods and the small plates grow without bound within a few thousand steps
//! (`tests/verification/thin_ice.rs`). Milling makes such ice: the cut's edge at d/40 holds tens of
//! hexes one hex thin and a few one hex wide both ways once the blades are in.
//!
//! # The estimate
//! A hex is *thin* when along some axis neither of its two faces is joined to a live hex
//! (no neighbour, an eroded one, or, with extrinsic fracture, an activated face: the
//! copies there are cut). For a thin hex $e$ the patch is the live hexes within two rings
//! of it through shared nodes (tied groups), and the patch's highest frequency is found by
//! power iteration on $\mathbf M^{-1}\mathbf K$: $\mathbf K$ the patch's elastic stiffness
//! (the fully integrated hex at the reference positions, which is at least the one-point
//! hex's and the selectively reduced hex's), $\mathbf M$ the nodes' (groups') whole
//! lumped masses, boundary conditions left out. With the whole masses and only the
//! patch's stiffness, no Rayleigh quotient of the patch exceeds the model's, so the patch
//! finds no frequency the model does not have (but for the supports, left out to the safe
//! side), and a mode that lives in the sliver, dying out within two rings, it finds
//! (power iteration, from below, stopped once an iteration changes the Rayleigh quotient
//! by less than $10^{-4}$: the blocks above then come to 0.89-0.90 at the model's step).
//! Hex $e$'s bulk $\omega^2$ is then taken times $F_e = \max(1, \omega_p^2 l_e^2 / 4 c_e^2)$, its reference length
//! $l_e$ and wave speed $c_e$: the sliver's mode has the same safety factor as every hex.
//! Thick ice is never thin, so its step is as before.
//!
//! # When
//! At the build, for every hex; then, after each change of the topology (a hex eroded, the
//! copies at a point cut by an activated face), for the live hexes within two rings of the
//! change: the hexes whose patch or thinness it can have changed.
//!
//! # What it costs: a bound first, the patch within a budget
//! Whether a hex is thin is a look at its six faces; its patch's power iteration is a few
//! hundred stiffness products over a hundred hexes (about a millisecond). Ice that breaks
//! in many places at once makes thousands of hexes thin in a few steps, and judging each
//! at once made such a step hundreds of times dearer than the step itself. So a hex that
//! turns thin (or whose patch changed) first takes an upper bound,
//! $F^+_e = \max(1, \lambda^+ l_e^2/4c_e^2)$, with $\lambda^+$ the largest $\omega^2$ of any
//! lone hex of the mesh (its stiffness' largest eigenvalue over its corner mass at the
//! reference positions and masses; one per shape of hex, so once for the block's bricks).
//! No patch exceeds it: with the whole masses, $\mathbf u^T\mathbf K\mathbf u =
//! \sum_e \mathbf u_e^T\mathbf K_e\mathbf u_e \le \lambda^+\sum_e \mathbf u_e^T\mathbf M_e
//! \mathbf u_e \le \lambda^+\,\mathbf u^T\mathbf M\mathbf u$ (masses only grow with mass
//! scaling, and a node keeps the shares of its live hexes). The hex then waits in a queue
//! for its patch, and at most one patch per [`HEXES_PER_PATCH`] hexes of the mesh
//! (and [`MIN_PATCHES_PER_STEP`]) is estimated per step (first
//! come, first served; a hex judged again while it waits keeps its place). So the
//! estimate costs in proportion to what changed: each change is a walk of two rings and a
//! look at their faces, and each thin hex one patch, however many break in one step.
//! While it waits a hex's step is shorter than its patch asks, never longer (for a cube,
//! $F^+ = r$, the lone hex's 1.86 with SPEC's ice); thick ice never waits, and a step with
//! no more than the budget of new thin hexes gives the same bits as judging them at once.
//! A checkpoint keeps the factors and the queue, so a resumed run steps the same bits.

use super::*;
use crate::solve::full::{
    add_force_modes, cofactors, jacobian, modes, nodal, point, rate_times_volume,
};
use crate::solve::hex8::Lanes;

/// No hex, node or local index.
const NONE: u32 = u32::MAX;
/// Power iterations: at most, and the relative change of the Rayleigh quotient to stop at.
const MAX_ITERATIONS: usize = 400;
const TOLERANCE: Real = 1e-4;
/// Patches estimated per step at most: one per this many hexes of the mesh (a patch costs
/// about as much as the step of a few thousand hexes), and never fewer than
/// [`MIN_PATCHES_PER_STEP`]; the other thin hexes wait with their bound.
pub(crate) const HEXES_PER_PATCH: usize = 8192;
pub(crate) const MIN_PATCHES_PER_STEP: usize = 2;

/// The thin-ice estimate's scratch and counters (see the module's doc).
#[derive(Debug, Clone)]
pub(crate) struct Thin {
    lambda: Real,
    shear: Real,
    /// Per hex: the last round that reached it.
    seen: Vec<u32>,
    round: u32,
    /// The hexes of a patch, and per patch hex its corners' local indices.
    patch: Vec<u32>,
    corners: Vec<[u32; 8]>,
    /// Per node (plain mesh) or group (tied copies): its local index in the patch.
    local: Vec<u32>,
    dofs: Vec<u32>,
    mass: Vec<Real>,
    u: Vec<Vec3>,
    w: Vec<Vec3>,
    /// Hexes whose topology changed, hexes to judge again, and a ring's frontier and
    /// the next.
    pub(crate) changed: Vec<u32>,
    todo: Vec<u32>,
    front: Vec<u32>,
    next: Vec<u32>,
    /// Patches estimated.
    pub(crate) patches: u64,
    /// Hexes judged (thin or not) after changes of the topology.
    pub(crate) judged: u64,
    /// $\lambda^+$: the largest $\omega^2$ of a lone hex of the mesh (see the module's doc).
    bound_omega2: Real,
    /// Thin hexes waiting for their patch, first come first served; a hex taken off
    /// (judged not thin, eroded) is skipped when its turn comes.
    pub(crate) queue: std::collections::VecDeque<u32>,
    pub(crate) waiting: Vec<bool>,
    /// Patches per step, and those left to this one.
    per_step: usize,
    budget: usize,
}

impl Thin {
    pub(crate) fn new(ne: usize, material: &BulkMaterial) -> Self {
        Thin {
            lambda: material.lambda,
            shear: material.shear,
            seen: vec![0; ne],
            round: 0,
            patch: Vec::new(),
            corners: Vec::new(),
            local: Vec::new(),
            dofs: Vec::new(),
            mass: Vec::new(),
            u: Vec::new(),
            w: Vec::new(),
            changed: Vec::new(),
            todo: Vec::new(),
            front: Vec::new(),
            next: Vec::new(),
            patches: 0,
            judged: 0,
            bound_omega2: 0.0,
            queue: std::collections::VecDeque::new(),
            waiting: vec![false; ne],
            per_step: (ne / HEXES_PER_PATCH).max(MIN_PATCHES_PER_STEP),
            budget: 0,
        }
    }

    /// Grow two rings from the hexes of `front` (marked with `round`): each hex that
    /// `reach(e, corner, f)` gives from a hex of a ring, not marked yet, is marked and
    /// pushed onto `out`.
    fn two_rings(
        &mut self,
        round: u32,
        out: &mut Vec<u32>,
        reach: impl Fn(usize, usize, &mut dyn FnMut(usize)),
    ) {
        for _ in 0..2 {
            let front = std::mem::take(&mut self.front);
            let mut next = std::mem::take(&mut self.next);
            next.clear();
            for &e in &front {
                for c in 0..8 {
                    reach(e as usize, c, &mut |h| {
                        if self.seen[h] != round {
                            self.seen[h] = round;
                            next.push(h as u32);
                            out.push(h as u32);
                        }
                    });
                }
            }
            self.next = front;
            self.front = next;
        }
    }

    fn next_round(&mut self) -> u32 {
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.seen.fill(0);
            self.round = 1;
        }
        self.round
    }
}

/// $\mathbf K_e\mathbf u$ of the fully integrated elastic hex at positions `x`.
pub(crate) fn elastic_apply(x: &[Vec3; 8], u: &[Vec3; 8], lambda: Real, shear: Real) -> [Vec3; 8] {
    let comp = |p: &[Vec3; 8], r: usize| -> [Lanes<1>; 8] { std::array::from_fn(|i| [p[i][r]]) };
    let mx = [0, 1, 2].map(|r| modes(&comp(x, r)));
    let mu = [0, 1, 2].map(|r| modes(&comp(u, r)));
    let mut fm = [[[0.0; 1]; 8]; 3];
    for g in 0..8 {
        let p = point(g);
        let (cof, det) = cofactors(&jacobian(&mx, p));
        let t = rate_times_volume(&jacobian(&mu, p), &cof);
        let inv = 1.0 / det[0];
        let e = |r: usize, c: usize| 0.5 * (t[r][c][0] + t[c][r][0]) * inv;
        let tr = e(0, 0) + e(1, 1) + e(2, 2);
        let s = [
            [lambda * tr + 2.0 * shear * e(0, 0)],
            [lambda * tr + 2.0 * shear * e(1, 1)],
            [lambda * tr + 2.0 * shear * e(2, 2)],
            [2.0 * shear * e(0, 1)],
            [2.0 * shear * e(1, 2)],
            [2.0 * shear * e(0, 2)],
        ];
        add_force_modes(&mut fm, &s, &cof, p);
    }
    let f = fm.map(|m| nodal(&m.map(|a| [0.125 * a[0]])));
    std::array::from_fn(|i| [f[0][i][0], f[1][i][0], f[2][i][0]])
}

/// How the hexes hang together: through shared nodes, or through tied copies.
struct Topology<'a> {
    conn: &'a [[u32; 8]],
    hex: &'a [HexState],
    mass: &'a [Real],
    /// Per node, the mass that mass scaling added (empty without): the patch takes the
    /// masses without it.
    added: &'a [Real],
    /// Plain mesh: per node, its corners `8e + c`.
    node_corner_start: &'a [u32],
    node_corners: &'a [u32],
    face_neighbours: Option<&'a [[u32; 6]]>,
    coh: Option<&'a CohesiveModel>,
}

impl Topology<'_> {
    fn ties(&self) -> Option<&ties::Ties> {
        self.coh.and_then(|c| c.ties.as_ref())
    }

    /// The node or group that corner `c` of hex `e` moves with.
    fn dof(&self, e: usize, c: usize) -> u32 {
        match self.ties() {
            Some(t) => t.group_of[8 * e + c],
            None => self.conn[e][c],
        }
    }

    fn dof_mass(&self, e: usize, c: usize) -> Real {
        let n = self.conn[e][c];
        let (m, a) = match self.ties() {
            Some(t) => (
                t.group_mass_of(n, self.mass),
                if self.added.is_empty() {
                    0.0
                } else {
                    t.group_sum_of(n, self.added)
                },
            ),
            None => (
                self.mass[n as usize],
                self.added.get(n as usize).map_or(0.0, |&a| a),
            ),
        };
        if self.added.is_empty() { m } else { m - a }
    }

    /// Every hex, live or not, with a corner at the grid point of corner `c` of hex `e`.
    fn around(&self, e: usize, c: usize, mut f: impl FnMut(usize)) {
        match self.ties() {
            Some(t) => {
                for n in t.point_copies(t.point_of((8 * e + c) as u32)) {
                    if n != NONE {
                        f((n / 8) as usize);
                    }
                }
            }
            None => {
                let n = self.conn[e][c] as usize;
                let (a, b) = (self.node_corner_start[n], self.node_corner_start[n + 1]);
                for &k in &self.node_corners[a as usize..b as usize] {
                    f((k / 8) as usize);
                }
            }
        }
    }

    /// The live hexes that share corner `c`'s node (group) of hex `e`.
    fn joined_at(&self, e: usize, c: usize, mut f: impl FnMut(usize)) {
        let d = self.dof(e, c);
        if d == NONE {
            return;
        }
        self.around(e, c, |h| {
            if self.hex[h].alive && (0..8).any(|k| self.dof(h, k) == d) {
                f(h);
            }
        });
    }

    /// Whether face `f` (into `HEX_FACES`) of hex `e` is joined to a live hex.
    fn face_joined(&self, e: usize, f: usize) -> bool {
        if let Some(coh) = self.coh {
            let q = coh.hex_faces[e][f];
            return q != NONE && {
                let s = &coh.state[q as usize];
                let [a, b] = coh.hexes[q as usize];
                s.alive && !s.active && self.hex[a as usize].alive && self.hex[b as usize].alive
            };
        }
        self.face_neighbours
            .is_some_and(|nb| nb[e][f] != NONE && self.hex[nb[e][f] as usize].alive)
    }

    /// Whether live hex `e` is thin: along some axis neither face is joined.
    fn thin(&self, e: usize) -> bool {
        (0..3).any(|a| !self.face_joined(e, 2 * a) && !self.face_joined(e, 2 * a + 1))
    }
}

impl Model {
    /// Whether this model's step takes the thin-ice estimate: every model but the
    /// intrinsic fractured mesh (each hex on its own nodes, its springs holding the step).
    fn thin_topology(&self) -> Option<Topology<'_>> {
        let coh = self.cohesive.as_ref();
        if self.hexes.disjoint && coh.is_none_or(|c| c.ties.is_none()) {
            return None;
        }
        Some(Topology {
            conn: &self.hexes.conn,
            hex: &self.hexes.state,
            mass: &self.nodes.mass,
            added: &self.scaling.added_node,
            node_corner_start: &self.hexes.node_corner_start,
            node_corners: &self.hexes.node_corners,
            face_neighbours: self.contacts.face_neighbours.as_deref(),
            coh,
        })
    }

    /// Set up the thin-ice estimate and judge every hex at once (at the build, and after a
    /// checkpoint without the estimate's state was read).
    pub(crate) fn rebuild_thin(&mut self) {
        if let Some(mut thin) = self.setup_thin() {
            thin.todo.clear();
            thin.todo.extend(
                (0..self.hexes.conn.len() as u32).filter(|&e| self.hexes.state[e as usize].alive),
            );
            self.judge_thin(&mut thin, None, true);
            self.keep_thin(thin);
        }
    }

    /// Set up the thin-ice estimate with the factors and the queue a checkpoint kept
    /// (`factors` per hex; `queue` in its order).
    pub(crate) fn restore_thin(&mut self, factors: &[Real], queue: &[u32]) {
        let Some(mut thin) = self.setup_thin() else {
            return;
        };
        for (e, &f) in factors.iter().enumerate() {
            let loose = self.loose_factor(e);
            let c = &mut self.hexes.consts[e];
            c.thin = f;
            c.detached = loose.max(f);
        }
        thin.queue.clear();
        thin.waiting.fill(false);
        for &e in queue {
            thin.queue.push_back(e);
            thin.waiting[e as usize] = true;
        }
        self.keep_thin(thin);
    }

    /// The factors and the queue, for a checkpoint (empty without the estimate).
    pub(crate) fn thin_state(&self) -> (Vec<Real>, Vec<u32>) {
        match &self.thin {
            Some(t) => (
                self.hexes.consts.iter().map(|c| c.thin).collect(),
                t.queue
                    .iter()
                    .copied()
                    .filter(|&e| t.waiting[e as usize])
                    .collect(),
            ),
            None => (Vec::new(), Vec::new()),
        }
    }

    /// The estimate's scratch with its bound, or None for a model that does not take it.
    fn setup_thin(&mut self) -> Option<Thin> {
        self.thin_topology()?;
        // A plain mesh's faces from their neighbours.
        if self.cohesive.is_none() && self.contacts.face_neighbours.is_none() {
            self.contacts.face_neighbours =
                Some(crate::solve::ice_contact::face_neighbours(&self.hexes.conn));
        }
        let mut thin = self
            .thin
            .take()
            .unwrap_or_else(|| Thin::new(self.hexes.conn.len(), &self.material));
        thin.bound_omega2 = self.lone_hex_bound();
        Some(thin)
    }

    /// Keep the scratch; a plain mesh that cannot erode keeps its topology, so it keeps
    /// neither the faces nor the scratch.
    fn keep_thin(&mut self, thin: Thin) {
        let once = self.cohesive.is_none() && !self.effects.erosion && self.contacts.ice.is_none();
        if once {
            self.contacts.face_neighbours = None;
        } else {
            self.thin = Some(thin);
        }
    }

    /// $\lambda^+$ (see the module's doc): the largest eigenvalue of each shape of hex's
    /// elastic stiffness at the reference positions over its corner mass there, over the
    /// mesh, with a margin of $10^{-6}$ for the shapes' rounding.
    fn lone_hex_bound(&self) -> Real {
        let mut shapes: std::collections::HashMap<[i64; 21], Real> =
            std::collections::HashMap::new();
        let mut bound: Real = 0.0;
        for (e, nodes) in self.hexes.conn.iter().enumerate() {
            let x = nodes.map(|n| self.nodes.x0[n as usize]);
            let mut d = [0.0; 21];
            for c in 1..8 {
                for k in 0..3 {
                    d[3 * (c - 1) + k] = x[c][k] - x[0][k];
                }
            }
            let scale = d.iter().fold(0.0 as Real, |a, v| a.max(v.abs()));
            if !(scale > 0.0) {
                continue;
            }
            let key = d.map(|v| (v / scale * (1u64 << 30) as Real).round() as i64);
            // The stiffness is linear in the size of a shape.
            let unit = *shapes.entry(key).or_insert_with(|| {
                let xs: [Vec3; 8] = std::array::from_fn(|c| {
                    if c == 0 {
                        [0.0; 3]
                    } else {
                        std::array::from_fn(|k| d[3 * (c - 1) + k] / scale)
                    }
                });
                stiffness_max_eigenvalue(&xs, self.material.lambda, self.material.shear)
            });
            let mass0 = self.material.density * self.hexes.consts[e].volume0 / 8.0;
            bound = bound.max(unit * scale / mass0);
        }
        bound * (1.0 + 1e-6)
    }

    /// At the start of a step: this step's budget of patches, the first of it spent on
    /// the hexes waiting (their factors only fall, so the coming pass takes them).
    pub(super) fn thin_tick(&mut self) {
        let Some(mut thin) = self.thin.take() else {
            return;
        };
        thin.budget = thin.per_step;
        if !thin.queue.is_empty() {
            let start = Instant::now();
            let patches = thin.patches;
            self.serve_queue(&mut thin);
            self.counters.thin += start.elapsed();
            self.counters.thin_patches += thin.patches - patches;
        }
        self.thin = Some(thin);
    }

    /// After a change of the topology at hexes `changed`: judge again the live hexes within
    /// two rings of them, folding the new factors into `pass` if given.
    pub(super) fn thin_after(&mut self, changed: &[u32], pass: Option<&mut Pass>) {
        if let Some(thin) = self.thin.as_mut() {
            thin.changed.clear();
            thin.changed.extend_from_slice(changed);
            self.thin_after_changed(pass);
        }
    }

    /// [`Model::thin_after`] of the hexes in `thin.changed`.
    pub(super) fn thin_after_changed(&mut self, pass: Option<&mut Pass>) {
        let Some(mut thin) = self.thin.take() else {
            return;
        };
        let changed = std::mem::take(&mut thin.changed);
        let topo = self
            .thin_topology()
            .expect("the thin estimate has a topology");
        let round = thin.next_round();
        thin.todo.clear();
        thin.front.clear();
        for &e in &changed {
            if thin.seen[e as usize] != round {
                thin.seen[e as usize] = round;
                thin.front.push(e);
                thin.todo.push(e);
            }
        }
        let mut todo = std::mem::take(&mut thin.todo);
        thin.two_rings(round, &mut todo, |e, c, f| topo.around(e, c, f));
        thin.todo = todo;
        thin.changed = changed;
        let hex = &self.hexes.state;
        thin.todo.retain(|&e| hex[e as usize].alive);
        thin.todo.sort_unstable();
        self.judge_thin(&mut thin, pass, false);
        self.thin = Some(thin);
    }

    /// Judge the hexes of `thin.todo`: each one's factor $F$ (1 unless thin; `now`: its
    /// patch at once, else its bound and a place in the queue, which this step's budget
    /// then serves), then its hex's step factor, folded into `pass` if given.
    fn judge_thin(&mut self, thin: &mut Thin, pass: Option<&mut Pass>, now: bool) {
        let start = Instant::now();
        let patches = thin.patches;
        let todo = std::mem::take(&mut thin.todo);
        thin.judged += todo.len() as u64;
        for &e in &todo {
            let e = e as usize;
            let is_thin = self
                .thin_topology()
                .expect("the thin estimate has a topology")
                .thin(e);
            let factor = if !is_thin {
                thin.waiting[e] = false;
                1.0
            } else if now {
                thin.waiting[e] = false;
                self.thin_factor(thin, e)
            } else {
                if !thin.waiting[e] {
                    thin.waiting[e] = true;
                    thin.queue.push_back(e as u32);
                }
                self.thin_upper(thin, e)
            };
            self.set_thin(e, factor);
        }
        if !now {
            self.serve_queue(thin);
        }
        if let Some(pass) = pass {
            for &e in &todo {
                let e = e as usize;
                pass.fold(&self.hexes.state[e], &self.hexes.consts[e], e);
            }
        }
        thin.todo = todo;
        self.counters.thin += start.elapsed();
        self.counters.thin_patches += thin.patches - patches;
    }

    /// Estimate the patches of the hexes waiting, first come first served, while this
    /// step's budget lasts.
    fn serve_queue(&mut self, thin: &mut Thin) {
        while thin.budget > 0 {
            let Some(e) = thin.queue.pop_front() else {
                break;
            };
            let e = e as usize;
            if !thin.waiting[e] {
                continue;
            }
            thin.waiting[e] = false;
            if !self.hexes.state[e].alive {
                continue;
            }
            let f = self.thin_factor(thin, e);
            self.set_thin(e, f);
            thin.budget -= 1;
        }
    }

    fn set_thin(&mut self, e: usize, factor: Real) {
        let loose = self.loose_factor(e);
        let hc = &mut self.hexes.consts[e];
        hc.thin = factor;
        hc.detached = loose.max(factor);
    }

    /// $l_e^2/4c_e^2$ of hex `e`: its reference length and the ice's wave speed. With mass
    /// scaling the patch and the hex are taken without the mass it added, so that $F$ is the
    /// topology's and the hex's own frequency carries its mass: a hex that takes mass
    /// lowers its step's frequency by it (were $F$ taken with the scaled hex against an
    /// unscaled patch, it would grow with the hex's mass and ask for more without end).
    fn thin_scale(&self, e: usize) -> Real {
        let xe = self.hexes.conn[e].map(|n| self.nodes.x0[n as usize]);
        let b = hex8::b_vectors(&xe);
        let l = hex8::characteristic_length(&xe, hex8::volume_from_b(&xe, &b));
        let c = self.material.wave_speed;
        l * l / (4.0 * c * c)
    }

    /// The factor of thin hex `e` from its patch.
    fn thin_factor(&self, thin: &mut Thin, e: usize) -> Real {
        let topo = self
            .thin_topology()
            .expect("the thin estimate has a topology");
        let w2 = patch_omega2(&topo, thin, e, &self.nodes.x0);
        (w2 * self.thin_scale(e)).max(1.0)
    }

    /// The bound $F^+_e$ of thin hex `e` while it waits.
    fn thin_upper(&self, thin: &Thin, e: usize) -> Real {
        (thin.bound_omega2 * self.thin_scale(e)).max(1.0)
    }
}

/// The largest eigenvalue of the fully integrated elastic hex's stiffness at positions `x`.
fn stiffness_max_eigenvalue(x: &[Vec3; 8], lambda: Real, shear: Real) -> Real {
    let mut k = nalgebra::SMatrix::<Real, 24, 24>::zeros();
    for j in 0..24 {
        let mut u = [[0.0; 3]; 8];
        u[j / 3][j % 3] = 1.0;
        let f = elastic_apply(x, &u, lambda, shear);
        for i in 0..24 {
            k[(i, j)] = f[i / 3][i % 3];
        }
    }
    let k = (k + k.transpose()) * 0.5;
    k.symmetric_eigenvalues().max()
}

/// The highest $\omega^2$ of the patch of thin hex `e` (see the module's doc).
fn patch_omega2(topo: &Topology, thin: &mut Thin, e: usize, x0: &[Vec3]) -> Real {
    // The patch: live hexes within two rings through shared nodes, in hex order.
    let round = thin.next_round();
    thin.patch.clear();
    thin.front.clear();
    thin.seen[e] = round;
    thin.patch.push(e as u32);
    thin.front.push(e as u32);
    let mut patch = std::mem::take(&mut thin.patch);
    thin.two_rings(round, &mut patch, |h, c, f| topo.joined_at(h, c, f));
    thin.patch = patch;
    thin.patch.sort_unstable();
    // Local indices of the patch's nodes (groups), in order of first appearance.
    thin.dofs.clear();
    thin.mass.clear();
    thin.corners.clear();
    for &h in &thin.patch {
        let h = h as usize;
        let mut local = [NONE; 8];
        for c in 0..8 {
            let d = topo.dof(h, c) as usize;
            if thin.local.len() <= d {
                thin.local.resize(d + 1, NONE);
            }
            if thin.local[d] == NONE {
                thin.local[d] = thin.dofs.len() as u32;
                thin.dofs.push(d as u32);
                thin.mass.push(topo.dof_mass(h, c));
            }
            local[c] = thin.local[d];
        }
        thin.corners.push(local);
    }
    let n = thin.dofs.len();
    // A start with every kind of motion in it, the same for every run.
    thin.u.clear();
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..n {
        let mut r = [0.0; 3];
        for c in r.iter_mut() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            *c = (s >> 11) as Real / (1u64 << 53) as Real - 0.5;
        }
        thin.u.push(r);
    }
    thin.w.clear();
    thin.w.resize(n, [0.0; 3]);
    let mut rq_prev = 0.0;
    let mut rq = 0.0;
    for it in 0..MAX_ITERATIONS {
        // u normalised in the mass norm.
        let norm: Real = (0..n)
            .map(|i| thin.mass[i] * crate::math::dot(thin.u[i], thin.u[i]))
            .sum();
        let inv = 1.0 / norm.sqrt();
        for u in thin.u.iter_mut() {
            *u = u.map(|c| c * inv);
        }
        thin.w.fill([0.0; 3]);
        for (k, &h) in thin.patch.iter().enumerate() {
            let h = h as usize;
            let xe = topo.conn[h].map(|m| x0[m as usize]);
            let ue = thin.corners[k].map(|i| thin.u[i as usize]);
            let f = elastic_apply(&xe, &ue, thin.lambda, thin.shear);
            for c in 0..8 {
                let w = &mut thin.w[thin.corners[k][c] as usize];
                for d in 0..3 {
                    w[d] += f[c][d];
                }
            }
        }
        rq = (0..n)
            .map(|i| crate::math::dot(thin.u[i], thin.w[i]))
            .sum::<Real>();
        for i in 0..n {
            let m = 1.0 / thin.mass[i];
            thin.u[i] = thin.w[i].map(|c| c * m);
        }
        if it > 10 && (rq - rq_prev).abs() <= TOLERANCE * rq {
            break;
        }
        rq_prev = rq;
    }
    for &d in &thin.dofs {
        thin.local[d as usize] = NONE;
    }
    thin.patches += 1;
    rq
}

#[cfg(test)]
mod tests;
