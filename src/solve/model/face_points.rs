//! Step 3b, with scene `contact.ice_face_points` = n > 0: contact points on the ice's free
//! faces, a segment-based complement to the eroding nodes-to-surface contact.
//!
//! # Why
//! Node-to-surface contact lets the propeller meet the ice only at the ice's nodes. Where
//! the hexes are coarse against the blade (a 1 mm edge against 6 to 7.5 mm faces at d/40),
//! the edge presses a face between its nodes and nothing pushes back until it reaches one:
//! the patch is as coarse as the mesh, and so is the load's chatter.
//!
//! # What
//! Every free face of a live hex (a boundary face, or one whose cohesive face has failed or
//! whose neighbour has eroded) carries n x n points at the Gauss points of its bilinear
//! map, ξ, η = ±1/√3 for n = 2. Each point meets the propeller as an ice node does, by the
//! same function (`contact::propeller_contact`: penalty k = s m / Δt², Coulomb friction
//! with its stick spring, the work, the blade loads), at the position and velocity the
//! shape functions give it from the face's four nodes, $\mathbf x_p = \sum_i N_i(\xi_p)
//! \mathbf x_i$; its force goes back to the four nodes with the same weights, so the power
//! the point's force spends on the ice is the nodes' power and the ledger closes as it
//! does for nodes. The nodes keep their own contact: the points add resolution between
//! them.
//!
//! # Mass and stability
//! A point's mass for the penalty is the share of its face's nodal masses it stands for,
//! $m_p = \sum_i N_i(\xi_p)\, m_i\, \frac{4}{n^2 c_i}$, with $c_i$ the free faces node i is on,
//! so that the points around a node add at most the node's own penalty mass: with the
//! node's own contact, the stiffness on a node is at most 2 s m / Δt² (ωΔt ≤ √0.2), stable.
//!
//! # A face that erosion or a crack exposes inside the blade
//! A face becomes free when its neighbour erodes or its cohesive face fails, which under
//! the blade is when the blade is already through it: its points would be found deep
//! inside and pushed out at once, a force no motion caused. Such a point is *buried*, with
//! the depth it was found at as its offset $g_0$: it is pushed back along the normal by
//! $k\,(g - g_0)$ only for penetration past the offset, and the offset follows the depth
//! down whenever the point comes out ($g_0 \leftarrow \min(g_0, g)$), until it is outside
//! and contacts as any other (LS-DYNA's tracking of initial penetrations, IGNORE = 1). Its
//! stored energy is $\tfrac12 k (g - g_0)^2$, so a face exposed inside does not spring, and
//! one the blade presses on further resists (a buried point without that resistance, no
//! force at all until outside, let the exposed faces under a blade pressing along the shaft
//! resist through their nodes alone: `docs/validation.md`, 2026-12-24). A buried point
//! carries no friction. A point of a newly free face that is outside is armed at once.

use super::*;
use crate::mesh::ice::HEX_FACES;
use crate::solve::contact::{self, ContactState};

/// A point's state: contacts as any node.
const ARMED: u8 = 0;
/// Its face has just become free: not yet seen by the contact.
const FRESH: u8 = 1;
/// Its face became free with the point inside the propeller: pushed back only on its
/// penetration past the least it has had since, until it is outside.
const BURIED: u8 = 2;

/// The face points and their contact state.
#[derive(Debug, Clone)]
pub(crate) struct FacePoints {
    /// Points per edge of a face.
    pub(crate) n: usize,
    /// The bilinear shape functions of the face's corners (`HEX_FACES` order) at each point.
    weights: Vec<[Real; 4]>,
    /// Per point, indexed (6 hex + face) n² + k: position, velocity, penalty mass (zero off
    /// the free faces), this step's force, and whether sleeping ice holds it.
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    m: Vec<Real>,
    f: Vec<Vec3>,
    held: Vec<bool>,
    /// Per point: [`ARMED`], [`FRESH`] or [`BURIED`].
    pub(crate) flag: Vec<u8>,
    /// Per buried point: the least penetration it has had since its face was exposed (m).
    pub(crate) offset: Vec<Real>,
    /// The free faces (6 hex + face), ascending.
    free: Vec<u32>,
    spare_free: Vec<u32>,
    /// Free faces per node, for the masses.
    faces_of_node: Vec<u8>,
    /// The contact of the points: candidates, stick forces, this step's hits.
    pub(crate) state: ContactState,
    /// Eroded hexes plus deleted cohesive faces when the free faces were last listed (the
    /// topology), or `u64::MAX` before the first listing.
    pub(crate) topology: u64,
}

