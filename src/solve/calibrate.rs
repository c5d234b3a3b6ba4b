//! What this machine is, and how fast: the CPU's name and a short, fixed reference run.
//!
//! Timings of the same run differ by 2x and more between machines of the same kind, and by
//! a third from hour to hour on one shared VM. A cost quoted alone cannot be carried to
//! another machine; a cost quoted as a ratio to a fixed reference kernel, timed on the
//! machine that ran it, can. The reference here is icemill's own step on a fixed,
//! cache-resident model, one thread: a 10 x 10 x 10 block of 3 mm fully integrated hexes
//! with a cohesive element in every internal face (SPEC's materials), crushing, fracture and
//! erosion, compressed at 1 m/s from one side. It is timed as the fastest of
//! [`WINDOWS`] windows of [`WINDOW_STEPS`] steps (about 0.3 s in all), so a passing load
//! spike on the machine does not become its speed.
//!
//! A run (`run.json`), `icemill bench` and the cost predictions record it; the docs give
//! costs as multiples of it (`ns per hex-step / calibration ns per hex-step`), which is
//! what a user scales to their own machine.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::math::Real;
use crate::mesh::ice::{Block, mesh_block};
use crate::scene::{Effects, Materials};
use crate::solve::contact::ContactSetupError;
use crate::solve::model::{Element, Model, SolverOptions};

/// Timed windows (the fastest counts) and steps in each.
pub const WINDOWS: usize = 7;
pub const WINDOW_STEPS: usize = 30;
/// The reference block: hexes per edge and their size (m).
const EDGE: usize = 10;
const SIZE: f64 = 3e-3;

/// This machine: its CPU and the reference step's cost.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Calibration {
    /// The CPU's model name (`/proc/cpuinfo`), and the logical CPUs the process may use.
    pub cpu: String,
    pub cpus: usize,
    /// The reference step's cost on one thread: ns per hex per step (fully integrated
    /// hex with fracture, 2.7 cohesive elements per hex).
    pub ns_per_hex_step: f64,
    /// The element kernels' instruction set ("avx2" or "baseline").
    pub kernels: String,
}

/// What a whole run costs per hex-step, as a multiple of the calibration, by bulk element
/// and fracture, on one thread: measured on this project's machine over milling runs of
/// the baseline (docs/performance.md). The cost of the contacts is in it; the other
/// threads divide it by [`thread_speedup`].
pub fn run_ratio(element: Element, fracture: bool) -> f64 {
    match (element, fracture) {
        (Element::Full, true) => RATIO_FULL_FRACTURE,
        (Element::Full, false) => RATIO_FULL,
        (Element::Reduced, true) => RATIO_REDUCED_FRACTURE,
        (Element::Reduced, false) => RATIO_REDUCED,
    }
}

/// The ratios of [`run_ratio`] (docs/performance.md has the runs).
const RATIO_FULL_FRACTURE: f64 = 1.0;
const RATIO_FULL: f64 = 1.0;
const RATIO_REDUCED_FRACTURE: f64 = 1.0;
const RATIO_REDUCED: f64 = 1.0;
/// With sleeping ice, what an awake hex-step costs as a multiple of the calibration: the
/// step's whole cost divided by the awake hexes, so the node pass over the held sheet,
/// the propeller contact and the scattered gathers of a thin awake band are in it.
/// Measured over whole runs of the model test's sheet, d/40 to S3 (docs/performance.md,
/// 2026-12-20).
pub const RATIO_SLEEPING_AWAKE: f64 = 1.75;
/// Measured speedup of the step on two threads over one.
const SPEEDUP_2: f64 = 1.7;

/// How much faster a run is on `threads` threads than on one: measured for two, and
/// assumed to grow as the same parallel fraction (Amdahl) beyond.
pub fn thread_speedup(threads: usize) -> f64 {
    let p = 2.0 * (1.0 - 1.0 / SPEEDUP_2);
    1.0 / ((1.0 - p) + p / threads.max(1) as f64)
}

/// Predicted wall time (s) of a run of `steps` steps over `hexes` hexes on this machine.
pub fn predict_wall(
    cal: &Calibration,
    element: Element,
    fracture: bool,
    threads: usize,
    steps: u64,
    hexes: usize,
) -> f64 {
    steps as f64 * hexes as f64 * cal.ns_per_hex_step * run_ratio(element, fracture)
        / thread_speedup(threads)
        * 1e-9
}

