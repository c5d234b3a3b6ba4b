//! The rigid propeller and its penalty contact with the ice ("eroding nodes to surface",
//! SPEC §2, §6), with Coulomb friction and the 6-DOF loads per blade.
//!
//! # Motion
//! The propeller frame is the global frame at t = 0. At time t the propeller has turned by
//! $\theta(t) = \omega t$ about +x ($\omega = -2\pi n$ for a right-handed propeller, clockwise
//! seen from behind) and its centre has moved to $\mathbf c(t) = (-V t, 0, 0)$:
//! $\mathbf x = \mathbf R_x(\theta)\,\mathbf x_{prop} + \mathbf c$. Ice nodes are taken into the
//! propeller frame (one rotation per node) and queried against the fixed triangles, whose
//! bounding-volume hierarchy (parry's `Bvh`) is built once.
//!
//! # Candidates
//! Every ice node near a blade takes part: each [`REBUILD_STEPS`] steps the list is rebuilt
//! from the nodes within a pad of the propeller's surface, inside or outside it: the search
//! margin plus the largest relative travel until the next rebuild (only the nodes in the
//! blades' bounding boxes, inflated by the same pad, are tested). The distance of a node to the
//! surface changes by at most its travel against it, so a node left out cannot come
//! within the search margin before the next rebuild: every query it is spared would have
//! found nothing, and the contact is the same, bit for bit, as over every node in the
//! boxes. Interior nodes count too: a blade edge (1 mm)
//! thinner than the ice elements can slice into a face between surface nodes, and the
//! nodes it then reaches must push back at once, not when erosion or separation exposes
//! them (which would find them deep inside the blade).
//!
//! # Penalty
//! An ice node found inside the propeller (parry's point projection with
//! pseudo-normals, searched within `SEARCH_MARGIN` of the surface) at depth $g$ along the
//! outward normal $\mathbf n$ is pushed out by $\mathbf f_n = k\,g\,\mathbf n$ with the
//! soft-constraint stiffness $k = s\,m/\Delta t^2$ (nodal mass m, s = `PENALTY_SCALE` = 0.1),
//! stable whatever the steel/ice stiffness ratio ($\omega\Delta t = \sqrt s$).
//!
//! # The stiffness follows the step
//! $k$ is the current step's (and the node's mass's, under mass scaling), so it changes
//! under a penetration: when a collapsing hex cuts the step from 2.34 to 1.76 us, by
//! 1.76 at once. Central differences then let the forces do
//! $\tfrac12(k_1 - k_0)\,g_0 g_1$ less work than the spring's energy $\tfrac12 k g^2$
//! gains from $g_0$ to $g_1$ (the trapezoid's work $\tfrac12(k_0g_0 + k_1g_1)(g_1 - g_0)$
//! against it), and the stick spring's $\tfrac12|\mathbf f_t|^2/k$ changes by
//! $\tfrac12|\mathbf f_t|^2(1/k_1 - 1/k_0)$ at the force it holds: energy the numerics supply, as
//! mass scaling's added mass does. Each hit books the two ([`ContactHit::stiffening`]),
//! and the ledger takes their sum as supplied (`contact_stiffening_J`), as it takes mass
//! scaling's. Each candidate keeps its $k$ and $g$ of the step before for it.
//!
//! # Friction
//! Coulomb with an elastic-slip (stick) spring: the tangential force is updated from the
//! relative tangential velocity, $\mathbf f_t \leftarrow P_t(\mathbf f_t) - k\,\mathbf v_t\Delta t$,
//! and returned to the cone $|\mathbf f_t| \le \mu|\mathbf f_n|$ (slip). Friction dissipation is
//! the cone's force times the slip of the return, $\mu|\mathbf f_n|\,(|\mathbf f_t^{trial}| -
//! \mu|\mathbf f_n|)/k$, never negative; the stick spring's energy $\tfrac12|\mathbf f_t|^2/k$ is
//! stored, with the normal penalty's. (Booking the friction force's work against the
//! relative velocity as dissipation, clipped at zero, booked the stick spring's energy as
//! dissipated when it was loaded and dropped it when it was given back.)
//!
//! # No node passes through a blade undetected
//! The relative motion of an ice node against the blade surface in one step is at most
//! $(\omega R + V)\Delta t$: 7 rps x pi x 0.3 m + 0.8 m/s = 7.4 m/s, times a step under 1 us, is
//! under 8 um, against blade edges of 1 mm and the 3 mm search margin: a node is caught
//! within its first step inside ([`max_travel_per_step`] states the bound).

