//! The explicit model: state in structure-of-arrays form and the central-difference step.
//!
//! # The step (reads as the physics)
//! With $\mathbf x_n$, $\mathbf v_{n-1/2}$ and the element states at $t_n$:
//! 1. **bulk**: per hex, the uniform-strain B-vectors at $\mathbf x_n$, the velocity
//!    gradient from $\mathbf v_{n-1/2}$, the stress update over $\Delta t_{n-1/2}$
//!    (`crushing`), bulk viscosity and FB hourglass forces (`hourglass`; with `crushing`
//!    held to the hex's strength), the element's stable frequency; erosion flags
//!    (`erosion`). With the fully integrated hex (the default, [`Element::Full`]) the same
//!    at its eight Gauss points and no hourglass forces (see `full`);
//! 2. **erosion**: flagged hexes leave the model with their mass, their energy and their
//!    cohesive faces;
//! 3. **cohesive** (with `fracture`): layer unit by layer unit, in parallel (below);
//! 4. **nodes**: $\mathbf a_n = \mathbf f_n / m + \mathbf g$,
//!    $\mathbf v_{n+1/2} = \mathbf v_{n-1/2} + \Delta t_n \mathbf a_n$ with
//!    $\Delta t_n = \tfrac12(\Delta t_{n-1/2} + \Delta t_{n+1/2})$, boundary conditions,
//!    $\mathbf x_{n+1} = \mathbf x_n + \Delta t_{n+1/2}\mathbf v_{n+1/2}$;
//! 5. **time step**: $\Delta t_{n+1/2}$ from step 1's element frequencies, reduced in the
//!    bulk pass itself (the stiffest hex that stays).
//!
//! # Layout and determinism
//! The bulk and cohesive kernels take [`LANES`] elements per call, one `[f64; 4]` per
//! quantity (see `hex8::Coords`), and run with AVX2 where the CPU has it (`simd`); a lane's
//! arithmetic is that of its element alone, so neither the batch nor the instruction set
//! changes a bit of the result.
//! Nodal fields are flat arrays. With fracture every node belongs to one hex (node
//! `8e + c`), so the hex kernel writes its 8 nodal forces directly (`par_chunks_mut(8 * LANES)`).
//! Without fracture, nodes are shared: forces go to a per-corner buffer and each node
//! sums its corners in a fixed order (LULESH). The cohesive pass goes through the block in
//! units of [`UNIT_LAYERS`] layers of hexes (along z, the slowest hex index): a unit runs
//! its layers' x and y faces and the z faces inside it, in order on one thread, while
//! the units run in parallel (they share no node); then the z faces between units, in
//! parallel too. So each node's cohesive forces are summed in one fixed order for any
//! number of threads, and a unit's nodes stay in cache while its faces are summed into
//! them (one sweep of the block instead of one per colour group). Sums of energies are taken per
//! fixed-size chunk and then in chunk order, so results are bitwise the same for any
//! number of threads. Per-element state is a small struct per hex (all of it is read by
//! the kernel together); nothing is allocated in the time loop.

// Lane loops index several arrays in lockstep by lane (and node) number: that is the
// form the compiler vectorizes, so clippy's iterator advice does not apply here.
#![allow(clippy::needless_range_loop)]

use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::math::{Real, Vec3};
use crate::mesh::ice::IceMesh;
use crate::scene::{Effects, Materials};
use crate::solve::cohesive::{self, CohesiveLaw};
use crate::solve::crushing::{self, BulkMaterial};
use crate::solve::energy::Ledger;
use crate::solve::full::{self, GaussPoint};
use crate::solve::hex8::{self, Coords, Lanes, Voigt};
use crate::solve::hourglass::{self, HourglassForm};
use crate::solve::simd;

/// Chunk size of deterministic reductions.
const CHUNK: usize = 4096;
/// LS-DYNA's default bulk-viscosity coefficients (quadratic, linear).
pub const BV_Q1: Real = 1.5;
pub const BV_Q2: Real = 0.06;
/// Largest growth of the time step from one step to the next.
const DT_GROWTH: Real = 1.1;
/// A hex whose stable step falls below this fraction of its initial one is eroded.
const DT_COLLAPSE: Real = 0.1;

/// Why a run stopped. How to fix: the message names the element, step and time; look at
/// the last frames before it (and consider `erosion`, a smaller `time.dt_safety`, or a
/// finer mesh).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SolveError {
    #[error(
        "hex {element} inverted (volume {volume:.3e} m3) at step {step}, t = {time:.6e} s; name the `erosion` effect to delete such elements"
    )]
    Inverted {
        element: usize,
        volume: Real,
        step: u64,
        time: Real,
    },
    #[error("non-finite state in {what} {index} at step {step}, t = {time:.6e} s")]
    NonFinite {
        what: &'static str,
        index: usize,
        step: u64,
        time: Real,
    },
    #[error(
        "the time step collapsed to {dt:.3e} s (element {element}) at step {step}, t = {time:.6e} s"
    )]
    TimeStepCollapse {
        dt: Real,
        element: usize,
        step: u64,
        time: Real,
    },
}

/// Options of the solver that are not physics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    pub dt_safety: Real,
    /// Mass-scale every hex whose stable step is below this (s).
    pub mass_scaling_dt: Option<Real>,
    /// Hourglass form and coefficient Q_hg (default viscous, 0.1).
    pub hourglass: hourglass::HourglassForm,
    pub hourglass_qh: Real,
    /// The bulk element (default the fully integrated hex: see the README's measurements of
    /// the one-point hex's hourglass drag).
    pub element: Element,
    /// Bulk-viscosity coefficients (quadratic Q1, linear Q2), default (1.5, 0.06).
    pub bulk_viscosity: (Real, Real),
    /// Gravity vector (m/s2), applied when the scene names `gravity`.
    pub gravity: Vec3,
}

/// The bulk hexahedron.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// One point with FB hourglass control (LS-DYNA ELFORM 1 in kind).
    Reduced,
    /// 2x2x2 Gauss points, selectively reduced (ELFORM 2 in kind), see [`full`].
    Full,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            dt_safety: 0.9,
            mass_scaling_dt: None,
            hourglass: hourglass::HourglassForm::Viscous,
            hourglass_qh: hourglass::QH_DEFAULT,
            element: Element::Full,
            bulk_viscosity: (BV_Q1, BV_Q2),
            gravity: [0.0, 0.0, -9.81],
        }
    }
}

/// Boundary condition of a node (one byte: the node pass streams it every step).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(u8)]
pub enum NodeBc {
    Free,
    Fixed,
    /// In the prescribed-velocity list.
    Velocity,
}

/// State of one hex that the bulk kernel reads and writes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HexState {
    pub stress: Voigt,
    pub eps_p: Real,
    pub volume: Real,
    /// Cumulative plastic, hourglass and bulk-viscosity dissipation (J).
    pub plastic: Real,
    pub hourglass: Real,
    pub viscous: Real,
    /// Stable angular frequency squared of the last update (1/s2).
    pub omega2: Real,
    /// Last step's generalized hourglass forces $\mathbf Q_\alpha$ (nodal forces
    /// $-\sum_\alpha\gamma_{\alpha I}\mathbf Q_\alpha$) and their power per unit time step,
    /// $\sum_\alpha\mathbf Q_\alpha\cdot\mathbf q_\alpha$: the second half of their work is booked
    /// with the next step's rates (see [`StepTimes`]), and the stiffness form carries them
    /// on from step to step.
    pub hg_force: [Vec3; 4],
    pub hg_power: Real,
    /// q V and the volumetric rate of the last step (bulk viscosity).
    pub bv_qv: Real,
    pub bv_ev: Real,
    pub alive: bool,
    /// Set by the kernel, consumed by erosion.
    pub flag: u8,
}

/// Per-hex constants.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HexConst {
    /// Lumped mass per corner (kg), mass scaling included.
    pub corner_mass: Real,
    /// Density including mass scaling.
    pub density: Real,
    /// omega^2 of the cohesive springs on its nodes (mass scaling included).
    pub omega2_cohesive: Real,
    /// Initial stable step of the hex alone.
    pub dt0: Real,
    /// Initial volume and its cube root (for the hourglass coefficient).
    pub volume0: Real,
    pub cbrt_volume0: Real,
    /// Wave speed with mass scaling, $c\sqrt{\rho_0/\rho_s}$.
    pub wave_speed: Real,
}

pub const FLAG_NONE: u8 = 0;
pub const FLAG_FAILED: u8 = 1;
pub const FLAG_INVERTED: u8 = 2;
pub const FLAG_DT: u8 = 3;
pub const FLAG_NONFINITE: u8 = 4;

/// State of one cohesive element.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CohState {
    pub damage: [Real; 4],
    pub dissipated: Real,
    pub stored: Real,
    pub alive: bool,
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
}

impl CohesiveModel {
    /// The energy a live element `q` holds at positions `x` (zero for a deleted one): what
    /// the step's kernel books, for one element.
    pub fn stored_energy(&self, x: &[Vec3], q: usize) -> Real {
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
        let law = &self.laws[self.axis[q] as usize];
        cohesive::update(&xa, &xb, &[self.area[q]], law, &mut damage, true).stored_energy[0]
    }
}

/// Wall time per stage of the step.
#[derive(Debug, Clone, Copy, Default)]
pub struct Counters {
    pub steps: u64,
    pub bulk: Duration,
    pub cohesive: Duration,
    pub erosion: Duration,
    pub nodes: Duration,
    pub contact: Duration,
    /// Kernel invocations (a disabled effect's stay at zero).
    pub bulk_calls: u64,
    pub cohesive_calls: u64,
    pub contact_calls: u64,
    /// Ice-ice contact: time, evaluations, rebuilds of the pair list, pairs and active
    /// pairs at the last evaluation.
    pub ice_contact: Duration,
    pub ice_contact_calls: u64,
    pub ice_contact_rebuilds: u64,
    pub ice_contact_pairs: u64,
    pub ice_contact_active: u64,
    pub plastic_calls: u64,
    pub eroded_hexes: u64,
    /// Of which: failure strain reached, inverted, time step collapsed.
    pub eroded_failed: u64,
    pub eroded_inverted: u64,
    pub eroded_dt: u64,
    pub deleted_cohesive: u64,
    /// Ice nodes in contact with the propeller at the last evaluation.
    pub contact_active: u64,
}

