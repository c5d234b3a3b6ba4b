//! Ice-ice contact ("eroding single surface", SPEC §6): the free faces of the ice against
//! the free nodes of the ice, chips against the block and against each other, with
//! Coulomb friction (mu = 0.1). Exists only when the scene names `ice_ice_contact`.
//!
//! # What is free
//! A face of a live hex is free when nothing holds it: with `fracture`, when its cohesive
//! element is gone (separated, or removed with an eroded neighbour) or it is on the
//! block's boundary; without, when the neighbour across it is eroded or absent. The free
//! surface is live: the status is read again at every evaluation, and the free nodes (the
//! nodes of free faces) are gathered at every rebuild.
//!
//! # Detection: behind a free face of the hex
//! A free node n is in contact with a live hex e (not its own) when it is behind one of
//! e's free faces F: behind F's plane, in front of the opposite face's plane and nearer F
//! (inside the half of e at F), and over F to its rim. The depth g is measured to the
//! bilinear face at the closest point, whose bilinear weights w_i spread the reaction to
//! F's four nodes, and whose normal pushes (a gap taken from the face's mean plane pumps
//! energy in through a warped face). Two cases keep bonded neighbours apart:
//! - a node closing a crack (e is the hex its own hex was bonded to, across face F) counts
//!   only through F, rim included (the crack faces match node to node), and only while
//!   less than a quarter of F's size deep;
//! - a node that started on a corner of e (bonded to e around a shared edge or corner,
//!   through the hexes between) is never in contact with e, as the same node of a mesh
//!   without fracture, a node of e, is not. It lies on three of e's face planes, the
//!   cohesive penalty's compliance moves it behind them, and where the blade crushes the
//!   surface at an edge it sinks behind e's free face there: counted, that is a stiff
//!   spurious spring that switches on deep (at d/40, 7 rps: 1.3 mm, a sixth of the edge,
//!   and the run blew up). The contact lost is that of a chip's corner against the hex it
//!   was diagonal to, near where it broke off; the chip still touches every other hex.
//!
//! # One face per node, kept while the contact lasts
//! A node inside several hexes (on a shared edge or corner of their faces) touches through
//! one: the face it touched at the previous step while it is still behind it, else the
//! face it moved into the most over the step (not the shallowest, see
//! `through_free_face`). Judged afresh every step,
//! a node that pushed in through a face near an edge would switch to the neighbouring face
//! whose plane it lies on (at no depth), losing its penalty's energy and its resistance:
//! the face-on-face impact of the tests lost 3-5% of its energy that way and rang the
//! hourglass modes (11-15% of the energy); kept, the ledger closes to 0.8%.
//!
//! # A contact begins at no force
//! The penalty acts on the depth beyond the one the node had when its contact began (its
//! offset), and the offset follows the node down to any smaller depth as it backs out
//! (LS-DYNA's IGNORE option for initial penetrations). A contact that a node makes by
//! moving begins within one step's travel of the face, where the offset is a fraction of
//! a micrometre. A contact that appears deep, where erosion exposes a face that a crushed
//! neighbour's node had already passed, would otherwise spring to k g at once: energy
//! made from nothing (in the quick scene, 0.065 J in 0.2 ms, a 9% hole in the ledger that
//! the hourglass and erosion then absorbed).
//!
//! When the node's contact moves to another face (of the same hex or another), what it
//! carries is its penetration g - offset, not its offset: the new face's offset is its
//! depth less the penetration of the previous step, so the penalty force goes on from
//! where it was. Carrying the offset instead sprang a node that left one face at a depth
//! of 0.1 um into the face beside it, 0.39 mm deep, with 346 N at once: at S4 at 136.4 ms
//! two lone corner copies left at 50-150 m/s and the ledger lost 1.3%.
//!
//! # Penalty and friction
//! As against the propeller: $\mathbf f = k g \mathbf n$ on the node with the
//! soft-constraint stiffness $k = s\,m/(\Delta t^2 L)$ (s = 0.1, m the smaller of the
//! node's mass and the face's mass at the contact point $\sum w_i m_i$, L the largest
//! contact load among the pair's nodes, at least 2, see [`LOAD_BUDGET`]), and
//! $-w_i \mathbf f$ on the face's nodes, so the pair exerts no net force (momentum is
//! conserved exactly). Friction is an elastic-slip spring returned to the Coulomb cone
//! $\mu |\mathbf f_n|$; as against the propeller, the return's slip is dissipated and the
//! stick spring's energy is stored.
//!
//! # The stiffness follows the step, the masses and the load
//! A pair's k changes under a held penetration: with the step, with the pair's mass as
//! the contact point slides over the face's nodes (and as mass scaling adds mass), and with
//! L as other pairs come and go. As against the propeller (`solve::contact`, "The
//! stiffness follows the step"), central differences then let the forces do
//! $\tfrac12(k_1 - k_0)\,g_0 g_1$ less work than the spring's energy gains, and the stick
//! spring's energy changes by $\tfrac12|\mathbf f_t|^2(1/k_1 - 1/k_0)$ at the force it
//! holds: each pair books the two ([`IceHit::stiffening`]) against its k and penetration of
//! the step before (the node's, carried with its contact to another face), and the ledger
//! takes their sum as supplied, with the propeller contact's (`contact_stiffening_J`).
//!
//! # Broad phase: a sorted spatial hash, rebuilt when the margin is used up
//! At a rebuild, every live hex with a free face is entered into the cells of a uniform
//! grid (cell = the largest element extent plus twice the margin) that its bounding box,
//! inflated by the margin, overlaps: a list of (cell key, hex) sorted once, so a free
//! node finds its candidates by a binary search of its own cell. The pairs (node, hex)
//! whose inflated box holds the node are kept and evaluated every step. Two bodies
//! approach each other at most at $2 v_b$, with $v_b$ the larger of 1.5 times the fastest
//! free node at the rebuild and the propeller's surface speed; the list is rebuilt before
//! the summed $2 v_b \Delta t$ exceeds the margin, so no pair can be missed in between.
//! The pair list is sorted and summed in its order: deterministic for any thread count.
//!
//! With sleeping ice (`model::sleep`) the broad phase leaves out the pairs of held ice
//! (a held node and a hex whose nodes are all held) that did not touch at the last
//! evaluation: held nodes keep their place until the next sleep rebuild, so such a pair
//! stays apart, and the evaluation is the same bits without it. A held hex enters the
//! grid only near a free node that moves (or where it touches), a held node looks up
//! its cell only inside the boxes of the hexes that move (or where it touches); the first
//! broad phase after a sleep rebuild leaves nothing out (docs/performance.md measures
//! what it saves on the 600 mm sheet).