use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use rayon::prelude::*;

use crate::math::{Real, Vec3, add, cross, dot, sub};
use crate::mesh::surface::TriSurface;
use crate::scene::Hand;

/// Soft-constraint penalty scale s in k = s m / dt^2.
pub const PENALTY_SCALE: Real = 0.1;
/// How far outside the surface the projection searches (m).
pub const SEARCH_MARGIN: Real = 3e-3;

/// Why a propeller surface cannot be used for contact.
#[derive(Debug, thiserror::Error)]
#[error("the propeller surface cannot be used for contact: {0}")]
pub struct ContactSetupError(#[from] parry3d_f64::shape::TriMeshBuilderError);

/// The rigid, kinematically driven propeller.
#[derive(Clone)]
pub struct Propeller {
    pub mesh: TriMesh,
    /// Blade id per triangle (hub = blades).
    pub part: Vec<u32>,
    /// Which side of its blade each triangle is on ([`Side`]), by its outward normal in
    /// the propeller frame.
    pub side: Vec<u8>,
    pub blades: u32,
    /// Angular speed about +x (rad/s), signed.
    pub omega: Real,
    /// Advance speed along -x (m/s).
    pub advance: Real,
    pub radius: Real,
    /// Axial extent of the surface in its frame.
    pub x_range: [Real; 2],
    /// Bounding box of each blade (and the hub) in the propeller frame.
    pub part_boxes: Vec<[Vec3; 2]>,
    /// Rotation from the generator's frame to the pose at t = 0 (for the blade frames).
    pub phase: Real,
    /// Each blade's spindle point at the pose at t = 0 (SPEC section 6), where the
    /// propeller names one (the generator's); the spindle axis is the radial line through
    /// it, outward.
    pub spindle: Option<Vec<Vec3>>,
}

impl std::fmt::Debug for Propeller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Propeller")
            .field("triangles", &self.part.len())
            .field("omega", &self.omega)
            .field("advance", &self.advance)
            .finish()
    }
}

impl Propeller {
    /// The scene's propeller, `mesh` its meshed surface, turning and advancing as the
    /// scene's motion says.
    pub fn of_scene(
        scene: &crate::scene::Scene,
        mesh: &crate::mesh::Propeller,
    ) -> Result<Self, ContactSetupError> {
        let mut prop = Self::new(
            &mesh.surface,
            mesh.phase,
            scene.propeller.blades,
            scene.propeller.hand,
            scene.motion.rotation_rps,
            scene.motion.advance_mps,
        )?;
        prop.spindle = mesh.spindle.clone();
        Ok(prop)
    }

    /// A rigid, kinematically driven surface: `surface` at its pose at t = 0 (global
    /// frame), `phase` the rotation from the frame its blade ids refer to (0 for a plain
    /// obstacle), turning at `rotation_rps` in the sense of `hand` and advancing along -x
    /// at `advance_mps`.
    pub fn new(
        surface: &TriSurface,
        phase: Real,
        blades: u32,
        hand: Hand,
        rotation_rps: Real,
        advance_mps: Real,
    ) -> Result<Self, ContactSetupError> {
        let verts: Vec<Vector> = surface
            .vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        let mesh = TriMesh::with_flags(verts, surface.triangles.clone(), TriMeshFlags::ORIENTED)?;
        let parts = surface.part_count().max(1) as usize;
        let mut part_boxes = vec![[[Real::MAX; 3], [Real::MIN; 3]]; parts];
        for (t, tri) in surface.triangles.iter().enumerate() {
            let b = &mut part_boxes[surface.part[t] as usize];
            for &v in tri {
                let p = surface.vertices[v as usize];
                for k in 0..3 {
                    b[0][k] = b[0][k].min(p[k]);
                    b[1][k] = b[1][k].max(p[k]);
                }
            }
        }
        let x_range = surface
            .vertices
            .iter()
            .fold([Real::MAX, Real::MIN], |r, v| {
                [r[0].min(v[0]), r[1].max(v[0])]
            });
        Ok(Propeller {
            mesh,
            part: surface.part.clone(),
            side: surface
                .triangles
                .iter()
                .map(|t| {
                    let v = |i: usize| surface.vertices[t[i] as usize];
                    Side::of_normal(cross(sub(v(1), v(0)), sub(v(2), v(0)))) as u8
                })
                .collect(),
            blades,
            omega: angular_velocity(hand, rotation_rps),
            advance: advance_mps,
            radius: surface.max_radius(),
            x_range,
            part_boxes,
            phase,
            spindle: None,
        })
    }

