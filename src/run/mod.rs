//! A run of a scene into a run directory: mesh, model, time loop, outputs, checkpoints.
//!
//! The run directory holds `scene.yaml` (the resolved scene: defaults and overrides
//! filled in), `mesh.json`, `energy.csv` (one row per output interval, appended and
//! flushed as the run goes), `loads.csv` (likewise, with a propeller), `run.log`,
//! `checkpoint.bin` (at `time.checkpoint_interval_s`), the field series `ice.pvd`,
//! `cohesive.pvd`, `propeller.pvd` with their frames in `frames/` (at
//! `time.field_interval_s`, see [`frames`]) and, at the end, `run.json`
//! (steps, wall time, grind times, counters, frame costs, peak memory).
//! `--resume DIR` rebuilds the model from `DIR/scene.yaml`, loads the checkpoint, cuts
//! `energy.csv` back to the checkpoint's time and continues; the result is bitwise the
//! same as an uninterrupted run.

mod clock;
mod files;
pub mod frames;
mod loads;
mod outputs;
mod resume;
mod signals;
mod summary;

use std::path::Path;
use std::time::Instant;

use crate::io::{self, OutputError};
use crate::mesh::{self, MeshError, MeshSet};
use crate::scene::{Scene, SceneError};
use crate::solve::calibrate;
use crate::solve::checkpoint::{self, CheckpointError, Schedule};
use crate::solve::energy::{Ledger, Watch};
use crate::solve::model::{Model, SolveError, SolverOptions};

pub use clock::{TIMING_COLUMNS, TimingRow, peak_rss_mb};
pub use files::{MeshJson, write_mesh, write_mesh_json};
pub use loads::{loads_header, loads_row};
pub use signals::{Polling, signal_name, stop_on_signals};
pub use summary::RunSummary;

use clock::{Clock, SPLIT_TIME, stop_bar};
use files::Paths;
use frames::Frames;
use outputs::Outputs;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The run stopped on a numerical event; everything written so far is intact.
    #[error("{source} (outputs up to t = {time:.6e} s are in {dir})")]
    Solve {
        #[source]
        source: SolveError,
        time: f64,
        dir: String,
    },
    #[error("{dir}: cannot resume: {message}")]
    Resume { dir: String, message: String },
    #[error(transparent)]
    Lock(#[from] io::LockError),
    #[error(
        "{dir}: holds the run of another scene (its scene.yaml differs from this one's{name}); choose another `-o`, or give --force to replace that run"
    )]
    OtherScene { dir: String, name: String },
    #[error(transparent)]
    Contact(#[from] crate::solve::contact::ContactSetupError),
    /// The test hook `abort_at_step` was reached: the run stops where it stands, its files
    /// as a kill would leave them (no end-of-run outputs).
    #[error("aborted at step {step} (--abort-at-step)")]
    Aborted { step: u64 },
    /// A signal (SIGTERM, SIGINT) asked the run to stop: it wrote a checkpoint at the end
    /// of the step it was in, and `--resume` continues it bitwise.
    #[error(
        "{dir}: stopped by {} at step {step} (t = {time:.6e} s); a checkpoint was written there: resume with `icemill run <scene> -o {dir} --resume` or `icemill solve --resume {dir}`",
        signal_name(*signal)
    )]
    Stopped {
        signal: i32,
        step: u64,
        time: f64,
        dir: String,
    },
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub quiet: bool,
    /// Test hook: stop abruptly (as a kill would: [`RunError::Aborted`], nothing more
    /// written) when this step is reached.
    pub abort_at_step: Option<u64>,
    /// Set to a signal's number ([`stop_on_signals`]): the run writes a checkpoint at the
    /// end of the step it is in and stops with [`RunError::Stopped`].
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicUsize>>,
}

/// The meshes of a scene for a solve: [`mesh::build_within`], refused before the ice is
/// allocated when the memory that solving it needs (`solve::estimate`'s model of its
/// counts) is more than this machine has available.
pub fn build_meshes(scene: &Scene) -> Result<MeshSet, MeshError> {
    let available = available_memory_mb();
    mesh::build_within(scene, |c| {
        available.map(|a| (memory_needed_mb(scene, c), a))
    })
}