use rayon::prelude::*;

use crate::math::{Real, Vec3, cross, dot, sub};
use crate::mesh::ice::HEX_FACES;
use crate::solve::contact::PENALTY_SCALE;

mod geometry;
use geometry::*;

/// Margin of the broad phase as a fraction of the smallest element edge.
const MARGIN_FRACTION: Real = 0.5;
/// At most this many steps between rebuilds.
const MAX_INTERVAL: u64 = 100;
/// Slowest approach speed assumed (m/s).
const SPEED_FLOOR: Real = 1.0;

/// One pair's result this step.
#[derive(Debug, Clone, Copy, Default)]
pub struct IceHit {
    pub active: bool,
    /// Force on the node (normal + friction); the face's nodes get -w_i times it.
    pub force: Vec3,
    /// Outward normal of the face at the contact point.
    pub normal: Vec3,
    pub face_nodes: [u32; 4],
    pub weights: [Real; 4],
    pub depth: Real,
    pub stored: Real,
    pub friction: Real,
    /// The pair's mass: the smaller of the node's and the face's at the contact point.
    pub mass: Real,
    /// Index of the face (into `HEX_FACES`) the node is behind; remembered while the
    /// contact lasts.
    pub face: u8,
    /// Whether the contact goes on through the face of the previous step.
    pub continuing: bool,
    /// Penetration the penalty ignores: the depth the node had when its contact began,
    /// lowered as it backs out (see the module's notes).
    pub offset: Real,
    /// The pair's penalty stiffness this step (0 where not in contact).
    pub k: Real,
    /// The energy the penalty's stiffening since the step before supplied (see "The
    /// stiffness follows the step, the masses and the load" in the module's text).
    pub stiffening: Real,
    /// The node's contact at the previous step, if it was in contact then.
    pub before: Option<Before>,
}