    /// Rotation angle and centre at time t.
    pub fn pose(&self, t: Real) -> (Real, Vec3) {
        (self.omega * t, [-self.advance * t, 0.0, 0.0])
    }

    /// The point each part's moment of [`SPINDLE_M`] is taken about, at time t: a blade's
    /// spindle point, and the centre for the hub, or for every part of a propeller that
    /// names no spindle points.
    pub fn moment_point(&self, part: u32, t: Real) -> Vec3 {
        let (theta, c) = self.pose(t);
        match self.spindle.as_ref().and_then(|s| s.get(part as usize)) {
            Some(&p) => add(rot_x(theta, p), c),
            None => c,
        }
    }

    /// Blade k's spindle axis at time t: the outward radial unit vector through its
    /// spindle point. None where the propeller names no spindle points.
    pub fn spindle_axis(&self, blade: u32, t: Real) -> Option<Vec3> {
        let p = *self.spindle.as_ref()?.get(blade as usize)?;
        let r = p[1].hypot(p[2]);
        Some(rot_x(self.omega * t, [0.0, p[1] / r, p[2] / r]))
    }

    /// Velocity of the propeller's material point at global position x, time t.
    pub fn velocity_at(&self, x: Vec3, t: Real) -> Vec3 {
        let (_, c) = self.pose(t);
        let r = sub(x, c);
        let w = cross([self.omega, 0.0, 0.0], r);
        [w[0] - self.advance, w[1], w[2]]
    }
}

/// The angular velocity about +x (rad/s) of a propeller of `hand` turning at
/// `rotation_rps`: negative for a right-handed one (the blade angle atan2(y, z) grows).
pub fn angular_velocity(hand: Hand, rotation_rps: Real) -> Real {
    -hand.sense() * 2.0 * std::f64::consts::PI * rotation_rps
}

/// The side of a blade a propeller triangle is on, by its outward normal n in the
/// propeller frame (x along the shaft, aft): the **back** (suction side, facing the ice
/// ahead) where n_x < -|n|/2, the **face** (pressure side, facing aft) where n_x > |n|/2,
/// else an **edge** (the leading and trailing edges, the tip, the hub's rim): a normal
/// within 60 degrees of the shaft is a side's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Back = 0,
    Face = 1,
    Edge = 2,
}

impl Side {
    pub const ALL: [Side; 3] = [Side::Back, Side::Face, Side::Edge];

    pub fn of_normal(n: Vec3) -> Side {
        let half = 0.5 * dot(n, n).sqrt();
        if n[0] < -half {
            Side::Back
        } else if n[0] > half {
            Side::Face
        } else {
            Side::Edge
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Back => "back",
            Side::Face => "face",
            Side::Edge => "edge",
        }
    }
}

/// Bound on the relative travel of an ice node against the blade surface in one step.
pub fn max_travel_per_step(prop: &Propeller, dt: Real, ice_speed: Real) -> Real {
    (prop.omega.abs() * prop.radius + prop.advance + ice_speed) * dt
}