/// The peak memory (MB) that solving a mesh of these counts is estimated to take, the
/// growth of milling included when the propeller crushes the ice.
pub fn memory_needed_mb(scene: &Scene, c: &mesh::MeshCounts) -> f64 {
    crate::solve::estimate::memory_mb(
        c.nodes,
        c.hexes,
        c.cohesive,
        scene.effects.crushing && scene.effects.propeller_contact,
    )
}

/// This machine's available memory (`MemAvailable` of /proc/meminfo), MB; `None` where
/// unknown.
pub fn available_memory_mb() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The model of a scene: the ice block with its lateral ends fixed, and the turning,
/// advancing propeller in contact with it when the scene names `propeller_contact`.
pub fn build_model(scene: &Scene, set: &MeshSet) -> Result<Model, RunError> {
    let options = SolverOptions {
        dt_safety: scene.time.dt_safety,
        mass_scaling_dt: scene.time.mass_scaling_dt,
        mass_scaling_ratio: scene.time.mass_scaling_ratio,
        mass_scaling_max_share: scene.time.mass_scaling_max_share,
        hourglass: scene.numerics.hourglass,
        hourglass_qh: scene.numerics.hourglass_qh,
        element: scene.numerics.element,
        cohesive: scene.numerics.cohesive,
        bulk_viscosity: (
            scene.numerics.bulk_viscosity_q1,
            scene.numerics.bulk_viscosity_q2,
        ),
        ..SolverOptions::default()
    };
    let mut m = Model::new(&set.ice, &scene.materials, scene.effects, options);
    m.fix_nodes(&set.ice.fixed_nodes);
    if scene.effects.propeller_contact {
        let prop = crate::solve::contact::Propeller::of_scene(scene, &set.propeller)?;
        let mu = scene
            .effects
            .friction
            .then_some(scene.contact.propeller_ice_friction);
        m.add_propeller(prop, mu);
        if scene.contact.ice_face_points > 0 {
            m.add_face_points(scene.contact.ice_face_points as usize);
        }
    }
    if scene.effects.ice_ice_contact {
        let mu = scene
            .effects
            .friction
            .then_some(scene.contact.ice_ice_friction);
        m.add_ice_contact(mu);
    }
    if let Some(sleep) = scene.numerics.sleep {
        m.enable_sleep(sleep.look_ahead);
    }
    Ok(m)
}

/// The scene a run directory holds and its mesh (`icemill bench solve --from`).
pub fn scene_of_run(dir: &Path) -> Result<(Scene, MeshSet), crate::error::Error> {
    let scene = Scene::load(&dir.join("scene.yaml"), &[])?;
    let set = build_meshes(&scene)?;
    Ok((scene, set))
}

/// The model of `scene` at the last checkpoint of the run in `dir` (written by this
/// scene's physics).
pub fn model_at_checkpoint(
    scene: &Scene,
    set: &MeshSet,
    dir: &Path,
) -> Result<Model, crate::error::Error> {
    let mut model = build_model(scene, set)?;
    let accept = [
        fingerprint(&scene.physics_yaml(), &model),
        fingerprint(&scene.resolved_yaml(), &model),
    ];
    checkpoint::read(&dir.join("checkpoint.bin"), &mut model, &accept).map_err(RunError::from)?;
    Ok(model)
}

fn fingerprint(scene_yaml: &str, m: &Model) -> u64 {
    let mut bytes = scene_yaml.as_bytes().to_vec();
    bytes.extend_from_slice(&(m.node_count() as u64).to_le_bytes());
    bytes.extend_from_slice(&(m.hex_count() as u64).to_le_bytes());
    checkpoint::fingerprint(&bytes)
}

/// What a run leaves in its directory besides the files every fresh run rewrites: a
/// fresh run removes them first, so that nothing of an earlier run mixes with its own.
const EARLIER_OUTPUTS: [&str; 6] = [
    "checkpoint.bin",
    "run.json",
    "report.md",
    "post",
    "frames",
    "mesh",
];

