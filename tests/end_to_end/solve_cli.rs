//! `icemill solve` end to end: run directory, ledger output, kill and resume.

use crate::common;

use crate::common::{icemill, signal, spawn_icemill, text};
use std::process::Output;

/// A small, quick scene: the baseline on a d/40 (7.5 mm) mesh for 4 ms: the first blade
/// enters the ice after about 2.5 ms and mills it, under gravity, with ice-ice contact.
const SETS: [&str; 8] = [
    "mesh.size=d/40",
    "ice.length_y_mm=120",
    "effects=[crushing, erosion, fracture, propeller_contact, friction, ice_ice_contact, gravity]",
    "time.end_s=4.0e-3",
    "time.output_interval_s=1.0e-4",
    "time.checkpoint_interval_s=5.0e-4",
    "time.field_interval_s=1.0e-3",
    "post.window_s=[0, 4.0e-3]",
];

/// `icemill run` of the baseline into `dir`, quiet, with `--set` for each of `sets`.
fn run_args(dir: &std::path::Path, sets: &[&str]) -> Vec<String> {
    let mut a = vec![
        "run".to_string(),
        "assets/scenes/baseline.yaml".into(),
        "-o".into(),
        dir.display().to_string(),
        "--quiet".into(),
    ];
    for s in sets {
        a.extend(["--set".into(), s.to_string()]);
    }
    a
}

fn solve(dir: &std::path::Path, extra: &[&str]) -> Output {
    common::solve_baseline(dir, &SETS, extra)
}

