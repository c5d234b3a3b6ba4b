//! Tied node copies: with extrinsic fracture the fractured mesh keeps its own corner nodes
//! per hex (node `8e + c`), but the copies that meet at a grid point move as one while the
//! hexes around the point hang together, and come apart only where activated faces (or
//! erosion) cut them apart.
//!
//! # Groups
//! The hexes around a grid point (up to eight, by their slot
//! $s = d_i + 2 d_j + 4 d_k$, hex $(i - 1 + d_i, \dots)$) are joined across the faces that
//! meet at the point (the twelve edges of the slots' cube) whose cohesive face is intact:
//! not activated, not deleted. The copies of one connected part of that graph form a
//! group; a group has one acceleration, $\mathbf a = \sum_m \mathbf f_m / \sum_m m_m + \mathbf g$
//! summed over its live members in slot order, and its members take the same velocity and
//! position, bit for bit: to the hexes around it the point is a shared node. When a face
//! is activated (or a hex erodes) the groups of its corner points are cut again; the
//! parts keep the position and velocity they shared, so nothing jumps. A single activated
//! face inside the ice cuts nothing (its corners stay joined around the edges): the crack
//! opens at a point only once the activated faces there separate the hexes around it, as
//! with node duplication at insertion (Akantu's `CohesiveElementInserter`).
//!
//! # Why copies and not node duplication
//! Tying the copies that the mesher already makes keeps every other stage as it is (the
//! hex kernels write their nodes directly, the contacts, frames and checkpoints see the
//! same nodes as with intrinsic fracture) and makes a cut a local relabelling of at most
//! eight copies. Its price is the node pass over all copies, eight per hex, against one
//! per hex on a shared grid; docs/performance.md measures it against the plain mesh.
//!
//! # Determinism
//! A group's result depends only on its members in slot order, not on its label, so the
//! groups rebuilt from the activated faces and the live hexes after a checkpoint step the
//! same bits as the groups that grew cut by cut.

use super::sleep::{NODE_CHUNK, SKIP_BLOCK};
use super::*;

/// No node, no group.
const NONE: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub(crate) struct Ties {
    /// Per grid point, its copies by slot (NONE where there is no hex).
    point_nodes: Vec<[u32; 8]>,
    /// Per node, its grid point.
    node_point: Vec<u32>,
    /// Per group: members in slot order (NONE padded), their count, mass and the
    /// strongest boundary condition among them.
    members: Vec<[u32; 8]>,
    len: Vec<u8>,
    mass: Vec<Real>,
    bc: Vec<NodeBc>,
    /// Per node, its group (NONE for a node of an eroded hex).
    pub(crate) group_of: Vec<u32>,
    /// The step's new velocity and position per group (scratch of the node pass).
    gv: Vec<Vec3>,
    gx: Vec<Vec3>,
    /// Per group: held at rest (by sleeping ice or a fixed boundary), so the node pass
    /// skips it (set by `model::sleep`, cleared where a cut relabels a group; empty
    /// without sleeping).
    skip: Vec<bool>,
}

/// Groups per chunk of the node pass.
const GROUP_CHUNK: usize = 256;

/// What decides the cuts: whether hex `e` is alive, and the state of cohesive face `q`.
pub(crate) struct Cut<'a> {
    pub(crate) hex: &'a [HexState],
    pub(crate) hex_faces: &'a [[u32; 6]],
    pub(crate) state: &'a [CohState],
}

impl Cut<'_> {
    /// Whether the copies `a` (the lower hex along `axis`) and `b` hang together.
    fn joined(&self, a: u32, axis: usize) -> bool {
        let q = self.hex_faces[(a / 8) as usize][2 * axis + 1];
        q != NONE && {
            let s = &self.state[q as usize];
            s.alive && !s.active
        }
    }
    fn live(&self, n: u32) -> bool {
        n != NONE && self.hex[(n / 8) as usize].alive
    }
}