/// Take `dir` for a run of `scene`, before anything is written into it: its lock (one
/// writer at a time), and unless resuming, the check that it does not hold another
/// scene's run (`force`: replace it) and the removal of an earlier run's outputs. The
/// directory is the run's while the returned guard lives.
pub fn claim(
    dir: &Path,
    scene: &Scene,
    resume: bool,
    force: bool,
) -> Result<io::DirLock, RunError> {
    io::create_dir(dir)?;
    let lock = io::DirLock::acquire(dir)?;
    if !resume {
        if let Ok(earlier) = std::fs::read_to_string(dir.join("scene.yaml"))
            && earlier != scene.resolved_yaml()
            && !force
        {
            let name = earlier
                .lines()
                .find_map(|l| l.strip_prefix("name: "))
                .map(|n| format!(": `name: {}`", n.trim()))
                .unwrap_or_default();
            return Err(RunError::OtherScene {
                dir: dir.display().to_string(),
                name,
            });
        }
        for f in EARLIER_OUTPUTS {
            let p = dir.join(f);
            let gone = if p.is_dir() {
                std::fs::remove_dir_all(&p)
            } else {
                std::fs::remove_file(&p)
            };
            if let Err(source) = gone.or_else(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    Ok(())
                } else {
                    Err(e)
                }
            }) {
                return Err(RunError::Output(OutputError::Io { path: p, source }));
            }
        }
    }
    Ok(lock)
}

/// Run a scene into `dir` (fresh), or resume the run in `dir`. The caller holds `dir`
/// ([`claim`]).
///
/// The time loop runs on a thread of rayon's pool: called from outside it, each of the
/// step's parallel passes would be handed to the pool and waited for, two thread switches
/// per pass (about twenty passes a step); inside it, the loop's thread takes part in every
/// pass and a one-thread pool runs them inline. The passes split their work the same way
/// either way, so the results are the same bits.
pub fn run(
    scene: &Scene,
    dir: &Path,
    opts: &RunOptions,
    resume: bool,
) -> Result<RunSummary, RunError> {
    if rayon::current_thread_index().is_none() {
        return rayon::scope(|_| run_in_pool(scene, dir, opts, resume));
    }
    run_in_pool(scene, dir, opts, resume)
}

fn run_in_pool(
    scene: &Scene,
    dir: &Path,
    opts: &RunOptions,
    resume: bool,
) -> Result<RunSummary, RunError> {
    io::create_dir(dir)?;
    // What a killed run left half-written (its results are whole: every file is renamed
    // into place only once complete).
    for d in [dir.to_path_buf(), dir.join("frames"), dir.join("mesh")] {
        io::remove_stale_temporaries(&d);
    }
    let set = build_meshes(scene)?;
    let mut model = build_model(scene, &set)?;
    // A checkpoint belongs to the scene's physics: not to its end or its analysis, so a
    // run can be resumed to a later end.
    let print = fingerprint(&scene.physics_yaml(), &model);
    let paths = Paths::new(dir);
    let start = if resume {
        resume::resume(scene, dir, &paths, &mut model, print)?
    } else {
        resume::Start::fresh(scene, &set, dir, &paths, &model)?
    };
    let mut out = Outputs::open(&paths, scene, &model, resume, opts.quiet)?;
    out.say_start(scene, &model, resume.then_some(start.earlier_end))?;
    let mut frames = Frames::new(
        dir,
        model.contacts.propeller.as_ref(),
        resume.then_some(model.clock.time),
    );
    let mut schedule = start.schedule;
    if !resume {
        frames.write(&model, scene, 0)?;
        schedule.next_field = 1;
    }
    let machine = calibrate::calibrate();
    let start_time = model.clock.time;
    let lp = time_loop(
        scene,
        dir,
        opts,
        &paths,
        print,
        &mut model,
        &mut schedule,
        &mut out,
        &mut frames,
    )?;
    out.bar.finish_and_clear();
    frames.finish()?;
    let final_ledger = match lp.last {
        Some(l) => l,
        None => model.ledger(),
    };
    let summary = RunSummary::of(
        scene,
        &model,
        &frames,
        summary::Timing {
            wall_s: lp.wall.elapsed().as_secs_f64(),
            start_time,
            at_5ms: lp.at_5ms,
            wall_before: start.wall_before,
            machine,
        },
        final_ledger,
        lp.warnings,
        start.resumed_from,
    );
    // The log's; the terminal gets the command's own summary line.
    out.log(&summary.done_line())?;
    let json = serde_json::to_vec_pretty(&summary).expect("summary serialises");
    io::write_atomic(&dir.join("run.json"), |w| w.write_all(&json))?;
    Ok(summary)
}