/// A node's contact at the step before, carried to this step's kept pair.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Before {
    /// The penetration the penalty ignored (see "A contact begins at no force").
    pub offset: Real,
    /// The depth less the offset.
    pub penetration: Real,
    /// The penalty stiffness.
    pub k: Real,
}

/// What the evaluation reads of the model.
pub struct IceView<'a> {
    pub x: &'a [Vec3],
    /// Reference positions: tell a node that started on a corner of the hex.
    pub x0: &'a [Vec3],
    pub v: &'a [Vec3],
    pub mass: &'a [Real],
    pub conn: &'a [[u32; 8]],
    pub alive: &'a (dyn Fn(usize) -> bool + Sync),
    /// Is face f (index into `HEX_FACES`) of live hex e free?
    pub free: &'a (dyn Fn(usize, usize) -> bool + Sync),
    /// The face of hex e that node n's own hex shared with it in the mesh (with fracture:
    /// the face of a cohesive element between them), if any.
    pub shared_face: &'a (dyn Fn(usize, usize) -> Option<usize> + Sync),
    pub disjoint: bool,
    /// With sleeping ice: is node n held at rest (a fixed node) until the next sleep
    /// rebuild? A pair whose node and whose hex's nodes are all held cannot change, so
    /// the broad phase leaves it out unless it is in contact (see [`IceContact::rebuild`]).
    pub held: Option<&'a (dyn Fn(usize) -> bool + Sync)>,
}

/// Ice-ice contact state, kept between steps.
#[derive(Debug, Clone)]
pub struct IceContact {
    pub mu: Option<Real>,
    /// Broad-phase margin (m).
    pub margin: Real,
    /// Hash cell edge (m).
    pub cell: Real,
    /// Candidate pairs (node, hex), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Stick force per pair.
    pub tangential: Vec<Vec3>,
    pub hits: Vec<IceHit>,
    /// Approach-speed bound of the current list and the travel used up so far.
    pub speed_bound: Real,
    pub travel: Real,
    /// Whether the list must be rebuilt before the next evaluation.
    pub stale: bool,
    pub rebuilds: u64,
    /// Eroded hexes plus deleted cohesive elements at the last rebuild: the free surface
    /// changes only when these do, and the list is rebuilt at once when they have.
    pub topology: u64,
    /// Penalty energy stored now and friction dissipated in the last evaluation.
    pub stored: Real,
    /// The energy the penalties' stiffening supplied in the last evaluation.
    pub stiffening: Real,
    pub active: usize,
    /// Set at a sleep rebuild: the next broad phase leaves no held pair out (the last
    /// evaluation was made before those nodes were held).
    pub after_sleep: bool,
    // Scratch of the rebuild, kept so that rebuilding allocates only when lists grow.
    free_mask: Vec<u8>,
    /// With sleeping ice, per hex: all its nodes held; per hex and per node: in a pair in
    /// contact at the last evaluation.
    hex_held: Vec<bool>,
    hex_touching: Vec<bool>,
    node_touching: Vec<bool>,
    node_free: Vec<bool>,
    cells: Vec<(u64, u32)>,
    /// Contact load per node during an evaluation (zero outside it).
    load: Vec<Real>,
    boxes: Vec<[Vec3; 2]>,
    spare_pairs: Vec<[u32; 2]>,
    spare_tangential: Vec<Vec3>,
    spare_hits: Vec<IceHit>,
}

impl IceContact {
    /// Contact for a mesh with elements `conn` at positions `x`.
    pub fn new(x: &[Vec3], conn: &[[u32; 8]], mu: Option<Real>) -> Self {
        let (mut hmin, mut hmax) = (Real::MAX, 0.0 as Real);
        for h in conn {
            let xe = h.map(|n| x[n as usize]);
            let b = aabb(&xe);
            for k in 0..3 {
                let d = b[1][k] - b[0][k];
                hmin = hmin.min(d);
                hmax = hmax.max(d);
            }
        }
        if conn.is_empty() {
            (hmin, hmax) = (1.0, 1.0);
        }
        let margin = MARGIN_FRACTION * hmin;
        IceContact {
            mu,
            margin,
            cell: hmax + 2.0 * margin,
            pairs: Vec::new(),
            tangential: Vec::new(),
            hits: Vec::new(),
            speed_bound: 0.0,
            travel: 0.0,
            stale: true,
            rebuilds: 0,
            topology: 0,
            stored: 0.0,
            stiffening: 0.0,
            active: 0,
            after_sleep: false,
            free_mask: Vec::new(),
            hex_held: Vec::new(),
            hex_touching: Vec::new(),
            node_touching: Vec::new(),
            node_free: Vec::new(),
            cells: Vec::new(),
            load: Vec::new(),
            boxes: Vec::new(),
            spare_pairs: Vec::new(),
            spare_tangential: Vec::new(),
            spare_hits: Vec::new(),
        }
    }

