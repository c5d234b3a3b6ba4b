//! The model's state in named parts, each with the invariants it keeps. The kernels take
//! their slices; the checkpoint writes and reads each part as one named section
//! (`solve::checkpoint`), from the part's own list of fields.

use super::*;

/// The nodes: positions, velocities, forces and masses, one entry per node.
///
/// Invariant: every array has `total` entries, fixed at the build (the kernels index them
/// without bounds checks); `x0` never changes after the build.
#[derive(Debug, Clone)]
pub struct Nodes {
    pub(crate) x0: Vec<Vec3>,
    pub(crate) x: Vec<Vec3>,
    pub(crate) v: Vec<Vec3>,
    /// Nodal forces of the step; the cohesive pass writes them through a raw pointer, so
    /// their length is private (read them with [`Model::forces`]).
    pub(crate) f: Vec<Vec3>,
    pub(crate) mass: Vec<Real>,
    pub(crate) bc: Vec<NodeBc>,
    /// (node, velocity, component mask).
    pub(crate) prescribed: Vec<(u32, Vec3, [bool; 3])>,
    /// The node count when built (x and v keep it; checked per pass).
    pub(crate) total: usize,
}

impl Nodes {
    /// The mesh's nodes at rest, free, with no mass yet.
    pub(crate) fn at_rest(x: &[Vec3]) -> Self {
        let n = x.len();
        Nodes {
            x0: x.to_vec(),
            x: x.to_vec(),
            v: vec![[0.0; 3]; n],
            f: vec![[0.0; 3]; n],
            mass: vec![0.0; n],
            bc: vec![NodeBc::Free; n],
            prescribed: Vec::new(),
            total: n,
        }
    }
}

/// The hexes: connectivity, per-hex state and constants, and with shared nodes the
/// corner-force buffers that sum them in a fixed order.
///
/// Invariant: `conn`, `state`, `consts` (and `gauss` with the fully integrated element,
/// `corner_f` with shared nodes) have one entry per hex; `conn` names nodes in range,
/// and with `disjoint` hex e's nodes are 8e..8e+8 (checked at the build: the kernels
/// read them without bounds checks).
#[derive(Debug, Clone)]
pub struct Hexes {
    /// Hex connectivity: read without bounds checks by the bulk kernels, so only
    /// [`Model::conn`] outside the crate.
    pub(crate) conn: Vec<[u32; 8]>,
    /// Every node belongs to exactly one hex (the fractured mesh).
    pub(crate) disjoint: bool,
    pub(crate) state: Vec<HexState>,
    pub(crate) consts: Vec<HexConst>,
    /// With the fully integrated element, each hex's Gauss points (empty otherwise).
    pub(crate) gauss: Vec<[GaussPoint; 8]>,
    /// Shared mesh: per-corner forces and the node -> corner table (CSR).
    pub(crate) corner_f: Vec<[Vec3; 8]>,
    pub(crate) node_corner_start: Vec<u32>,
    pub(crate) node_corners: Vec<u32>,
}

impl Hexes {
    /// The mesh's hexes at rest: volumes, masses and stable frequencies from their shape,
    /// and with shared nodes the node -> corner table that sums their forces.
    pub(crate) fn build(mesh: &IceMesh, material: &BulkMaterial, options: &SolverOptions) -> Self {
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
        let c = material.wave_speed;
        let (state, consts) = (mesh.hexes.iter())
            .map(|h| {
                let xe = h.map(|n| mesh.nodes[n as usize]);
                let b = hex8::b_vectors(&xe);
                let vol = hex8::volume_from_b(&xe, &b);
                let l = hex8::characteristic_length(&xe, vol);
                let state = HexState {
                    volume: vol,
                    alive: true,
                    omega2: timestep::hex_omega_at_rest(c, l, options.bulk_viscosity.1).powi(2),
                    ..Default::default()
                };
                let consts = HexConst {
                    corner_mass: material.density * vol / 8.0,
                    density: material.density,
                    omega2_cohesive: 0.0,
                    detached: 1.0,
                    thin: 1.0,
                    dt0: 0.0,
                    volume0: vol,
                    cbrt_volume0: vol.cbrt(),
                    wave_speed: c,
                };
                (state, consts)
            })
            .unzip();
        let (node_corner_start, node_corners) = if disjoint {
            (Vec::new(), Vec::new())
        } else {
            corner_table(&mesh.hexes, nn)
        };
        Hexes {
            conn: mesh.hexes.clone(),
            disjoint,
            state,
            consts,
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
        }
    }
}

