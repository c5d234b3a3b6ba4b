//! Field frames ("nephograms"): at every `time.field_interval_s` the solver writes the ice,
//! the cohesive layer and the propeller at that instant as VTK XML unstructured grids in
//! `frames/`, and three `.pvd` collections (`ice.pvd`, `cohesive.pvd`, `propeller.pvd`)
//! that ParaView opens as time series.
//!
//! - `frames/ice_NNNNN.vtu`, live hexes only (eroded ones are left out). Cell data:
//!   `von_mises` and `pressure` (Pa, pressure positive in compression), `stress` (6
//!   components, VTK's symmetric-tensor order xx, yy, zz, xy, yz, xz), `plastic_strain`,
//!   `state` (0 elastic, 1 softening, 2 crushed: plastic strain at the crushed strain),
//!   `element_id`. Point data: `displacement` and `velocity` (m, m/s).
//! - `frames/cohesive_NNNNN.vtu` (with fracture): the live cohesive elements as quads on
//!   their side-a nodes, with `damage` (the largest of the four node pairs) and
//!   `cohesive_id`.
//! - `frames/propeller_NNNNN.vtu`: the propeller's triangles at the frame's pose, with
//!   `blade_id`.
//!
//! Each collection is rewritten (atomically) after each frame, so a killed run leaves a
//! valid series up to its last frame; a resumed run drops the frames after its checkpoint.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use vtkio::model::CellType;

use crate::io::{self, Grid, OutputError};
use crate::math::{Vec3, sub};
use crate::scene::Scene;
use crate::solve::contact::Propeller;
use crate::solve::crushing::von_mises_sq;
use crate::solve::model::Model;

/// The three series of a run directory and what writing them has cost.
pub struct Frames {
    dir: PathBuf,
    ice: Vec<(f64, String)>,
    cohesive: Vec<(f64, String)>,
    propeller: Vec<(f64, String)>,
    /// Frames written by this process and the wall time they took.
    pub written: u64,
    pub time: Duration,
    /// Propeller triangles at t = 0 and their blade ids, when there is a propeller.
    surface: Option<(Vec<Vec3>, Vec<[u32; 3]>, Vec<i32>)>,
}

impl Frames {
    /// The series of run directory `dir`. With `resume_time`, the collections on disk are
    /// read back and cut to the frames at or before it.
    pub fn new(dir: &Path, propeller: Option<&Propeller>, resume_time: Option<f64>) -> Self {
        let surface = propeller.map(|p| {
            let verts = p
                .mesh
                .vertices()
                .iter()
                .map(|v| [v.x, v.y, v.z])
                .collect::<Vec<Vec3>>();
            let tris = p.mesh.indices().to_vec();
            let ids = p.part.iter().map(|&b| b as i32).collect();
            (verts, tris, ids)
        });
        let mut f = Frames {
            dir: dir.to_path_buf(),
            ice: Vec::new(),
            cohesive: Vec::new(),
            propeller: Vec::new(),
            written: 0,
            time: Duration::ZERO,
            surface,
        };
        if let Some(t) = resume_time {
            for (name, list) in [
                ("ice.pvd", &mut f.ice),
                ("cohesive.pvd", &mut f.cohesive),
                ("propeller.pvd", &mut f.propeller),
            ] {
                *list = read_pvd(&dir.join(name))
                    .into_iter()
                    .filter(|(ft, _)| *ft <= t)
                    .collect();
            }
        }
        f
    }

    /// Number of frames in the series (this process's and earlier ones').
    pub fn count(&self) -> usize {
        self.ice.len()
    }

