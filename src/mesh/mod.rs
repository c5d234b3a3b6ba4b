//! `icemill mesh`: the propeller surface and the ice block mesh, placed in the global
//! frame at t = 0, with a summary of what solving them will cost.
//!
//! Global frame: propeller centre at the origin at t = 0, shaft axis along X, advance
//! along -X; the ice block lies ahead of the propeller (-X), centred in Y (tangential to
//! the blade path), and above the axis (+Z) so that the disc overlaps it radially by the
//! cutting depth. Its face toward the propeller stands `ice.clearance_mm` ahead of the
//! foremost point that the blades sweep in the overlapped radii.

pub mod ice;
pub mod propeller;
pub mod stl;
pub mod surface;
pub mod tables;

use std::path::Path;

use serde::Serialize;

use crate::io::{self, Grid, OutputError};
use crate::math::{Real, Vec3};
use crate::scene::{PropellerSource, Scene};
use ice::{Block, IceMesh};
use propeller::GeneratorInfo;
use surface::{PropellerChecks, TriSurface};
use vtkio::model::CellType;

/// Why meshing failed. How to fix: see the wrapped error; it names the file and field.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error(transparent)]
    Stl(#[from] stl::StlError),
    #[error(transparent)]
    Tables(#[from] tables::TableError),
    #[error("{file}: `propeller.diameter_mm` = {given_mm}: the STL's largest radius is {found_mm:.3} mm, a diameter of {:.3} mm; give the STL's diameter (or its `unit`)", 2.0 * found_mm)]
    StlDiameter {
        file: String,
        given_mm: Real,
        found_mm: Real,
    },
    #[error(
        "`mesh.size` = {size} mm: the {extent} mm block would be {dims} = {hexes:.3e} hexes, {why}; choose a larger `mesh.size`{hint}"
    )]
    TooLarge {
        size: String,
        extent: String,
        dims: String,
        hexes: f64,
        why: String,
        hint: &'static str,
    },
}

#[derive(Debug, Clone)]
pub struct Propeller {
    /// Rotation (rad, about +x) from the generator's frame (blade 0 at +Z) to the pose at t = 0.
    pub phase: Real,
    /// At its pose at t = 0, in the global frame.
    pub surface: TriSurface,
    /// `generator` or the STL path.
    pub source: String,
    pub generator: Option<GeneratorInfo>,
    pub checks: PropellerChecks,
    pub blades: u32,
    pub radius: Real,
    pub hub_radius: Real,
    /// Each blade's spindle point at its pose at t = 0 (global frame, m): the generator's
    /// (SPEC section 6). None for a user's STL, which names no spindle axis.
    pub spindle: Option<Vec<Vec3>>,
}

/// Build the propeller surface the scene asks for.
pub fn build_propeller(scene: &Scene) -> Result<Propeller, MeshError> {
    let p = &scene.propeller;
    let r_hub = 0.5 * p.diameter * p.hub_ratio;
    let (surface, source, generator) = match &p.source {
        PropellerSource::Generator(g) => {
            let tables = match &g.tables {
                Some(path) => tables::BladeTables::load(path)?,
                None => tables::BladeTables::builtin(),
            };
            let (s, info) =
                propeller::generate(p.blades, p.diameter, p.hub_ratio, p.hand, g, &tables);
            (s, "generator".to_string(), Some(info))
        }
        PropellerSource::Stl { path, unit_m } => {
            let s = stl::read_propeller_stl(path, *unit_m, p.blades, r_hub)?;
            let found = s.max_radius();
            if (2.0 * found - p.diameter).abs() > 0.01 * p.diameter {
                return Err(MeshError::StlDiameter {
                    file: path.display().to_string(),
                    given_mm: p.diameter * 1e3,
                    found_mm: found * 1e3,
                });
            }
            (s, path.display().to_string(), None)
        }
    };
    let checks = surface::measure_propeller(&surface, p.blades, r_hub);
    // Turn it to its pose at t = 0 (measured before, so the checks see the generator's frame).
    let phase = initial_phase(scene, &surface);
    let mut surface = surface;
    rotate_about_x(&mut surface, phase);
    let spindle = generator.as_ref().map(|g| {
        g.spindle_points_m
            .iter()
            .map(|&p| turned_about_x(p, phase))
            .collect()
    });
    Ok(Propeller {
        spindle,
        phase,
        radius: 0.5 * p.diameter,
        hub_radius: r_hub,
        blades: p.blades,
        surface,
        source,
        generator,
        checks,
    })
}