/// What a scene is predicted to cost on this machine ([`predict_run`]).
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The step, steps and memory over the whole ice mesh.
    pub estimate: crate::solve::estimate::Estimate,
    /// With sleeping ice, the mean share of the hexes awake over the run
    /// ([`crate::solve::model::mean_awake_share`]); `None` without.
    pub awake_share: Option<Real>,
    /// Predicted wall time (s): the steps times the hexes a step updates (the awake ones
    /// with sleeping ice) times the cost of a hex-step.
    pub wall_s: f64,
}

/// A scene's step estimate over its meshes, and its predicted wall time (s) on `threads`
/// threads of this machine. With sleeping ice (`numerics.sleep`) a step updates the awake
/// hexes only, so the wall time is charged for their mean share over the run, each at
/// [`RATIO_SLEEPING_AWAKE`] (the element updates are scaled to the share too); the memory
/// is the whole sheet's.
pub fn predict_run(
    cal: &Calibration,
    scene: &crate::scene::Scene,
    set: &crate::mesh::MeshSet,
    threads: usize,
) -> Result<Prediction, ContactSetupError> {
    let ice = &set.ice;
    let mut estimate = crate::solve::estimate::for_scene(scene, ice);
    let mut wall_s = predict_wall(
        cal,
        scene.numerics.element,
        scene.effects.fracture,
        threads,
        estimate.steps,
        ice.hex_count(),
    );
    let awake_share = match scene.numerics.sleep {
        Some(sleep) => {
            let prop = crate::solve::contact::Propeller::of_scene(scene, &set.propeller)?;
            let share =
                crate::solve::model::mean_awake_share(&prop, ice, sleep.look_ahead, scene.time.end);
            estimate.element_updates *= share;
            wall_s *= share * RATIO_SLEEPING_AWAKE;
            Some(share)
        }
        None => None,
    };
    Ok(Prediction {
        estimate,
        awake_share,
        wall_s,
    })
}

/// The CPU's model name, or "unknown".
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The reference model (deterministic: the same every time).
pub fn reference_model() -> Model {
    let n = EDGE as f64 * SIZE;
    let mesh = mesh_block(
        Block {
            min: [0.0; 3],
            max: [n; 3],
        },
        SIZE,
        true,
    );
    let mut effects = Effects::default();
    effects.crushing = true;
    effects.erosion = true;
    effects.fracture = true;
    // The reference is the intrinsic form, as it was when the calibration was defined.
    let options = SolverOptions {
        element: Element::Full,
        cohesive: crate::solve::model::CohesiveForm::Intrinsic,
        ..SolverOptions::default()
    };
    let mut m = Model::new(&mesh, &Materials::spec_defaults(), effects, options);
    let (fixed, pushed): (Vec<u32>, Vec<u32>) = {
        let mut fixed = Vec::new();
        let mut pushed = Vec::new();
        for (k, p) in m.nodes.x0.iter().enumerate() {
            if p[0] < 1e-9 {
                fixed.push(k as u32);
            } else if p[0] > n - 1e-9 {
                pushed.push(k as u32);
            }
        }
        (fixed, pushed)
    };
    m.fix_nodes(&fixed);
    m.prescribe_velocity(&pushed, [-1.0, 0.0, 0.0], [true, false, false]);
    m
}

/// Time the reference model on one thread of a pool of its own.
pub fn calibrate() -> Calibration {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let best = pool.install(|| {
        let mut m = reference_model();
        // Warm the caches and the step's lazily sized buffers.
        for _ in 0..WINDOW_STEPS {
            let _ = m.step();
        }
        let mut best = f64::INFINITY;
        for _ in 0..WINDOWS {
            let t = Instant::now();
            for _ in 0..WINDOW_STEPS {
                let _ = m.step();
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        best * 1e9 / (WINDOW_STEPS * m.hex_count()) as f64
    });
    Calibration {
        cpu: cpu_name(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        ns_per_hex_step: best,
        kernels: crate::solve::simd::name().to_string(),
    }
}
