//! `icemill study`: plan a study, predict a mesh study's cost, run its cases (each an
//! `icemill run` process, so a crash or a thread pool stays within its case) or write them
//! as a Slurm job array, and aggregate them. The plan, the rows and the tables are
//! this folder's (`study/mod.rs`, `rows.rs`, `aggregate.rs`, `passes.rs`); this file is the orchestration above mesh,
//! solve and post.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::error::Error;
use crate::io::{self, Lines, OutputError};
use crate::mesh;
use crate::post::PostError;
use crate::scene::Scene;
use crate::solve::calibrate;
use crate::study::{self, Case, Study, WindowRule, finished};

/// What kind of study, with its own options.
#[derive(Debug, Clone)]
pub enum StudyKind {
    /// The scene at each mesh size, one after the other with every core.
    Mesh { sizes: Vec<String> },
    /// Every combination of the comma lists among the overrides.
    Sweep,
    /// Copies of the scene with the block moved by `shift_nm` each.
    Scatter { copies: usize, shift_nm: f64 },
}

impl StudyKind {
    fn name(&self) -> &'static str {
        match self {
            StudyKind::Mesh { .. } => "mesh",
            StudyKind::Sweep => "sweep",
            StudyKind::Scatter { .. } => "scatter",
        }
    }
}

/// A study as the command line asks for it.
#[derive(Debug, Clone)]
pub struct StudyRequest {
    pub kind: StudyKind,
    pub scene: PathBuf,
    /// Overrides: fixed (`PATH=VALUE`) or swept (`PATH=V1,V2,...`).
    pub set: Vec<String>,
    /// The study directory (default `out/<scene name>/study-<kind>`).
    pub output: Option<PathBuf>,
    /// Key-blade DOF to aggregate (default F and M for a mesh study, Fx and My otherwise).
    pub dof: Option<Vec<String>>,
    /// The blade aggregated; `None`: each case's busiest over its window.
    pub key_blade: Option<u32>,
    pub cutoff_hz: f64,
    pub order: usize,
    /// Write the cases and a Slurm script with this many threads per task instead of
    /// running them.
    pub emit_slurm: Option<usize>,
    /// Cases at a time (default one for a mesh study, the number of cores otherwise).
    pub jobs: Option<usize>,
    pub quiet: bool,
    /// The `icemill` executable that runs each case.
    pub exe: PathBuf,
    /// How each case's window follows its motion, if it does.
    pub window: Option<WindowRule>,
    /// Set to a signal's number ([`crate::run::stop_on_signals`]): the running cases are
    /// sent SIGTERM (each writes a checkpoint and stops), no other case starts, and the
    /// study stops with [`Error::StudyStopped`].
    pub stop: Option<Arc<AtomicUsize>>,
}