/// A raw pointer to the nodal forces for the cohesive scatter.
#[derive(Clone, Copy)]
struct ForcePtr(*mut Vec3);
// SAFETY: the cohesive pass runs the elements of one layer unit (or one unit boundary) in
// order on one thread, and units and boundaries touch disjoint layers of hexes (the mesh
// is disjoint with fracture: a node is in one hex), so no two threads write one node.
unsafe impl Send for ForcePtr {}
unsafe impl Sync for ForcePtr {}
impl ForcePtr {
    /// # Safety
    /// No other thread may access node `i` during the call.
    #[inline]
    unsafe fn add(&self, i: u32, f: Vec3) {
        unsafe {
            let p = &mut *self.0.add(i as usize);
            p[0] += f[0];
            p[1] += f[1];
            p[2] += f[2];
        }
    }
}

#[derive(Debug, Clone)]
pub struct Model {
    pub effects: Effects,
    pub options: SolverOptions,
    pub material: BulkMaterial,
    // Nodes.
    pub x0: Vec<Vec3>,
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub f: Vec<Vec3>,
    pub mass: Vec<Real>,
    pub bc: Vec<NodeBc>,
    /// (node, velocity, component mask).
    pub prescribed: Vec<(u32, Vec3, [bool; 3])>,
    // Hexes.
    /// Hex connectivity: checked when the model is built and read without bounds checks
    /// by the bulk kernels, so only [`Model::conn`] outside the crate.
    pub(crate) conn: Vec<[u32; 8]>,
    /// The node count when built (x and v keep it; checked per pass).
    pub(crate) node_total: usize,
    /// Every node belongs to exactly one hex (the fractured mesh).
    pub disjoint: bool,
    pub hex: Vec<HexState>,
    pub hex_const: Vec<HexConst>,
    /// With the fully integrated element, each hex's Gauss points (empty otherwise).
    pub gauss: Vec<[GaussPoint; 8]>,
    /// Shared mesh: per-corner forces and the node -> corner table (CSR).
    corner_f: Vec<[Vec3; 8]>,
    node_corner_start: Vec<u32>,
    node_corners: Vec<u32>,
    pub cohesive: Option<CohesiveModel>,
    /// The rigid propeller and the contact state (with `propeller_contact`).
    pub propeller: Option<crate::solve::contact::Propeller>,
    pub contact: Option<crate::solve::contact::ContactState>,
    /// Ice-ice contact (with `ice_ice_contact`), and without fracture the face neighbours
    /// it needs to tell free faces.
    pub ice_contact: Option<crate::solve::ice_contact::IceContact>,
    pub face_neighbours: Option<Vec<[u32; 6]>>,
    /// Coulomb coefficient propeller-ice when `friction` is named.
    pub friction_mu: Option<Real>,
    /// Cumulative friction dissipation and propeller work; penalty energy stored now.
    pub friction_energy: Real,
    pub propeller_work: Real,
    pub contact_energy: Real,
    // Time.
    pub time: Real,
    pub step: u64,
    /// Delta t_{n-1/2}: the step that led to the current positions.
    pub dt_prev: Real,
    /// Delta t_{n-3/2}.
    pub dt_prev2: Real,
    /// Delta t_{n+1/2}: the step about to be taken (estimated at construction, then set
    /// by each update).
    pub dt: Real,
    /// Hex that set the last time step.
    pub dt_element: usize,
    // Energy bookkeeping outside the elements.
    pub initial_energy: Real,
    pub external_work: Real,
    pub eroded_energy: Real,
    pub gravity_work_eroded: Real,
    pub added_mass: Real,
    /// Largest mass added to one hex by mass scaling (kg).
    pub max_added_mass: Real,
    pub counters: Counters,
    scratch: Vec<Real>,
    chunk_sums: Vec<Real>,
}