impl FacePoints {
    /// n x n points per free face of a model with `hexes` hexes and `nodes` nodes.
    pub(crate) fn new(n: usize, hexes: usize, nodes: usize) -> Self {
        let g: Vec<Real> = gauss_abscissae(n);
        let mut weights = Vec::with_capacity(n * n);
        for &eta in &g {
            for &xi in &g {
                // Corners of the face in HEX_FACES order: (-1,-1), (1,-1), (1,1), (-1,1).
                weights.push([
                    0.25 * (1.0 - xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 + eta),
                    0.25 * (1.0 - xi) * (1.0 + eta),
                ]);
            }
        }
        let np = 6 * hexes * n * n;
        FacePoints {
            n,
            weights,
            x: vec![[0.0; 3]; np],
            v: vec![[0.0; 3]; np],
            m: vec![0.0; np],
            f: vec![[0.0; 3]; np],
            held: vec![false; np],
            flag: vec![ARMED; np],
            offset: vec![0.0; np],
            free: Vec::new(),
            spare_free: Vec::new(),
            faces_of_node: vec![0; nodes],
            state: ContactState::default(),
            topology: u64::MAX,
        }
    }

    /// Points per face.
    fn per_face(&self) -> usize {
        self.n * self.n
    }
}

/// The n Gauss-Legendre abscissae on [-1, 1] (n = 1 to 4).
fn gauss_abscissae(n: usize) -> Vec<Real> {
    match n {
        1 => vec![0.0],
        2 => {
            let a = 1.0 / (3.0 as Real).sqrt();
            vec![-a, a]
        }
        3 => {
            let a = (0.6 as Real).sqrt();
            vec![-a, 0.0, a]
        }
        _ => {
            let a = ((3.0 - 2.0 * (1.2 as Real).sqrt()) / 7.0).sqrt();
            let b = ((3.0 + 2.0 * (1.2 as Real).sqrt()) / 7.0).sqrt();
            vec![-b, -a, a, b]
        }
    }
}

/// Whether face `f` (into `HEX_FACES`) of hex `e` is free: on the block's boundary, or its
/// cohesive face failed, or (without fracture, `nb` the face neighbours) its neighbour
/// eroded. The face points' and the ice-ice contact's test.
pub(super) fn face_is_free(
    coh: Option<&CohesiveModel>,
    nb: Option<&[[u32; 6]]>,
    hex: &[HexState],
    e: usize,
    f: usize,
) -> bool {
    match (coh, nb) {
        (Some(c), _) => {
            let q = c.hex_faces[e][f];
            q == u32::MAX || !c.state[q as usize].alive
        }
        (None, Some(nb)) => {
            let o = nb[e][f];
            o == u32::MAX || !hex[o as usize].alive
        }
        (None, None) => true,
    }
}

impl Model {
    /// Whether face `f` (into `HEX_FACES`) of hex `e` is free ([`face_is_free`]).
    pub(super) fn face_is_free(&self, e: usize, f: usize) -> bool {
        face_is_free(
            self.cohesive.as_ref(),
            self.contacts.face_neighbours.as_deref(),
            &self.hexes.state,
            e,
            f,
        )
    }

    /// Add n x n contact points on every free ice face (see the module's notes).
    pub fn add_face_points(&mut self, n: usize) {
        assert!((1..=4).contains(&n), "face points per edge: 1 to 4");
        if self.cohesive.is_none() && self.contacts.face_neighbours.is_none() {
            self.contacts.face_neighbours =
                Some(crate::solve::ice_contact::face_neighbours(&self.hexes.conn));
        }
        self.contacts.face_points = Some(FacePoints::new(
            n,
            self.hexes.conn.len(),
            self.nodes.x.len(),
        ));
    }