impl Ties {
    /// One group per grid point of a fractured structured mesh, every copy in it.
    pub(crate) fn new(mesh: &IceMesh, mass: &[Real]) -> Self {
        let [nx, ny, nz] = mesh.dims;
        let points = (nx + 1) * (ny + 1) * (nz + 1);
        let mut point_nodes = vec![[NONE; 8]; points];
        let mut node_point = vec![NONE; mesh.node_count()];
        for (e, ijk) in mesh.ijk.iter().enumerate() {
            for (c, o) in crate::mesh::ice::HEX_CORNERS.iter().enumerate() {
                let [i, j, k] = [0, 1, 2].map(|a| ijk[a] as usize + o[a]);
                let p = i + (nx + 1) * (j + (ny + 1) * k);
                let slot = (1 - o[0]) + 2 * (1 - o[1]) + 4 * (1 - o[2]);
                let n = mesh.hexes[e][c];
                point_nodes[p][slot] = n;
                node_point[n as usize] = p as u32;
            }
        }
        let mut t = Ties {
            members: Vec::with_capacity(points),
            len: Vec::with_capacity(points),
            mass: Vec::with_capacity(points),
            bc: Vec::with_capacity(points),
            group_of: vec![NONE; mesh.node_count()],
            gv: Vec::new(),
            gx: Vec::new(),
            skip: Vec::new(),
            point_nodes,
            node_point,
        };
        for p in 0..points {
            let slots = t.point_nodes[p];
            let mut m = [NONE; 8];
            let mut len = 0;
            for &n in slots.iter().filter(|&&n| n != NONE) {
                m[len] = n;
                len += 1;
            }
            if len == 0 {
                continue;
            }
            let g = t.members.len() as u32;
            for &n in &m[..len] {
                t.group_of[n as usize] = g;
            }
            t.members.push(m);
            t.len.push(len as u8);
            t.mass
                .push(m[..len].iter().map(|&n| mass[n as usize]).sum());
            t.bc.push(NodeBc::Free);
        }
        t.gv = vec![[0.0; 3]; t.members.len()];
        t.gx = vec![[0.0; 3]; t.members.len()];
        t
    }

    pub(crate) fn group_count(&self) -> usize {
        self.members.len()
    }

    /// The members of node `n`'s group (just `n` for a node in none).
    pub(crate) fn group_members(&self, n: u32) -> Vec<u32> {
        match self.group_of[n as usize] {
            NONE => vec![n],
            g => self.members[g as usize][..self.len[g as usize] as usize].to_vec(),
        }
    }

    /// `nodes` with every member of their groups, sorted, each once.
    pub(crate) fn expand(&self, nodes: &[u32]) -> Vec<u32> {
        let mut all: Vec<u32> = nodes.iter().flat_map(|&n| self.group_members(n)).collect();
        all.sort_unstable();
        all.dedup();
        all
    }

    /// Whether nodes `a` and `b` move as one.
    #[inline]
    pub(crate) fn tied(&self, a: u32, b: u32) -> bool {
        let g = self.group_of[a as usize];
        g != NONE && g == self.group_of[b as usize]
    }

    /// Grid points.
    pub(crate) fn point_count(&self) -> usize {
        self.point_nodes.len()
    }

    /// Node `n`'s mass changed (mass scaling): its group's mass is its members' sum again,
    /// as [`Ties::regroup`] makes it (so that a model read from a checkpoint has the same
    /// bits).
    pub(crate) fn refresh_mass(&mut self, n: u32, mass: &[Real]) {
        let g = self.group_of[n as usize];
        if g != NONE {
            let gi = g as usize;
            let len = self.len[gi] as usize;
            self.mass[gi] = self.members[gi][..len]
                .iter()
                .map(|&n| mass[n as usize])
                .sum();
        }
    }

    /// The mass of node `n`'s group (its own for a node in none).
    pub(crate) fn group_mass_of(&self, n: u32, mass: &[Real]) -> Real {
        match self.group_of[n as usize] {
            NONE => mass[n as usize],
            g => self.mass[g as usize],
        }
    }

    /// The sum of `values` over node `n`'s group (its own for a node in none).
    pub(crate) fn group_sum_of(&self, n: u32, values: &[Real]) -> Real {
        match self.group_of[n as usize] {
            NONE => values[n as usize],
            g => {
                let gi = g as usize;
                self.members[gi][..self.len[gi] as usize]
                    .iter()
                    .map(|&m| values[m as usize])
                    .sum()
            }
        }
    }

    /// The copies at grid point `p`, by slot.
    pub(crate) fn point_copies(&self, p: u32) -> [u32; 8] {
        self.point_nodes[p as usize]
    }

    /// The grid point of node `n`.
    pub(crate) fn point_of(&self, n: u32) -> u32 {
        self.node_point[n as usize]
    }

    /// The boundary condition of node `n`'s group (None for a node of an eroded hex).
    pub(crate) fn group_bc(&self, n: u32) -> Option<NodeBc> {
        let g = self.group_of[n as usize];
        (g != NONE).then(|| self.bc[g as usize])
    }