    /// Rebuild the candidate pairs. `surface_speed`: the fastest the propeller moves ice.
    pub fn rebuild(&mut self, m: &IceView, surface_speed: Real) {
        let ne = m.conn.len();
        self.free_mask.resize(ne, 0);
        self.free_mask
            .par_iter_mut()
            .enumerate()
            .for_each(|(e, mask)| {
                *mask = 0;
                if (m.alive)(e) {
                    for f in 0..6 {
                        if (m.free)(e, f) {
                            *mask |= 1 << f;
                        }
                    }
                }
            });
        self.node_free.clear();
        self.node_free.resize(m.x.len(), false);
        self.boxes.resize(ne, [[0.0; 3]; 2]);
        self.cells.clear();
        let inv = 1.0 / self.cell;
        for e in 0..ne {
            let mask = self.free_mask[e];
            if mask == 0 {
                continue;
            }
            for (f, face) in HEX_FACES.iter().enumerate() {
                if mask & (1 << f) != 0 {
                    for &c in face {
                        self.node_free[m.conn[e][c] as usize] = true;
                    }
                }
            }
            let xe = m.conn[e].map(|n| m.x[n as usize]);
            let mut b = aabb(&xe);
            for k in 0..3 {
                b[0][k] -= self.margin;
                b[1][k] += self.margin;
            }
            self.boxes[e] = b;
        }
        // With sleeping ice, what held ice can still touch: a held hex only near a free
        // node that moves, a held node only near a hex that moves, and any pair in contact.
        let held = if self.after_sleep { None } else { m.held };
        self.after_sleep = false;
        let (moving_nodes, moving_hexes) = match held {
            Some(held) => self.held_reach(m, held),
            None => (EVERYWHERE, EVERYWHERE),
        };
        for e in 0..ne {
            if self.free_mask[e] == 0 {
                continue;
            }
            let b = self.boxes[e];
            if held.is_some()
                && self.hex_held[e]
                && !self.hex_touching[e]
                && !overlap(&b, &moving_nodes)
            {
                continue;
            }
            let lo = b[0].map(|c| (c * inv).floor() as i64);
            let hi = b[1].map(|c| (c * inv).floor() as i64);
            for i in lo[0]..=hi[0] {
                for j in lo[1]..=hi[1] {
                    for k in lo[2]..=hi[2] {
                        self.cells.push((cell_key([i, j, k]), e as u32));
                    }
                }
            }
        }
        self.cells.par_sort_unstable();
        let mut vmax: Real = 0.0;
        for (n, &free) in self.node_free.iter().enumerate() {
            if free && m.mass[n] > 0.0 {
                vmax = vmax.max(dot(m.v[n], m.v[n]).sqrt());
            }
        }
        self.spare_pairs.clear();
        self.spare_tangential.clear();
        self.spare_hits.clear();
        let mut j = 0;
        for n in 0..m.x.len() {
            if !self.node_free[n] || m.mass[n] <= 0.0 {
                continue;
            }
            let p = m.x[n];
            // A held node outside every moving hex's box can touch only held hexes, and
            // those only if it touched one already.
            let frozen = held.is_some_and(|h| h(n));
            if frozen && !self.node_touching[n] && !inside(p, &moving_hexes) {
                continue;
            }
            let key = cell_key(p.map(|c| (c * inv).floor() as i64));
            let start = self.cells.partition_point(|&(k, _)| k < key);
            for &(k, e) in &self.cells[start..] {
                if k != key {
                    break;
                }
                // Its own hex; with fracture, a hex it is bonded to across a face that
                // still holds (any deletion rebuilds the list), and a hex it started on a
                // corner of but does not share a face with: never in contact (see
                // `pair_geometry`).
                let own = if m.disjoint {
                    n / 8 == e as usize
                        || match (m.shared_face)(n, e as usize) {
                            Some(f) => !(m.free)(e as usize, f),
                            None => m.conn[e as usize]
                                .iter()
                                .any(|&c| m.x0[c as usize] == m.x0[n]),
                        }
                } else {
                    m.conn[e as usize].contains(&(n as u32))
                };
                let b = &self.boxes[e as usize];
                if own || !inside(p, b) {
                    continue;
                }
                let pair = [n as u32, e];
                // Carry the stick force of pairs that stay (both lists are sorted).
                while j < self.pairs.len() && self.pairs[j] < pair {
                    j += 1;
                }
                let (ft, hit) = if j < self.pairs.len() && self.pairs[j] == pair {
                    (self.tangential[j], self.hits[j])
                } else {
                    ([0.0; 3], IceHit::default())
                };
                self.spare_pairs.push(pair);
                self.spare_tangential.push(ft);
                self.spare_hits.push(hit);
            }
        }
        std::mem::swap(&mut self.pairs, &mut self.spare_pairs);
        std::mem::swap(&mut self.tangential, &mut self.spare_tangential);
        std::mem::swap(&mut self.hits, &mut self.spare_hits);
        self.speed_bound = (1.5 * vmax).max(surface_speed).max(SPEED_FLOOR);
        self.travel = 0.0;
        self.stale = false;
        self.rebuilds += 1;
    }