/// Plan, predict, run and aggregate a study. Results go to `lines.result`, progress to
/// `lines.progress` (none with `quiet`).
pub fn study(req: StudyRequest, lines: &mut Lines) -> Result<(), Error> {
    let mut set = req.set.clone();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = match &req.kind {
        StudyKind::Mesh { sizes } => {
            set.push(format!("mesh.size={}", sizes.join(",")));
            1
        }
        StudyKind::Sweep => req.jobs.unwrap_or(cores),
        &StudyKind::Scatter { copies, shift_nm } => {
            check_scatter(copies, shift_nm, &set)?;
            let own = Scene::load(&req.scene, &set)?;
            let values =
                study::scatter_clearances(own.ice.clearance * 1e3, copies, shift_nm).join(",");
            set.push(format!("ice.clearance_mm={values}"));
            req.jobs.unwrap_or(cores)
        }
    };
    let kind = req.kind.name();
    let base = Scene::load(&req.scene, &[])?;
    let dir = req.output.clone().unwrap_or_else(|| {
        Path::new("out")
            .join(&base.name)
            .join(format!("study-{kind}"))
    });
    let dofs = req.dof.clone().unwrap_or_else(|| match req.kind {
        StudyKind::Mesh { .. } => vec!["F_N".into(), "M_Nm".into()],
        _ => vec!["Fx_N".into(), "My_Nm".into()],
    });
    let post_args = vec![
        "--cutoff".to_string(),
        req.cutoff_hz.to_string(),
        "--order".into(),
        req.order.to_string(),
    ];
    // The study and every case's scene are checked on the user's file before the study
    // directory is made: a refused study writes nothing. Its cases then run the copy.
    let mut st = Study::new(
        kind,
        &req.scene,
        &set,
        dofs,
        req.key_blade,
        post_args,
        req.window,
    )?;
    let scene = keep_scene(&dir, &req.scene, &base)?;
    st.scene = std::fs::canonicalize(&scene).map_err(|source| PostError::Read {
        path: scene.display().to_string(),
        source,
    })?;
    for note in entry_notes(&st)? {
        (lines.result)(&note);
    }
    if let Some(threads) = req.emit_slurm {
        emit_slurm(&dir, &mut st, threads, &req.exe)?;
        (lines.result)(&format!(
            "{} cases in {}; submit with: bash {} (or sbatch {}, then icemill study collect {})",
            st.cases.len(),
            dir.join("cases.txt").display(),
            dir.join("submit.sh").display(),
            dir.join("slurm.sh").display(),
            dir.display()
        ));
        return Ok(());
    }
    let mesh_study = matches!(req.kind, StudyKind::Mesh { .. });
    if mesh_study {
        predict_mesh_costs(&mut st, req.quiet, lines)?;
    }
    st.write(&dir)?;
    let threads = if jobs > 1 { Some(1) } else { None };
    let failed = run_cases(
        &dir,
        &st,
        jobs,
        threads,
        &req.exe,
        req.quiet,
        req.stop.as_deref(),
        lines,
    )?;
    let (rows, missing) = study::aggregate(&dir, &st)?;
    if mesh_study && !req.quiet {
        for r in &rows {
            if let Some(p) = r.predicted_s {
                (lines.result)(&format!(
                    "{}: predicted {:.1} s, took {:.1} s (the prediction {:+.0}% off)",
                    r.case,
                    p,
                    r.wall_s,
                    100.0 * (p / r.wall_s - 1.0)
                ));
            }
        }
    }
    aggregated(&dir, rows.len(), missing.len(), lines);
    if !failed.is_empty() {
        return Err(Error::CasesFailed(failed));
    }
    Ok(())
}

/// The study's own copy of its scene, `DIR/scene.yaml` (resolved: every default filled
/// in, file paths absolute), which its cases run: an edit of the user's file after the
/// study began cannot change the cases still to run. A study directory whose copy is of
/// another version of the scene is refused.
fn keep_scene(dir: &Path, user: &Path, base: &Scene) -> Result<PathBuf, Error> {
    let copy = dir.join("scene.yaml");
    let text = base.resolved_yaml();
    if let Ok(kept) = std::fs::read_to_string(&copy)
        && kept != text
    {
        return Err(PostError::Option(format!(
            "{}: the study there was begun from another version of {} (its copy is {}); \
             finish it with that version, or choose another `-o`",
            dir.display(),
            user.display(),
            copy.display()
        ))
        .into());
    }
    io::create_dir(dir)?;
    io::write_atomic(&copy, |w| w.write_all(text.as_bytes()))?;
    Ok(copy)
}

/// `icemill study collect DIR`: aggregate whatever cases have finished.
pub fn collect(dir: &Path, lines: &mut Lines) -> Result<(), Error> {
    let st = Study::read(dir)?;
    let (rows, missing) = study::aggregate(dir, &st)?;
    aggregated(dir, rows.len(), missing.len(), lines);
    Ok(())
}

fn aggregated(dir: &Path, rows: usize, missing: usize, lines: &mut Lines) {
    (lines.result)(&format!(
        "{rows} cases aggregated, {missing} missing; {}",
        dir.join("study.md").display()
    ));
}