#[inline]
fn rot_x(theta: Real, v: Vec3) -> Vec3 {
    let (s, c) = theta.sin_cos();
    [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
}

/// The fields of a part's load: Fx, Fy, Fz (N) and Mx, My, Mz (N m) about the propeller
/// centre, then the friction part of the force, Fx, Fy, Fz (N) (the rest of the force is
/// the normal penalty's, the ice's crushing pressure on the blade), then the number of ice
/// nodes in contact with the part ([`CONTACT_NODES`]), then the moment about the part's
/// own point, Mx, My, Mz (N m) ([`SPINDLE_M`]), then the nodes in contact on each
/// [`Side`] ([`SIDE_NODES`]) and the force on each ([`SIDE_F`]).
pub const LOAD_FIELDS: usize = 25;
/// The field of a part's load that counts its ice nodes in contact.
pub const CONTACT_NODES: usize = 9;
/// The first of the three fields of a part's moment about its own point,
/// [`Propeller::moment_point`]: a blade's spindle point.
pub const SPINDLE_M: usize = 10;
/// The first of the three fields that count the part's ice nodes in contact on each
/// [`Side`] (back, face, edge), then [`SIDE_F`].
pub const SIDE_NODES: usize = 13;
/// The first of the nine fields of the force on each [`Side`] (x, y, z per side).
pub const SIDE_F: usize = 16;

/// One contact found this step, for the loads (all in the global frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactHit {
    /// Force on the ice node (normal + friction).
    pub force: Vec3,
    /// Its friction part (tangent to the surface).
    pub friction_force: Vec3,
    /// Where it acts (the projection on the propeller surface).
    pub point: Vec3,
    pub blade: u32,
    /// The [`Side`] of the blade the node meets.
    pub side: u8,
    pub active: bool,
    /// Penetration depth (m).
    pub depth: Real,
    /// Stored penalty energy, friction dissipation and propeller work of this step.
    pub stored: Real,
    pub friction: Real,
    pub work: Real,
    /// The energy the penalty's stiffening since the step before supplied (see "The
    /// stiffness follows the step" in the module's text): 0 where the node was not in
    /// contact then.
    pub stiffening: Real,
}

/// Contact candidates and their state, kept between steps.
#[derive(Debug, Clone, Default)]
pub struct ContactState {
    /// Ice nodes near a blade (sorted), rebuilt every [`REBUILD_STEPS`] steps.
    pub nodes: Vec<u32>,
    /// Tangential (stick) force per entry of `nodes`.
    pub tangential: Vec<Vec3>,
    /// The penalty stiffness and depth of each entry's hit at the step before, `[k, g]`
    /// (zero where it was not in contact): for the energy its stiffening supplies.
    pub penalty: Vec<[Real; 2]>,
    /// This step's result per entry of `nodes`.
    pub hits: Vec<ContactHit>,
    /// Step at which the candidate list is rebuilt next.
    pub next_rebuild: u64,
    /// The ice's impulse on each part (the blades, then the hub) since the loads were last
    /// taken ([`ContactState::take_mean_loads`]): each step's 6-DOF load, as
    /// [`blade_loads`], times the step.
    pub load_sum: Vec<[Real; LOAD_FIELDS]>,
    /// The time that `load_sum` covers.
    pub load_time: Real,
    /// Scratch of the rebuild (kept so that rebuilding does not allocate).
    near: Vec<bool>,
    spare_nodes: Vec<u32>,
    spare_tangential: Vec<Vec3>,
    spare_penalty: Vec<[Real; 2]>,
}

/// Steps between rebuilds of the candidate list.
pub const REBUILD_STEPS: u64 = 50;
/// Fastest ice node assumed between rebuilds (m/s), for the inflation of the blade boxes.
const ICE_SPEED_BOUND: Real = 50.0;