    /// With sleeping ice, before the broad phase: which free hexes are held whole, which
    /// hexes and nodes touch at the last evaluation, and the boxes of the free nodes that
    /// move and of the (inflated) boxes of the free hexes that move.
    ///
    /// A pair of a held node and a hex of held nodes keeps its geometry until the next
    /// sleep rebuild: if it did not touch at the last evaluation (made with the held
    /// positions: the first broad phase after a sleep rebuild leaves nothing out, see
    /// [`IceContact::after_sleep`]), it does not touch before the next. So the pairs left
    /// out are pairs that stay apart, and the evaluation (the active pairs, in their
    /// order) is the same bits as with them.
    fn held_reach(
        &mut self,
        m: &IceView,
        held: &(dyn Fn(usize) -> bool + Sync),
    ) -> ([Vec3; 2], [Vec3; 2]) {
        let ne = m.conn.len();
        let free_mask = &self.free_mask;
        self.hex_held.resize(ne, false);
        self.hex_held.par_iter_mut().enumerate().for_each(|(e, h)| {
            *h = free_mask[e] != 0 && m.conn[e].iter().all(|&n| held(n as usize));
        });
        self.hex_touching.clear();
        self.hex_touching.resize(ne, false);
        self.node_touching.clear();
        self.node_touching.resize(m.x.len(), false);
        for (h, &[n, e]) in self.hits.iter().zip(&self.pairs) {
            if h.active {
                self.hex_touching[e as usize] = true;
                self.node_touching[n as usize] = true;
            }
        }
        let mut nodes = NOWHERE;
        for (n, &free) in self.node_free.iter().enumerate() {
            if free && m.mass[n] > 0.0 && !held(n) {
                grow(&mut nodes, &[m.x[n], m.x[n]]);
            }
        }
        let mut hexes = NOWHERE;
        for ((&mask, &held), b) in free_mask.iter().zip(&self.hex_held).zip(&self.boxes) {
            if mask != 0 && !held {
                grow(&mut hexes, b);
            }
        }
        (nodes, hexes)
    }

    /// Note that a step of `dt` was taken; the list goes stale before the margin is used up
    /// (or after [`MAX_INTERVAL`] steps' worth of travel at the bound).
    pub fn advance(&mut self, dt: Real) {
        let per_step = 2.0 * self.speed_bound * dt;
        self.travel += per_step;
        let cap = self.margin.min(per_step * MAX_INTERVAL as Real);
        if self.travel + per_step * DT_GROWTH_BOUND > cap {
            self.stale = true;
        }
    }