    /// List the free faces again, after erosion or a crack: the points of a face that has
    /// become free are fresh, the masses follow the new faces, and the candidates are
    /// rebuilt at once.
    fn list_free_faces(&mut self, fp: &mut FacePoints) {
        let np = fp.per_face();
        let old = std::mem::take(&mut fp.free);
        let mut free = std::mem::take(&mut fp.spare_free);
        free.clear();
        for e in 0..self.hexes.conn.len() {
            if !self.hexes.state[e].alive {
                continue;
            }
            for f in 0..6 {
                if self.face_is_free(e, f) {
                    free.push((6 * e + f) as u32);
                }
            }
        }
        // Faces no longer free (their hex eroded) lose their points' mass, and the penalty
        // energy their points held leaves with the hex, as eroded; new faces are fresh.
        for &q in &old {
            let q = q as usize;
            if free.binary_search(&(q as u32)).is_err() {
                for p in q * np..(q + 1) * np {
                    if let Ok(j) = fp.state.nodes.binary_search(&(p as u32))
                        && fp.state.hits[j].active
                    {
                        self.books.eroded_energy += fp.state.hits[j].stored;
                        fp.state.hits[j] = Default::default();
                        fp.state.tangential[j] = [0.0; 3];
                    }
                }
            }
            fp.m[q * np..(q + 1) * np].fill(0.0);
        }
        let mut j = 0;
        for &q in &free {
            while j < old.len() && old[j] < q {
                j += 1;
            }
            let was = j < old.len() && old[j] == q;
            if !was {
                let q = q as usize;
                fp.flag[q * np..(q + 1) * np].fill(FRESH);
            }
        }
        fp.faces_of_node.fill(0);
        for &q in &free {
            let (e, f) = (q as usize / 6, q as usize % 6);
            for c in HEX_FACES[f] {
                let node = self.hexes.conn[e][c] as usize;
                fp.faces_of_node[node] = fp.faces_of_node[node].saturating_add(1);
            }
        }
        let share = 4.0 / np as Real;
        for &q in &free {
            let (e, f) = (q as usize / 6, q as usize % 6);
            let nodes = HEX_FACES[f].map(|c| self.hexes.conn[e][c] as usize);
            for k in 0..np {
                let w = &fp.weights[k];
                fp.m[q as usize * np + k] = (0..4)
                    .map(|i| {
                        w[i] * self.nodes.mass[nodes[i]] * share
                            / fp.faces_of_node[nodes[i]] as Real
                    })
                    .sum();
            }
        }
        fp.spare_free = old;
        fp.free = free;
        fp.topology = self.counters.eroded_hexes + self.counters.deleted_cohesive;
        fp.state.next_rebuild = self.clock.step;
    }

    /// The face points as a checkpoint left them: the free faces and masses of the model
    /// as read, then the points' candidates, stick forces, flags, offsets and next rebuild.
    pub(crate) fn restore_face_points(
        &mut self,
        nodes: Vec<u32>,
        tangential: Vec<Vec3>,
        flag: Vec<u8>,
        offset: Vec<Real>,
        next_rebuild: u64,
    ) {
        let Some(mut fp) = self.contacts.face_points.take() else {
            return;
        };
        fp.free.clear();
        self.list_free_faces(&mut fp);
        fp.flag = flag;
        fp.offset = offset;
        fp.state.hits = vec![Default::default(); nodes.len()];
        fp.state.nodes = nodes;
        fp.state.tangential = tangential;
        fp.state.next_rebuild = next_rebuild;
        self.contacts.face_points = Some(fp);
    }

