//! Step 3, the cohesive pass: the cohesive elements' state, and the driver that runs
//! `cohesive::update` layer unit by layer unit (the crate's raw-pointer scatter lives here).
#![allow(clippy::needless_range_loop)]

use super::*;

/// State of one cohesive element.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CohState {
    pub damage: [Real; 4],
    /// Each pair's release $R$ at the kernel's last step (`cohesive::update`): the
    /// dissipation's booking takes it with this step's.
    pub release: [Real; 4],
    pub dissipated: Real,
    pub stored: Real,
    pub alive: bool,
    /// Extrinsic only: the face has been activated (it is a cohesive element now), and
    /// the pre-stretch its pairs' gaps start from, the activation traction over the
    /// penalty (see `model::extrinsic`).
    pub active: bool,
    pub shift: Vec3,
}

#[derive(Debug, Clone)]
pub struct CohesiveModel {
    /// Node quadruples of the two sides: checked against the node count when the model is
    /// built and read without bounds checks, so not to be changed from outside the crate.
    pub(crate) side_a: Vec<[u32; 4]>,
    pub(crate) side_b: Vec<[u32; 4]>,
    pub hexes: Vec<[u32; 2]>,
    pub axis: Vec<u8>,
    pub(crate) area: Vec<Real>,
    /// The element count when built (every per-element array keeps it; checked per pass).
    pub(crate) count: usize,
    pub groups: [std::ops::Range<usize>; 6],
    /// Per layer k of hexes (along z), the part of each colour group whose lower hex is in
    /// layer k (contiguous: a group runs k, j, i in order). The z faces of layer k join it
    /// to layer k + 1. The cohesive pass runs these ranges unit by unit.
    pub(crate) layers: Vec<[std::ops::Range<usize>; 6]>,
    pub laws: [CohesiveLaw; 3],
    pub state: Vec<CohState>,
    /// Cohesive ids on each hex's faces (u32::MAX for none), -x,+x,-y,+y,-z,+z.
    pub hex_faces: Vec<[u32; 6]>,
    /// With extrinsic fracture: the tied copies and the activation's state.
    pub(crate) ties: Option<super::ties::Ties>,
    pub(crate) ext: Option<super::extrinsic::Extrinsic>,
}

impl CohesiveModel {
    /// The cohesive elements of a fractured mesh's faces, with one law per axis (its
    /// faces' size) and the layer units the pass runs; checks what the unchecked pass
    /// relies on (nodes in range, each face joining its own hexes' nodes, every element
    /// in exactly one unit).
    pub(crate) fn build(
        set: &CohesiveSet,
        mesh: &IceMesh,
        materials: &Materials,
        material: &BulkMaterial,
        form: CohesiveForm,
    ) -> Self {
        let ne = mesh.hex_count();
        let extrinsic = form == CohesiveForm::Extrinsic;
        let laws = [0, 1, 2].map(|a| {
            if extrinsic {
                CohesiveLaw::extrinsic(&materials.cohesive, mesh.h[a])
            } else {
                CohesiveLaw::new(&materials.cohesive, mesh.h[a])
            }
        });
        // The cohesive pass reads nodes and elements without bounds checks.
        let nn = mesh.nodes.len();
        assert!(
            set.side_a
                .iter()
                .chain(&set.side_b)
                .flatten()
                .all(|&n| (n as usize) < nn),
            "a cohesive element names a node out of range"
        );
        assert!(set.groups.iter().all(|r| r.end <= set.len()));
        assert!(set.area.len() == set.len() && set.side_b.len() == set.len());
        // The kernel takes one law per colour group: a group is one axis.
        for r in &set.groups {
            assert!(
                set.axis[r.clone()].windows(2).all(|w| w[0] == w[1]),
                "a cohesive colour group spans two axes"
            );
        }
        let mut hex_faces = vec![[u32::MAX; 6]; ne];
        for q in 0..set.len() {
            let a = set.axis[q] as usize;
            let [ha, hb] = set.hexes[q];
            hex_faces[ha as usize][2 * a + 1] = q as u32;
            hex_faces[hb as usize][2 * a] = q as u32;
        }
        let per_layer = mesh.dims[0] * mesh.dims[1];
        let mut layers = vec![std::array::from_fn::<_, 6, _>(|_| 0..0); mesh.dims[2]];
        for (g, r) in set.groups.iter().enumerate() {
            let mut q = r.start;
            while q < r.end {
                let k = set.hexes[q][0] as usize / per_layer;
                let s0 = q;
                while q < r.end && set.hexes[q][0] as usize / per_layer == k {
                    // The units' threads write disjoint nodes only if each face
                    // joins its own hexes' nodes, in layer k (x, y) or k, k + 1 (z).
                    let [ha, hb] = set.hexes[q];
                    assert!(
                        hb as usize / per_layer == k + usize::from(g >= 4)
                            && (0..4).all(|p| {
                                set.side_a[q][p] / 8 == ha && set.side_b[q][p] / 8 == hb
                            }),
                        "cohesive element {q} does not join its own hexes' nodes"
                    );
                    q += 1;
                }
                assert!(
                    layers[k][g].is_empty(),
                    "a cohesive colour group is not in layer order"
                );
                layers[k][g] = s0..q;
            }
        }
        // The pass runs groups 0..4 of each layer and the z group of its parity:
        // that must be every element, once.
        let run: usize = (0..layers.len())
            .map(|k| {
                layers[k][..4].iter().map(|r| r.len()).sum::<usize>() + layers[k][4 + k % 2].len()
            })
            .sum();
        assert_eq!(run, set.len(), "the cohesive pass would miss elements");
        CohesiveModel {
            layers,
            count: set.len(),
            side_a: set.side_a.clone(),
            side_b: set.side_b.clone(),
            hexes: set.hexes.clone(),
            axis: set.axis.clone(),
            area: set.area.clone(),
            groups: set.groups.clone(),
            laws,
            state: vec![
                CohState {
                    alive: true,
                    ..Default::default()
                };
                set.len()
            ],
            hex_faces,
            ties: None,
            ext: extrinsic.then(|| extrinsic::Extrinsic::new(ne, &materials.cohesive, material)),
        }
    }
}