impl Model {
    /// Build the model of an ice mesh. Effects pick what is allocated: without `fracture`
    /// there are no cohesive arrays (the mesh has shared nodes), without `crushing` the
    /// bulk law is elastic.
    pub fn new(
        mesh: &IceMesh,
        materials: &Materials,
        effects: Effects,
        options: SolverOptions,
    ) -> Self {
        let material = BulkMaterial::new(&materials.ice, effects.crushing);
        let nn = mesh.node_count();
        let ne = mesh.hex_count();
        let disjoint = mesh.cohesive.is_some();
        // The bulk kernels read nodes without bounds checks; with fracture they take hex
        // e's nodes as 8e..8e+8.
        assert!(
            mesh.hexes.iter().flatten().all(|&n| (n as usize) < nn),
            "a hex names a node out of range"
        );
        assert!(
            !disjoint
                || (nn == 8 * ne
                    && (mesh.hexes.iter().enumerate())
                        .all(|(e, c)| (0..8).all(|i| c[i] as usize == 8 * e + i))),
            "a fractured mesh must number each hex's own nodes 8e..8e+8"
        );
        let mut hex = vec![HexState::default(); ne];
        let mut hex_const = vec![HexConst::default(); ne];
        let mut mass = vec![0.0; nn];
        let c = material.wave_speed;
        for e in 0..ne {
            let xe = mesh.hexes[e].map(|n| mesh.nodes[n as usize]);
            let b = hex8::b_vectors(&xe);
            let vol = hex8::volume_from_b(&xe, &b);
            let l = hex8::characteristic_length(&xe, vol);
            hex[e] = HexState {
                volume: vol,
                alive: true,
                omega2: {
                    let q2 = options.bulk_viscosity.1;
                    (2.0 * c * (q2 + (1.0 + q2 * q2).sqrt()) / l).powi(2)
                },
                ..Default::default()
            };
            hex_const[e] = HexConst {
                corner_mass: material.density * vol / 8.0,
                density: material.density,
                omega2_cohesive: 0.0,
                dt0: 0.0,
                volume0: vol,
                cbrt_volume0: vol.cbrt(),
                wave_speed: c,
            };
        }
        let cohesive = mesh
            .cohesive
            .as_ref()
            .filter(|_| effects.fracture)
            .map(|set| {
                let laws = [0, 1, 2].map(|a| CohesiveLaw::new(&materials.cohesive, mesh.h[a]));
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
                        layers[k][..4].iter().map(|r| r.len()).sum::<usize>()
                            + layers[k][4 + k % 2].len()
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
                }
            });
        // Cohesive springs' frequency per hex: a node pair across face q with k = K A/4,
        // moving against each other, omega^2 = 2 sum k / m in the stiffest direction.
        if let Some(coh) = &cohesive {
            for e in 0..ne {
                let m = hex_const[e].corner_mass;
                // A node of the hex lies on one face per axis at most: per axis take the
                // stiffer of the hex's two faces, then sum the axes per direction.
                let mut k_dir = [0.0; 3];
                for axis in 0..3 {
                    let law = &coh.laws[axis];
                    let ap = (0..2)
                        .map(|side| coh.hex_faces[e][2 * axis + side])
                        .filter(|&q| q != u32::MAX)
                        .map(|q| 0.25 * coh.area[q as usize])
                        .fold(0.0, Real::max);
                    for (d, k) in k_dir.iter_mut().enumerate() {
                        *k += if d == axis {
                            law.k_n * ap
                        } else {
                            law.k_t * ap
                        };
                    }
                }
                let kmax = k_dir.iter().copied().fold(0.0, Real::max);
                hex_const[e].omega2_cohesive = 2.0 * kmax / m;
            }
        }
        // Mass scaling: scale each hex's density so that its stable step reaches the target.
        let mut added_mass = 0.0;
        let mut max_added: Real = 0.0;
        if let Some(target) = options.mass_scaling_dt {
            for e in 0..ne {
                let w2 = hex[e].omega2 + hex_const[e].omega2_cohesive;
                let dt = options.dt_safety * 2.0 / w2.sqrt();
                if dt < target {
                    let s = (target / dt).powi(2);
                    let dm = (s - 1.0) * 8.0 * hex_const[e].corner_mass;
                    added_mass += dm;
                    max_added = max_added.max(dm);
                    hex_const[e].corner_mass *= s;
                    hex_const[e].density *= s;
                    hex_const[e].omega2_cohesive /= s;
                    hex_const[e].wave_speed /= s.sqrt();
                    hex[e].omega2 /= s;
                }
            }
        }
        for e in 0..ne {
            hex_const[e].dt0 = 2.0 / (hex[e].omega2 + hex_const[e].omega2_cohesive).sqrt();
        }
        for e in 0..ne {
            for &n in &mesh.hexes[e] {
                mass[n as usize] += hex_const[e].corner_mass;
            }
        }
        let (node_corner_start, node_corners) = if disjoint {
            (Vec::new(), Vec::new())
        } else {
            let mut count = vec![0u32; nn + 1];
            for h in &mesh.hexes {
                for &n in h {
                    count[n as usize + 1] += 1;
                }
            }
            for i in 0..nn {
                count[i + 1] += count[i];
            }
            let mut fill = count.clone();
            let mut corners = vec![0u32; 8 * ne];
            for (e, h) in mesh.hexes.iter().enumerate() {
                for (c, &n) in h.iter().enumerate() {
                    corners[fill[n as usize] as usize] = (8 * e + c) as u32;
                    fill[n as usize] += 1;
                }
            }
            (count, corners)
        };
        let mut m = Model {
            effects,
            options,
            material,
            x0: mesh.nodes.clone(),
            x: mesh.nodes.clone(),
            v: vec![[0.0; 3]; nn],
            f: vec![[0.0; 3]; nn],
            mass,
            bc: vec![NodeBc::Free; nn],
            prescribed: Vec::new(),
            conn: mesh.hexes.clone(),
            node_total: nn,
            disjoint,
            hex,
            hex_const,
            gauss: if options.element == Element::Full {
                vec![[GaussPoint::default(); 8]; ne]
            } else {
                Vec::new()
            },
            corner_f: if disjoint {
                Vec::new()
            } else {
                vec![[[0.0; 3]; 8]; ne]
            },
            node_corner_start,
            node_corners,
            cohesive,
            propeller: None,
            contact: None,
            ice_contact: None,
            face_neighbours: None,
            friction_mu: None,
            friction_energy: 0.0,
            propeller_work: 0.0,
            contact_energy: 0.0,
            time: 0.0,
            step: 0,
            dt_prev: 0.0,
            dt_prev2: 0.0,
            dt: 0.0,
            dt_element: 0,
            initial_energy: 0.0,
            external_work: 0.0,
            eroded_energy: 0.0,
            gravity_work_eroded: 0.0,
            added_mass,
            max_added_mass: max_added,
            counters: Counters::default(),
            scratch: vec![0.0; nn.max(ne)],
            chunk_sums: vec![0.0; nn.max(ne).div_ceil(CHUNK)],
        };
        m.dt = m.stable_dt().0;
        m
    }

    /// The hexes' nodes (VTK order).
    pub fn conn(&self) -> &[[u32; 8]] {
        &self.conn
    }

    pub fn node_count(&self) -> usize {
        self.x.len()
    }

    /// Add the rigid propeller with penalty contact against the ice, and friction
    /// coefficient `mu` if given. Every ice node near a blade is a contact candidate (see
    /// `contact`): interior nodes that the blade reaches take part as soon as it reaches
    /// them, whether or not erosion or separation has exposed them yet.
    pub fn add_propeller(&mut self, prop: crate::solve::contact::Propeller, mu: Option<Real>) {
        let mut state = crate::solve::contact::ContactState::default();
        state.load_sum = vec![[0.0; 6]; prop.blades as usize + 1];
        self.propeller = Some(prop);
        self.contact = Some(state);
        self.friction_mu = mu;
    }

    /// Add ice-ice contact among the free faces of the ice, with friction coefficient `mu`
    /// if given (see `ice_contact`).
    pub fn add_ice_contact(&mut self, mu: Option<Real>) {
        if !self.disjoint {
            self.face_neighbours = Some(crate::solve::ice_contact::face_neighbours(&self.conn));
        }
        self.ice_contact = Some(crate::solve::ice_contact::IceContact::new(
            &self.x, &self.conn, mu,
        ));
    }

    pub fn hex_count(&self) -> usize {
        self.conn.len()
    }

    pub fn fix_nodes(&mut self, nodes: &[u32]) {
        for &n in nodes {
            self.bc[n as usize] = NodeBc::Fixed;
            self.v[n as usize] = [0.0; 3];
        }
    }

    /// Prescribe velocity components (where `mask` is true) on `nodes`.
    pub fn prescribe_velocity(&mut self, nodes: &[u32], velocity: Vec3, mask: [bool; 3]) {
        for &n in nodes {
            self.prescribed.push((n, velocity, mask));
            self.bc[n as usize] = NodeBc::Velocity;
            for d in 0..3 {
                if mask[d] {
                    self.v[n as usize][d] = velocity[d];
                }
            }
        }
    }

    /// Set an initial velocity (before the first step).
    pub fn set_velocity(&mut self, nodes: &[u32], velocity: Vec3) {
        for &n in nodes {
            self.v[n as usize] = velocity;
        }
    }

    /// Stable step from the elements' last frequencies: (dt, element).
    fn stable_dt(&self) -> (Real, usize) {
        self.hex
            .par_iter()
            .zip(&self.hex_const)
            .enumerate()
            .filter(|(_, (h, _))| h.alive)
            .map(|(e, (h, c))| Pass {
                flagged: 0,
                omega2: h.omega2 + c.omega2_cohesive,
                element: e,
            })
            .reduce(Pass::default, Pass::join)
            .stable_dt(self.options.dt_safety)
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<(), SolveError> {
        self.advance(false).map(|_| ())
    }

    /// Advance one step and return the ledger at the step's start time $t_n$, with the
    /// kinetic energy $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ that leapfrog
    /// conserves exactly for linear problems.
    pub fn step_with_ledger(&mut self) -> Result<Ledger, SolveError> {
        self.advance(true).map(|l| l.expect("ledger requested"))
    }

    fn advance(&mut self, want_ledger: bool) -> Result<Option<Ledger>, SolveError> {
        if self.step == 0 {
            self.initial_energy = self.kinetic_energy_plain();
        }
        let t0 = Instant::now();
        let pass = self.bulk_update();
        let t1 = Instant::now();
        self.counters.bulk += t1 - t0;
        if pass.flagged > 0 {
            self.process_erosion()?;
        }
        let t2 = Instant::now();
        self.counters.erosion += t2 - t1;
        if self.cohesive.is_some() {
            self.cohesive_update(want_ledger);
        }
        let t3 = Instant::now();
        self.counters.cohesive += t3 - t2;
        if self.contact.is_some() {
            self.contact_update();
        }
        let t3b = Instant::now();
        self.counters.contact += t3b - t3;
        if self.ice_contact.is_some() {
            self.ice_contact_update();
        }
        let t4 = Instant::now();
        self.counters.ice_contact += t4 - t3b;
        // The step for the coming interval, its growth limited.
        let (dt_stable, e) = pass.stable_dt(self.options.dt_safety);
        let mut dt = dt_stable;
        if self.step > 0 {
            dt = dt.min(DT_GROWTH * self.dt_prev);
        }
        if !(dt.is_finite() && dt > 0.0)
            || dt < 1e-3 * self.options.dt_safety * self.hex_const[e].dt0
        {
            return Err(SolveError::TimeStepCollapse {
                dt,
                element: e,
                step: self.step,
                time: self.time,
            });
        }
        self.dt = dt;
        self.dt_element = e;
        if let Some(ic) = &mut self.ice_contact {
            ic.advance(dt);
        }
        self.node_update(want_ledger);
        self.counters.nodes += t4.elapsed();
        let ledger = if want_ledger {
            let kinetic = det_sum(&self.scratch[..self.x.len()], &mut self.chunk_sums);
            if !kinetic.is_finite() {
                let index = self
                    .v
                    .iter()
                    .position(|w| !w.iter().all(|c| c.is_finite()))
                    .unwrap_or(0);
                return Err(SolveError::NonFinite {
                    what: "node",
                    index,
                    step: self.step,
                    time: self.time,
                });
            }
            // Positions are at x_{n+1} already; the ledger is at t_n.
            Some(self.ledger_with_kinetic_at(kinetic, true))
        } else {
            None
        };
        self.time += dt;
        self.dt_prev2 = self.dt_prev;
        self.dt_prev = dt;
        self.step += 1;
        self.counters.steps += 1;
        Ok(ledger)
    }

    /// Step 1: stress update and internal forces of every live hex. Returns how many
    /// hexes were flagged for erosion and the stiffest hex that stays.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    fn bulk_update(&mut self) -> Pass {
        let dt = StepTimes {
            half: self.dt_prev,
            full_prev: 0.5 * (self.dt_prev2 + self.dt_prev),
            guess_prev: self.dt_prev2,
        };
        // The kernels index nodes without bounds checks (see `conn`).
        assert!(self.x.len() == self.node_total && self.v.len() == self.node_total);
        let mat = self.material;
        let hg = (self.options.hourglass, self.options.hourglass_qh);
        let bv = self.options.bulk_viscosity;
        let erosion = self.effects.erosion;
        let (x, v) = (&self.x, &self.v);
        let simd = simd::isa();
        let p = BulkParams {
            mat: &mat,
            hg,
            bv,
            times: dt,
            erosion,
            simd,
        };
        let pass = if !self.gauss.is_empty() {
            self.full_update(&p)
        } else if self.disjoint {
            // With fracture the hex's nodes are contiguous: no gather.
            self.f
                .par_chunks_mut(8 * LANES)
                .zip(self.hex.par_chunks_mut(LANES))
                .zip(self.hex_const.par_chunks(LANES))
                .enumerate()
                .map(|(k, ((f, h), c))| {
                    let base = 8 * LANES * k;
                    // SAFETY: lane l < h.len() holds hex LANES k + l, whose nodes are
                    // 8 (LANES k + l) + i < x.len() = v.len() (checked when the model is
                    // built).
                    let node = |l: usize, i: usize| unsafe {
                        let j = base + 8 * l + i;
                        (*x.get_unchecked(j), *v.get_unchecked(j))
                    };
                    run_batch(&p, LANES * k, node, h, c, f)
                })
                .reduce(Pass::default, Pass::join)
        } else {
            let n = self
                .corner_f
                .par_chunks_mut(LANES)
                .zip(self.hex.par_chunks_mut(LANES))
                .zip(self.hex_const.par_chunks(LANES))
                .zip(self.conn.par_chunks(LANES))
                .enumerate()
                .map(|(k, (((f, h), c), conn))| {
                    // SAFETY: every node index is < x.len() = v.len() (checked when the
                    // model is built).
                    let node = |l: usize, i: usize| unsafe {
                        let k = conn[l][i] as usize;
                        (*x.get_unchecked(k), *v.get_unchecked(k))
                    };
                    run_batch(&p, LANES * k, node, h, c, f.as_flattened_mut())
                })
                .reduce(Pass::default, Pass::join);
            self.gather_corners();
            n
        };
        self.counters.bulk_calls += 1;
        if self.material.crush.is_some() {
            self.counters.plastic_calls += 1;
        }
        pass
    }

    /// Shared mesh: each node sums its corners' forces, in a fixed order.
    fn gather_corners(&mut self) {
        let cf = &self.corner_f;
        let start = &self.node_corner_start;
        let corners = &self.node_corners;
        self.f.par_iter_mut().enumerate().for_each(|(node, f)| {
            let mut s = [0.0; 3];
            for &c in &corners[start[node] as usize..start[node + 1] as usize] {
                let v = cf[c as usize / 8][c as usize % 8];
                s[0] += v[0];
                s[1] += v[1];
                s[2] += v[2];
            }
            *f = s;
        });
    }

    /// Step 1 with the fully integrated element, [`LANES`] hexes per call.
    fn full_update(&mut self, p: &BulkParams) -> Pass {
        let (x, v) = (&self.x, &self.v);
        let states = self
            .hex
            .par_chunks_mut(LANES)
            .zip(self.hex_const.par_chunks(LANES))
            .zip(self.gauss.par_chunks_mut(LANES));
        let pass = if self.disjoint {
            // With fracture each hex writes its own 8 nodes, in order.
            self.f
                .par_chunks_mut(8 * LANES)
                .zip(states)
                .enumerate()
                .map(|(k, (f, ((h, c), g)))| {
                    let base = 8 * LANES * k;
                    // SAFETY: as in bulk_update's disjoint path.
                    let node = |l: usize, i: usize| unsafe {
                        let j = base + 8 * l + i;
                        (*x.get_unchecked(j), *v.get_unchecked(j))
                    };
                    run_full(p, LANES * k, node, h, c, g, f)
                })
                .reduce(Pass::default, Pass::join)
        } else {
            let conn = &self.conn;
            let pass = self
                .corner_f
                .par_chunks_mut(LANES)
                .zip(states)
                .enumerate()
                .map(|(k, (f, ((h, c), g)))| {
                    let conn = &conn[LANES * k..];
                    // SAFETY: as in bulk_update's shared-node path.
                    let node = |l: usize, i: usize| unsafe {
                        let k = conn[l][i] as usize;
                        (*x.get_unchecked(k), *v.get_unchecked(k))
                    };
                    run_full(p, LANES * k, node, h, c, g, f.as_flattened_mut())
                })
                .reduce(Pass::default, Pass::join);
            self.gather_corners();
            pass
        };
        pass
    }

    /// Step 2: remove flagged hexes (sequential; erosion is rare).
    fn process_erosion(&mut self) -> Result<(), SolveError> {
        for e in 0..self.hex.len() {
            let flag = self.hex[e].flag;
            if flag == FLAG_NONE {
                continue;
            }
            match flag {
                FLAG_NONFINITE => {
                    return Err(SolveError::NonFinite {
                        what: "hex",
                        index: e,
                        step: self.step,
                        time: self.time,
                    });
                }
                FLAG_INVERTED if !self.effects.erosion => {
                    return Err(SolveError::Inverted {
                        element: e,
                        volume: self.hex[e].volume,
                        step: self.step,
                        time: self.time,
                    });
                }
                FLAG_INVERTED => self.counters.eroded_inverted += 1,
                FLAG_DT => self.counters.eroded_dt += 1,
                _ => self.counters.eroded_failed += 1,
            }
            self.erode_hex(e);
        }
        Ok(())
    }

    /// Delete hex `e`: its stored energy and the kinetic energy of its mass are booked as
    /// eroded, its nodal mass share leaves, its cohesive faces are removed.
    pub fn erode_hex(&mut self, e: usize) {
        let h = self.hex[e];
        if !h.alive {
            return;
        }
        let stored = hex_elastic_energy(&self.material, &h, self.gauss.get(e));
        self.eroded_energy += stored;
        let dm = self.hex_const[e].corner_mass;
        let g = if self.effects.gravity {
            self.options.gravity
        } else {
            [0.0; 3]
        };
        for &n in &self.conn[e] {
            let n = n as usize;
            let v = self.v[n];
            let take = dm.min(self.mass[n]);
            self.eroded_energy += 0.5 * take * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            let du = crate::math::sub(self.x[n], self.x0[n]);
            self.gravity_work_eroded += take * crate::math::dot(g, du);
            self.mass[n] -= take;
            if self.mass[n] <= 1e-12 * dm {
                self.mass[n] = 0.0;
                self.v[n] = [0.0; 3];
            }
        }
        self.hex[e].alive = false;
        self.hex[e].flag = FLAG_NONE;
        self.hex[e].stress = [0.0; 6];
        self.counters.eroded_hexes += 1;
        if let Some(coh) = &mut self.cohesive {
            for q in coh.hex_faces[e] {
                if q != u32::MAX && coh.state[q as usize].alive {
                    // The energy it holds now (the steps only keep it for the ledger's).
                    self.eroded_energy += coh.stored_energy(&self.x, q as usize);
                    let s = &mut coh.state[q as usize];
                    s.stored = 0.0;
                    s.alive = false;
                    self.counters.deleted_cohesive += 1;
                }
            }
        }
    }

    /// Step 3: cohesive forces, in layer units (see [`CohesiveModel::layers`]); with
    /// `energy`, the stored energies too. Returns how many elements separated.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    fn cohesive_update(&mut self, energy: bool) -> u64 {
        let Some(coh) = &mut self.cohesive else {
            return 0;
        };
        // The pass indexes nodes and elements without bounds checks.
        let n = coh.count;
        assert!(self.x.len() == self.node_total && coh.state.len() == n);
        assert!(coh.side_a.len() == n && coh.side_b.len() == n && coh.area.len() == n);
        let run = CohesiveRun {
            x: &self.x,
            f: ForcePtr(self.f.as_mut_ptr()),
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

    /// Step 3b: penalty contact with the propeller (positions x_n, time t_n).
    fn contact_update(&mut self) {
        let (Some(prop), Some(state)) = (&self.propeller, &mut self.contact) else {
            return;
        };
        // Soft constraint with the current step (SPEC §6).
        let dt = if self.dt_prev > 0.0 {
            self.dt_prev
        } else {
            self.dt
        };
        if self.step >= state.next_rebuild {
            crate::solve::contact::rebuild_candidates(
                prop, state, &self.x, &self.mass, self.time, dt, self.step,
            );
        }
        let active = crate::solve::contact::propeller_contact(
            prop,
            state,
            &self.x,
            &self.v,
            &self.mass,
            &mut self.f,
            self.time,
            dt,
            self.friction_mu,
        );
        let (mut stored, mut fric, mut work) = (0.0, 0.0, 0.0);
        for h in state.hits.iter().filter(|h| h.active) {
            stored += h.stored;
            fric += h.friction;
            work += h.work;
        }
        self.counters.contact_active = active as u64;
        self.contact_energy = stored;
        self.friction_energy += fric;
        self.propeller_work += work;
        // Held for the step that the work is booked with.
        state.add_loads(prop, self.time, dt);
        self.counters.contact_calls += 1;
    }

    /// Step 3c: ice-ice contact (positions x_n).
    fn ice_contact_update(&mut self) {
        let Some(ic) = &mut self.ice_contact else {
            return;
        };
        let dt = if self.dt_prev > 0.0 {
            self.dt_prev
        } else {
            self.dt
        };
        let hex = &self.hex;
        let alive = |e: usize| hex[e].alive;
        let coh = self.cohesive.as_ref();
        let nb = self.face_neighbours.as_deref();
        let free = |e: usize, f: usize| match (coh, nb) {
            (Some(c), _) => {
                let q = c.hex_faces[e][f];
                q == u32::MAX || !c.state[q as usize].alive
            }
            (None, Some(nb)) => {
                let o = nb[e][f];
                o == u32::MAX || !hex[o as usize].alive
            }
            (None, None) => true,
        };
        // With fracture, node n's hex is n / 8 and its bonded neighbours are the other
        // sides of its cohesive faces. Without, nodes are shared: no crack faces.
        let shared_face = |n: usize, e: usize| -> Option<usize> {
            let c = coh?;
            let own = n / 8;
            c.hex_faces[own].iter().find_map(|&q| {
                if q == u32::MAX {
                    return None;
                }
                let [ha, hb] = c.hexes[q as usize];
                let axis = c.axis[q as usize] as usize;
                if ha as usize == e {
                    Some(2 * axis + 1)
                } else if hb as usize == e {
                    Some(2 * axis)
                } else {
                    None
                }
            })
        };
        let view = crate::solve::ice_contact::IceView {
            x: &self.x,
            x0: &self.x0,
            v: &self.v,
            mass: &self.mass,
            conn: &self.conn,
            alive: &alive,
            free: &free,
            shared_face: &shared_face,
            disjoint: self.disjoint,
        };
        let topology = self.counters.eroded_hexes + self.counters.deleted_cohesive;
        if ic.stale || topology != ic.topology {
            ic.topology = topology;
            let surface_speed = self
                .propeller
                .as_ref()
                .map_or(0.0, |p| p.omega.abs() * p.radius + p.advance);
            ic.rebuild(&view, surface_speed);
            self.counters.ice_contact_rebuilds += 1;
        }
        let friction = ic.evaluate(&view, &mut self.f, dt);
        self.friction_energy += friction;
        self.counters.ice_contact_calls += 1;
        self.counters.ice_contact_pairs = ic.pairs.len() as u64;
        self.counters.ice_contact_active = ic.active as u64;
    }

    /// Step 4: accelerations, velocities (with boundary conditions), positions. With
    /// `energy`, leaves $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ per node in `scratch`.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    fn node_update(&mut self, energy: bool) {
        let dt_n = 0.5 * (self.dt_prev + self.dt);
        let dt = self.dt;
        let g = if self.effects.gravity {
            self.options.gravity
        } else {
            [0.0; 3]
        };
        let scratch = &mut self.scratch[..self.x.len()];
        let simd = simd::isa();
        const NODES: usize = 256;
        self.x
            .par_chunks_mut(NODES)
            .zip(self.v.par_chunks_mut(NODES))
            .zip(self.f.par_chunks(NODES))
            .zip(self.mass.par_chunks(NODES))
            .zip(self.bc.par_chunks(NODES))
            .zip(scratch.par_chunks_mut(NODES))
            .for_each(|(((((x, v), f), mass), bc), ke)| {
                let k = NodeKernel {
                    x,
                    v,
                    f,
                    mass,
                    bc,
                    ke: energy.then_some(ke),
                    dt_n,
                    dt,
                    g,
                };
                simd::dispatch(simd, k)
            });
        // Prescribed velocities: the constraint force R = m (v_p - v_free)/dt_n does work
        // R . (v_old + v_p)/2 dt_n.
        for &(n, vp, mask) in &self.prescribed {
            let n = n as usize;
            let m = self.mass[n];
            let mut vnew = self.v[n];
            for k in 0..3 {
                if mask[k] {
                    let free = vnew[k];
                    let old = vp[k];
                    let r = m * (vp[k] - free) / dt_n.max(Real::MIN_POSITIVE);
                    self.external_work += r * 0.5 * (old + vp[k]) * dt_n;
                    vnew[k] = vp[k];
                }
            }
            self.v[n] = vnew;
            for k in 0..3 {
                self.x[n][k] += dt * vnew[k];
            }
        }
    }

    fn kinetic_energy_plain(&mut self) -> Real {
        let mass = &self.mass;
        let v = &self.v;
        let s = &mut self.scratch[..v.len()];
        s.par_iter_mut().enumerate().for_each(|(i, k)| {
            let w = v[i];
            *k = 0.5 * mass[i] * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        });
        det_sum(s, &mut self.chunk_sums)
    }

    /// What shows a run's health now, beside its ledger (the columns after the ledger's in
    /// `energy.csv`): the step about to be taken, the steps so far, the live hexes and
    /// cohesive elements, and the contacts of the last evaluation.
    pub fn health(&self) -> Health {
        Health {
            dt: self.dt,
            steps: self.step,
            live_hexes: self.hex.len() as u64 - self.counters.eroded_hexes,
            live_cohesive: self.cohesive.as_ref().map_or(0, |c| c.count as u64)
                - self.counters.deleted_cohesive,
            contact_nodes: self.counters.contact_active,
            ice_contact_pairs: self.counters.ice_contact_active,
        }
    }

    /// The energy ledger at the current time. Costs one pass over nodes and elements.
    ///
    /// Between steps only $\mathbf v_{n+1/2}$ is at hand, so the kinetic energy here is
    /// $\frac12 m v_{n+1/2}^2$; the ledger of [`Model::step_with_ledger`] uses the product
    /// form that leapfrog conserves.
    pub fn ledger(&mut self) -> Ledger {
        let kinetic = self.kinetic_energy_plain();
        // The steps keep the cohesive stored energy for their own ledgers only.
        if let Some(coh) = &mut self.cohesive {
            let stored = &mut self.scratch[..coh.state.len()];
            let (coh_ref, x) = (&*coh, &self.x);
            stored
                .par_iter_mut()
                .enumerate()
                .for_each(|(q, o)| *o = coh_ref.stored_energy(x, q));
            // A deleted element keeps the energy it held when it went (booked as eroded).
            for (s, &e) in coh.state.iter_mut().zip(stored.iter()) {
                if s.alive {
                    s.stored = e;
                }
            }
        }
        self.ledger_with_kinetic_at(kinetic, false)
    }

    fn ledger_with_kinetic_at(&mut self, kinetic: Real, shifted: bool) -> Ledger {
        let mat = self.material;
        let n = self.hex.len();
        let s = &mut self.scratch[..n];
        let hex = &self.hex;
        let sum =
            |s: &mut [Real], chunks: &mut Vec<Real>, f: &(dyn Fn(&HexState) -> Real + Sync)| {
                s.par_iter_mut()
                    .zip(hex.par_iter())
                    .for_each(|(o, h)| *o = f(h));
                det_sum(s, chunks)
            };
        let gauss = &self.gauss;
        s.par_iter_mut().enumerate().for_each(|(e, o)| {
            *o = hex_elastic_energy(&mat, &hex[e], gauss.get(e));
        });
        let elastic_bulk = det_sum(s, &mut self.chunk_sums);
        let plastic = sum(s, &mut self.chunk_sums, &|h| h.plastic);
        let hourglass = sum(s, &mut self.chunk_sums, &|h| h.hourglass);
        let bulk_viscosity = sum(s, &mut self.chunk_sums, &|h| h.viscous);
        let (mut elastic_cohesive, mut fracture, mut released) = (0.0, 0.0, 0.0);
        if let Some(coh) = &self.cohesive {
            let m = coh.state.len();
            let s = &mut self.scratch[..m];
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = if c.alive { c.stored } else { 0.0 });
            elastic_cohesive = det_sum(s, &mut self.chunk_sums);
            // What separated elements held when they were deleted.
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = if c.alive { 0.0 } else { c.stored });
            released = det_sum(s, &mut self.chunk_sums);
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = c.dissipated);
            fracture = det_sum(s, &mut self.chunk_sums);
        }
        // Gravity: work = sum m g . (x - x0) over live mass, plus what left with erosion.
        let mut gravity_work = self.gravity_work_eroded;
        if self.effects.gravity {
            let g = self.options.gravity;
            let nn = self.x.len();
            let s = &mut self.scratch[..nn];
            let (x, x0, v, mass) = (&self.x, &self.x0, &self.v, &self.mass);
            let dt = self.dt;
            s.par_iter_mut().enumerate().for_each(|(i, o)| {
                let mut xi = x[i];
                if shifted {
                    for k in 0..3 {
                        xi[k] -= dt * v[i][k];
                    }
                }
                *o = mass[i] * crate::math::dot(g, crate::math::sub(xi, x0[i]));
            });
            gravity_work += det_sum(s, &mut self.chunk_sums);
        }
        Ledger {
            time: self.time,
            kinetic,
            elastic_bulk,
            elastic_cohesive,
            plastic,
            fracture,
            hourglass,
            bulk_viscosity,
            friction: self.friction_energy,
            contact: self.contact_energy + self.ice_contact.as_ref().map_or(0.0, |c| c.stored),
            eroded: self.eroded_energy + released,
            external_work: self.external_work + gravity_work + self.propeller_work,
            initial: self.initial_energy,
            added_mass: self.added_mass,
        }
    }
}