    /// Step 3b for the face points (after the nodes' contact, with the same `dt`): their
    /// forces go to the face nodes, their energies and loads to the propeller contact's.
    pub(super) fn face_points_update(&mut self, dt: Real) {
        let Some(mut fp) = self.contacts.face_points.take() else {
            return;
        };
        let topology = self.counters.eroded_hexes + self.counters.deleted_cohesive;
        if topology != fp.topology {
            self.list_free_faces(&mut fp);
        }
        let np = fp.per_face();
        let prop = self
            .contacts
            .propeller
            .as_ref()
            .expect("face points need the propeller");
        // The points' positions and velocities from their faces' nodes: of every free
        // face when the candidates are rebuilt, else of the candidates alone (the others
        // are not read until the next rebuild).
        let rebuild = self.clock.step >= fp.state.next_rebuild;
        {
            let FacePoints {
                x,
                v,
                held,
                weights,
                free,
                state,
                ..
            } = &mut fp;
            let (xs, vs, conn) = (&self.nodes.x, &self.nodes.v, &self.hexes.conn);
            let at = |p: usize| -> (Vec3, Vec3) {
                let q = p / np;
                let (e, f) = (q / 6, q % 6);
                let w = &weights[p % np];
                let (mut xp, mut vp) = ([0.0; 3], [0.0; 3]);
                for (i, c) in HEX_FACES[f].iter().enumerate() {
                    let n = conn[e][*c] as usize;
                    for d in 0..3 {
                        xp[d] += w[i] * xs[n][d];
                        vp[d] += w[i] * vs[n][d];
                    }
                }
                (xp, vp)
            };
            if rebuild {
                let sleep_held = self.sleep.as_ref().map(|s| &s.held_mask[..]);
                for &q in free.iter() {
                    let (e, f) = (q as usize / 6, q as usize % 6);
                    let h = sleep_held
                        .is_some_and(|s| HEX_FACES[f].iter().any(|&c| s[conn[e][c] as usize]));
                    for p in q as usize * np..(q as usize + 1) * np {
                        (x[p], v[p]) = at(p);
                        held[p] = h;
                    }
                }
            } else {
                for &p in &state.nodes {
                    (x[p as usize], v[p as usize]) = at(p as usize);
                }
            }
        }
        if rebuild {
            contact::rebuild_candidates(
                prop,
                &mut fp.state,
                &fp.x,
                &fp.m,
                &fp.held,
                self.clock.time,
                dt,
                self.clock.step,
            );
            // A fresh point out of every blade's reach is outside: armed.
            let mut j = 0;
            for &q in &fp.free {
                for p in q as usize * np..(q as usize + 1) * np {
                    while j < fp.state.nodes.len() && (fp.state.nodes[j] as usize) < p {
                        j += 1;
                    }
                    let listed = j < fp.state.nodes.len() && fp.state.nodes[j] as usize == p;
                    if !listed && fp.flag[p] == FRESH {
                        fp.flag[p] = ARMED;
                    }
                }
            }
        }
        for &p in &fp.state.nodes {
            fp.f[p as usize] = [0.0; 3];
        }
        contact::propeller_contact(
            prop,
            &mut fp.state,
            &fp.x,
            &fp.v,
            &fp.m,
            &mut fp.f,
            self.clock.time,
            dt,
            self.contacts.friction_mu,
        );
        // Fresh points found inside are buried, and buried ones are pushed back only on
        // their penetration past the least they have had (see the module's notes).
        let (mut stored, mut fric, mut work, mut active) = (0.0, 0.0, 0.0, 0u64);
        {
            let FacePoints {
                state,
                flag,
                offset,
                weights,
                m: mass,
                ..
            } = &mut fp;
            let time = self.clock.time;
            let ContactState {
                nodes,
                hits,
                tangential,
                ..
            } = state;
            for ((hit, ft), &p) in hits.iter_mut().zip(tangential.iter_mut()).zip(nodes.iter()) {
                let p = p as usize;
                match (flag[p], hit.active) {
                    (ARMED, _) => {}
                    (FRESH, true) => {
                        flag[p] = BURIED;
                        offset[p] = hit.depth;
                        *hit = Default::default();
                        *ft = [0.0; 3];
                    }
                    (_, true) => {
                        // Buried: pushed back on its penetration past the least it has had
                        // since it was exposed, along the normal, without friction.
                        *ft = [0.0; 3];
                        let g = hit.depth;
                        if g <= offset[p] {
                            offset[p] = g;
                            *hit = Default::default();
                        } else {
                            let past = g - offset[p];
                            let s = past / g;
                            let normal = crate::math::sub(hit.force, hit.friction_force);
                            let force = normal.map(|c| c * s);
                            let k = contact::PENALTY_SCALE * mass[p] / (dt * dt);
                            let vp = prop.velocity_at(hit.point, time);
                            *hit = contact::ContactHit {
                                force,
                                friction_force: [0.0; 3],
                                stored: 0.5 * k * past * past,
                                friction: 0.0,
                                work: crate::math::dot(force, vp) * dt,
                                ..*hit
                            };
                        }
                    }
                    (_, false) => {
                        flag[p] = ARMED;
                        offset[p] = 0.0;
                    }
                }
                if hit.active {
                    stored += hit.stored;
                    fric += hit.friction;
                    work += hit.work;
                    active += 1;
                    let (e, f) = (p / np / 6, p / np % 6);
                    let w = &weights[p % np];
                    for (i, c) in HEX_FACES[f].iter().enumerate() {
                        let node = &mut self.nodes.f[self.hexes.conn[e][*c] as usize];
                        for d in 0..3 {
                            node[d] += w[i] * hit.force[d];
                        }
                    }
                }
            }
        }
        self.books.contact_energy += stored;
        self.books.friction_energy += fric;
        self.books.propeller_work += work;
        self.counters.face_points_active = active;
        // The points' loads go to the propeller contact's sums (the time is counted there).
        if let Some(c) = &mut self.contacts.propeller_state {
            contact::add_impulses(&mut c.load_sum, &fp.state.hits, prop, self.clock.time, dt);
        }
        self.contacts.face_points = Some(fp);
    }
}