/// Rotate a surface about +x by `angle`: (y, z) -> (c y - s z, s y + c z).
pub fn rotate_about_x(s: &mut TriSurface, angle: Real) {
    for v in &mut s.vertices {
        *v = turned_about_x(*v, angle);
    }
}

/// A point turned about +x by `angle`, as [`rotate_about_x`] turns a surface.
pub fn turned_about_x(v: Vec3, angle: Real) -> Vec3 {
    let (sn, cs) = angle.sin_cos();
    [v[0], cs * v[1] - sn * v[2], sn * v[1] + cs * v[2]]
}

/// Angle (about +x) that puts the propeller at its pose at t = 0. With
/// `motion.initial_angle_deg` given, blade 0 turns from +Z by that angle in the sense of
/// rotation. By default the foremost point of blade 0 among the radii that cut the ice is
/// placed 2 degrees before the ice's angular window, on the side the blades come from, so
/// the first blade enters within the first milliseconds.
pub fn initial_phase(scene: &Scene, s: &TriSurface) -> Real {
    // Angle alpha = atan2(y, z) grows with time for a right-handed propeller.
    let sense = scene.propeller.hand.sense();
    if let Some(a) = scene.motion.initial_angle {
        return -sense * a;
    }
    let r_tip = 0.5 * scene.propeller.diameter;
    let r_in = r_tip - scene.ice.cutting_depth;
    let mut best: Option<(Real, [Real; 3])> = None;
    for (t, tri) in s.triangles.iter().enumerate() {
        if s.part[t] != 0 {
            continue;
        }
        for &v in tri {
            let p = s.vertices[v as usize];
            if p[1].hypot(p[2]) >= r_in && best.is_none_or(|b| p[0] < b.0) {
                best = Some((p[0], p));
            }
        }
    }
    let Some((_, p)) = best else { return 0.0 };
    let r = p[1].hypot(p[2]);
    let alpha0 = p[1].atan2(p[2]);
    let window = (r_in / r).clamp(-1.0, 1.0).acos();
    let target = -sense * (window + 2f64.to_radians());
    // rot_x(phi) turns alpha into alpha - phi.
    alpha0 - target
}

/// The ice block's place in the global frame (see the module docs).
pub fn place_block(scene: &Scene, prop: &Propeller) -> Block {
    let ice = &scene.ice;
    let r_in = prop.radius - ice.cutting_depth;
    let (x_fore, _) = cut_extent(prop, r_in);
    let x_front = x_fore - ice.clearance;
    Block {
        min: [x_front - ice.thickness_x, -0.5 * ice.length_y, r_in],
        max: [x_front, 0.5 * ice.length_y, r_in + ice.height_z],
    }
}

/// The foremost and hindmost x of the propeller's surface at radii from `r_in` out
/// (`(MAX, MIN)` where it has none there).
fn cut_extent(prop: &Propeller, r_in: Real) -> (Real, Real) {
    prop.surface
        .vertices
        .iter()
        .filter(|p| p[1].hypot(p[2]) >= r_in)
        .fold((Real::MAX, Real::MIN), |(lo, hi), p| {
            (lo.min(p[0]), hi.max(p[0]))
        })
}

/// The blades' depth along the advance in the radii that cut the ice (the foremost to the
/// hindmost point of the surface at radii from R - h to R, m), and the time from which
/// the disc is into the block by that depth, (depth + clearance) / V: from then on every
/// blade passes through the ice over all of its depth, and a window of whole passes can
/// repeat the one before (steady milling); before it, each pass meets more of the blade
/// than the last (the entry). `None` with no advance.
pub fn full_engagement(scene: &Scene, prop: &Propeller) -> Option<(Real, Real)> {
    let v = scene.motion.advance_mps;
    if !(v > 0.0) {
        return None;
    }
    let (lo, hi) = cut_extent(prop, prop.radius - scene.ice.cutting_depth);
    if lo > hi {
        return None;
    }
    let depth = hi - lo;
    Some((depth, (depth + scene.ice.clearance) / v))
}

/// Everything `icemill mesh` makes.
#[derive(Debug, Clone)]
pub struct MeshSet {
    pub propeller: Propeller,
    pub ice: IceMesh,
}

/// Mesh a scene: propeller, placed block, cohesive insertion when `fracture` is named.
/// Refused before the ice is allocated when it is past `numerics.max_elements`; the
/// memory a solve needs is the layer above's to check ([`build_within`]).
pub fn build(scene: &Scene) -> Result<MeshSet, MeshError> {
    build_within(scene, |_| None)
}