/// A run's state at an output time beyond its energies (see [`Model::health`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Health {
    pub dt: Real,
    pub steps: u64,
    pub live_hexes: u64,
    pub live_cohesive: u64,
    pub contact_nodes: u64,
    pub ice_contact_pairs: u64,
}

impl Health {
    pub const CSV_HEADER: &'static str =
        "dt_s,steps,live_hexes,live_cohesive,contact_nodes,ice_contact_pairs";

    pub fn csv_row(&self) -> String {
        format!(
            "{:.6e},{},{},{},{},{}",
            self.dt,
            self.steps,
            self.live_hexes,
            self.live_cohesive,
            self.contact_nodes,
            self.ice_contact_pairs
        )
    }
}

/// The step sizes a hex update needs.
///
/// A dissipative force $\mathbf f_n$ (hourglass, bulk viscosity), computed from
/// $\mathbf v_{n-1/2}$, acts over $\Delta t_n = \frac12(\Delta t_{n-1/2} + \Delta t_{n+1/2})$
/// and does the work $\mathbf f_n\cdot\frac12(\mathbf v_{n-1/2} + \mathbf v_{n+1/2})\Delta t_n$
/// that keeps the leapfrog energy $\frac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ in
/// balance. At step n the first half is booked with the guess $\Delta t_{n-1/2}$; at step
/// n + 1, with $\mathbf v_{n+1/2}$ and $\Delta t_n$ known, the second half and the guess's
/// correction.
#[derive(Debug, Clone, Copy)]
pub struct StepTimes {
    /// $\Delta t_{n-1/2}$: the interval of this step's strain increment.
    pub half: Real,
    /// $\Delta t_{n-1}$: the interval the previous step's forces acted over.
    pub full_prev: Real,
    /// $\Delta t_{n-3/2}$: what the previous step guessed for it.
    pub guess_prev: Real,
}