    /// Contact forces at positions x_n, velocities v_{n-1/2}, added to `f`. Returns the
    /// friction work dissipated in this step.
    ///
    /// Passes: the geometry of every pair (parallel); one face per node; each node's
    /// contact load, the sum of its weights over the active pairs (1 as the pair's node,
    /// w_i as a face node); then the forces, each pair's stiffness divided by the largest
    /// load among its nodes but at least [`LOAD_BUDGET`] (parallel), and the scatter in
    /// pair order.
    pub fn evaluate(&mut self, m: &IceView, f: &mut [Vec3], dt: Real) -> Real {
        let mu = self.mu;
        self.hits
            .par_iter_mut()
            .zip(self.pairs.par_iter())
            .for_each(|(hit, &[n, e])| {
                let face = hit.active.then_some(hit.face as usize);
                let before = hit.active.then_some(Before {
                    offset: hit.offset,
                    penetration: (hit.depth - hit.offset).max(0.0),
                    k: hit.k,
                });
                *hit = pair_geometry(m, n as usize, e as usize, face, dt).unwrap_or_default();
                hit.before = before;
            });
        keep_one_hit_per_node(&self.pairs, &mut self.hits);
        self.load.resize(m.x.len(), 0.0);
        for (h, &[n, _]) in self.hits.iter().zip(&self.pairs) {
            if h.active {
                self.load[n as usize] += 1.0;
                for (i, &q) in h.face_nodes.iter().enumerate() {
                    self.load[q as usize] += h.weights[i];
                }
            }
        }
        let load = &self.load;
        self.hits
            .par_iter_mut()
            .zip(self.tangential.par_iter_mut())
            .zip(self.pairs.par_iter())
            .for_each(|((hit, ft), &[n, _])| {
                if !hit.active {
                    *ft = [0.0; 3];
                    return;
                }
                let mut share = load[n as usize];
                for (i, &q) in hit.face_nodes.iter().enumerate() {
                    if hit.weights[i] > 0.0 {
                        share = share.max(load[q as usize]);
                    }
                }
                *ft = pair_force(m, n as usize, hit, *ft, mu, dt, share.max(LOAD_BUDGET));
            });
        let (mut stored, mut friction, mut stiffening, mut active) = (0.0, 0.0, 0.0, 0);
        for (h, &[n, _]) in self.hits.iter().zip(&self.pairs) {
            if !h.active {
                continue;
            }
            self.load[n as usize] = 0.0;
            let fi = &mut f[n as usize];
            for k in 0..3 {
                fi[k] += h.force[k];
            }
            for (i, &fnode) in h.face_nodes.iter().enumerate() {
                self.load[fnode as usize] = 0.0;
                let fj = &mut f[fnode as usize];
                for k in 0..3 {
                    fj[k] -= h.weights[i] * h.force[k];
                }
            }
            stored += h.stored;
            friction += h.friction;
            stiffening += h.stiffening;
            active += 1;
        }
        self.stored = stored;
        self.stiffening = stiffening;
        self.active = active;
        friction
    }
}

/// A node touches the other body through one face: of its active pairs (contiguous, the
/// list is sorted by node) a continuing contact is kept before a new one, then the
/// shallowest, the first on a tie. A node on a shared edge or corner of coplanar faces
/// would otherwise push through each of them. The kept pair's offset: going on through
/// the same face, the previous offset lowered to the depth; through another face (or
/// another hex), the depth less the previous penetration, so that the force is continuous;
/// for a node that was in no contact, the whole depth.
fn keep_one_hit_per_node(pairs: &[[u32; 2]], hits: &mut [IceHit]) {
    let mut start = 0;
    while start < pairs.len() {
        let n = pairs[start][0];
        let mut end = start;
        let mut best: Option<usize> = None;
        while end < pairs.len() && pairs[end][0] == n {
            let rank = |h: &IceHit| (!h.continuing, h.depth);
            if hits[end].active && best.is_none_or(|b| rank(&hits[end]) < rank(&hits[b])) {
                best = Some(end);
            }
            end += 1;
        }
        if let Some(b) = best {
            let before = hits[start..end].iter().find_map(|h| h.before);
            let depth = hits[b].depth;
            hits[b].offset = match before {
                None => depth,
                Some(p) if hits[b].continuing => p.offset.min(depth),
                Some(p) => (depth - p.penetration).clamp(0.0, depth),
            };
            // The node's contact before, wherever it was: its penalty's stiffening.
            hits[b].before = before;
            for (i, h) in hits[start..end].iter_mut().enumerate() {
                if start + i != b {
                    h.active = false;
                }
            }
        }
        start = end;
    }
}