/// Rebuild the candidate list: every ice node with mass whose position in the propeller
/// frame lies in a blade's bounding box inflated by the search margin plus the largest
/// relative travel until the next rebuild, unless `held` (empty, or one flag per node)
/// says that sleeping ice holds it. Tangential state is carried over by node.
#[allow(clippy::too_many_arguments)]
pub fn rebuild_candidates(
    prop: &Propeller,
    state: &mut ContactState,
    x: &[Vec3],
    mass: &[Real],
    held: &[bool],
    t: Real,
    dt: Real,
    step: u64,
) {
    let (theta, c) = prop.pose(t);
    let travel = (prop.omega.abs() * prop.radius + prop.advance + ICE_SPEED_BOUND)
        * dt
        * REBUILD_STEPS as Real;
    let pad = SEARCH_MARGIN + travel;
    let boxes = &prop.part_boxes;
    // Reused buffers: after the first rebuild nothing here allocates unless the list grows.
    state.near.resize(x.len(), false);
    state.near.par_iter_mut().enumerate().for_each(|(n, near)| {
        *near = mass[n] > 0.0 && held.get(n) != Some(&true) && {
            let l = rot_x(-theta, sub(x[n], c));
            boxes
                .iter()
                .any(|b| (0..3).all(|k| l[k] >= b[0][k] - pad && l[k] <= b[1][k] + pad))
                // Within the pad of the surface itself, inside or out: a node farther
                // cannot come within the search margin before the next rebuild, so its
                // every query until then would find nothing (see the module's notes).
                && prop
                    .mesh
                    .project_local_point_and_get_location_with_max_dist(
                        Vector::new(l[0], l[1], l[2]),
                        false,
                        pad,
                    )
                    .is_some()
        };
    });
    let ContactState {
        nodes,
        tangential,
        hits,
        next_rebuild,
        near,
        spare_nodes,
        spare_tangential,
        penalty,
        spare_penalty,
        ..
    } = state;
    spare_nodes.clear();
    spare_tangential.clear();
    spare_penalty.clear();
    // A list without the penalties (face points' own, built elsewhere) carries none.
    penalty.resize(nodes.len(), [0.0; 2]);
    let mut j = 0;
    for (n, _) in near.iter().enumerate().filter(|(_, near)| **near) {
        let n = n as u32;
        // Carry the stick force of nodes that stay (both lists are sorted).
        while j < nodes.len() && nodes[j] < n {
            j += 1;
        }
        let (ft, pen) = if j < nodes.len() && nodes[j] == n {
            (tangential[j], penalty[j])
        } else {
            ([0.0; 3], [0.0; 2])
        };
        spare_nodes.push(n);
        spare_tangential.push(ft);
        spare_penalty.push(pen);
    }
    std::mem::swap(nodes, spare_nodes);
    std::mem::swap(tangential, spare_tangential);
    std::mem::swap(penalty, spare_penalty);
    hits.clear();
    hits.resize(nodes.len(), ContactHit::default());
    *next_rebuild = step + REBUILD_STEPS;
}