impl CohesiveModel {
    /// Whether fracture is extrinsic (faces become cohesive elements when activated).
    pub fn is_extrinsic(&self) -> bool {
        self.ext.is_some()
    }

    /// Faces activated so far, and $W_{act}$, the energy booked at their cuts (J); zero
    /// with intrinsic fracture.
    pub fn activated(&self) -> (u64, Real) {
        self.ext
            .as_ref()
            .map_or((0, 0.0), |e| (e.activated, e.activation_energy))
    }

    /// Restore [`CohesiveModel::activated`] (from a checkpoint).
    pub(crate) fn set_activated(&mut self, count: u64, energy: Real) {
        if let Some(e) = &mut self.ext {
            e.activated = count;
            e.activation_energy = energy;
        }
    }

    /// Groups of tied copies (grid points and their cut parts); zero with intrinsic
    /// fracture.
    pub fn tie_groups(&self) -> usize {
        self.ties.as_ref().map_or(0, |t| t.group_count())
    }

    /// The energy a live element `q` holds at positions `x` (zero for a deleted one): what
    /// the step's kernel books, for one element.
    pub fn stored_energy(&self, x: &[Vec3], q: usize) -> Real {
        if let Some(ties) = &self.ties {
            return super::extrinsic::stored_energy(self, ties, x, q);
        }
        let s = &self.state[q];
        if !s.alive {
            return 0.0;
        }
        let (mut xa, mut xb) = ([[[0.0; 1]; 4]; 3], [[[0.0; 1]; 4]; 3]);
        for p in 0..4 {
            let (a, b) = (x[self.side_a[q][p] as usize], x[self.side_b[q][p] as usize]);
            for k in 0..3 {
                xa[k][p][0] = a[k];
                xb[k][p][0] = b[k];
            }
        }
        let mut damage = s.damage.map(|d| [d]);
        let mut release = s.release.map(|r| [r]);
        let law = &self.laws[self.axis[q] as usize];
        cohesive::update(
            &xa,
            &xb,
            &[self.area[q]],
            law,
            &mut damage,
            &mut release,
            true,
        )
        .stored_energy[0]
    }
}