/// Contact load every pair's stiffness is divided by, at the least: a node pushing into a
/// face is usually also a face node that a node of the other body pushes into (meshes that
/// meet node to node give every node exactly 1 + 1). A fixed divisor keeps a pair's
/// stiffness constant through its contact, so its penalty energy is that of one spring;
/// only beyond this load (several nodes on one) is k divided further.
const LOAD_BUDGET: Real = 2.0;
/// A node in front of any face plane of a hex by more than this fraction of the face's
/// size is outside it.
const INSIDE_TOLERANCE: Real = 1e-9;
/// A node farther than this fraction of a hex's extent outside its box is not behind any
/// of its faces.
const BOX_GROWTH: Real = 0.05;
/// Contact is taken through a face only inside this margin of its rim (natural coordinates).
const EDGE_TOLERANCE: Real = 1e-3;
/// Deepest a node may be behind a crack face, over the face's size, and still be
/// closing that crack (deeper, it came from elsewhere).
const CRACK_DEPTH: Real = 0.25;
/// Ratio by which dt may grow over a step, allowed for in the stale test: the model's.
use crate::solve::timestep::DT_GROWTH as DT_GROWTH_BOUND;

/// A box that holds every point, and one that holds none.
const EVERYWHERE: [Vec3; 2] = [[Real::NEG_INFINITY; 3], [Real::INFINITY; 3]];
const NOWHERE: [Vec3; 2] = [[Real::INFINITY; 3], [Real::NEG_INFINITY; 3]];

fn inside(p: Vec3, b: &[Vec3; 2]) -> bool {
    (0..3).all(|d| p[d] >= b[0][d] && p[d] <= b[1][d])
}

fn overlap(a: &[Vec3; 2], b: &[Vec3; 2]) -> bool {
    (0..3).all(|d| a[0][d] <= b[1][d] && b[0][d] <= a[1][d])
}

fn grow(a: &mut [Vec3; 2], b: &[Vec3; 2]) {
    for d in 0..3 {
        a[0][d] = a[0][d].min(b[0][d]);
        a[1][d] = a[1][d].max(b[1][d]);
    }
}

fn cell_key(c: [i64; 3]) -> u64 {
    const B: i64 = 1 << 20;
    let w = |v: i64| (v.clamp(-B, B - 1) + B) as u64;
    w(c[0]) | (w(c[1]) << 21) | (w(c[2]) << 42)
}

fn aabb(xe: &[Vec3; 8]) -> [Vec3; 2] {
    let mut b = [[Real::MAX; 3], [Real::MIN; 3]];
    for p in xe {
        for k in 0..3 {
            b[0][k] = b[0][k].min(p[k]);
            b[1][k] = b[1][k].max(p[k]);
        }
    }
    b
}

/// The hex across each face (`u32::MAX` for none) of a shared-node mesh, by matching
/// the faces' sorted node ids.
pub fn face_neighbours(conn: &[[u32; 8]]) -> Vec<[u32; 6]> {
    let mut keys: Vec<([u32; 4], u32, u8)> = Vec::with_capacity(6 * conn.len());
    for (e, h) in conn.iter().enumerate() {
        for (f, face) in HEX_FACES.iter().enumerate() {
            let mut k = face.map(|c| h[c]);
            k.sort_unstable();
            keys.push((k, e as u32, f as u8));
        }
    }
    keys.sort_unstable();
    let mut nb = vec![[u32::MAX; 6]; conn.len()];
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            nb[w[0].1 as usize][w[0].2 as usize] = w[1].1;
            nb[w[1].1 as usize][w[1].2 as usize] = w[0].1;
        }
    }
    nb
}