    /// Write frame `index` of the model's current state.
    pub fn write(&mut self, m: &Model, scene: &Scene, index: u64) -> Result<(), OutputError> {
        let start = Instant::now();
        let sub_dir = self.dir.join("frames");
        io::create_dir(&sub_dir)?;
        let t = m.time;
        let name = |kind: &str| format!("frames/{kind}_{index:05}.vtu");
        let ice = name("ice");
        ice_frame(m, scene.materials.ice.crushed_strain).write_vtu(&self.dir.join(&ice))?;
        push(&mut self.ice, t, ice);
        io::write_pvd(&self.dir.join("ice.pvd"), &self.ice)?;
        if let Some(g) = cohesive_frame(m) {
            let coh = name("cohesive");
            g.write_vtu(&self.dir.join(&coh))?;
            push(&mut self.cohesive, t, coh);
            io::write_pvd(&self.dir.join("cohesive.pvd"), &self.cohesive)?;
        }
        if let (Some(p), Some((verts, tris, ids))) = (&m.propeller, &self.surface) {
            let (theta, c) = p.pose(t);
            let (s, co) = theta.sin_cos();
            let placed: Vec<Vec3> = verts
                .iter()
                .map(|v| {
                    [
                        v[0] + c[0],
                        co * v[1] - s * v[2] + c[1],
                        s * v[1] + co * v[2] + c[2],
                    ]
                })
                .collect();
            let mut g = Grid::new(&placed);
            g.add_cells(tris.iter().copied(), CellType::Triangle);
            g.cell_scalar("blade_id", ids.clone());
            let pr = name("propeller");
            g.write_vtu(&self.dir.join(&pr))?;
            push(&mut self.propeller, t, pr);
            io::write_pvd(&self.dir.join("propeller.pvd"), &self.propeller)?;
        }
        self.written += 1;
        self.time += start.elapsed();
        Ok(())
    }
}

/// Replace a frame of the same file (a resumed run writes it again), else append.
fn push(list: &mut Vec<(f64, String)>, t: f64, file: String) {
    list.retain(|(_, f)| *f != file);
    list.push((t, file));
}

/// The (time, file) entries of a collection written by [`io::write_pvd`]; empty if absent.
pub fn read_pvd(path: &Path) -> Vec<(f64, String)> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        let len = line[start..].find('"')?;
        Some(line[start..start + len].to_string())
    };
    text.lines()
        .filter_map(|l| {
            let t = attr(l, "timestep")?.parse().ok()?;
            Some((t, attr(l, "file")?))
        })
        .collect()
}

/// The ice at the model's current state: live hexes with stress, strain and state
/// (crushed from plastic strain `eps_c` on).
pub fn ice_frame(m: &Model, eps_c: f64) -> Grid {
    let mut g = Grid::new(&m.x);
    let live: Vec<usize> = (0..m.hex_count()).filter(|&e| m.hex[e].alive).collect();
    g.add_cells(live.iter().map(|&e| m.conn[e]), CellType::Hexahedron);
    let mut vm = Vec::with_capacity(live.len());
    let mut pressure = Vec::with_capacity(live.len());
    let mut stress = Vec::with_capacity(6 * live.len());
    let mut eps = Vec::with_capacity(live.len());
    let mut state = Vec::with_capacity(live.len());
    for &e in &live {
        let h = &m.hex[e];
        vm.push(von_mises_sq(&h.stress).sqrt());
        pressure.push(-(h.stress[0] + h.stress[1] + h.stress[2]) / 3.0);
        stress.extend_from_slice(&h.stress);
        eps.push(h.eps_p);
        state.push(if h.eps_p <= 0.0 {
            0i32
        } else if h.eps_p < eps_c {
            1
        } else {
            2
        });
    }
    g.cell_scalar("von_mises", vm);
    g.cell_scalar("pressure", pressure);
    g.cell_array("stress", 6, stress);
    g.cell_scalar("plastic_strain", eps);
    g.cell_scalar("state", state);
    g.cell_scalar(
        "element_id",
        live.iter().map(|&e| e as i32).collect::<Vec<i32>>(),
    );
    let disp: Vec<f64> =
        m.x.iter()
            .zip(&m.x0)
            .flat_map(|(x, x0)| sub(*x, *x0))
            .collect();
    g.point_vectors("displacement", disp);
    g.point_vectors(
        "velocity",
        m.v.iter()
            .flat_map(|v| v.iter().copied())
            .collect::<Vec<f64>>(),
    );
    g
}

/// The live cohesive elements with their damage, if the model has fracture.
pub fn cohesive_frame(m: &Model) -> Option<Grid> {
    let c = m.cohesive.as_ref()?;
    let mut g = Grid::new(&m.x);
    let live: Vec<usize> = (0..c.state.len()).filter(|&q| c.state[q].alive).collect();
    g.add_cells(live.iter().map(|&q| c.side_a[q]), CellType::Quad);
    g.cell_scalar(
        "damage",
        live.iter()
            .map(|&q| c.state[q].damage.iter().copied().fold(0.0, f64::max))
            .collect::<Vec<f64>>(),
    );
    g.cell_scalar(
        "cohesive_id",
        live.iter().map(|&q| q as i32).collect::<Vec<i32>>(),
    );
    Some(g)
}