/// A raw pointer to the nodal forces for the cohesive scatter.
#[derive(Clone, Copy)]
pub(super) struct ForcePtr(*mut Vec3);
// SAFETY: the cohesive pass runs the elements of one layer unit (or one unit boundary) in
// order on one thread, and units and boundaries touch disjoint layers of hexes (the mesh
// is disjoint with fracture: a node is in one hex), so no two threads write one node.
unsafe impl Send for ForcePtr {}
// SAFETY: as for Send: the pointer is shared, the nodes written through it are not.
unsafe impl Sync for ForcePtr {}
impl ForcePtr {
    /// # Safety
    /// `i` is below the length of the forces the pointer was taken from, and no other
    /// thread may access node `i` during the call.
    #[inline]
    unsafe fn add(&self, i: u32, f: Vec3) {
        // SAFETY: this function's contract: node i is in bounds and no other thread
        // touches it.
        unsafe {
            let p = &mut *self.0.add(i as usize);
            p[0] += f[0];
            p[1] += f[1];
            p[2] += f[2];
        }
    }
}

impl Model {
    /// Step 3: cohesive forces, in layer units (see [`CohesiveModel::layers`]); with
    /// `energy`, the stored energies too. Returns how many elements separated.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    pub(super) fn cohesive_update(&mut self, energy: bool) -> u64 {
        let Some(coh) = &mut self.cohesive else {
            return 0;
        };
        // The pass indexes nodes and elements without bounds checks.
        let n = coh.count;
        assert!(
            self.nodes.x.len() == self.nodes.total
                && self.nodes.f.len() == self.nodes.total
                && coh.state.len() == n,
            "the model's node or cohesive arrays changed length since it was built"
        );
        assert!(coh.side_a.len() == n && coh.side_b.len() == n && coh.area.len() == n);
        let run = CohesiveRun {
            x: &self.nodes.x,
            f: ForcePtr(self.nodes.f.as_mut_ptr()),
            state: StatePtr(coh.state.as_mut_ptr()),
            coh,
            simd: simd::isa(),
            energy,
        };
        let nz = coh.layers.len();
        let units = nz.div_ceil(UNIT_LAYERS);
        // Phase 1: each unit's own faces; units touch disjoint layers of hexes.
        let mut separated: u64 = (0..units)
            .into_par_iter()
            .map(|u| {
                let (k0, k1) = (u * UNIT_LAYERS, ((u + 1) * UNIT_LAYERS).min(nz));
                let mut n = 0;
                for k in k0..k1 {
                    for g in 0..4 {
                        n += run.range(coh.layers[k][g].clone());
                    }
                    if k > k0 {
                        n += run.range(coh.layers[k - 1][4 + (k - 1) % 2].clone());
                    }
                }
                n
            })
            .sum();
        // Phase 2: the z faces between units, UNIT_LAYERS layers apart.
        separated += (1..units)
            .into_par_iter()
            .map(|u| {
                let k = u * UNIT_LAYERS - 1;
                run.range(coh.layers[k][4 + k % 2].clone())
            })
            .sum::<u64>();
        self.counters.cohesive_calls += 1;
        self.counters.deleted_cohesive += separated;
        separated
    }
}

/// Layers of hexes per unit of the cohesive pass: a fixed number, so that the order in
/// which a node's cohesive forces are summed does not depend on the threads.
pub(super) const UNIT_LAYERS: usize = 4;

/// A raw pointer to the cohesive states, for the layer units.
#[derive(Clone, Copy)]
pub(super) struct StatePtr(*mut CohState);
// SAFETY: each element is in exactly one range of `CohesiveModel::layers`, and each range
// is run by one unit or one boundary of the cohesive pass, never by two at once.
unsafe impl Send for StatePtr {}
// SAFETY: as for Send: the ranges read and written through the pointer are disjoint.
unsafe impl Sync for StatePtr {}

/// One cohesive pass: what every range of elements needs.
pub(super) struct CohesiveRun<'a> {
    pub(super) x: &'a [Vec3],
    pub(super) f: ForcePtr,
    pub(super) state: StatePtr,
    pub(super) coh: &'a CohesiveModel,
    pub(super) simd: simd::Isa,
    pub(super) energy: bool,
}