/// The node pass over one chunk of nodes (step 4 of the step).
struct NodeKernel<'a> {
    x: &'a mut [Vec3],
    v: &'a mut [Vec3],
    f: &'a [Vec3],
    mass: &'a [Real],
    bc: &'a [NodeBc],
    /// With the ledger: $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ per node.
    ke: Option<&'a mut [Real]>,
    dt_n: Real,
    dt: Real,
    g: Vec3,
}

impl NodeKernel<'_> {
    /// Node `i` alone.
    #[inline(always)]
    fn node(&mut self, i: usize) {
        let (m, old) = (self.mass[i], self.v[i]);
        let free = m > 0.0 && self.bc[i] != NodeBc::Fixed;
        let inv = 1.0 / m;
        let mut vn = [0.0; 3];
        for k in 0..3 {
            let moved = old[k] + self.dt_n * (self.f[i][k] * inv + self.g[k]);
            vn[k] = if free { moved } else { 0.0 };
        }
        self.v[i] = vn;
        if let Some(ke) = &mut self.ke {
            ke[i] = 0.5 * m * (old[0] * vn[0] + old[1] * vn[1] + old[2] * vn[2]);
        }
        let step = self.bc[i] != NodeBc::Velocity;
        for k in 0..3 {
            let moved = self.x[i][k] + self.dt * vn[k];
            self.x[i][k] = if step { moved } else { self.x[i][k] };
        }
    }
}