/// What the time loop leaves: the last ledger row, the ledger's warnings, when it began
/// and where it passed [`SPLIT_TIME`] (its time and wall time then).
struct LoopEnd {
    last: Option<Ledger>,
    warnings: Vec<String>,
    wall: Instant,
    at_5ms: Option<(f64, f64)>,
}

/// Step the model to the scene's end: a row of every series at each output interval, a
/// frame at each field interval, a checkpoint at each checkpoint interval, and a stop
/// with a checkpoint when a signal asks for it.
#[allow(clippy::too_many_arguments)]
fn time_loop(
    scene: &Scene,
    dir: &Path,
    opts: &RunOptions,
    paths: &Paths,
    print: u64,
    model: &mut Model,
    schedule: &mut Schedule,
    out: &mut Outputs,
    frames: &mut Frames,
) -> Result<LoopEnd, RunError> {
    let t = &scene.time;
    let end = t.end;
    let wall = Instant::now();
    let start_time = model.clock.time;
    let mut at_5ms: Option<(f64, f64)> = None;
    let mut clock = Clock::new(&model.counters);
    let mut watch = Watch::default();
    let mut warnings = Vec::new();
    let mut last = None;
    let polling = opts.stop.as_ref().map(|_| Polling::start());
    while model.clock.time < end {
        let out_due = model.clock.time >= schedule.next_output as f64 * t.output_interval;
        let res = if out_due {
            model.step_with_ledger().map(Some)
        } else {
            model.step().map(|_| None)
        };
        match res {
            Err(source) => {
                let _ = out.say(&format!("error: {source}"));
                stop_bar(&out.bar);
                // The frames up to the error are worth having.
                let _ = frames.finish();
                return Err(RunError::Solve {
                    source,
                    time: model.clock.time,
                    dir: dir.display().to_string(),
                });
            }
            Ok(Some(l)) => {
                schedule.next_output = (l.time / t.output_interval).floor() as u64 + 1;
                out.rows(model, scene, &l, &mut clock)?;
                for w in watch.check(&l) {
                    out.say(&format!("warning: {w}"))?;
                    warnings.push(w);
                }
                last = Some(l);
            }
            Ok(None) => {}
        }
        if !model.erosion_notes.is_empty() {
            for n in std::mem::take(&mut model.erosion_notes) {
                out.log(&format!("note: {n}"))?;
            }
        }
        if model.clock.time >= schedule.next_field as f64 * t.field_interval {
            frames.write(model, scene, schedule.next_field)?;
            schedule.next_field = (model.clock.time / t.field_interval).floor() as u64 + 1;
        }
        if model.clock.time >= schedule.next_checkpoint as f64 * t.checkpoint_interval {
            schedule.next_checkpoint =
                (model.clock.time / t.checkpoint_interval).floor() as u64 + 1;
            frames.sync()?;
            checkpoint::write(&paths.checkpoint, model, schedule, print)?;
        }
        if at_5ms.is_none() && model.clock.time >= SPLIT_TIME && start_time < SPLIT_TIME {
            at_5ms = Some((model.clock.time, wall.elapsed().as_secs_f64()));
        }
        if model.clock.step % 256 == 0 {
            out.progress(model);
        }
        if opts.abort_at_step == Some(model.clock.step) {
            return Err(RunError::Aborted {
                step: model.clock.step,
            });
        }
        let signal = opts
            .stop
            .as_ref()
            .map_or(0, |s| s.load(std::sync::atomic::Ordering::Relaxed));
        if signal != 0 && model.clock.time < end {
            stop_bar(&out.bar);
            frames.sync()?;
            checkpoint::write(&paths.checkpoint, model, schedule, print)?;
            let e = RunError::Stopped {
                signal: signal as i32,
                step: model.clock.step,
                time: model.clock.time,
                dir: dir.display().to_string(),
            };
            out.log(&format!("stopped: {e}"))?;
            return Err(e);
        }
    }
    drop(polling);
    Ok(LoopEnd {
        last,
        warnings,
        wall,
        at_5ms,
    })
}