fn check_scatter(copies: usize, shift_nm: f64, set: &[String]) -> Result<(), PostError> {
    if !(2..=100).contains(&copies) {
        return Err(PostError::Option(format!(
            "--copies {copies}: must be 2 to 100 (the spread needs two at least)"
        )));
    }
    if !(shift_nm.is_finite() && (1e-3..=1e3).contains(&shift_nm)) {
        return Err(PostError::Option(format!(
            "--shift-nm {shift_nm}: must be 0.001 to 1000 nm (a shift far below any \
             physical meaning, that still moves every node)"
        )));
    }
    if let Some(s) = set
        .iter()
        .find(|s| s.split_once('=').is_some_and(|(_, v)| study::is_swept(v)))
    {
        return Err(PostError::Option(format!(
            "--set {s}: a scatter study sweeps nothing but the block's position; \
             run a sweep for each value instead"
        )));
    }
    Ok(())
}

/// Predict each mesh-study case's wall time on this machine: its estimated steps times its
/// hexes times the cost of a hex-step, the machine's calibration times the measured ratio
/// of a milling run to it (see `solve::calibrate`).
fn predict_mesh_costs(st: &mut Study, quiet: bool, lines: &mut Lines) -> Result<(), Error> {
    let cal = calibrate::calibrate();
    let threads = rayon::current_num_threads();
    if !quiet {
        (lines.result)(&format!(
            "machine: {}; calibration {:.1} ns per hex-step; {threads} threads",
            cal.cpu, cal.ns_per_hex_step
        ));
    }
    for i in 0..st.cases.len() {
        let (s, set, p) = predict_case(st, &st.cases[i], &cal, threads)?;
        st.predicted_s[i] = Some(p.wall_s);
        if !quiet {
            let awake = p.awake_share.map_or(String::new(), |a| {
                format!(" ({:.1}% of them awake on average)", 100.0 * a)
            });
            (lines.result)(&format!(
                "{}: {} hexes{awake}, {} steps to {} s: predicted {:.1} s",
                st.cases[i].name,
                set.ice.hex_count(),
                p.estimate.steps,
                s.time.end,
                p.wall_s
            ));
        }
    }
    Ok(())
}