impl simd::Kernel for NodeKernel<'_> {
    type Output = ();
    /// Four nodes at a time as twelve flat components (three 4-lane vectors, with each
    /// node's factors spread over its three components), then the rest one by one:
    /// the same IEEE operations per component as [`NodeKernel::node`].
    #[inline(always)]
    fn run(mut self) {
        let n = self.x.len();
        let blocks = if self.ke.is_some() { 0 } else { n / 4 };
        let (dt_n, dt, g) = (self.dt_n, self.dt, self.g);
        let gc = [
            [g[0], g[1], g[2], g[0]],
            [g[1], g[2], g[0], g[1]],
            [g[2], g[0], g[1], g[2]],
        ];
        {
            let xs = self.x.as_flattened_mut();
            let vs = self.v.as_flattened_mut();
            let fs = self.f.as_flattened();
            for b in 0..blocks {
                let i = 4 * b;
                let (m, bc) = (&self.mass[i..i + 4], &self.bc[i..i + 4]);
                let mut inv4 = [0.0; 4];
                let mut free4 = [0.0; 4];
                let mut step4 = [0.0; 4];
                for l in 0..4 {
                    inv4[l] = 1.0 / m[l];
                    free4[l] = if m[l] > 0.0 && bc[l] != NodeBc::Fixed {
                        1.0
                    } else {
                        0.0
                    };
                    step4[l] = if bc[l] != NodeBc::Velocity { 1.0 } else { 0.0 };
                }
                // Component c = 4 j + l of the block is node c / 3's component c % 3.
                let spread = |a: [Real; 4]| -> [[Real; 4]; 3] {
                    [
                        [a[0], a[0], a[0], a[1]],
                        [a[1], a[1], a[2], a[2]],
                        [a[2], a[3], a[3], a[3]],
                    ]
                };
                let (inv, free, step) = (spread(inv4), spread(free4), spread(step4));
                let load = |s: &[Real]| -> [[Real; 4]; 3] {
                    let mut o = [[0.0; 4]; 3];
                    for j in 0..3 {
                        o[j].copy_from_slice(&s[4 * j..4 * j + 4]);
                    }
                    o
                };
                let r = 3 * i..3 * i + 12;
                let (mut x, mut v, f) = (
                    load(&xs[r.clone()]),
                    load(&vs[r.clone()]),
                    load(&fs[r.clone()]),
                );
                for j in 0..3 {
                    for l in 0..4 {
                        let moved = v[j][l] + dt_n * (f[j][l] * inv[j][l] + gc[j][l]);
                        let vn = if free[j][l] != 0.0 { moved } else { 0.0 };
                        v[j][l] = vn;
                        let xm = x[j][l] + dt * vn;
                        x[j][l] = if step[j][l] != 0.0 { xm } else { x[j][l] };
                    }
                }
                for j in 0..3 {
                    xs[3 * i + 4 * j..3 * i + 4 * j + 4].copy_from_slice(&x[j]);
                    vs[3 * i + 4 * j..3 * i + 4 * j + 4].copy_from_slice(&v[j]);
                }
            }
        }
        for i in 4 * blocks..n {
            self.node(i);
        }
    }
}

/// Layers of hexes per unit of the cohesive pass: a fixed number, so that the order in
/// which a node's cohesive forces are summed does not depend on the threads.
const UNIT_LAYERS: usize = 4;

/// A raw pointer to the cohesive states, for the layer units.
#[derive(Clone, Copy)]
struct StatePtr(*mut CohState);
// SAFETY: each element is in exactly one range of `CohesiveModel::layers`, and each range
// is run by one unit or one boundary of the cohesive pass, never by two at once.
unsafe impl Send for StatePtr {}
unsafe impl Sync for StatePtr {}

/// One cohesive pass: what every range of elements needs.
struct CohesiveRun<'a> {
    x: &'a [Vec3],
    f: ForcePtr,
    state: StatePtr,
    coh: &'a CohesiveModel,
    simd: simd::Isa,
    energy: bool,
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
struct CohesiveBatch<'a> {
    q0: usize,
    state: &'a mut [CohState],
    side_a: &'a [[u32; 4]],
    side_b: &'a [[u32; 4]],
    area: &'a [Real],
    law: &'a CohesiveLaw,
    x: &'a [Vec3],
    f: ForcePtr,
    energy: bool,
    /// Gather and scatter a full batch's nodes with [`simd::avx2`] (run under AVX2 only).
    avx2: bool,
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
        let out = cohesive::update(&xa, &xb, &area, self.law, &mut damage, self.energy);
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
            // Below every onset, off the ledger's steps and with none separated, the
            // states are as they were: nothing to write back.
            if !out.damaging && !self.energy && !out.separated.iter().any(|&d| d) {
                return 0;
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
fn lane_stored_energy<const N: usize>(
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
    cohesive::update(&a, &b, &[area], law, &mut d, true).stored_energy[0]
}

/// What the bulk kernel needs besides the hexes.
struct BulkParams<'a> {
    mat: &'a BulkMaterial,
    hg: (HourglassForm, Real),
    bv: (Real, Real),
    times: StepTimes,
    erosion: bool,
    simd: simd::Isa,
}

/// What the bulk pass reports: hexes flagged for erosion, and the largest stable
/// frequency squared (cohesive springs included) of the hexes that stay, with its hex
/// (the lowest index on a tie, so that any split of the pass gives the same answer).
#[derive(Debug, Clone, Copy)]
struct Pass {
    flagged: usize,
    omega2: Real,
    element: usize,
}

impl Default for Pass {
    fn default() -> Self {
        Pass {
            flagged: 0,
            omega2: 0.0,
            element: usize::MAX,
        }
    }
}

impl Pass {
    fn join(a: Pass, b: Pass) -> Pass {
        let stiffer = b.omega2 > a.omega2 || (b.omega2 == a.omega2 && b.element < a.element);
        let (omega2, element) = if stiffer {
            (b.omega2, b.element)
        } else {
            (a.omega2, a.element)
        };
        Pass {
            flagged: a.flagged + b.flagged,
            omega2,
            element,
        }
    }

    /// The stable step (safety factor applied) and its hex; infinite with no hex left.
    fn stable_dt(&self, safety: Real) -> (Real, usize) {
        if self.element == usize::MAX {
            return (Real::INFINITY, 0);
        }
        (safety * 2.0 / self.omega2.sqrt(), self.element)
    }
}

/// One batch of the bulk pass: skips a batch of dead hexes, else runs [`hex_batch`] with
/// the widest vectors the CPU has.
#[inline]
fn run_batch(
    p: &BulkParams,
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    out: &mut [Vec3],
) -> Pass {
    if h.iter().all(|h| !h.alive) {
        out.fill([0.0; 3]);
        return Pass::default();
    }
    simd::dispatch(
        p.simd,
        HexBatch {
            e0,
            node,
            h,
            c,
            p,
            out,
        },
    )
}

/// The arguments of one [`hex_batch`] call.
struct HexBatch<'a, F> {
    e0: usize,
    node: F,
    h: &'a mut [HexState],
    c: &'a [HexConst],
    p: &'a BulkParams<'a>,
    out: &'a mut [Vec3],
}

impl<F: Fn(usize, usize) -> (Vec3, Vec3)> simd::Kernel for HexBatch<'_, F> {
    type Output = Pass;
    #[inline(always)]
    fn run(self) -> Pass {
        hex_batch(self.e0, self.node, self.h, self.c, self.p, self.out)
    }
}

/// Hexes per call of the bulk kernel: 4 lanes of f64 fill a 256-bit AVX2 register.
pub const LANES: usize = 4;