    /// Held groups skipped, of the groups with members, and their members (debugging).
    pub(crate) fn skip_summary(&self) -> String {
        let live = (0..self.members.len()).filter(|&g| self.len[g] > 0);
        let (mut n, mut s, mut m, mut ms) = (0, 0, 0usize, 0usize);
        for g in live {
            n += 1;
            m += self.len[g] as usize;
            if self.skip[g] {
                s += 1;
                ms += self.len[g] as usize;
            }
        }
        format!("{s}/{n} skipped, members {ms}/{m}")
    }

    /// Mark each held group for the node pass to skip, its velocity zero and its
    /// position its members' (see `model::sleep`).
    pub(crate) fn refresh_skip(&mut self, x: &[Vec3]) {
        let n = self.members.len();
        self.skip.resize(n, false);
        for g in 0..n {
            self.skip[g] = self.len[g] > 0 && self.bc[g] == NodeBc::Fixed;
            if self.skip[g] {
                self.gv[g] = [0.0; 3];
                self.gx[g] = x[self.members[g][0] as usize];
            }
        }
    }

    /// A cut relabelled group `g`: it is stepped again until the next rebuild.
    fn touch(&mut self, g: usize) {
        if let Some(s) = self.skip.get_mut(g) {
            *s = false;
        }
    }

    /// The boundary condition of every group from its members' (after they changed).
    pub(crate) fn refresh_bc(&mut self, bc: &[NodeBc]) {
        for g in 0..self.members.len() {
            self.bc[g] = strongest(&self.members[g][..self.len[g] as usize], bc);
        }
    }

    /// Cut the groups at grid point `p` again, from the live hexes and the intact faces
    /// around it (`cut`); the parts keep the labels of the point's groups, in slot order,
    /// and take new labels past them.
    pub(crate) fn regroup(&mut self, p: u32, cut: &Cut, mass: &[Real], bc: &[NodeBc]) {
        let slots = self.point_nodes[p as usize];
        let mut root: [usize; 8] = std::array::from_fn(|s| s);
        fn find(root: &mut [usize; 8], mut s: usize) -> usize {
            while root[s] != s {
                s = root[s];
            }
            s
        }
        for axis in 0..3 {
            for s in (0..8).filter(|s| s >> axis & 1 == 0) {
                let t = s | 1 << axis;
                if cut.live(slots[s]) && cut.live(slots[t]) && cut.joined(slots[s], axis) {
                    let (a, b) = (find(&mut root, s), find(&mut root, t));
                    // The smaller slot is the root: parts are labelled in slot order.
                    root[a.max(b)] = a.min(b);
                }
            }
        }
        // The point's labels, in slot order of their first copy.
        let mut labels = [NONE; 8];
        let mut n_labels = 0;
        for &n in slots.iter().filter(|&&n| n != NONE) {
            let g = self.group_of[n as usize];
            if g != NONE && !labels[..n_labels].contains(&g) {
                labels[n_labels] = g;
                n_labels += 1;
            }
        }
        // The parts, by their smallest slot.
        let mut used = 0;
        for s in 0..8 {
            if !cut.live(slots[s]) || find(&mut root, s) != s {
                continue;
            }
            let mut m = [NONE; 8];
            let mut len = 0;
            for t in s..8 {
                if cut.live(slots[t]) && find(&mut root, t) == s {
                    m[len] = slots[t];
                    len += 1;
                }
            }
            let g = if used < n_labels {
                labels[used]
            } else {
                self.members.push([NONE; 8]);
                self.len.push(0);
                self.mass.push(0.0);
                self.bc.push(NodeBc::Free);
                self.gv.push([0.0; 3]);
                self.gx.push([0.0; 3]);
                (self.members.len() - 1) as u32
            };
            used += 1;
            let gi = g as usize;
            self.touch(gi);
            self.members[gi] = m;
            self.len[gi] = len as u8;
            self.mass[gi] = m[..len].iter().map(|&n| mass[n as usize]).sum();
            self.bc[gi] = strongest(&m[..len], bc);
            for &n in &m[..len] {
                self.group_of[n as usize] = g;
            }
        }
        // Labels left over (their copies eroded) are empty.
        for &g in &labels[used.min(n_labels)..n_labels] {
            let gi = g as usize;
            self.touch(gi);
            self.members[gi] = [NONE; 8];
            self.len[gi] = 0;
            self.mass[gi] = 0.0;
        }
        for &n in slots.iter().filter(|&&n| n != NONE) {
            if !cut.live(n) {
                self.group_of[n as usize] = NONE;
            }
        }
    }