/// Contact forces of step n (positions x_n, velocities v_{n-1/2}) added to `f`.
/// `dt` is the step the penalty is scaled with. Returns the number of nodes in contact.
#[allow(clippy::too_many_arguments)]
pub fn propeller_contact(
    prop: &Propeller,
    state: &mut ContactState,
    x: &[Vec3],
    v: &[Vec3],
    mass: &[Real],
    f: &mut [Vec3],
    t: Real,
    dt: Real,
    friction: Option<Real>,
) -> usize {
    let (theta, c) = prop.pose(t);
    let reach = prop.radius + SEARCH_MARGIN;
    let (xlo, xhi) = (
        prop.x_range[0] - SEARCH_MARGIN,
        prop.x_range[1] + SEARCH_MARGIN,
    );
    let ContactState {
        nodes,
        tangential,
        hits,
        penalty,
        ..
    } = state;
    // A list built without the penalties (face points' own) starts with none.
    if penalty.len() != nodes.len() {
        penalty.clear();
        penalty.resize(nodes.len(), [0.0; 2]);
    }
    hits.par_iter_mut()
        .zip(tangential.par_iter_mut())
        .zip(penalty.par_iter_mut())
        .zip(nodes.par_iter())
        .for_each(|(((hit, ft), pen), &n)| {
            *hit = ContactHit::default();
            let [k0, g0] = std::mem::take(pen);
            let n = n as usize;
            let m = mass[n];
            if m <= 0.0 {
                *ft = [0.0; 3];
                return;
            }
            let rel = sub(x[n], c);
            // Cheap envelope test before the BVH.
            if rel[0] < xlo || rel[0] > xhi || rel[1] * rel[1] + rel[2] * rel[2] > reach * reach {
                *ft = [0.0; 3];
                return;
            }
            let local = rot_x(-theta, rel);
            let p = Vector::new(local[0], local[1], local[2]);
            let Some((proj, (tri, _))) = prop
                .mesh
                .project_local_point_and_get_location_with_max_dist(p, false, SEARCH_MARGIN)
            else {
                *ft = [0.0; 3];
                return;
            };
            if !proj.is_inside {
                *ft = [0.0; 3];
                return;
            }
            let d_local = [
                proj.point.x - local[0],
                proj.point.y - local[1],
                proj.point.z - local[2],
            ];
            let depth = dot(d_local, d_local).sqrt();
            if depth <= 0.0 {
                return;
            }
            let normal = rot_x(
                theta,
                [d_local[0] / depth, d_local[1] / depth, d_local[2] / depth],
            );
            let surf = rot_x(theta, [proj.point.x, proj.point.y, proj.point.z]);
            let point = [surf[0] + c[0], surf[1] + c[1], surf[2] + c[2]];
            let k = PENALTY_SCALE * m / (dt * dt);
            *pen = [k, depth];
            // The normal spring's stiffening under the two steps' depths (the module's
            // text); the stick spring's is added below, at its force of the step before.
            let mut stiffening = if k0 > 0.0 {
                0.5 * (k - k0) * g0 * depth
            } else {
                0.0
            };
            let fn_mag = k * depth;
            let mut force = [fn_mag * normal[0], fn_mag * normal[1], fn_mag * normal[2]];
            let vp = prop.velocity_at(point, t);
            let vrel = sub(v[n], vp);
            let (mut fric_diss, mut stick, mut friction_force) = (0.0, 0.0, [0.0; 3]);
            if let Some(mu) = friction {
                let vn = dot(vrel, normal);
                let vt = [
                    vrel[0] - vn * normal[0],
                    vrel[1] - vn * normal[1],
                    vrel[2] - vn * normal[2],
                ];
                // Keep the stick force in the tangent plane, then add the elastic increment.
                let ftn = dot(*ft, normal);
                if k0 > 0.0 {
                    let held = dot(*ft, *ft) - ftn * ftn;
                    stiffening += 0.5 * held * (1.0 / k - 1.0 / k0);
                }
                let mut trial = [
                    ft[0] - ftn * normal[0] - k * vt[0] * dt,
                    ft[1] - ftn * normal[1] - k * vt[1] * dt,
                    ft[2] - ftn * normal[2] - k * vt[2] * dt,
                ];
                let cap = mu * fn_mag;
                let mag = dot(trial, trial).sqrt();
                if mag > cap {
                    let s = cap / mag;
                    trial = [trial[0] * s, trial[1] * s, trial[2] * s];
                    // The slip of the return to the cone, (|trial| - cap) / k, against
                    // the cone's force: the dissipation of the step, never negative.
                    fric_diss = cap * (mag - cap) / k;
                }
                *ft = trial;
                friction_force = trial;
                stick = 0.5 * dot(trial, trial) / k;
                for k in 0..3 {
                    force[k] += trial[k];
                }
            }
            let tri = tri as usize;
            *hit = ContactHit {
                force,
                friction_force,
                point,
                blade: prop.part[tri],
                side: prop.side[tri],
                active: true,
                depth,
                stored: 0.5 * k * depth * depth + stick,
                friction: fric_diss,
                // Work done by the propeller on the ice: force on the ice along the surface's motion.
                work: dot(force, vp) * dt,
                stiffening,
            };
        });
    let mut count = 0;
    for (hit, &n) in hits.iter().zip(nodes.iter()) {
        if hit.active {
            let fi = &mut f[n as usize];
            for k in 0..3 {
                fi[k] += hit.force[k];
            }
            count += 1;
        }
    }
    count
}

