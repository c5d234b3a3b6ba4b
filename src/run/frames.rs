//! Field frames ("nephograms"): at every `time.field_interval_s` the solver writes the ice,
//! the cohesive layer and the propeller at that instant as VTK XML unstructured grids in
//! `frames/`, and three `.pvd` collections (`ice.pvd`, `cohesive.pvd`, `propeller.pvd`)
//! that ParaView opens as time series.
//!
//! - `frames/ice_NNNNN.vtu`, live hexes only (eroded ones are left out). Cell data:
//!   `von_mises` and `pressure` (Pa, pressure positive in compression; of the volume-average
//!   stress over the Gauss points with the fully integrated hex), `stress` (6
//!   components, VTK's symmetric-tensor order xx, yy, zz, xy, yz, xz), `plastic_strain`,
//!   `state` (0 elastic, 1 softening, 2 crushed: plastic strain at the crushed strain),
//!   `hourglass_energy` (J, the work the element's hourglass control has taken so far:
//!   where the ledger's hourglass energy goes), `element_id`, and with sleeping ice
//!   (`numerics.sleep`) `asleep` (1 where the hex sleeps, held at rest; 0 awake). Point data: `displacement` and `velocity` (m, m/s).
//! - `frames/cohesive_NNNNN.vtu` (with fracture): the live cohesive elements as quads on
//!   their side-a nodes, with `damage` (the largest of the four node pairs), `active`
//!   (extrinsic fracture: 1 where the stress has activated the face, a crack; threshold it
//!   in ParaView to see the cracks) and `cohesive_id`.
//! - `frames/propeller_NNNNN.vtu`: the propeller's triangles at the frame's pose, with
//!   `blade_id`.
//!
//! Frames are zlib-compressed (fastest level; ParaView, VTK and meshio read them). Each
//! collection is rewritten (atomically) after each frame, so a killed run leaves a
//! valid series up to its last frame; a resumed run drops the frames after its checkpoint.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use vtkio::model::CellType;

use crate::io::{self, Grid, OutputError};
use crate::math::{Vec3, sub};
use crate::scene::Scene;
use crate::solve::contact::Propeller;
use crate::solve::crushing::von_mises_sq;
use crate::solve::model::Model;

/// The three series of a run directory and what writing them has cost.
///
/// The time loop only gathers a frame's grids from the model ([`Frames::write`]); a
/// writer thread compresses and writes them and rewrites the collections, so the solver
/// goes on meanwhile. At most two frames wait for the writer (bounded memory); an error of
/// the writer is returned by the next `write` or by [`Frames::finish`].
pub struct Frames {
    /// Frames in the series: those kept from before a resume plus those sent.
    count: usize,
    /// Frames written by this process, the time the loop spent gathering them and the
    /// time the writer spent compressing and writing them.
    pub written: u64,
    pub time: Duration,
    pub writer_time: Arc<Mutex<Duration>>,
    /// Propeller triangles at t = 0 and their blade ids, when there is a propeller.
    surface: Option<(Vec<Vec3>, Vec<[u32; 3]>, Vec<i32>)>,
    jobs: Option<SyncSender<Job>>,
    worker: Option<JoinHandle<Result<(), OutputError>>>,
}

/// One frame for the writer: (series 0 ice / 1 cohesive / 2 propeller, file, grid).
struct Job {
    time: f64,
    grids: Vec<(usize, String, Grid)>,
    /// Told once this job (and so every earlier one) is written.
    done: Option<std::sync::mpsc::Sender<()>>,
}