/// [`build`], refused also when `memory` says that what the counts need does not fit:
/// given the counts of the mesh to be, it returns the memory needed and the memory
/// available (MB), or `None` to check nothing. The mesher knows the counts, the layer
/// above knows what a solve of them costs and what the machine has.
pub fn build_within(
    scene: &Scene,
    memory: impl FnOnce(&MeshCounts) -> Option<(Real, Real)>,
) -> Result<MeshSet, MeshError> {
    let propeller = build_propeller(scene)?;
    let block = place_block(scene, &propeller);
    let need = memory(&counts(scene, &block));
    check_size(scene, &block, need)?;
    let ice = ice::mesh_block(block, scene.mesh.size, scene.effects.fracture);
    Ok(MeshSet { propeller, ice })
}

/// What a block meshes into, counted in floating point before anything is allocated (no
/// product can overflow): the divisions per axis, as `ice::divisions` counts them, the
/// hexes, the nodes (eight per hex with fracture, shared without) and the cohesive faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshCounts {
    pub divisions: [Real; 3],
    pub hexes: Real,
    pub nodes: Real,
    pub cohesive: Real,
}

/// The counts of `block` meshed at the scene's size.
pub fn counts(scene: &Scene, block: &ice::Block) -> MeshCounts {
    let size = scene.mesh.size;
    let n: [Real; 3] =
        std::array::from_fn(|a| ((block.max[a] - block.min[a]) / size).round().max(1.0));
    let hexes = n[0] * n[1] * n[2];
    let (nodes, cohesive) = if scene.effects.fracture {
        (
            8.0 * hexes,
            3.0 * hexes - (n[1] * n[2] + n[0] * n[2] + n[0] * n[1]),
        )
    } else {
        ((n[0] + 1.0) * (n[1] + 1.0) * (n[2] + 1.0), 0.0)
    };
    MeshCounts {
        divisions: n,
        hexes,
        nodes,
        cohesive,
    }
}

/// Refuse a mesh before anything of it is allocated: more hexes than
/// `numerics.max_elements`, or `memory`'s (needed, available) MB with more needed than
/// available (none: not checked).
pub fn check_size(
    scene: &Scene,
    block: &ice::Block,
    memory: Option<(Real, Real)>,
) -> Result<(), MeshError> {
    let size = scene.mesh.size;
    let MeshCounts {
        divisions: n,
        hexes,
        ..
    } = counts(scene, block);
    let limit = scene.numerics.max_elements as f64;
    let why = if hexes > limit {
        Some((
            format!("past `numerics.max_elements` = {limit:.0}"),
            " or raise `numerics.max_elements`",
        ))
    } else {
        memory.filter(|&(need, a)| need > a).map(|(need, a)| {
            (
                format!(
                    "about {need:.0} MB to solve against the {a:.0} MB this machine has available"
                ),
                "",
            )
        })
    };
    match why {
        None => Ok(()),
        Some((why, hint)) => Err(MeshError::TooLarge {
            size: if size >= 1e-5 {
                format!("{}", (size * 1e7).round() / 1e4)
            } else {
                format!("{:.3e}", size * 1e3)
            },
            extent: (0..3)
                .map(|a| format!("{:.0}", (block.max[a] - block.min[a]) * 1e3))
                .collect::<Vec<_>>()
                .join(" x "),
            dims: format!("{:.0} x {:.0} x {:.0}", n[0], n[1], n[2]),
            hexes,
            why,
            hint,
        }),
    }
}

/// What `mesh.json` says of the mesh (the run adds the step estimate, see
/// `run::MeshJson`).
#[derive(Debug, Clone, Serialize)]
pub struct MeshSummary {
    pub scene: String,
    pub effects: Vec<&'static str>,
    pub mesh_size: String,
    pub requested_size_m: Real,
    pub ice: IceSummary,
    pub propeller: PropellerSummary,
}