/// The node -> corner table of a mesh with shared nodes (CSR): node n's corners
/// `8e + c` are `corners[start[n]..start[n + 1]]`, in hex order.
fn corner_table(conn: &[[u32; 8]], nn: usize) -> (Vec<u32>, Vec<u32>) {
    let mut count = vec![0u32; nn + 1];
    for h in conn {
        for &n in h {
            count[n as usize + 1] += 1;
        }
    }
    for i in 0..nn {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut corners = vec![0u32; 8 * conn.len()];
    for (e, h) in conn.iter().enumerate() {
        for (c, &n) in h.iter().enumerate() {
            corners[fill[n as usize] as usize] = (8 * e + c) as u32;
            fill[n as usize] += 1;
        }
    }
    (count, corners)
}

/// The clock: time, step count and the steps of the central-difference scheme.
///
/// Invariant: `time` is the sum of the steps taken; `dt_prev` is the last one taken
/// (0 before the first), `dt` the one about to be taken (> 0 and finite).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Clock {
    pub(crate) time: Real,
    pub(crate) step: u64,
    /// Delta t_{n-1/2}: the step that led to the current positions.
    pub(crate) dt_prev: Real,
    /// Delta t_{n-3/2}.
    pub(crate) dt_prev2: Real,
    /// Delta t_{n+1/2}: the step about to be taken (estimated at construction, then set
    /// by each update).
    pub(crate) dt: Real,
    /// Hex that set the last time step.
    pub(crate) dt_element: usize,
}

/// The ledger's books kept outside the elements (J): what entered, what left with eroded
/// hexes, what contact and friction did. With the elements' own energies they close the
/// balance (`model::ledger`).
///
/// Invariant: the cumulative terms only grow in magnitude by what a step books;
/// `contact_energy` is the penalty energy stored now.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Books {
    pub(crate) initial_energy: Real,
    pub(crate) external_work: Real,
    pub(crate) eroded_energy: Real,
    pub(crate) gravity_work_eroded: Real,
    /// Cumulative friction dissipation and propeller work; penalty energy stored now.
    pub(crate) friction_energy: Real,
    pub(crate) propeller_work: Real,
    pub(crate) contact_energy: Real,
    /// Cumulative energy the contacts' penalties (the propeller's and the ice-ice pairs')
    /// supplied as their stiffness followed the step (`solve::contact`, "The stiffness
    /// follows the step"; `solve::ice_contact`).
    pub(crate) contact_stiffening: Real,
}

/// Mass scaling (`model::mass_scaling`): its target step, the ice's mass at the build,
/// the mass added that is still in live hexes, the largest one hex took, the live hexes
/// that carry some, and the kinetic energy the added mass was given.
///
/// Invariant: without a target nothing is added and `added_node` is empty; with one,
/// `added_node` has one entry per node and sums to `added_mass`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MassScaling {
    pub(crate) target: Option<Real>,
    pub(crate) ice_mass: Real,
    pub(crate) added_mass: Real,
    pub(crate) max_added_mass: Real,
    pub(crate) scaled_hexes: u64,
    pub(crate) energy: Real,
    /// Per node, the mass that mass scaling added and that is still there (empty without
    /// scaling; see `model::thin`'s patches).
    pub(crate) added_node: Vec<Real>,
}

/// The contacts: the rigid propeller and its penalty contact with the ice (with
/// `propeller_contact`), the face points, and ice-ice contact (with `ice_ice_contact`).
///
/// Invariant: `propeller` and `propeller_state` are both set or both unset;
/// `face_neighbours` is set only for ice-ice contact on a mesh with shared nodes.
#[derive(Debug, Clone, Default)]
pub struct Contacts {
    pub(crate) propeller: Option<crate::solve::contact::Propeller>,
    pub(crate) propeller_state: Option<crate::solve::contact::ContactState>,
    /// Coulomb coefficient propeller-ice when `friction` is named.
    pub(crate) friction_mu: Option<Real>,
    /// Contact points on the free ice faces (scene `contact.ice_face_points`).
    pub(crate) face_points: Option<face_points::FacePoints>,
    /// Ice-ice contact, and without fracture the face neighbours it needs to tell free
    /// faces.
    pub(crate) ice: Option<crate::solve::ice_contact::IceContact>,
    pub(crate) face_neighbours: Option<Vec<[u32; 6]>>,
}