#[test]
fn a_killed_run_resumes_to_the_same_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let o = solve(&whole, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in [
        "scene.yaml",
        "mesh.json",
        "energy.csv",
        "loads.csv",
        "run.log",
        "checkpoint.bin",
        "run.json",
    ] {
        assert!(whole.join(f).exists(), "{f} missing");
    }
    let a = std::fs::read_to_string(whole.join("energy.csv")).unwrap();
    let rows: Vec<&str> = a.lines().collect();
    assert!(rows[0].starts_with("time_s,kinetic_J"));
    assert_eq!(rows.len(), 1 + 40, "one row per output interval");
    // The propeller and gravity did work, the ice crushed, and the ledger closed.
    let last: Vec<f64> = rows
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |name: &str| {
        let i = rows[0].split(',').position(|c| c == name).expect(name);
        last[i]
    };
    assert!(col("external_work_J") > 0.0, "external work");
    assert!(col("plastic_J") > 0.0, "plastic (crushing) energy");
    let balance = col("balance_error");
    assert!(balance.abs() < 0.05, "balance error {balance}");
    // Loads: exactly zero before the first blade reaches the ice, then a blade carries load.
    let loads = std::fs::read_to_string(whole.join("loads.csv")).unwrap();
    let lrows: Vec<Vec<f64>> = loads
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lrows.len(), 40);
    let total = loads
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "total_F_N")
        .expect("a total_F_N column");
    assert!(
        lrows
            .iter()
            .filter(|r| r[0] < 1.5e-3)
            .all(|r| r[1..].iter().all(|&v| v == 0.0)),
        "loads before contact"
    );
    assert!(
        lrows.iter().any(|r| r[total] > 0.0),
        "no load after the blade entered"
    );

    // Kill it part-way (after a checkpoint and a few more rows), then resume.
    let cut = tmp.path().join("cut");
    let o = solve(&cut, &["--abort-at-step", "1300"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(!cut.join("run.json").exists());
    let partial = std::fs::read_to_string(cut.join("energy.csv")).unwrap();
    assert!(partial.lines().count() < rows.len());
    // A checkpoint changed after it was written is refused by name, exit 2: one byte of
    // one f64 in the middle (a plausible value, which used to resume silently), the last
    // byte, or another format's magic. The run directory is left as it was.
    let ckpt = cut.join("checkpoint.bin");
    let good = std::fs::read(&ckpt).unwrap();
    let resume = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
            .args(["solve", "--resume", cut.to_str().unwrap(), "--quiet"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let mid = good.len() / 2;
    let last_byte = good.len() - 1;
    for (what, at, want) in [
        ("a byte in the middle", Some(mid), "checksum does not match"),
        ("the checksum", Some(last_byte), "checksum does not match"),
        (
            "the format",
            None,
            "format 7, written by another icemill version",
        ),
    ] {
        let mut bad = good.clone();
        match at {
            Some(i) => bad[i] ^= 0x01,
            // Another version's magic: `ICEMILL-CKPT-7` (the version ends at the newline).
            None => {
                let nl = bad.iter().position(|&c| c == b'\n').unwrap();
                bad.splice(13..nl, b"7".iter().copied());
            }
        }
        std::fs::write(&ckpt, &bad).unwrap();
        let o = resume();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains("checkpoint.bin") && err.contains(want),
            "{what}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(cut.join("energy.csv")).unwrap(),
            partial,
            "{what}: a refused resume changed the run"
        );
    }
    std::fs::write(&ckpt, &good).unwrap();
    // The resumed part runs the element kernels without AVX2: the same IEEE operations
    // lane by lane, so the same bits (see solve::simd).
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
        .args(["solve", "--resume", cut.to_str().unwrap(), "--quiet"])
        .env("ICEMILL_NO_SIMD", "1")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let b = std::fs::read_to_string(cut.join("energy.csv")).unwrap();
    assert_eq!(
        a, b,
        "resumed run (baseline kernels) differs from the uninterrupted one"
    );
    let lb = std::fs::read_to_string(cut.join("loads.csv")).unwrap();
    assert_eq!(loads, lb, "resumed loads differ");
    let ja: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("run.json")).unwrap()).unwrap();
    let jb: serde_json::Value =
        serde_json::from_slice(&std::fs::read(cut.join("run.json")).unwrap()).unwrap();
    assert_eq!(ja["steps"], jb["steps"]);
    assert_eq!(ja["final_ledger"], jb["final_ledger"]);
    assert!(jb["resumed_from_step"].as_u64().unwrap() > 0);
    assert_eq!(jb["kernels"], "baseline");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert_eq!(ja["kernels"], "avx2");
    }
    // The field series: the same frames at the same times, the last one the same bytes.
    for pvd in ["ice.pvd", "cohesive.pvd", "propeller.pvd"] {
        let pa = std::fs::read_to_string(whole.join(pvd)).unwrap();
        assert_eq!(pa, std::fs::read_to_string(cut.join(pvd)).unwrap(), "{pvd}");
        assert_eq!(
            pa.matches("<DataSet").count(),
            1 + 4,
            "{pvd}: t = 0 and every ms"
        );
    }
    let last = "frames/ice_00004.vtu";
    assert_eq!(
        std::fs::read(whole.join(last)).unwrap(),
        std::fs::read(cut.join(last)).unwrap()
    );
}