/// Node n against hex e: the geometry of the contact (normal, depth, face and weights,
/// the face's index and the pair's mass), or None when apart.
fn pair_geometry(m: &IceView, n: usize, e: usize, face: Option<usize>, dt: Real) -> Option<IceHit> {
    let ms = m.mass[n];
    if ms <= 0.0 || !(m.alive)(e) {
        return None;
    }
    let p = m.x[n];
    let conn = &m.conn[e];
    // The face its own hex shared with e (freed: bonded pairs are not in the list).
    let crack = (m.shared_face)(n, e);
    // Most candidates are clear of e: outside its box, grown by a twentieth for warped
    // faces whose planes lean past their corners.
    let xe = conn.map(|c| m.x[c as usize]);
    let b = aabb(&xe);
    let grow = BOX_GROWTH * (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, Real::max);
    if !(0..3).all(|k| p[k] >= b[0][k] - grow && p[k] <= b[1][k] + grow) {
        return None;
    }
    // (A node that started on a corner of e, a node of e in the mesh without fracture, is
    // never in contact with it: such pairs are not in the list, see the module's notes.)
    let found = if let Some(f) = crack {
        across_crack(m, p, conn, e, f).map(|h| (h, f, face == Some(f)))
    } else {
        through_free_face(m, n, conn, e, face, dt)
    };
    let ((normal, depth, face_nodes, weights), face, continuing) = found?;
    let mf: Real = (0..4)
        .map(|i| weights[i] * m.mass[face_nodes[i] as usize])
        .sum();
    if mf <= 0.0 {
        return None;
    }
    Some(IceHit {
        active: true,
        normal,
        face_nodes,
        weights,
        depth,
        mass: ms.min(mf),
        face: face as u8,
        continuing,
        ..Default::default()
    })
}

/// The pair's penalty and friction forces, with its stiffness shared `share` ways; returns
/// the new stick force.
///
/// The soft-constraint stiffness k = s m / dt^2 of one pair gives its nodes
/// (omega dt)^2 <= 2 s. A node in several pairs (a corner where four faces meet, and with
/// fracture four coincident nodes on each side) would add them up past the stability
/// limit that the bulk and cohesive springs already use 81% of; dividing each pair's k by
/// the largest contact load among its nodes keeps every node's row sum, and so by
/// Gershgorin the contact's share of (omega dt)^2, at most 2 s.
fn pair_force(
    m: &IceView,
    n: usize,
    hit: &mut IceHit,
    ft: Vec3,
    mu: Option<Real>,
    dt: Real,
    share: Real,
) -> Vec3 {
    let nrm = hit.normal;
    let k = PENALTY_SCALE * hit.mass / (dt * dt) / share;
    let g = (hit.depth - hit.offset).max(0.0);
    // The normal spring's stiffening under the two steps' penetrations (the module's
    // text); the stick spring's is added below, at its force of the step before.
    let before = hit.before.filter(|b| b.k > 0.0);
    let mut stiffening = before.map_or(0.0, |b| 0.5 * (k - b.k) * b.penetration * g);
    let fn_mag = k * g;
    let mut force = nrm.map(|c| fn_mag * c);
    let mut vface = [0.0; 3];
    for i in 0..4 {
        let vi = m.v[hit.face_nodes[i] as usize];
        for c in 0..3 {
            vface[c] += hit.weights[i] * vi[c];
        }
    }
    let vrel = sub(m.v[n], vface);
    let mut stick = [0.0; 3];
    let (mut friction, mut stick_energy) = (0.0, 0.0);
    if let Some(mu) = mu {
        let vn = dot(vrel, nrm);
        let vt = [0, 1, 2].map(|c| vrel[c] - vn * nrm[c]);
        let ftn = dot(ft, nrm);
        if let Some(b) = before
            && k > 0.0
        {
            stiffening += 0.5 * (dot(ft, ft) - ftn * ftn) * (1.0 / k - 1.0 / b.k);
        }
        let mut trial = [0, 1, 2].map(|c| ft[c] - ftn * nrm[c] - k * vt[c] * dt);
        let cap = mu * fn_mag;
        let mag = dot(trial, trial).sqrt();
        if mag > cap {
            trial = trial.map(|c| c * cap / mag);
            // Dissipated: the cone's force times the return's slip (see contact.rs).
            if k > 0.0 {
                friction = cap * (mag - cap) / k;
            }
        }
        stick = trial;
        if k > 0.0 {
            stick_energy = 0.5 * dot(trial, trial) / k;
        }
        for c in 0..3 {
            force[c] += trial[c];
        }
    }
    hit.force = force;
    hit.stored = 0.5 * k * g * g + stick_energy;
    hit.friction = friction;
    hit.k = k;
    hit.stiffening = stiffening;
    stick
}

#[cfg(test)]
mod tests;