impl CohesiveRun<'_> {
    /// Run the elements `r` (of one colour group in one layer) in order, [`LANES`] at a
    /// time. Returns how many separated.
    fn range(&self, r: std::ops::Range<usize>) -> u64 {
        if r.is_empty() {
            return 0;
        }
        // A colour group is one axis: one law.
        let law = &self.coh.laws[self.coh.axis[r.start] as usize];
        let mut separated = 0;
        for q0 in r.clone().step_by(LANES) {
            let n = LANES.min(r.end - q0);
            // SAFETY: see StatePtr; the range is in bounds of the states.
            let state = unsafe { std::slice::from_raw_parts_mut(self.state.0.add(q0), n) };
            separated += simd::dispatch(
                self.simd,
                CohesiveBatch {
                    q0,
                    state,
                    side_a: &self.coh.side_a,
                    side_b: &self.coh.side_b,
                    area: &self.coh.area,
                    law,
                    x: self.x,
                    f: self.f,
                    energy: self.energy,
                    avx2: self.simd.avx2(),
                },
            );
        }
        separated
    }
}

/// One call of the cohesive kernel: up to [`LANES`] elements `q0..` of one range. The
/// fields are copied from [`CohesiveRun`] rather than reached through it: the indirection
/// measured 6% more instructions in the pass.
pub(super) struct CohesiveBatch<'a> {
    pub(super) q0: usize,
    pub(super) state: &'a mut [CohState],
    pub(super) side_a: &'a [[u32; 4]],
    pub(super) side_b: &'a [[u32; 4]],
    pub(super) area: &'a [Real],
    pub(super) law: &'a CohesiveLaw,
    pub(super) x: &'a [Vec3],
    pub(super) f: ForcePtr,
    pub(super) energy: bool,
    /// Gather and scatter a full batch's nodes with [`simd::avx2`] (run under AVX2 only).
    pub(super) avx2: bool,
}

