//! `icemill bench`: the mesher's and the step's costs on this machine, with its
//! calibration (`solve::calibrate`), reported line by line to the caller.

use std::path::Path;
use std::time::Instant;

use crate::error::Error;
use crate::mesh;
use crate::scene::Scene;

/// What `icemill bench solve` times.
pub struct BenchSolve<'a> {
    pub size: &'a str,
    pub steps: u64,
    pub repeat: u64,
    pub threads: &'a [usize],
    /// (element, fracture) pairs.
    pub cases: Vec<(&'static str, bool)>,
    /// A run directory: time the step from its last checkpoint (a real milling state)
    /// with its scene, instead of the loaded block.
    pub from: Option<&'a Path>,
}

/// `icemill bench mesh`: the mesher's time per hex at `size`, the median of `repeat` runs,
/// and the propeller generator's.
pub fn mesh(size: &str, repeat: usize, out: &mut dyn FnMut(String)) -> Result<(), Error> {
    let text = include_str!("../assets/scenes/baseline.yaml");
    let s = Scene::from_str(
        text,
        Path::new("assets/scenes/baseline.yaml"),
        &[format!("mesh.size={size}")],
    )?;
    let prop = mesh::build_propeller(&s)?;
    let block = mesh::place_block(&s, &prop);
    let mut times = Vec::new();
    let mut counts = (0, 0, 0);
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let ice = mesh::ice::mesh_block(block, s.mesh.size, true);
        times.push(t.elapsed().as_secs_f64());
        counts = (ice.hex_count(), ice.cohesive_count(), ice.node_count());
        drop(ice);
    }
    let t = Instant::now();
    let prop2 = mesh::build_propeller(&s)?;
    let t_prop = t.elapsed().as_secs_f64();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    out(format!(
        "bench mesh {size}: {} hexes, {} cohesive, {} nodes: median {:.3} s over {} runs ({:.1} ns per hex); propeller ({} triangles) {:.3} s; peak RSS {:.0} MB",
        counts.0,
        counts.1,
        counts.2,
        median,
        times.len(),
        median * 1e9 / counts.0 as f64,
        prop2.surface.triangles.len(),
        t_prop,
        crate::run::peak_rss_mb().unwrap_or(f64::NAN)
    ));
    Ok(())
}

/// `icemill bench solve`: the step's cost per hex and per stage, for each case and thread
/// count, with this machine's calibration; with `baseline`, also with the kernels that do
/// not use AVX2.
pub fn solve(b: &BenchSolve, baseline: bool, out: &mut dyn FnMut(String)) -> Result<(), Error> {
    let kernels: &[bool] = if baseline && crate::solve::simd::available() {
        &[false, true]
    } else {
        &[false]
    };
    for &base in kernels {
        crate::solve::simd::force_baseline(base);
        solve_kernels(b, out)?;
    }
    crate::solve::simd::force_baseline(false);
    out(format!(
        "peak RSS {:.0} MB",
        crate::run::peak_rss_mb().unwrap_or(f64::NAN)
    ));
    Ok(())
}

fn solve_kernels(b: &BenchSolve, out: &mut dyn FnMut(String)) -> Result<(), Error> {
    if let Some(dir) = b.from {
        return solve_from(b, dir, out);
    }
    let text = include_str!("../assets/scenes/baseline.yaml");
    let (size, steps) = (b.size, b.steps);
    let best = if b.repeat > 1 {
        format!(", fastest of {} windows", b.repeat)
    } else {
        String::new()
    };
    let cal = crate::solve::calibrate::calibrate();
    out(format!(
        "machine: {} ({} CPUs); calibration {:.1} ns per hex-step (the reference step on one thread; figures below divided by it are this machine's cost ratios)",
        cal.cpu, cal.cpus, cal.ns_per_hex_step
    ));
    out(format!(
        "bench solve {size}, {} kernels: {steps} steps after 20 warm-up{best}; ns per hex per step (bulk, cohesive per cohesive element, nodes per node)",
        crate::solve::simd::name()
    ));
    for &(element, fracture) in &b.cases {
        let effects = if fracture {
            "[crushing, erosion, fracture]"
        } else {
            "[crushing, erosion]"
        };
        let s = Scene::from_str(
            text,
            Path::new("assets/scenes/baseline.yaml"),
            &[
                format!("mesh.size={size}"),
                format!("effects={effects}"),
                format!("numerics.element={element}"),
            ],
        )?;
        let set = crate::run::build_meshes(&s)?;
        out(format!(
            "  {element} {effects}: {} hexes, {} cohesive elements, {} nodes",
            set.ice.hex_count(),
            if fracture {
                set.ice.cohesive_count()
            } else {
                0
            },
            set.ice.nodes.len()
        ));
        for &n in b.threads {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build()?;
            let (wall, c, m) = pool.install(|| -> Result<_, Error> {
                let mut m = crate::run::build_model(&s, &set)?;
                // Load the block: a downward velocity on its upper half so every kernel works.
                let zmid = 0.5 * (set.ice.block.min[2] + set.ice.block.max[2]);
                let upper: Vec<u32> = (0..m.node_count() as u32)
                    .filter(|&k| m.nodes.x0[k as usize][2] > zmid)
                    .collect();
                m.set_velocity(&upper, [0.0, 0.0, -1.0]);
                let (wall, c) = time_steps(&mut m, steps, b.repeat)?;
                Ok((wall, c, m))
            })?;
            out(report_line(element, effects, n, steps, wall, &c, &m, &cal));
        }
    }
    Ok(())
}