/// The bulk kernel for up to [`LANES`] hexes: `h`, `c` and `out` (8 corners per hex)
/// hold the `h.len()` hexes of the batch, `node(l, I)` gives position and velocity of
/// node I of hex l, the batch's first hex is `e0`. Returns the hexes it flagged for
/// erosion and the stiffest of the others.
///
/// All lanes take every operation; the results of a dead, inverted or padding lane are
/// dropped when the lanes are written back. Each lane's arithmetic is the IEEE sequence
/// of a hex alone, so a result does not depend on the batch (or on the CPU's vector
/// width).
#[inline(always)]
fn hex_batch(
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    p: &BulkParams,
    out: &mut [Vec3],
) -> Pass {
    const N: usize = LANES;
    let BulkParams {
        mat,
        hg: (hg_form, qh),
        times,
        erosion,
        ..
    } = *p;
    let n = h.len();
    debug_assert!((1..=N).contains(&n) && c.len() == n && out.len() == 8 * n);
    let dt = times.half;
    // Padding lanes repeat the first hex.
    let lane = |l: usize| if l < n { l } else { 0 };
    let xc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).0);
    let vc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).1);
    // Spelled out for N = 4 (`array::from_fn` would be left out of line, see hex8::voluder).
    let hs: [&HexState; N] = [&h[0], &h[lane(1)], &h[lane(2)], &h[lane(3)]];
    let cs: [&HexConst; N] = [&c[0], &c[lane(1)], &c[lane(2)], &c[lane(3)]];
    let b = hex8::b_coords(&xc);
    let vol = hex8::volume_coords(&xc, &b);
    let lg = hex8::velocity_gradient_coords(&vc, &b, &vol);
    let mut stress = [[0.0; N]; 6];
    let mut eps_p = [0.0; N];
    for l in 0..N {
        for k in 0..6 {
            stress[k][l] = hs[l].stress[k];
        }
        eps_p[l] = hs[l].eps_p;
    }
    let dwp = crushing::update_stress_lanes(&mut stress, &mut eps_p, &lg, dt, mat);
    let len = hex8::characteristic_length_coords(&xc, &vol);
    let (full, fix) = (times.full_prev, times.full_prev - times.guess_prev);
    let mut ev = [0.0; N];
    for l in 0..N {
        ev[l] = lg[0][0][l] + lg[1][1][l] + lg[2][2][l];
    }
    let Viscosity {
        rho,
        q,
        viscous,
        omega2,
    } = viscosity(&hs, &cs, &vol, &len, &ev, p);
    // The per-hex scalars as lanes first, so that the arithmetic below is vector code.
    let mut cw = [0.0; N];
    let mut vol0 = [0.0; N];
    let mut cbrt0 = [0.0; N];
    for l in 0..N {
        cw[l] = cs[l].wave_speed;
        vol0[l] = cs[l].volume0;
        cbrt0[l] = cs[l].cbrt_volume0;
    }
    let mut a_h = [0.0; N];
    for l in 0..N {
        // a_h = Q rho c V^(2/3) / 4 = Q c m V^(-1/3) / 4, with V^(-1/3) linearised about
        // V0 (ice's volume changes by well under 1%: J2 plasticity keeps it elastic).
        let r = vol[l] / vol0[l];
        a_h[l] =
            0.25 * qh * cw[l] * (rho[l] * vol[l]) * (1.0 - (r - 1.0) / 3.0).max(0.5) / cbrt0[l];
    }
    let mut old_force = [[[0.0; N]; 3]; 4];
    let mut power0 = [0.0; N];
    let mut hg0 = [0.0; N];
    let avx2 = cfg!(target_arch = "x86_64") && p.simd.avx2();
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is only set under AVX2.
        let flat = unsafe {
            simd::avx2::gather12(hs.map(|h| h.hg_force.as_flattened().try_into().unwrap()))
        };
        for a in 0..4 {
            for k in 0..3 {
                old_force[a][k] = flat[3 * a + k];
            }
        }
    }
    for l in 0..N {
        if !avx2 {
            for a in 0..4 {
                for k in 0..3 {
                    old_force[a][k][l] = hs[l].hg_force[a][k];
                }
            }
        }
        power0[l] = hs[l].hg_power;
        hg0[l] = hs[l].hourglass;
    }
    // With crushing, no mode's hourglass force passes what the element's current flow
    // stress can carry (see hourglass::strength_cap).
    let cap = mat.crush.map(|law| {
        let mut flow = [0.0; N];
        for l in 0..N {
            // CrushLaw::flow_stress, branch-free.
            let soft = law.yield_stress
                - (law.yield_stress - law.residual_stress) * eps_p[l] / law.crushed_strain;
            flow[l] = if eps_p[l] >= law.crushed_strain {
                law.residual_stress
            } else {
                soft
            };
        }
        hourglass::strength_cap(&flow, &vol, &cbrt0)
    });
    let cap = cap.as_ref();
    let modes = match hg_form {
        HourglassForm::Viscous => {
            let rule = hourglass::Rule::Viscous { a_h: &a_h };
            hourglass::modes(&xc, &vc, &lg, &vol, &rule, cap)
        }
        HourglassForm::Stiffness => {
            // Carried with the element's spin, so a spinning chip keeps its hourglass
            // force in its own frame.
            let kappa = hourglass::stiffness(qh, mat.lambda + 2.0 * mat.shear, &b, &vol);
            let mut spin = [[0.0; N]; 3];
            for l in 0..N {
                spin[0][l] = 0.5 * (lg[0][1][l] - lg[1][0][l]);
                spin[1][l] = 0.5 * (lg[1][2][l] - lg[2][1][l]);
                spin[2][l] = 0.5 * (lg[0][2][l] - lg[2][0][l]);
            }
            let rule = hourglass::Rule::Stiffness {
                kappa: &kappa,
                spin: &spin,
                old: &old_force,
                dt,
            };
            hourglass::modes(&xc, &vc, &lg, &vol, &rule, cap)
        }
    };
    let (rates, force) = (modes.rates, modes.force);
    // The nodal forces: those of the stress less the bulk viscosity and the hourglass
    // forces' linear part (one tensor), then their base part.
    let m = &modes.tensor;
    let mut rows = [[[0.0; N]; 3]; 3];
    // Voigt index of (k, j): xx yy zz xy yz xz.
    const VOIGT: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];
    for k in 0..3 {
        for j in 0..3 {
            for l in 0..N {
                let s = stress[VOIGT[k][j]][l];
                let s = if k == j { s - q[l] } else { s };
                rows[k][j][l] = s - m[k][j][l];
            }
        }
    }
    let mut fc = hex8::tensor_forces_coords(&rows, &b);
    hourglass::subtract_base_forces(&force, &mut fc);
    // Hourglass work, booked as in `StepTimes`: the last step's force with this step's
    // rates and its guess's correction (with its own rates), and the first half of this
    // step's force.
    let dot = hourglass::rates_dot_lanes::<N>;
    let (on, power) = (dot(&old_force, &rates), dot(&force, &rates));
    let mut hourglass = [0.0; N];
    for l in 0..N {
        hourglass[l] = hg0[l] + 0.5 * (full * on[l] + fix * power0[l] + dt * power[l]);
    }
    let dt_e = stable_steps(&omega2, c);
    // The lanes whose results are stored (their hourglass forces go back below).
    let mut stored = [false; N];
    let mut pass = Pass::default();
    for l in 0..n {
        let h = &mut h[l];
        let o = &mut out[8 * l..8 * l + 8];
        if !accept(h, o, vol[l], false, &mut pass) {
            continue;
        }
        for k in 0..6 {
            h.stress[k] = stress[k][l];
        }
        h.eps_p = eps_p[l];
        h.plastic += dwp[l] * vol[l];
        h.viscous = viscous[l];
        h.bv_qv = q[l] * vol[l];
        h.bv_ev = ev[l];
        for i in 0..8 {
            o[i] = [fc[0][i][l], fc[1][i][l], fc[2][i][l]];
        }
        if !avx2 {
            for a in 0..4 {
                for k in 0..3 {
                    h.hg_force[a][k] = force[a][k][l];
                }
            }
        }
        stored[l] = true;
        h.hourglass = hourglass[l];
        h.hg_power = power[l];
        h.omega2 = omega2[l];
        judge(h, &c[l], e0 + l, erosion, mat, dt_e[l], &mut pass);
    }
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        let mut flat = [[0.0; N]; 12];
        for a in 0..4 {
            for k in 0..3 {
                flat[3 * a + k] = force[a][k];
            }
        }
        let rows: [*mut [f64; 12]; N] = std::array::from_fn(|l| {
            let l = lane(l);
            let r: &mut [f64; 12] = h[l].hg_force.as_flattened_mut().try_into().unwrap();
            r as *mut [f64; 12]
        });
        // SAFETY: the stored lanes are distinct hexes of `h` (padding lanes are never
        // stored); `avx2` is only set under AVX2.
        unsafe { simd::avx2::scatter12(&flat, rows, stored) };
    }
    pass
}

/// Bulk viscosity and stable frequency of a batch of hexes, the same for both elements.
struct Viscosity<const N: usize> {
    /// Current density.
    rho: Lanes<N>,
    /// The viscous pressure (compression only).
    q: Lanes<N>,
    /// The hex's viscous dissipation so far, this step's share booked.
    viscous: Lanes<N>,
    /// The stable frequency squared.
    omega2: Lanes<N>,
}

/// [`Viscosity`] of the hexes `hs`, `cs` with current volume, characteristic length and
/// volumetric rate.
#[inline(always)]
fn viscosity<const N: usize>(
    hs: &[&HexState; N],
    cs: &[&HexConst; N],
    vol: &Lanes<N>,
    len: &Lanes<N>,
    ev: &Lanes<N>,
    p: &BulkParams,
) -> Viscosity<N> {
    let (bv_q1, bv_q2) = p.bv;
    let (full, fix, dt) = (
        p.times.full_prev,
        p.times.full_prev - p.times.guess_prev,
        p.times.half,
    );
    // The per-hex scalars as lanes first, so that the arithmetic below is vector code.
    let mut cm = [0.0; N];
    let mut cw = [0.0; N];
    let mut visc0 = [0.0; N];
    let mut qv0 = [0.0; N];
    let mut ev0 = [0.0; N];
    for l in 0..N {
        cm[l] = cs[l].corner_mass;
        cw[l] = cs[l].wave_speed;
        visc0[l] = hs[l].viscous;
        qv0[l] = hs[l].bv_qv;
        ev0[l] = hs[l].bv_ev;
    }
    let mut v = Viscosity {
        rho: [0.0; N],
        q: [0.0; N],
        viscous: [0.0; N],
        omega2: [0.0; N],
    };
    for l in 0..N {
        // Bulk viscosity in compression: q = rho l (Q1 l e_v^2 - Q2 c e_v), with the
        // current density and wave speed (mass scaling lowers c by sqrt(rho0 / rho_scaled)).
        v.rho[l] = 8.0 * cm[l] / vol[l];
        let qc = v.rho[l] * len[l] * (bv_q1 * len[l] * ev[l] * ev[l] - bv_q2 * cw[l] * ev[l]);
        v.q[l] = if ev[l] < 0.0 { qc } else { 0.0 };
        // Dissipation consistent with the leapfrog kinetic energy (see StepTimes): the
        // last step's force with the velocity after it (known now), the correction of its
        // guessed step, and the first half of this step's force.
        v.viscous[l] = visc0[l]
            - (0.5 * qv0[l] * (full * ev[l] + fix * ev0[l]) + 0.5 * v.q[l] * vol[l] * ev[l] * dt);
        // Stable frequency of the hex, omega = 2 (Q + sqrt(Q^2 + c^2)) / l with the
        // viscosity term Q = Q2 c + Q1 l |e_v| taken whatever the sign of e_v: a step that
        // is stable for either sign does not jump by 6% each time an element turns from
        // tension to compression (which would spoil the leapfrog energy balance).
        let qv = bv_q2 * cw[l] + bv_q1 * len[l] * ev[l].abs();
        let w = 2.0 * (qv + (qv * qv + cw[l] * cw[l]).sqrt()) / len[l];
        v.omega2[l] = w * w;
    }
    v
}

/// The head of a lane's write-back: a dead hex gives zero forces; an inverted one (or one
/// whose volume is not positive) is flagged with zero forces. Returns whether the lane's
/// results are to be stored; records the volume of a live hex.
#[inline(always)]
fn accept(h: &mut HexState, o: &mut [Vec3], vol: Real, inverted: bool, pass: &mut Pass) -> bool {
    if !h.alive {
        o.fill([0.0; 3]);
        return false;
    }
    h.volume = vol;
    if inverted || !(vol > 0.0) {
        h.flag = if vol.is_finite() {
            FLAG_INVERTED
        } else {
            FLAG_NONFINITE
        };
        o.fill([0.0; 3]);
        pass.flagged += 1;
        return false;
    }
    true
}

/// The elastic energy a live hex stores: at its one point, or summed over its Gauss points.
fn hex_elastic_energy(mat: &BulkMaterial, h: &HexState, gauss: Option<&[GaussPoint; 8]>) -> Real {
    if !h.alive {
        return 0.0;
    }
    match gauss {
        Some(gp) => gp
            .iter()
            .map(|g| mat.elastic_energy_density(&g.stress) * g.volume)
            .sum(),
        None => mat.elastic_energy_density(&h.stress) * h.volume,
    }
}

/// The stable steps $2/\omega$ of a batch's hexes with their cohesive springs, from their
/// new `omega2` (a vector square root and division for the lanes, where [`judge`] would
/// take one of each per hex).
#[inline(always)]
fn stable_steps<const N: usize>(omega2: &Lanes<N>, c: &[HexConst]) -> Lanes<N> {
    let n = c.len();
    let mut w2 = [0.0; N];
    for l in 0..N {
        w2[l] = omega2[l] + c[if l < n { l } else { 0 }].omega2_cohesive;
    }
    let mut dt = [0.0; N];
    for l in 0..N {
        dt[l] = 2.0 / w2[l].sqrt();
    }
    dt
}