impl ContactState {
    /// Add this step's hits, at time `t`, held for `dt`, to the impulse sums.
    pub fn add_loads(&mut self, prop: &Propeller, t: Real, dt: Real) {
        add_impulses(&mut self.load_sum, &self.hits, prop, t, dt);
        self.load_time += dt;
    }

    /// The mean load on each part over the time since the last call (the impulse over the
    /// time), with that time; the sums start again. None before the first step.
    pub fn take_mean_loads(&mut self) -> Option<(Vec<[Real; LOAD_FIELDS]>, Real)> {
        if !(self.load_time > 0.0) {
            return None;
        }
        let span = self.load_time;
        let mean = self.load_sum.iter().map(|l| l.map(|v| v / span)).collect();
        self.load_sum
            .iter_mut()
            .for_each(|l| *l = [0.0; LOAD_FIELDS]);
        self.load_time = 0.0;
        Some((mean, span))
    }
}

/// Add `hits`, at time `t`, held for `dt`, to the impulse sums `load_sum` (one per part):
/// [`ContactState::add_loads`], and other contacts' hits on the same propeller (the face
/// points') into its sums, whose time that call counts.
pub fn add_impulses(
    load_sum: &mut [[Real; LOAD_FIELDS]],
    hits: &[ContactHit],
    prop: &Propeller,
    t: Real,
    dt: Real,
) {
    for h in hits.iter().filter(|h| h.active) {
        add_hit(&mut load_sum[h.blade as usize], h, prop, t, dt);
    }
}

/// Add one hit's load on its part, times `w`, to `l` ([`LOAD_FIELDS`]).
fn add_hit(l: &mut [Real; LOAD_FIELDS], h: &ContactHit, prop: &Propeller, t: Real, w: Real) {
    let (_, c) = prop.pose(t);
    let fb = [-h.force[0], -h.force[1], -h.force[2]];
    let m = cross(sub(h.point, c), fb);
    let ms = cross(sub(h.point, prop.moment_point(h.blade, t)), fb);
    for k in 0..3 {
        l[k] += fb[k] * w;
        l[3 + k] += m[k] * w;
        l[6 + k] -= h.friction_force[k] * w;
        l[SPINDLE_M + k] += ms[k] * w;
        l[SIDE_F + 3 * h.side as usize + k] += fb[k] * w;
    }
    l[CONTACT_NODES] += w;
    l[SIDE_NODES + h.side as usize] += w;
}

/// 6-DOF loads on each blade (force on the blade = minus the force on the ice) about the
/// propeller centre and about the blade's spindle point, in the global frame, at this instant, with the force's friction part
/// ([`LOAD_FIELDS`]). Summed in node order: deterministic.
pub fn blade_loads(prop: &Propeller, hits: &[ContactHit], t: Real) -> Vec<[Real; LOAD_FIELDS]> {
    let mut loads = vec![[0.0; LOAD_FIELDS]; prop.blades as usize + 1];
    for h in hits.iter().filter(|h| h.active) {
        add_hit(&mut loads[h.blade as usize], h, prop, t, 1.0);
    }
    loads
}

/// Express a global load in the frame rotating with blade k: the propeller frame turned
/// by the blade's own angle 2 pi k / Z (same sense as the generator's blade numbering).
pub fn to_blade_frame(
    prop: &Propeller,
    load: &[Real; 6],
    blade: u32,
    t: Real,
    hand: Hand,
) -> [Real; 6] {
    let (theta, _) = prop.pose(t);
    // Blade k sits at +2 pi k / Z about +x from blade 0 (right hand; mirrored for left).
    let sign = hand.sense();
    let phi = prop.phase
        + theta
        + sign * 2.0 * std::f64::consts::PI * blade as Real / prop.blades as Real;
    let f = rot_x(-phi, [load[0], load[1], load[2]]);
    let m = rot_x(-phi, [load[3], load[4], load[5]]);
    [f[0], f[1], f[2], m[0], m[1], m[2]]
}