impl simd::Kernel for CohesiveBatch<'_> {
    /// Elements that separated.
    type Output = u64;
    #[inline(always)]
    fn run(self) -> u64 {
        const N: usize = LANES;
        let (q0, s) = (self.q0, self.state);
        if s.iter().all(|s| !s.alive) {
            return 0;
        }
        let n = s.len();
        // Padding lanes repeat the first element.
        let lane = |l: usize| if l < n { l } else { 0 };
        let mut xa = [[[0.0; N]; 4]; 3];
        let mut xb = [[[0.0; N]; 4]; 3];
        let mut area = [0.0; N];
        let mut damage = [[0.0; N]; 4];
        let mut release = [[0.0; N]; 4];
        // A full batch's node quadruples, pair by pair, for the AVX2 gather and scatter.
        let vector = cfg!(target_arch = "x86_64") && self.avx2 && n == N;
        let quad = |side: &[[u32; 4]], p: usize| -> [u32; 4] {
            // SAFETY: q0 + 3 < the element count (a full batch of a range inside it).
            unsafe {
                [
                    side.get_unchecked(q0)[p],
                    side.get_unchecked(q0 + 1)[p],
                    side.get_unchecked(q0 + 2)[p],
                    side.get_unchecked(q0 + 3)[p],
                ]
            }
        };
        // The quadruples, read once for the gather and the scatter.
        let (mut qa, mut qb) = ([[0u32; 4]; 4], [[0u32; 4]; 4]);
        if vector {
            for p in 0..4 {
                qa[p] = quad(self.side_a, p);
                qb[p] = quad(self.side_b, p);
            }
        }
        #[cfg(target_arch = "x86_64")]
        if vector {
            for p in 0..4 {
                // SAFETY: every node index is < x.len() (checked when the model is built);
                // `avx2` is only set when the kernel runs under AVX2.
                let (a, b) = unsafe {
                    (
                        simd::avx2::gather(self.x, qa[p]),
                        simd::avx2::gather(self.x, qb[p]),
                    )
                };
                for k in 0..3 {
                    xa[k][p] = a[k];
                    xb[k][p] = b[k];
                }
            }
        }
        for l in 0..N {
            let q = q0 + lane(l);
            for p in 0..4 {
                damage[p][l] = s[lane(l)].damage[p];
                release[p][l] = s[lane(l)].release[p];
                if vector {
                    continue;
                }
                // SAFETY: q < the element count (the ranges of `layers` are inside it) and
                // every node index is < x.len(); both checked when the model is built, and
                // neither changes. (The checked form costs 7% of the pass.)
                let (a, b) = unsafe {
                    (
                        *self
                            .x
                            .get_unchecked(self.side_a.get_unchecked(q)[p] as usize),
                        *self
                            .x
                            .get_unchecked(self.side_b.get_unchecked(q)[p] as usize),
                    )
                };
                for k in 0..3 {
                    xa[k][p][l] = a[k];
                    xb[k][p][l] = b[k];
                }
            }
            // SAFETY: as for the gather.
            area[l] = unsafe { *self.area.get_unchecked(q) };
        }
        let out = cohesive::update(
            &xa,
            &xb,
            &area,
            self.law,
            &mut damage,
            &mut release,
            self.energy,
        );
        #[cfg(target_arch = "x86_64")]
        if vector {
            let live = [s[0].alive, s[1].alive, s[2].alive, s[3].alive];
            for p in 0..4 {
                let fa = [out.force[0][p], out.force[1][p], out.force[2][p]];
                let fb = [out.force_b[0][p], out.force_b[1][p], out.force_b[2][p]];
                // SAFETY: see ForcePtr (the elements of one range touch disjoint nodes);
                // every node index is < f.len() (checked when the model is built);
                // `avx2` is only set under AVX2.
                unsafe {
                    simd::avx2::scatter_add(self.f.0, qa[p], &fa, live, false);
                    simd::avx2::scatter_add(self.f.0, qb[p], &fb, live, true);
                }
            }
        }
        let mut separated = 0;
        for (l, s) in s.iter_mut().enumerate() {
            if !s.alive {
                continue;
            }
            let q = q0 + l;
            if !vector {
                for p in 0..4 {
                    let fa = [out.force[0][p][l], out.force[1][p][l], out.force[2][p][l]];
                    let fb = [
                        out.force_b[0][p][l],
                        out.force_b[1][p][l],
                        out.force_b[2][p][l],
                    ];
                    // SAFETY: see ForcePtr; the elements of one range touch disjoint
                    // nodes, and q is in bounds (as for the gather above).
                    unsafe {
                        self.f.add(self.side_a.get_unchecked(q)[p], fa);
                        self.f.add(self.side_b.get_unchecked(q)[p], fb.map(|v| -v));
                    }
                }
            }
            for p in 0..4 {
                s.release[p] = release[p][l];
            }
            // Below every onset the damage is as it was and nothing was dissipated
            // (adding the zero would change no bit either).
            if out.damaging {
                for p in 0..4 {
                    s.damage[p] = damage[p][l];
                }
                s.dissipated += out.dissipated[l];
            }
            if self.energy {
                s.stored = out.stored_energy[l];
            }
            if out.separated[l] {
                // What its pairs hold as it goes: kept in `stored` of the dead element,
                // which the ledger books as eroded.
                s.stored = if self.energy {
                    out.stored_energy[l]
                } else {
                    lane_stored_energy(&xa, &xb, area[l], self.law, &damage, l)
                };
                s.alive = false;
                separated += 1;
            }
        }
        separated
    }
}

/// The energy that lane `l` of a cohesive batch holds at its positions and damage (for an
/// element that separates off the ledger's steps: rare, so one lane alone).
#[cold]
pub(super) fn lane_stored_energy<const N: usize>(
    xa: &[[Lanes<N>; 4]; 3],
    xb: &[[Lanes<N>; 4]; 3],
    area: Real,
    law: &CohesiveLaw,
    damage: &[Lanes<N>; 4],
    l: usize,
) -> Real {
    let (mut a, mut b) = ([[[0.0; 1]; 4]; 3], [[[0.0; 1]; 4]; 3]);
    for k in 0..3 {
        for p in 0..4 {
            a[k][p][0] = xa[k][p][l];
            b[k][p][0] = xb[k][p][l];
        }
    }
    let mut d = [
        [damage[0][l]],
        [damage[1][l]],
        [damage[2][l]],
        [damage[3][l]],
    ];
    // The stored energy does not depend on the release of the step before.
    let mut r = [[0.0]; 4];
    cohesive::update(&a, &b, &[area], law, &mut d, &mut r, true).stored_energy[0]
}