/// After its update: flag hex `e` for erosion (non-finite stress, failure strain, collapsed
/// step `dt_e`, see [`stable_steps`]), or count it in the pass's stiffest hex.
#[inline(always)]
fn judge(
    h: &mut HexState,
    c: &HexConst,
    e: usize,
    erosion: bool,
    mat: &BulkMaterial,
    dt_e: Real,
    pass: &mut Pass,
) {
    if !h.stress.iter().all(|v| v.is_finite()) {
        h.flag = FLAG_NONFINITE;
        pass.flagged += 1;
        return;
    }
    if erosion {
        if let Some(law) = &mat.crush
            && h.eps_p >= law.failure_strain
        {
            h.flag = FLAG_FAILED;
            pass.flagged += 1;
            return;
        }
        if dt_e < DT_COLLAPSE * c.dt0 {
            h.flag = FLAG_DT;
            pass.flagged += 1;
            return;
        }
    }
    let w2 = h.omega2 + c.omega2_cohesive;
    if w2 > pass.omega2 || pass.element == usize::MAX {
        pass.omega2 = w2;
        pass.element = e;
    }
}

/// [`full_batch`] through [`simd::dispatch`], unless the whole batch is dead.
fn run_full(
    p: &BulkParams,
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    g: &mut [[GaussPoint; 8]],
    out: &mut [Vec3],
) -> Pass {
    if h.iter().all(|h| !h.alive) {
        out.fill([0.0; 3]);
        return Pass::default();
    }
    let k = FullBatch {
        e0,
        node,
        h,
        c,
        g,
        p,
        out,
    };
    simd::dispatch(p.simd, k)
}

/// The arguments of one [`full_batch`] call.
struct FullBatch<'a, F> {
    e0: usize,
    node: F,
    h: &'a mut [HexState],
    c: &'a [HexConst],
    g: &'a mut [[GaussPoint; 8]],
    p: &'a BulkParams<'a>,
    out: &'a mut [Vec3],
}

impl<F: Fn(usize, usize) -> (Vec3, Vec3)> simd::Kernel for FullBatch<'_, F> {
    type Output = Pass;
    #[inline(always)]
    fn run(self) -> Pass {
        full_batch(self.e0, self.node, self.h, self.c, self.g, self.p, self.out)
    }
}

/// The fully integrated hex (see [`full`]) for up to [`LANES`] hexes at once, laid out as
/// [`hex_batch`]'s arguments, with their Gauss points `gp`: each point's stress update,
/// the nodal forces in `out`, and bulk viscosity and the stable frequency as the one-point
/// hex. Each lane's arithmetic is the IEEE sequence of its hex alone.
///
/// The kinematics work in the trilinear field's modes ([`full::modes`]): the Jacobian and
/// the velocity's parametric gradient at a point take 4 terms per entry where the shape
/// function gradients take 8, and the forces are summed per mode over the points and
/// turned into nodal forces once ([`full::nodal`]).
#[inline(always)]
fn full_batch(
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    gp: &mut [[GaussPoint; 8]],
    p: &BulkParams,
    out: &mut [Vec3],
) -> Pass {
    const N: usize = LANES;
    let BulkParams {
        mat,
        times,
        erosion,
        ..
    } = *p;
    let n = h.len();
    debug_assert!((1..=N).contains(&n) && c.len() == n && gp.len() == n && out.len() == 8 * n);
    let dt = times.half;
    // Padding lanes repeat the first hex.
    let lane = |l: usize| if l < n { l } else { 0 };
    let xc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).0);
    let vc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).1);
    let xm = [
        full::modes(&xc[0]),
        full::modes(&xc[1]),
        full::modes(&xc[2]),
    ];
    let vm = [
        full::modes(&vc[0]),
        full::modes(&vc[1]),
        full::modes(&vc[2]),
    ];
    // Each point's cofactors and velocity gradient are written whole below: left
    // uninitialised until then (zeroing them first cost two 2.3 kB memsets per batch).
    type Tensor = [[Lanes<LANES>; 3]; 3];
    let mut cof = [std::mem::MaybeUninit::<Tensor>::uninit(); 8];
    let mut lg = [std::mem::MaybeUninit::<Tensor>::uninit(); 8];
    let mut det = [[0.0; N]; 8];
    let mut vol = [0.0; N];
    let mut trace = [0.0; N];
    let mut inverted = [false; N];
    for g in 0..8 {
        let pt = full::point(g);
        let (cg, dg) = full::cofactors(&full::jacobian(&xm, pt));
        det[g] = dg;
        let t = full::rate_times_volume(&full::jacobian(&vm, pt), &cg);
        cof[g].write(cg);
        let mut lgg = [[[0.0; N]; 3]; 3];
        for l in 0..N {
            let d = det[g][l];
            vol[l] += d;
            trace[l] += t[0][0][l] + t[1][1][l] + t[2][2][l];
            inverted[l] |= !(d > 0.0);
            let inv = 1.0 / d;
            for r in 0..3 {
                for k in 0..3 {
                    lgg[r][k][l] = t[r][k][l] * inv;
                }
            }
        }
        lg[g].write(lgg);
    }
    // SAFETY: every element was written in the loop above; MaybeUninit<T> has T's layout
    // (read in place: no copy).
    let (cof, lg) = unsafe {
        (
            &*(cof.as_ptr() as *const [Tensor; 8]),
            &*(lg.as_ptr() as *const [Tensor; 8]),
        )
    };
    // The element's mean volumetric rate, and each point's deviatoric one.
    let mut ev = [0.0; N];
    for l in 0..N {
        ev[l] = trace[l] / vol[l];
    }
    let mut stress = [[[0.0; N]; 6]; 8];
    let mut eps_p = [[0.0; N]; 8];
    for l in 0..N {
        let g = &gp[lane(l)];
        for q in 0..8 {
            for k in 0..6 {
                stress[q][k][l] = g[q].stress[k];
            }
            eps_p[q][l] = g[q].eps_p;
        }
    }
    let mut dwp = [[0.0; N]; 8];
    for g in 0..8 {
        let mut lb = lg[g];
        for l in 0..N {
            let shift = (ev[l] - (lb[0][0][l] + lb[1][1][l] + lb[2][2][l])) / 3.0;
            for r in 0..3 {
                lb[r][r][l] += shift;
            }
        }
        dwp[g] = crushing::update_stress_lanes(&mut stress[g], &mut eps_p[g], &lb, dt, mat);
    }
    // Volume averages: the hex's stress and plastic strain, the plastic work.
    let mut mean = [[0.0; N]; 6];
    let mut eps = [0.0; N];
    let mut plastic = [0.0; N];
    for g in 0..8 {
        for l in 0..N {
            let d = det[g][l];
            for k in 0..6 {
                mean[k][l] += d * stress[g][k][l];
            }
            eps[l] += d * eps_p[g][l];
            plastic[l] += d * dwp[g][l];
        }
    }
    for l in 0..N {
        for k in 0..6 {
            mean[k][l] /= vol[l];
        }
        eps[l] /= vol[l];
    }
    // Bulk viscosity and the stable frequency as in `hex_batch`.
    let len = hex8::characteristic_length_coords(&xc, &vol);
    let Viscosity {
        q, viscous, omega2, ..
    } = {
        // Spelled out for N = 4, as in `hex_batch`.
        let hs: [&HexState; N] = [&h[0], &h[lane(1)], &h[lane(2)], &h[lane(3)]];
        let cs: [&HexConst; N] = [&c[0], &c[lane(1)], &c[lane(2)], &c[lane(3)]];
        viscosity(&hs, &cs, &vol, &len, &ev, p)
    };
    // Forces: each point's deviatoric stress, and the element's mean pressure and bulk
    // viscosity on the mean volumetric rate.
    let mut fm = [[[0.0; N]; 8]; 3];
    for g in 0..8 {
        let mut s = stress[g];
        for l in 0..N {
            let shift = (mean[0][l] + mean[1][l] + mean[2][l]) / 3.0
                - q[l]
                - (s[0][l] + s[1][l] + s[2][l]) / 3.0;
            for k in 0..3 {
                s[k][l] += shift;
            }
        }
        full::add_force_modes(&mut fm, &s, &cof[g], full::point(g));
    }
    let mut fc = [[[0.0; N]; 8]; 3];
    for r in 0..3 {
        for k in 0..8 {
            for l in 0..N {
                fm[r][k][l] *= -0.125;
            }
        }
        fc[r] = full::nodal(&fm[r]);
    }
    let dt_e = stable_steps(&omega2, c);
    let mut pass = Pass::default();
    for l in 0..n {
        let h = &mut h[l];
        let o = &mut out[8 * l..8 * l + 8];
        if !accept(h, o, vol[l], inverted[l], &mut pass) {
            continue;
        }
        for (g, st) in gp[l].iter_mut().enumerate() {
            for k in 0..6 {
                st.stress[k] = stress[g][k][l];
            }
            st.eps_p = eps_p[g][l];
            st.volume = det[g][l];
        }
        for k in 0..6 {
            h.stress[k] = mean[k][l];
        }
        h.eps_p = eps[l];
        h.plastic += plastic[l];
        h.viscous = viscous[l];
        h.bv_qv = q[l] * vol[l];
        h.bv_ev = ev[l];
        for i in 0..8 {
            o[i] = [fc[0][i][l], fc[1][i][l], fc[2][i][l]];
        }
        h.omega2 = omega2[l];
        judge(h, &c[l], e0 + l, erosion, mat, dt_e[l], &mut pass);
    }
    pass
}

/// Deterministic sum: fixed chunks summed in parallel, then in chunk order.
pub fn det_sum(values: &[Real], chunk_sums: &mut Vec<Real>) -> Real {
    let n = values.len().div_ceil(CHUNK);
    if chunk_sums.len() < n {
        chunk_sums.resize(n, 0.0); // only when the model grew; not in the time loop
    }
    chunk_sums[..n]
        .par_iter_mut()
        .zip(values.par_chunks(CHUNK))
        .for_each(|(s, c)| *s = c.iter().sum());
    chunk_sums[..n].iter().sum()
}