/// Run the cases that have not finished, `jobs` at a time, each an `exe run` process with
/// `threads` threads; returns the names of the cases that failed (their run.log says why).
/// Once `stop` holds a signal's number, the running cases are sent SIGTERM, no other
/// starts, and the study returns [`Error::StudyStopped`] when they have written their
/// checkpoints.
#[allow(clippy::too_many_arguments)]
pub fn run_cases(
    dir: &Path,
    study: &Study,
    jobs: usize,
    threads: Option<usize>,
    exe: &Path,
    quiet: bool,
    stop: Option<&AtomicUsize>,
    lines: &mut Lines,
) -> Result<Vec<String>, Error> {
    let todo: Vec<&Case> = study
        .cases
        .iter()
        .filter(|c| !finished(&dir.join("cases").join(&c.name)))
        .collect();
    if !quiet && todo.len() < study.cases.len() {
        (lines.progress)(&format!(
            "{} of {} cases already finished; running the other {}",
            study.cases.len() - todo.len(),
            study.cases.len(),
            todo.len()
        ));
    }
    let mut failed = Vec::new();
    let mut resumed = Vec::new();
    let mut running: Vec<(Child, &Case, Instant)> = Vec::new();
    let mut next = 0;
    let total = todo.len();
    let mut done = 0;
    // The signal that stopped the study, and the cases it stopped.
    let mut stopping = 0;
    let mut stopped = Vec::new();
    let _polling = stop.map(|_| crate::run::Polling::start());
    while (next < todo.len() && stopping == 0) || !running.is_empty() {
        let signal = stop.map_or(0, |s| s.load(Ordering::Relaxed));
        if signal != 0 && stopping == 0 {
            stopping = signal;
            for (child, _, _) in &running {
                // Each case writes a checkpoint at the end of its step and stops. One the
                // terminal's SIGINT reached already takes this as the same request.
                // SAFETY: kill(2) on a child's pid, which the child keeps until waited on.
                unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            }
            if !quiet {
                (lines.progress)(&format!(
                    "{}: stopping the {} running case(s) at their next step, each with a checkpoint",
                    crate::run::signal_name(signal as i32),
                    running.len()
                ));
            }
        }
        while stopping == 0 && running.len() < jobs.max(1) && next < todo.len() {
            let c = todo[next];
            next += 1;
            let case_dir = dir.join("cases").join(&c.name);
            // A case killed part-way continues from its last checkpoint (`run --resume`);
            // one killed before its first starts again.
            if !quiet && case_dir.join("checkpoint.bin").is_file() {
                (lines.progress)(&format!(
                    "case {}: resuming from its last checkpoint",
                    c.name
                ));
            }
            io::create_dir(&case_dir)?;
            let stderr_path = case_dir.join("stderr.txt");
            let stderr = std::fs::File::create(&stderr_path).map_err(|source| OutputError::Io {
                path: stderr_path.clone(),
                source,
            })?;
            let child = Command::new(exe)
                .args(study.run_args(c, &case_dir, threads))
                .stdout(Stdio::null())
                .stderr(Stdio::from(stderr))
                .spawn()
                .map_err(|source| Error::Spawn {
                    exe: exe.to_path_buf(),
                    source,
                })?;
            running.push((child, c, Instant::now()));
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
        let mut i = 0;
        while i < running.len() {
            let status = running[i].0.try_wait().ok().flatten();
            match status {
                Some(st) => {
                    let (_, c, start) = running.remove(i);
                    done += 1;
                    let ok = st.success() && finished(&dir.join("cases").join(&c.name));
                    // A case the signal stopped exits as the signal's (143 for SIGTERM)
                    // once its checkpoint is written; any other failure stays a failure.
                    let was_stopped = !ok
                        && stopping != 0
                        && st.code().is_some_and(|code| code > 128)
                        && dir
                            .join("cases")
                            .join(&c.name)
                            .join("checkpoint.bin")
                            .is_file();
                    if was_stopped {
                        stopped.push(c.name.clone());
                    } else if !ok {
                        failed.push(c.name.clone());
                    }
                    let from = ok
                        .then(|| resumed_at(&dir.join("cases").join(&c.name)))
                        .flatten();
                    if let Some(t) = from {
                        resumed.push(format!("{} (at t = {t:.4} s)", c.name));
                    }
                    if !quiet {
                        (lines.progress)(&format!(
                            "case {done}/{total} {}: {} in {:.1} s{}",
                            c.name,
                            if ok {
                                "done"
                            } else if was_stopped {
                                "stopped with a checkpoint"
                            } else {
                                "FAILED"
                            },
                            start.elapsed().as_secs_f64(),
                            from.map_or(String::new(), |t| format!(
                                ", resumed from its checkpoint at t = {t:.4} s"
                            ))
                        ));
                    }
                }
                None => i += 1,
            }
        }
    }
    if !resumed.is_empty() {
        (lines.result)(&format!(
            "resumed from a checkpoint: {}",
            resumed.join(", ")
        ));
    }
    if stopping != 0 {
        return Err(Error::StudyStopped {
            signal: stopping as i32,
            dir: dir.to_path_buf(),
            stopped,
            failed,
            not_started: todo[next..].iter().map(|c| c.name.clone()).collect(),
        });
    }
    Ok(failed)
}

/// The simulated time a finished case's run resumed from (its run.json), if it did.
fn resumed_at(case_dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(case_dir.join("run.json")).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["resumed_from_time_s"].as_f64()
}

/// A note for the cases whose window starts before the disc is into the ice by the
/// blades' depth ([`crate::mesh::full_engagement`]): their loads there are the entry's, not
/// steady milling's, and a run to that window is spent on them. Cases with the same
/// window, depth and speed share one note that names them all. Said before anything
/// runs; the steady-milling check of each case's post says it again from the loads.
pub fn entry_notes(study: &Study) -> Result<Vec<String>, Error> {
    // (what the note says, the cases it says it of), in the cases' order.
    let mut notes: Vec<(String, Vec<String>)> = Vec::new();
    for c in &study.cases {
        let scene = Scene::load(&study.scene, &study.overrides(c))?;
        let prop = crate::mesh::build_propeller(&scene)?;
        let start = scene.post.window[0];
        if let Some((depth, t)) = crate::mesh::full_engagement(&scene, &prop)
            && start < t
        {
            let text = format!(
                "window starts at t = {} s, before the blades are into the ice by their depth in the cut radii ({} mm, with the clearance, at {} m/s: t = {} s); the loads there are the entry's, not steady milling's: choose a window from t = {} s on",
                crate::post::num(start),
                crate::post::num(depth * 1e3),
                scene.motion.advance_mps,
                crate::post::num(t),
                crate::post::num(t)
            );
            match notes.iter_mut().find(|(said, _)| *said == text) {
                Some((_, cases)) => cases.push(c.name.clone()),
                None => notes.push((text, vec![c.name.clone()])),
            }
        }
    }
    Ok(notes
        .into_iter()
        .map(|(text, cases)| {
            let whose = if cases.len() == 1 { "its" } else { "their" };
            format!("note: {}: {whose} {text}", cases.join(", "))
        })
        .collect())
}

/// Write `cases.txt` (one case's `icemill` arguments per line, shell-quoted), `slurm.sh`
/// (a job array with one case per task running `exe`), `collect.sh` (the aggregation) and
/// `submit.sh` (submits the array, then the collect job after it) into `dir`.
///
/// The array asks for the largest case's predicted wall time and memory with a margin
/// (`--time`, `--mem`): predicted on this machine's calibration, so on a cluster whose
/// nodes are slower than the one that emits, raise them. Tasks are requeue-safe: a task
/// that is killed or requeued continues its case from the last checkpoint
/// (`run --resume`), and a finished case is skipped. Each case's prediction on `threads`
/// threads is kept in `study.json`, so that the collected table sets it against the
/// measured wall time, as a study run here does.
pub fn emit_slurm(dir: &Path, study: &mut Study, threads: usize, exe: &Path) -> Result<(), Error> {
    let (wall_s, memory_mb) = predict_all(study, threads)?;
    study.write(dir)?;
    // The tasks write their logs there before any case has run.
    io::create_dir(&dir.join("cases"))?;
    // Absolute, so that the tasks find the cases from wherever they start.
    let dir = &std::fs::canonicalize(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let minutes = (SLURM_TIME_MARGIN * wall_s / 60.0).ceil() as u64 + SLURM_TIME_EXTRA_MIN;
    let mem = ((SLURM_MEM_MARGIN * memory_mb).ceil() as u64).max(SLURM_MEM_FLOOR_MB);
    let mut lines = String::new();
    for c in &study.cases {
        let case_dir = dir.join("cases").join(&c.name);
        let args: Vec<String> = study
            .run_args(c, &case_dir, None)
            .iter()
            .map(|a| shell_quote(a))
            .collect();
        let _ = writeln!(lines, "{}", args.join(" "));
    }
    io::write_atomic(&dir.join("cases.txt"), |w| w.write_all(lines.as_bytes()))?;
    let exe = shell_quote(&exe.display().to_string());
    let n = study.cases.len();
    let qdir = shell_quote(&dir.display().to_string());
    let script = format!(
        r#"#!/usr/bin/env bash
# icemill study: {n} cases, one per array task. Submit with: bash submit.sh
# (the unfinished cases, then `icemill study collect` once every task has ended).
# Every task runs `icemill run --resume` for one line of cases.txt: a finished case is
# skipped, and a killed or requeued one continues from its last checkpoint.
# --time and --mem: the largest case's prediction on the machine that emitted this
# ({wall_min:.0} min, {memory_mb:.0} MB), times {tm} plus {te} min, and times {mm} but
# at least {floor} MB.
# --signal: SIGTERM {warn_min} min before the time limit (icemill is the batch step: exec
# below). icemill then writes a checkpoint at the end of its step and exits 143; run
# submit.sh again (it submits the unfinished cases) and the task goes on from there. The lead
# is for the finest meshes, whose checkpoints are gigabytes on a shared filesystem.
#SBATCH --job-name=icemill-study
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={threads}
#SBATCH --time={minutes}
#SBATCH --mem={mem}M
#SBATCH --signal=B:TERM@{warn_s}
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output={qdir}/cases/slurm-%A_%a.out
set -euo pipefail
ICEMILL="${{ICEMILL:-{exe}}}"
STUDY={qdir}
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$STUDY/cases.txt")
if [ -z "$line" ]; then
  echo "no case $SLURM_ARRAY_TASK_ID in $STUDY/cases.txt" >&2
  exit 1
fi
eval "set -- $line"
# $1 = run, $2 = scene, $3 = -o, $4 = the case directory
if [ -f "$4/post/post.json" ]; then
  echo "case $4 already finished"
  exit 0
fi
mkdir -p "$4"
exec "$ICEMILL" "$@" --threads "${{SLURM_CPUS_PER_TASK:-{threads}}}"
"#,
        last = n.saturating_sub(1),
        wall_min = wall_s / 60.0,
        tm = SLURM_TIME_MARGIN,
        te = SLURM_TIME_EXTRA_MIN,
        mm = SLURM_MEM_MARGIN,
        floor = SLURM_MEM_FLOOR_MB,
        warn_s = SLURM_SIGNAL_LEAD_S,
        warn_min = SLURM_SIGNAL_LEAD_S / 60,
    );
    io::write_atomic(&dir.join("slurm.sh"), |w| w.write_all(script.as_bytes()))?;
    let collect = format!(
        r#"#!/usr/bin/env bash
# Aggregate the study's finished cases and name the others (run by submit.sh once every
# task of the array has ended).
#SBATCH --job-name=icemill-collect
#SBATCH --cpus-per-task=1
#SBATCH --time=30
#SBATCH --mem=2048M
#SBATCH --output={qdir}/collect-%j.out
set -euo pipefail
ICEMILL="${{ICEMILL:-{exe}}}"
exec "$ICEMILL" study collect {qdir}
"#
    );
    io::write_atomic(&dir.join("collect.sh"), |w| w.write_all(collect.as_bytes()))?;
    let submit = format!(
        r#"#!/usr/bin/env bash
# Submit the study's unfinished cases as an array, then its collect job once every task
# has ended, however it ended (afterany: collect reports the unfinished cases by name).
# Running it again is safe: while the last submission's jobs are queued or running it
# submits nothing, and otherwise it submits only the cases that have not finished.
set -euo pipefail
cd {qdir}
if [ -f jobs.txt ]; then
  read -r last_array last_collect < jobs.txt
  if squeue -h -o %i -j "$last_array,$last_collect" 2>/dev/null | grep -q .; then
    echo "array job $last_array or collect job $last_collect is still queued or running: nothing submitted (scancel them to submit again)"
    exit 0
  fi
fi
todo=()
task=0
while IFS= read -r line; do
  eval "set -- $line"
  # $1 = run, $2 = scene, $3 = -o, $4 = the case directory
  if [ ! -f "$4/post/post.json" ]; then
    todo+=("$task")
  fi
  task=$((task + 1))
done < cases.txt
if [ "${{#todo[@]}}" -eq 0 ]; then
  echo "all {n} cases finished: nothing to run; collect with: icemill study collect {qdir}"
  exit 0
fi
list=$(IFS=,; echo "${{todo[*]}}")
array=$(sbatch --parsable --array="$list" slurm.sh)
array=${{array%%;*}}
collect=$(sbatch --parsable --dependency=afterany:"$array" collect.sh)
collect=${{collect%%;*}}
echo "$array $collect" > jobs.txt.tmp
mv jobs.txt.tmp jobs.txt
echo "array job $array (${{#todo[@]}} of {n} cases), collect job $collect"
"#
    );
    io::write_atomic(&dir.join("submit.sh"), |w| w.write_all(submit.as_bytes()))?;
    Ok(())
}

/// What the array asks for over the predictions: wall time times this, plus this many
/// minutes (the mesher, the post, a loaded node); memory times this.
const SLURM_TIME_MARGIN: f64 = 2.0;
const SLURM_TIME_EXTRA_MIN: u64 = 10;
/// The memory prediction's largest measured error is 1.42x (a d/25 case: 47 MB peak
/// against 33 MB predicted, the process's fixed part weighing most on a small mesh):
/// twice the prediction covers it with 40% to spare, and no task asks for less than the
/// floor, the fixed part and a margin on any node.
const SLURM_MEM_MARGIN: f64 = 2.0;
const SLURM_MEM_FLOOR_MB: u64 = 512;
/// How long before its time limit a task is sent SIGTERM to write its checkpoint (s);
/// inside the extra minutes above, so a case that runs as predicted never gets it.
const SLURM_SIGNAL_LEAD_S: u64 = 300;

/// Each case's predicted wall time (s) on `threads` threads, from this machine's
/// calibration and the case's mesh, kept in the study; returns the largest wall time and
/// memory (MB) over the cases.
fn predict_all(study: &mut Study, threads: usize) -> Result<(f64, f64), Error> {
    let cal = calibrate::calibrate();
    let mut worst = (0.0_f64, 0.0_f64);
    for i in 0..study.cases.len() {
        let (_, _, p) = predict_case(study, &study.cases[i], &cal, threads)?;
        study.predicted_s[i] = Some(p.wall_s);
        worst = (worst.0.max(p.wall_s), worst.1.max(p.estimate.memory_mb));
    }
    Ok(worst)
}

/// A case's scene, mesh and predicted cost on `threads` threads.
fn predict_case(
    study: &Study,
    c: &Case,
    cal: &calibrate::Calibration,
    threads: usize,
) -> Result<(Scene, mesh::MeshSet, calibrate::Prediction), Error> {
    let s = Scene::load(&study.scene, &study.overrides(c))?;
    let set = crate::run::build_meshes(&s)?;
    let p = calibrate::predict_run(cal, &s, &set, threads).map_err(|e| Error::Run(e.into()))?;
    Ok((s, set, p))
}

/// Quote for POSIX sh (shlex): bare when safe, else quoted. A nul byte, which no shell
/// argument can hold, is left in single quotes for the shell to refuse.
pub fn shell_quote(s: &str) -> String {
    shlex::try_quote(s).map_or_else(
        |_| format!("'{}'", s.replace('\'', "'\\''")),
        std::borrow::Cow::into_owned,
    )
}

#[cfg(test)]
mod tests {
    /// A case's arguments survive the shell: quoted, joined and split again as sh splits
    /// them, each comes back whole (spaces, quotes, brackets, `$`).
    #[test]
    fn quoted_arguments_split_back_as_they_were() {
        let args = [
            "--set",
            "post.window_s=[0.15, 0.2]",
            "/tmp/my runs/it's here",
            "$HOME",
            "plain",
            "",
        ];
        let line: Vec<String> = args.iter().map(|a| super::shell_quote(a)).collect();
        let back = shlex::split(&line.join(" ")).expect("splits");
        assert_eq!(back, args);
        assert_eq!(super::shell_quote("plain"), "plain");
    }
}