const SERIES: [&str; 3] = ["ice.pvd", "cohesive.pvd", "propeller.pvd"];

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
        let mut lists: [Vec<(f64, String)>; 3] = Default::default();
        if let Some(t) = resume_time {
            for (k, name) in SERIES.iter().enumerate() {
                // The collection prints times to ten digits: a frame written at the
                // checkpoint's own step reads back a hair after it.
                lists[k] = read_pvd(&dir.join(name))
                    .into_iter()
                    .filter(|(ft, _)| *ft <= t * (1.0 + 1e-9))
                    .collect();
            }
        }
        let count = lists[0].len();
        let (tx, rx) = sync_channel::<Job>(2);
        let writer_time = Arc::new(Mutex::new(Duration::ZERO));
        let (spent, dir) = (writer_time.clone(), dir.to_path_buf());
        let worker = std::thread::spawn(move || -> Result<(), OutputError> {
            io::create_dir(&dir.join("frames"))?;
            for job in rx {
                let start = Instant::now();
                for (k, file, grid) in job.grids {
                    grid.write_vtu_zlib(&dir.join(&file))?;
                    push(&mut lists[k], job.time, file);
                    io::write_pvd(&dir.join(SERIES[k]), &lists[k])?;
                }
                *spent.lock().expect("writer time") += start.elapsed();
                if let Some(done) = job.done {
                    let _ = done.send(());
                }
            }
            Ok(())
        });
        Frames {
            count,
            written: 0,
            time: Duration::ZERO,
            writer_time,
            surface,
            jobs: Some(tx),
            worker: Some(worker),
        }
    }

    /// Number of frames in the series (this process's and earlier ones').
    pub fn count(&self) -> usize {
        self.count
    }

    /// Send frame `index` of the model's current state to the writer.
    pub fn write(&mut self, m: &Model, scene: &Scene, index: u64) -> Result<(), OutputError> {
        let start = Instant::now();
        let t = m.clock.time;
        let name = |kind: &str| format!("frames/{kind}_{index:05}.vtu");
        let mut grids = vec![(
            0,
            name("ice"),
            ice_frame(m, scene.materials.ice.crushed_strain),
        )];
        if let Some(g) = cohesive_frame(m) {
            grids.push((1, name("cohesive"), g));
        }
        if let (Some(p), Some((verts, tris, ids))) = (&m.contacts.propeller, &self.surface) {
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
            grids.push((2, name("propeller"), g));
        }
        let sent = self.jobs.as_ref().is_some_and(|tx| {
            tx.send(Job {
                time: t,
                grids,
                done: None,
            })
            .is_ok()
        });
        if !sent {
            // The writer stopped: its error says why.
            return self.finish();
        }
        self.count += 1;
        self.written += 1;
        self.time += start.elapsed();
        Ok(())
    }

    /// Wait until every frame sent so far is on disk (before a checkpoint: a checkpoint
    /// that counts a frame as written must not outlive it in the writer's queue).
    pub fn sync(&mut self) -> Result<(), OutputError> {
        let (tx, rx) = std::sync::mpsc::channel();
        let sent = self.jobs.as_ref().is_some_and(|jobs| {
            jobs.send(Job {
                time: 0.0,
                grids: Vec::new(),
                done: Some(tx),
            })
            .is_ok()
        });
        if !sent || rx.recv().is_err() {
            // The writer stopped: its error says why.
            return self.finish();
        }
        Ok(())
    }

    /// Wait for the writer to write every frame sent; its first error, if any.
    pub fn finish(&mut self) -> Result<(), OutputError> {
        self.jobs = None;
        match self.worker.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(OutputError::Io {
                path: PathBuf::from("frames"),
                source: std::io::Error::other("the frame writer panicked"),
            }),
            None => Ok(()),
        }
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
    let mut g = Grid::new(&m.nodes.x);
    let live: Vec<usize> = (0..m.hex_count())
        .filter(|&e| m.hexes.state[e].alive)
        .collect();
    g.add_cells(live.iter().map(|&e| m.hexes.conn[e]), CellType::Hexahedron);
    let mut vm = Vec::with_capacity(live.len());
    let mut pressure = Vec::with_capacity(live.len());
    let mut stress = Vec::with_capacity(6 * live.len());
    let mut eps = Vec::with_capacity(live.len());
    let mut state = Vec::with_capacity(live.len());
    let mut hourglass = Vec::with_capacity(live.len());
    for &e in &live {
        let h = &m.hexes.state[e];
        hourglass.push(h.hourglass);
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
    g.cell_scalar("hourglass_energy", hourglass);
    g.cell_scalar(
        "element_id",
        live.iter().map(|&e| e as i32).collect::<Vec<i32>>(),
    );
    if let Some(asleep) = m.asleep() {
        g.cell_scalar(
            "asleep",
            live.iter()
                .map(|&e| i32::from(asleep[e]))
                .collect::<Vec<i32>>(),
        );
    }
    let disp: Vec<f64> = m
        .nodes
        .x
        .iter()
        .zip(&m.nodes.x0)
        .flat_map(|(x, x0)| sub(*x, *x0))
        .collect();
    g.point_vectors("displacement", disp);
    g.point_vectors(
        "velocity",
        m.nodes
            .v
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect::<Vec<f64>>(),
    );
    g
}

/// The live cohesive elements with their damage, if the model has fracture.
pub fn cohesive_frame(m: &Model) -> Option<Grid> {
    let c = m.cohesive.as_ref()?;
    let mut g = Grid::new(&m.nodes.x);
    let live: Vec<usize> = (0..c.state.len()).filter(|&q| c.state[q].alive).collect();
    g.add_cells(live.iter().map(|&q| c.side_a[q]), CellType::Quad);
    g.cell_scalar(
        "damage",
        live.iter()
            .map(|&q| c.state[q].damage.iter().copied().fold(0.0, f64::max))
            .collect::<Vec<f64>>(),
    );
    // Extrinsic: 1 on a face the stress has activated (a crack, open or not), 0 on an intact
    // one (the ice continuous through it); intrinsic: every face is a cohesive element.
    let extrinsic = c.is_extrinsic();
    g.cell_scalar(
        "active",
        live.iter()
            .map(|&q| i32::from(!extrinsic || c.state[q].active))
            .collect::<Vec<i32>>(),
    );
    g.cell_scalar(
        "cohesive_id",
        live.iter().map(|&q| q as i32).collect::<Vec<i32>>(),
    );
    Some(g)
}