#[derive(Debug, Clone, Serialize)]
pub struct IceSummary {
    pub elements_per_axis: [usize; 3],
    pub element_size_m: [Real; 3],
    pub block_min_m: [Real; 3],
    pub block_max_m: [Real; 3],
    pub hexes: usize,
    pub nodes: usize,
    pub cohesive_elements: usize,
    pub boundary_faces: usize,
    pub fixed_nodes: usize,
    pub mass_kg: Real,
    /// How the cohesive grid is written.
    pub cohesive_vtu: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub struct PropellerSummary {
    pub source: String,
    pub blades: u32,
    /// Rotation about +x from the generator's frame (blade 0 at +Z) to the pose at t = 0, rad.
    pub initial_phase_rad: Real,
    pub diameter_m: Real,
    pub hub_radius_m: Real,
    pub vertices: usize,
    pub triangles: usize,
    pub checks: PropellerChecks,
    pub generator: Option<GeneratorInfo>,
}

impl MeshSet {
    pub fn summary(&self, scene: &Scene) -> MeshSummary {
        let ice = &self.ice;
        let volume = (ice.block.max[0] - ice.block.min[0])
            * (ice.block.max[1] - ice.block.min[1])
            * (ice.block.max[2] - ice.block.min[2]);
        let p = &self.propeller;
        MeshSummary {
            scene: scene.name.clone(),
            effects: scene.effects.names(),
            mesh_size: scene.mesh.label.clone(),
            requested_size_m: scene.mesh.size,
            ice: IceSummary {
                elements_per_axis: ice.dims,
                element_size_m: ice.h,
                block_min_m: ice.block.min,
                block_max_m: ice.block.max,
                hexes: ice.hex_count(),
                nodes: ice.node_count(),
                cohesive_elements: ice.cohesive_count(),
                boundary_faces: ice.boundary.len(),
                fixed_nodes: ice.fixed_nodes.len(),
                mass_kg: volume * scene.materials.ice.density,
                cohesive_vtu: "one VTK_QUAD per cohesive element on its face, drawn on the side-a nodes",
            },
            propeller: PropellerSummary {
                source: p.source.clone(),
                blades: p.blades,
                initial_phase_rad: p.phase,
                diameter_m: 2.0 * p.radius,
                hub_radius_m: p.hub_radius,
                vertices: p.surface.vertices.len(),
                triangles: p.surface.triangles.len(),
                checks: p.checks.clone(),
                generator: p.generator.clone(),
            },
        }
    }

    /// Write propeller.stl, propeller.vtu, ice.vtu and cohesive.vtu (with fracture) into
    /// `dir`, each atomically (`run::write_mesh` adds mesh.json).
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        io::create_dir(dir)?;
        let s = &self.propeller.surface;
        io::write_atomic(&dir.join("propeller.stl"), |w| stl::write_stl(w, s, 1e-3))?;
        propeller_grid(s).write_vtu(&dir.join("propeller.vtu"))?;
        ice_grid(&self.ice).write_vtu(&dir.join("ice.vtu"))?;
        if let Some(g) = cohesive_grid(&self.ice) {
            g.write_vtu(&dir.join("cohesive.vtu"))?;
        }
        Ok(())
    }
}

/// Propeller triangles with their blade id (hub = Z), in metres.
pub fn propeller_grid(s: &TriSurface) -> Grid {
    let mut g = Grid::new(&s.vertices);
    g.add_cells(s.triangles.iter().copied(), CellType::Triangle);
    g.cell_scalar(
        "blade_id",
        s.part.iter().map(|&p| p as i32).collect::<Vec<i32>>(),
    );
    g
}

/// Ice hexes with element id, i/j/k and material id (0 = ice).
pub fn ice_grid(m: &IceMesh) -> Grid {
    let mut g = Grid::new(&m.nodes);
    g.add_cells(m.hexes.iter().copied(), CellType::Hexahedron);
    g.cell_scalar(
        "element_id",
        (0..m.hex_count() as i32).collect::<Vec<i32>>(),
    );
    for (a, name) in ["i", "j", "k"].iter().enumerate() {
        g.cell_scalar(
            name,
            m.ijk.iter().map(|v| v[a] as i32).collect::<Vec<i32>>(),
        );
    }
    g.cell_scalar("material", vec![0i32; m.hex_count()]);
    g
}

/// Cohesive elements as quads on their faces (side-a nodes), with id, axis and hexes.
pub fn cohesive_grid(m: &IceMesh) -> Option<Grid> {
    let c = m.cohesive.as_ref()?;
    let mut g = Grid::new(&m.nodes);
    g.add_cells(c.side_a.iter().copied(), CellType::Quad);
    g.cell_scalar("cohesive_id", (0..c.len() as i32).collect::<Vec<i32>>());
    g.cell_scalar(
        "axis",
        c.axis.iter().map(|&a| a as i32).collect::<Vec<i32>>(),
    );
    g.cell_scalar(
        "hex_a",
        c.hexes.iter().map(|h| h[0] as i32).collect::<Vec<i32>>(),
    );
    g.cell_scalar(
        "hex_b",
        c.hexes.iter().map(|h| h[1] as i32).collect::<Vec<i32>>(),
    );
    Some(g)
}