    /// Cut every point again (after a checkpoint is read: the groups follow from the live
    /// hexes and the faces' states alone).
    pub(crate) fn regroup_all(&mut self, cut: &Cut, mass: &[Real], bc: &[NodeBc]) {
        for p in 0..self.point_nodes.len() as u32 {
            self.regroup(p, cut, mass, bc);
        }
    }
}

/// Fixed over prescribed over free.
fn strongest(members: &[u32], bc: &[NodeBc]) -> NodeBc {
    let mut out = NodeBc::Free;
    for &n in members {
        match bc[n as usize] {
            NodeBc::Fixed => return NodeBc::Fixed,
            NodeBc::Velocity => out = NodeBc::Velocity,
            NodeBc::Free => {}
        }
    }
    out
}

impl Model {
    /// Step 4 with tied copies: each group's velocity and position from its members'
    /// forces and mass (in parallel over groups), then each node takes its group's (in
    /// parallel over nodes). With `energy`, leaves
    /// $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ per node in `scratch`.
    pub(super) fn node_update_tied(&mut self, energy: bool) {
        let (dt_n, dt, g) = self.node_terms();
        let ties = self
            .cohesive
            .as_mut()
            .and_then(|c| c.ties.as_mut())
            .expect("tied copies");
        let (x, v, f) = (&self.nodes.x, &self.nodes.v, &self.nodes.f);
        let skip = &ties.skip;
        ties.gv
            .par_chunks_mut(GROUP_CHUNK)
            .zip(ties.gx.par_chunks_mut(GROUP_CHUNK))
            .enumerate()
            .for_each(|(c, (gv, gx))| {
                let g0 = c * GROUP_CHUNK;
                for (i, (gv, gx)) in gv.iter_mut().zip(gx.iter_mut()).enumerate() {
                    let gi = g0 + i;
                    let len = ties.len[gi] as usize;
                    // Held groups keep their place at rest (see `model::sleep`).
                    if len == 0 || skip.get(gi) == Some(&true) {
                        continue;
                    }
                    let m = &ties.members[gi][..len];
                    let mut sum = [0.0; 3];
                    for &n in m {
                        let fn_ = f[n as usize];
                        for k in 0..3 {
                            sum[k] += fn_[k];
                        }
                    }
                    let (mass, bc) = (ties.mass[gi], ties.bc[gi]);
                    let (old, pos) = (v[m[0] as usize], x[m[0] as usize]);
                    let free = mass > 0.0 && bc != NodeBc::Fixed;
                    let inv = 1.0 / mass;
                    for k in 0..3 {
                        let moved = old[k] + dt_n * (sum[k] * inv + g[k]);
                        gv[k] = if free { moved } else { 0.0 };
                        let xm = pos[k] + dt * gv[k];
                        gx[k] = if bc != NodeBc::Velocity { xm } else { pos[k] };
                    }
                }
            });
        let ties = self
            .cohesive
            .as_ref()
            .and_then(|c| c.ties.as_ref())
            .expect("tied copies");
        let scratch = &mut self.scratch[..self.nodes.x.len()];
        let node_skip = self.sleep.as_ref().map_or(&[][..], |s| &s.node_skip[..]);
        self.nodes
            .x
            .par_chunks_mut(NODE_CHUNK)
            .zip(self.nodes.v.par_chunks_mut(NODE_CHUNK))
            .zip(self.nodes.mass.par_chunks(NODE_CHUNK))
            .zip(ties.group_of.par_chunks(NODE_CHUNK))
            .zip(scratch.par_chunks_mut(NODE_CHUNK))
            .enumerate()
            .for_each(|(c, ((((x, v), mass), group), ke))| {
                let n = x.len();
                for start in (0..n).step_by(SKIP_BLOCK) {
                    let r = start..(start + SKIP_BLOCK).min(n);
                    // Held nodes keep their place at rest (see `model::sleep`).
                    if node_skip.get((c * NODE_CHUNK + start) / SKIP_BLOCK) == Some(&true) {
                        if energy {
                            ke[r].fill(0.0);
                        }
                        continue;
                    }
                    for i in r {
                        let old = v[i];
                        let gi = group[i];
                        let vn = if gi == NONE {
                            [0.0; 3]
                        } else {
                            x[i] = ties.gx[gi as usize];
                            ties.gv[gi as usize]
                        };
                        v[i] = vn;
                        if energy {
                            ke[i] =
                                0.5 * mass[i] * (old[0] * vn[0] + old[1] * vn[1] + old[2] * vn[2]);
                        }
                    }
                }
            });
        self.apply_prescribed(dt_n, dt);
    }
}