/// 20 warm-up steps, then the fastest of `repeat` windows of `steps`: its wall time and
/// its stages' (each stage's fastest).
fn time_steps(
    m: &mut crate::solve::Model,
    steps: u64,
    repeat: u64,
) -> Result<(f64, crate::solve::model::Counters), Error> {
    for _ in 0..20 {
        m.step()?;
    }
    let (mut wall, mut best) = (f64::INFINITY, None::<crate::solve::model::Counters>);
    for _ in 0..repeat {
        m.counters = Default::default();
        let t = Instant::now();
        for _ in 0..steps {
            m.step()?;
        }
        wall = wall.min(t.elapsed().as_secs_f64());
        let c = m.counters;
        best = Some(match best {
            None => c,
            Some(o) => crate::solve::model::Counters {
                bulk: o.bulk.min(c.bulk),
                cohesive: o.cohesive.min(c.cohesive),
                nodes: o.nodes.min(c.nodes),
                erosion: o.erosion.min(c.erosion),
                contact: o.contact.min(c.contact),
                ice_contact: o.ice_contact.min(c.ice_contact),
                thin: o.thin.min(c.thin),
                ..o
            },
        });
    }
    Ok((wall, best.unwrap_or_default()))
}

/// One case's line: the step per hex and per awake hex (sleeping ice is out of the step),
/// against the calibration, and by stage.
#[allow(clippy::too_many_arguments)]
fn report_line(
    element: &str,
    effects: &str,
    threads: usize,
    steps: u64,
    wall: f64,
    c: &crate::solve::model::Counters,
    m: &crate::solve::Model,
    cal: &crate::solve::calibrate::Calibration,
) -> String {
    let per = |d: std::time::Duration, count: usize| {
        d.as_secs_f64() * 1e9 / (steps as f64 * count.max(1) as f64)
    };
    let nc = m.cohesive.as_ref().map_or(0, |c| c.state.len());
    let cohesive = if nc > 0 {
        format!("{:>6.1}", per(c.cohesive, nc))
    } else {
        format!("{:>6}", "-")
    };
    let step_ns = wall * 1e9 / (steps as f64 * m.hex_count() as f64);
    let awake = m.hex_count() - m.sleeping_hexes();
    let awake_note = if awake < m.hex_count() {
        format!(
            ", {:.1} ns per awake hex ({} of {} awake)",
            wall * 1e9 / (steps as f64 * awake.max(1) as f64),
            awake,
            m.hex_count()
        )
    } else {
        String::new()
    };
    format!(
        "  {element:<7} {effects:<22} threads {threads}: step {step_ns:>7.1} ns/hex = {:.2} x calibration{awake_note}  (bulk {:>6.1} ns/hex, cohesive {cohesive} ns/elem, nodes {:>5.1} ns/node, contact {:>5.1}, ice-ice {:>5.1}, erosion {:>5.1}, thin {:>5.1} ns/hex; thin patches {})  {:.2} ms/step",
        step_ns / cal.ns_per_hex_step,
        per(c.bulk, m.hex_count()),
        per(c.nodes, m.node_count()),
        per(c.contact, m.hex_count()),
        per(c.ice_contact, m.hex_count()),
        per(c.erosion, m.hex_count()),
        per(c.thin, m.hex_count()),
        c.thin_patches,
        wall * 1e3 / steps as f64
    )
}

/// `icemill bench solve --from DIR`: the step of the run in `DIR` from its last
/// checkpoint, with its scene (milling as it is there: contact, fracture, sleeping ice).
fn solve_from(b: &BenchSolve, dir: &Path, out: &mut dyn FnMut(String)) -> Result<(), Error> {
    let (scene, set) = crate::run::scene_of_run(dir)?;
    let cal = crate::solve::calibrate::calibrate();
    out(format!(
        "machine: {} ({} CPUs); calibration {:.1} ns per hex-step (the reference step on one thread; figures below divided by it are this machine's cost ratios)",
        cal.cpu, cal.cpus, cal.ns_per_hex_step
    ));
    let effects = format!("[{}]", scene.effects.names().join(", "));
    for &n in b.threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build()?;
        let mut m = crate::run::model_at_checkpoint(&scene, &set, dir)?;
        if n == b.threads[0] {
            out(format!(
                "bench solve from {} at t = {:.6} s (step {}): {} hexes, {} asleep, {} cohesive, {} nodes; {} steps after 20 warm-up",
                dir.display(),
                m.time(),
                m.steps(),
                m.hex_count(),
                m.sleeping_hexes(),
                m.cohesive.as_ref().map_or(0, |c| c.state.len()),
                m.node_count(),
                b.steps
            ));
        }
        let (wall, c) = pool.install(|| time_steps(&mut m, b.steps, b.repeat))?;
        let element = match scene.numerics.element {
            crate::scene::Element::Full => "full",
            crate::scene::Element::Reduced => "reduced",
        };
        out(report_line(
            element, &effects, n, b.steps, wall, &c, &m, &cal,
        ));
    }
    Ok(())
}