#[test]
fn resume_without_a_checkpoint_and_bad_scenes_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let o = icemill(&["solve", "--resume", tmp.path().to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("scene.yaml"),
        "{}",
        text(&o.stderr)
    );
    let o = icemill(&[
        "solve",
        "assets/scenes/baseline.yaml",
        "--set",
        "time.end_s=-1",
        "-o",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("`time.end_s` = -1"));
    assert!(!tmp.path().join("x").exists());
}

/// A run killed before its first checkpoint cannot be resumed: the refusal says so (not
/// "cannot read the checkpoint: No such file"), tells how to start again, and is the
/// user's to fix (exit 2); the command it gives works.
#[test]
fn a_resume_before_the_first_checkpoint_says_how_to_start_again() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("early");
    let o = solve(&dir, &["--abort-at-step", "20"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(!dir.join("checkpoint.bin").exists());
    let d = dir.to_str().unwrap();
    let o = icemill(&["solve", "--resume", d, "--quiet"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no checkpoint yet") && err.contains("start it again"),
        "{err}"
    );
    let scene = dir.join("scene.yaml");
    let o = icemill(&["solve", scene.to_str().unwrap(), "-o", d, "--quiet"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// A run directory has one writer: a second run into it while the first is alive is
/// refused (exit 2, naming the first's process); once the first is killed its lock is
/// stale and the next run takes the directory. A fresh run into a directory that holds
/// another scene's run is refused unless `--force`, which replaces that run whole: none
/// of the earlier run's frames, checkpoint or report is left to mix with the new one's.
#[test]
fn a_run_directory_has_one_writer_and_one_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("shared");
    let d = dir.to_str().unwrap();
    let mut args: Vec<String> = ["solve", "assets/scenes/baseline.yaml", "-o", d, "--quiet"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for s in SETS {
        args.push("--set".into());
        args.push(s.into());
    }
    // The first run, long enough to be alive during the second.
    let mut first = std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
        .args(&args)
        .args(["--set", "time.end_s=1.0", "--set", "post.window_s=[0, 1.0]"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .spawn()
        .unwrap();
    let lock = dir.join("icemill.lock");
    let mut waited = 0;
    // Its lock is taken first; its scene is written once the model is built.
    while !(lock.is_file() && dir.join("energy.csv").is_file()) {
        std::thread::sleep(std::time::Duration::from_millis(20));
        waited += 1;
        assert!(waited < 3000, "the first run never took its lock");
    }
    let o = solve(&dir, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("another icemill (process {})", first.id())),
        "{err}"
    );
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(lock.is_file(), "a killed run leaves its lock");
    // Stale: taken over. This run is another scene (its end time): refused without force.
    let o = solve(&dir, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("holds the run of another scene"), "{err}");
    // A frame of the earlier run (it may have been killed before its first).
    std::fs::create_dir_all(dir.join("frames")).unwrap();
    std::fs::write(dir.join("frames").join("ice_00099.vtu"), "earlier").unwrap();
    let o = solve(&dir, &["--force"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(!lock.exists(), "a finished run releases its lock");
    assert!(!dir.join("frames/ice_00099.vtu").exists());
    // The same scene again: a fresh run of it needs no force.
    let o = solve(
        &dir,
        &[
            "--set",
            "time.end_s=1.0e-3",
            "--set",
            "post.window_s=[0, 1.0e-3]",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "another end time is another scene"
    );
    let o = solve(&dir, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// `run --resume` with a later `time.end_s` goes on from the last checkpoint: a run to
/// 2 ms extended to 4 ms is bitwise the run straight to 4 ms (ledger, loads, steps), its
/// directory's scene and post say 4 ms, and its log says what was extended. An end before
/// the last checkpoint, or another physics, is refused (exit 2) and leaves the run as it
/// was.
#[test]
fn a_finished_run_resumed_to_a_later_end_is_the_longer_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |dir: &std::path::Path, end: &str, extra: &[&str]| {
        let mut a = run_args(dir, &SETS[..SETS.len() - 1]);
        a.extend([
            "--set".into(),
            format!("time.end_s={end}"),
            "--set".into(),
            format!("post.window_s=[0, {end}]"),
        ]);
        a.extend(extra.iter().map(|s| s.to_string()));
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        icemill(&a)
    };
    let whole = tmp.path().join("whole");
    let o = run(&whole, "4.0e-3", &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let longer = tmp.path().join("longer");
    let o = run(&longer, "2.0e-3", &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let short_energy = std::fs::read_to_string(longer.join("energy.csv")).unwrap();
    assert_eq!(short_energy.lines().count(), 1 + 20);
    // Refused: an end before the last checkpoint (at 2 ms), and another rotation.
    for (end, extra, want) in [
        ("1.0e-3", &[][..], "past the new `time.end_s`"),
        (
            "2.0e-3",
            &["--set", "motion.rotation_rps=6"][..],
            "another scene",
        ),
    ] {
        let mut a = vec!["--resume"];
        a.extend_from_slice(extra);
        let o = run(&longer, end, &a);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{end} {extra:?}: {err}");
        assert!(err.contains(want), "{end} {extra:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(longer.join("energy.csv")).unwrap(),
            short_energy,
            "{end} {extra:?}: a refused resume changed the run"
        );
    }
    let o = run(&longer, "4.0e-3", &["--resume"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["energy.csv", "loads.csv", "scene.yaml"] {
        assert_eq!(
            std::fs::read_to_string(whole.join(f)).unwrap(),
            std::fs::read_to_string(longer.join(f)).unwrap(),
            "{f}: the extended run differs from the run straight to 4 ms"
        );
    }
    let json = |d: &std::path::Path, f: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.join(f)).unwrap()).unwrap()
    };
    let (a, b) = (json(&whole, "run.json"), json(&longer, "run.json"));
    assert_eq!(a["steps"], b["steps"]);
    assert_eq!(a["final_ledger"], b["final_ledger"]);
    assert_eq!(
        json(&longer, "post/post.json")["window_s"],
        serde_json::json!([0.0, 0.004])
    );
    let log = std::fs::read_to_string(longer.join("run.log")).unwrap();
    assert!(
        log.contains("to time.end_s = 0.004 s (was 0.002 s)"),
        "{log}"
    );
}

/// SIGTERM (a cluster's time limit, `kill`) or SIGINT (Ctrl-C) stops a run at the end of
/// its step with a checkpoint there, exit 128 + the signal, and a message that says how to
/// resume; the resumed run is bitwise the uninterrupted one. Here the scene's own
/// checkpoints come later than the end, so the only checkpoint is the signal's.
#[test]
fn a_signal_stops_a_run_with_a_checkpoint_it_resumes_from_bitwise() {
    let tmp = tempfile::tempdir().unwrap();
    let args = |dir: &std::path::Path| {
        let mut a = run_args(dir, &SETS);
        a.extend(["--set".into(), "time.checkpoint_interval_s=1.0".into()]);
        a
    };
    let whole = tmp.path().join("whole");
    let a = args(&whole);
    let o = icemill(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o.stderr));
    for (sig, code, name) in [
        (libc::SIGTERM, 143, "SIGTERM"),
        (libc::SIGINT, 130, "SIGINT"),
    ] {
        let cut = tmp.path().join(name);
        let a = args(&cut);
        let mut child = common::spawn_icemill(&a.iter().map(String::as_str).collect::<Vec<_>>());
        common::wait_for_rows(&mut child, &cut.join("energy.csv"), 10);
        common::signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        assert!(
            err.contains(&format!("stopped by {name}")) && err.contains("--resume"),
            "{name}: {err}"
        );
        assert!(
            cut.join("checkpoint.bin").is_file(),
            "{name}: no checkpoint"
        );
        assert!(
            !cut.join("run.json").exists(),
            "{name}: a stopped run is not finished"
        );
        assert!(
            !cut.join("icemill.lock").exists(),
            "{name}: the lock is left"
        );
        let rows = std::fs::read_to_string(cut.join("energy.csv"))
            .unwrap()
            .lines()
            .count();
        assert!(
            rows < 41,
            "{name}: the signal came after the end ({rows} rows)"
        );
        let log = std::fs::read_to_string(cut.join("run.log")).unwrap();
        assert!(log.contains("stopped: "), "{name}: {log}");
        // Resumed to the end: the same bits as the run never stopped.
        let mut a = args(&cut);
        a.push("--resume".into());
        let o = icemill(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        for f in ["energy.csv", "loads.csv", "ice.pvd"] {
            assert_eq!(
                std::fs::read(whole.join(f)).unwrap(),
                std::fs::read(cut.join(f)).unwrap(),
                "{name}: {f} of the resumed run differs"
            );
        }
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(cut.join("run.json")).unwrap()).unwrap();
        assert!(j["resumed_from_step"].as_u64().unwrap() > 0, "{name}");
    }
}

/// With contact points on the ice's faces (`contact.ice_face_points`), a run on one
/// thread and the same run on two, killed after its checkpoint and resumed, have the same
/// bits: the points' candidates, stick forces, flags and offsets are in the checkpoint,
/// and their pass sums in a fixed order.
#[test]
fn a_run_with_face_points_resumes_to_the_same_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let fp = ["--set", "contact.ice_face_points=2"];
    let whole = tmp.path().join("whole");
    let mut extra = fp.to_vec();
    extra.extend(["--threads", "1"]);
    let o = solve(&whole, &extra);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cut = tmp.path().join("cut");
    let mut extra = fp.to_vec();
    extra.extend(["--threads", "2", "--abort-at-step", "1700"]);
    let o = solve(&cut, &extra);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let o = icemill(&[
        "solve",
        "--resume",
        cut.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["energy.csv", "loads.csv"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap(),
            "{f} of the resumed run differs"
        );
    }
    // The points took part: the loads differ from the nodes' alone.
    let nodes = tmp.path().join("nodes");
    let o = solve(&nodes, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_ne!(
        std::fs::read(nodes.join("loads.csv")).unwrap(),
        std::fs::read(whole.join("loads.csv")).unwrap(),
        "the face points changed nothing"
    );
}

/// Outside the time loop a signal ends `icemill run` at once, as by default: SIGTERM
/// while it writes a big mesh kills it within seconds (not after the mesh, the model and a
/// first step, with a checkpoint), and what it wrote is whole (every file renamed into
/// place; no temporary file left).
#[test]
fn a_signal_outside_the_time_loop_ends_the_run_at_once() {
    use std::os::unix::process::ExitStatusExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    let mut child = spawn_icemill(&[
        "run",
        "assets/scenes/quick.yaml",
        "--set",
        "mesh.size=d/200",
        "-o",
        d,
        "--quiet",
    ]);
    // The mesh directory: the run is meshing (its handlers are set before).
    let start = std::time::Instant::now();
    while !dir.join("mesh").is_dir() {
        assert!(child.try_wait().unwrap().is_none(), "ended before meshing");
        assert!(start.elapsed().as_secs() < 60, "never began to mesh");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    signal(&child, libc::SIGTERM);
    let sent = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            sent.elapsed().as_secs() < 10,
            "still running 10 s after SIGTERM"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    assert_eq!(status.signal(), Some(libc::SIGTERM), "{status}");
    assert!(!dir.join("checkpoint.bin").exists());
    // What it was writing is a temporary file of its own, which the next run there
    // removes; every file under its final name is whole.
    let temp = format!(".tmp-{}", child.id());
    let mut temps = 0;
    for entry in std::fs::read_dir(dir.join("mesh")).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().into_string().unwrap();
        if name.ends_with(&temp) {
            temps += 1;
            continue;
        }
        assert!(
            ["ice.vtu", "cohesive.vtu", "propeller.stl", "propeller.vtu"].contains(&name.as_str()),
            "{name}"
        );
        let text = std::fs::read(entry.path()).unwrap();
        let tail = String::from_utf8_lossy(&text[text.len().saturating_sub(64)..]).into_owned();
        assert!(
            tail.contains("</VTKFile>") || tail.contains("endsolid") || name.ends_with(".stl"),
            "{name} is not whole: ...{tail}"
        );
    }
    assert_eq!(
        icemill::io::remove_stale_temporaries(&dir.join("mesh")),
        temps
    );
}

/// Every file of a run directory, by name, with its bytes.
fn contents(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().into_string().unwrap(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// A resume proves, before it changes anything, that the checkpoint lies within its run
/// (not a longer run's of the same scene, which would end the run past its end with its
/// CSVs short of it) and that the run's CSVs reach the checkpoint (rows lost after it
/// would leave a gap): either refused by name, exit 2, every file as it was.
#[test]
fn a_resume_refuses_a_checkpoint_past_its_run_or_beyond_its_rows_and_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let long = tmp.path().join("long");
    let o = solve(&long, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let short = tmp.path().join("short");
    let o = solve(
        &short,
        &[
            "--set",
            "time.end_s=2.0e-3",
            "--set",
            "post.window_s=[0, 2.0e-3]",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::copy(long.join("checkpoint.bin"), short.join("checkpoint.bin")).unwrap();
    for (dir, damage, want) in [
        (&short, None, "past this run's `time.end_s`"),
        (&long, Some("energy.csv"), "energy.csv: its rows end at"),
        (&long, Some("loads.csv"), "loads.csv: its rows end at"),
    ] {
        let whole = damage.map(|file| {
            let p = dir.join(file);
            let text = std::fs::read_to_string(&p).unwrap();
            let kept: String = text
                .lines()
                .take(1 + 18)
                .map(|l| format!("{l}\n"))
                .collect();
            std::fs::write(&p, kept).unwrap();
            (p, text)
        });
        let before = contents(dir);
        let o = icemill(&["solve", "--resume", dir.to_str().unwrap(), "--quiet"]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{want}: {err}");
        assert!(err.contains(want), "{want}: {err}");
        assert!(
            contents(dir) == before,
            "{want}: the refused resume changed files"
        );
        if let Some((p, text)) = whole {
            std::fs::write(p, text).unwrap();
        }
    }
    // A directory where the checkpoint should be: the run directory's fault, exit 2.
    let odd = tmp.path().join("odd");
    std::fs::create_dir_all(odd.join("checkpoint.bin")).unwrap();
    std::fs::copy(short.join("scene.yaml"), odd.join("scene.yaml")).unwrap();
    let o = icemill(&["solve", "--resume", odd.to_str().unwrap(), "--quiet"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("checkpoint.bin"), "{err}");
    // loads.csv gone: refused before energy.csv is cut back to the checkpoint.
    let kept = std::fs::read(long.join("loads.csv")).unwrap();
    std::fs::remove_file(long.join("loads.csv")).unwrap();
    let before = contents(&long);
    let o = icemill(&["solve", "--resume", long.to_str().unwrap(), "--quiet"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("loads.csv"), "{err}");
    assert!(
        contents(&long) == before,
        "the refused resume changed files"
    );
    std::fs::write(long.join("loads.csv"), kept).unwrap();
}

/// Each blade's contact by side (`bladeK_back_contact_nodes`, `_face_`, `_edge_`, and the
/// force on each): the sides' nodes add up to the blade's nodes in contact, the sides'
/// forces to at least the blade's force (|a + b + c| <= |a| + |b| + |c|) and each to no
/// more than their sum; and a blade in the ice meets it on more than one side.
#[test]
fn the_contact_by_side_adds_up_to_the_blades_contact() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let o = solve(&dir, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = std::fs::read_to_string(dir.join("loads.csv")).unwrap();
    let mut lines = s.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    let (mut rows, mut touched, mut sides_seen) = (0, 0, [false; 3]);
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        rows += 1;
        for k in 0..4 {
            let at = |s: &str| v[col(&format!("blade{k}_{s}"))];
            let nodes = ["back", "face", "edge"].map(|s| at(&format!("{s}_contact_nodes")));
            let forces = ["back", "face", "edge"].map(|s| at(&format!("{s}_F_N")));
            let (n, f) = (at("contact_nodes"), at("F_N"));
            let sum_n: f64 = nodes.iter().sum();
            assert!(
                (sum_n - n).abs() <= 1e-5 * n.max(1.0),
                "blade {k}: {nodes:?} against {n}"
            );
            let sum_f: f64 = forces.iter().sum();
            assert!(
                sum_f >= f * (1.0 - 1e-5) - 1e-9,
                "blade {k}: {forces:?} against {f}"
            );
            if n > 0.0 {
                touched += 1;
                for i in 0..3 {
                    sides_seen[i] |= nodes[i] > 0.0;
                }
            }
        }
    }
    assert!(
        rows > 10 && touched > 3,
        "{rows} rows, {touched} in contact"
    );
    assert!(
        sides_seen.iter().filter(|&&s| s).count() >= 2,
        "the sides that met the ice: {sides_seen:?}"
    );
}
