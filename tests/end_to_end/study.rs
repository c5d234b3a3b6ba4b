//! `icemill study` on a coarse, short scene: a 2 x 2 sweep makes four run directories, the
//! aggregate table and plots; a killed study reruns only its unfinished cases; the mesh
//! study's table has one row per size with differences against the finest; the emitted
//! Slurm script is valid shell, runs a case as an array task would, and `collect`
//! aggregates what has finished.

use crate::common;

use crate::common::{icemill, text};
use std::path::Path;

/// The quick scene on a short block for 3 ms: blade 0 enters the ice at 2.3 ms.
const SMALL: [&str; 4] = [
    "ice.length_y_mm=120",
    "time.end_s=3e-3",
    "post.window_s=[0, 3e-3]",
    "time.field_interval_s=1.5e-3",
];

fn study(kind: &str, dir: &Path, extra: &[&str]) -> std::process::Output {
    let a = study_args(kind, dir, extra);
    icemill(&a.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The arguments of [`study`].
fn study_args(kind: &str, dir: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "study",
        kind,
        "assets/scenes/quick.yaml",
        "-o",
        dir.to_str().unwrap(),
        "--cutoff",
        "1000",
    ]
    .map(String::from)
    .to_vec();
    for s in SMALL {
        a.extend(["--set".into(), s.into()]);
    }
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// `icemill study sweep` of `assets/scenes/SCENE.yaml` into `dir`, each of `sets` a
/// `--set`, then `extra`, emitted for Slurm (nothing runs).
fn emit_sweep(scene: &str, dir: &Path, sets: &[&str], extra: &[&str]) -> std::process::Output {
    let scene = format!("assets/scenes/{scene}.yaml");
    let mut a = vec![
        "study",
        "sweep",
        scene.as_str(),
        "-o",
        dir.to_str().unwrap(),
    ];
    for s in sets {
        a.extend(["--set", s]);
    }
    a.extend(extra);
    a.extend(["--emit", "slurm"]);
    icemill(&a)
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let s = std::fs::read_to_string(path).unwrap();
    let mut l = s.lines();
    let head = l.next().unwrap().split(',').map(String::from).collect();
    (
        head,
        l.map(|r| r.split(',').map(String::from).collect())
            .collect(),
    )
}

fn field<'a>(t: &'a (Vec<String>, Vec<Vec<String>>), row: usize, name: &str) -> &'a str {
    let k =
        t.0.iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name}"));
    &t.1[row][k]
}

#[test]
fn a_two_by_two_sweep_aggregates_and_a_killed_study_reruns_only_what_is_missing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let sweep = [
        "--set",
        "motion.rotation_rps=4,6",
        "--set",
        "ice.cutting_depth_mm=28,35",
        "--set",
        "time.checkpoint_interval_s=1e-3",
        "--jobs",
        "2",
    ];
    let o = study("sweep", &dir, &sweep);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let names = [
        "rotation_rps=4_cutting_depth_mm=28",
        "rotation_rps=4_cutting_depth_mm=35",
        "rotation_rps=6_cutting_depth_mm=28",
        "rotation_rps=6_cutting_depth_mm=35",
    ];
    for n in names {
        let c = dir.join("cases").join(n);
        assert!(
            c.join("post/post.json").is_file() && c.join("report.md").is_file(),
            "{n}"
        );
        // Each case ran with its own values.
        let scene = std::fs::read_to_string(c.join("scene.yaml")).unwrap();
        let rps = if n.contains("rps=4") { "4.0" } else { "6.0" };
        assert!(
            scene.contains(&format!("rotation_rps: {rps}")),
            "{n}: {scene}"
        );
    }
    let t = table(&dir.join("study.csv"));
    assert_eq!(t.1.len(), 4);
    // No case has the scene's own values (5 rps is not swept): the base is the first
    // case. Percent of base is each mean over the base's (undefined when the base's is 0).
    let num = |r: usize, n: &str| field(&t, r, n).parse::<f64>().unwrap();
    assert!(
        (0..4).any(|r| num(r, "F_N_mean") > 0.0),
        "no case reached the ice"
    );
    for d in ["Fx_N", "My_Nm", "F_N"] {
        let b = num(0, &format!("{d}_mean"));
        for r in 0..4 {
            let p = num(r, &format!("{d}_mean_pct_of_base"));
            if b == 0.0 {
                assert!(p.is_nan() || p.is_infinite(), "{d}: {p} of a zero base");
            } else {
                let expect = 100.0 * num(r, &format!("{d}_mean")) / b;
                assert!(
                    (p - expect).abs() < 1e-3 * expect.abs().max(1.0),
                    "{d}: {p} vs {expect}"
                );
            }
        }
    }
    for p in [
        "sweep_Fx_N_mean",
        "sweep_My_Nm_std",
        "sweep_force_over_angle",
    ] {
        let b = std::fs::read(dir.join("plots").join(format!("{p}.png"))).unwrap();
        assert_eq!(&b[..4], b"\x89PNG");
    }
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("4 of 4 cases finished"));

    // Kill: one case unfinished. The rerun runs it alone and leaves the others.
    let unfinished = dir.join("cases").join(names[2]);
    std::fs::remove_file(unfinished.join("post/post.json")).unwrap();
    let kept = dir.join("cases").join(names[0]).join("run.json");
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    let o = study("sweep", &dir, &sweep);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("3 of 4 cases already finished"), "{err}");
    assert_eq!(err.matches("done in").count(), 1, "{err}");
    assert_eq!(
        std::fs::metadata(&kept).unwrap().modified().unwrap(),
        before
    );
    assert!(unfinished.join("post/post.json").is_file());

    // Killed part-way, after its checkpoint at 2 ms: the study continues the case from
    // it, says so, and its results are the uninterrupted run's, bitwise.
    let whole: Vec<Vec<u8>> = ["loads.csv", "energy.csv"]
        .iter()
        .map(|f| std::fs::read(unfinished.join(f)).unwrap())
        .collect();
    let scene = tmp.path().join("case.yaml");
    std::fs::copy(unfinished.join("scene.yaml"), &scene).unwrap();
    std::fs::remove_dir_all(&unfinished).unwrap();
    let o = icemill(&[
        "solve",
        scene.to_str().unwrap(),
        "-o",
        unfinished.to_str().unwrap(),
        "--quiet",
        "--abort-at-step",
        "1000",
    ]);
    assert!(!o.status.success(), "the hook stops the run");
    assert!(unfinished.join("checkpoint.bin").is_file());
    let o = study("sweep", &dir, &sweep);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("resuming from its last checkpoint"), "{err}");
    assert!(
        err.contains("resumed from its checkpoint at t = 0.0020 s"),
        "{err}"
    );
    for (f, want) in ["loads.csv", "energy.csv"].iter().zip(&whole) {
        assert!(
            &std::fs::read(unfinished.join(f)).unwrap() == want,
            "{f} of the resumed case differs from the uninterrupted run's"
        );
    }
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(unfinished.join("run.json")).unwrap()).unwrap();
    let this = run["wall_s"].as_f64().unwrap();
    let all = run["wall_s_whole_run"].as_f64().unwrap();
    assert!(
        all > this,
        "the whole run's wall {all} s counts the part before the kill"
    );
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(
        md.contains("Resumed from a checkpoint: rotation_rps=6_cutting_depth_mm=28"),
        "{md}"
    );
}

#[test]
fn the_mesh_study_compares_every_size_with_the_finest() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mesh");
    let o = study("mesh", &dir, &["--sizes", "d/30,d/40"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("predicted") && out.contains("took"), "{out}");
    let t = table(&dir.join("study.csv"));
    assert_eq!(t.1.len(), 2);
    let h: Vec<f64> = (0..2)
        .map(|r| field(&t, r, "element_size_mm").parse().unwrap())
        .collect();
    let finest = if h[0] < h[1] { 0 } else { 1 };
    assert!(h[1 - finest] > h[finest]);
    for d in ["F_N", "M_Nm"] {
        let m: Vec<f64> = (0..2)
            .map(|r| field(&t, r, &format!("{d}_mean")).parse().unwrap())
            .collect();
        let rel: Vec<f64> = (0..2)
            .map(|r| {
                field(&t, r, &format!("{d}_mean_vs_finest"))
                    .parse()
                    .unwrap()
            })
            .collect();
        assert_eq!(rel[finest], 0.0);
        let expect = m[1 - finest] / m[finest] - 1.0;
        assert!(
            (rel[1 - finest] - expect).abs() < 1e-5,
            "{rel:?} vs {expect}"
        );
    }
    // Costs are measured and the finer mesh has more of everything.
    let num = |r: usize, n: &str| field(&t, r, n).parse::<f64>().unwrap();
    assert!(num(finest, "hexes") > num(1 - finest, "hexes"));
    assert!(num(finest, "steps") >= num(1 - finest, "steps"));
    assert!(num(0, "wall_s") > 0.0 && num(0, "peak_rss_mb") > 0.0 && num(0, "predicted_s") > 0.0);
    for p in [
        "mesh_F_N",
        "mesh_M_Nm",
        "mesh_error_vs_time",
        "mesh_force_over_time",
    ] {
        assert!(dir.join("plots").join(format!("{p}.svg")).is_file(), "{p}");
    }
}

#[test]
fn an_emitted_slurm_study_is_valid_shell_runs_a_task_and_collects() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slurm");
    let o = study(
        "sweep",
        &dir,
        &[
            "--set",
            "motion.advance_mps=0.3,0.5,0.7",
            "--emit",
            "slurm",
            "--cpus-per-task",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let script = dir.join("slurm.sh");
    let s = std::fs::read_to_string(&script).unwrap();
    assert!(s.contains("#SBATCH --array=0-2") && s.contains("#SBATCH --cpus-per-task=1"));
    assert!(
        s.contains("#SBATCH --requeue") && !s.contains("rm -rf"),
        "{s}"
    );
    // A time and memory request: at least the margin over the mesher and post, and at
    // least the memory model's base.
    let sbatch = |key: &str| -> u64 {
        let line = s
            .lines()
            .find_map(|l| l.strip_prefix(&format!("#SBATCH --{key}=")))
            .unwrap_or_else(|| panic!("no --{key} in {s}"));
        line.trim_end_matches('M').parse().unwrap()
    };
    assert!(sbatch("time") >= 10 && sbatch("mem") >= 512, "{s}");
    // SIGTERM before the limit goes to the batch step, which is icemill itself (exec), so
    // the task writes a checkpoint and stops; the lead is inside the limit.
    let lead: u64 = s
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --signal=B:TERM@"))
        .unwrap_or_else(|| panic!("no --signal in {s}"))
        .parse()
        .unwrap();
    assert!(lead > 0 && lead < 60 * sbatch("time"), "{s}");
    assert!(s.contains("exec \"$ICEMILL\""), "{s}");
    let cases = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
    assert_eq!(cases.lines().count(), 3);
    assert!(
        cases
            .lines()
            .all(|l| l.contains("--resume") && !l.contains("--threads")),
        "{cases}"
    );
    // The logs' folder exists before any task; nothing has run.
    assert!(dir.join("cases").is_dir());
    assert_eq!(std::fs::read_dir(dir.join("cases")).unwrap().count(), 0);
    for f in ["slurm.sh", "collect.sh", "submit.sh"] {
        let syntax = std::process::Command::new("bash")
            .arg("-n")
            .arg(dir.join(f))
            .output()
            .unwrap();
        assert!(syntax.status.success(), "{f}: {}", text(&syntax.stderr));
    }
    // Run array task 1 as Slurm would, with the threads Slurm gives it, then collect what
    // has finished.
    let bin = env!("CARGO_BIN_EXE_icemill");
    let task = std::process::Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "2")
        .env("ICEMILL", bin)
        .output()
        .unwrap();
    assert!(task.status.success(), "{}", text(&task.stderr));
    assert!(dir.join("cases/advance_mps=0.5/post/post.json").is_file());
    submit_is_idempotent(&dir, tmp.path());
    let o = icemill(&["study", "collect", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("1 cases aggregated, 2 missing"),
        "{}",
        text(&o.stdout)
    );
    let t = table(&dir.join("study.csv"));
    assert_eq!(t.1.len(), 1);
    assert_eq!(field(&t, 0, "motion.advance_mps"), "0.5");
    // The prediction made when the array was emitted is set against the measured time.
    let predicted: f64 = field(&t, 0, "predicted_s").parse().unwrap();
    let wall: f64 = field(&t, 0, "wall_s").parse().unwrap();
    assert!(
        predicted > 0.0 && wall > 0.0,
        "predicted {predicted} s, took {wall} s"
    );
    // The base case (0.5 m/s, the scene's own) is found by value: 100% of itself.
    assert_eq!(
        field(&t, 0, "Fx_N_mean_pct_of_base")
            .parse::<f64>()
            .unwrap(),
        100.0
    );
    // A case whose files look finished but are not what a run writes (a run.json of `{}`,
    // a field of the wrong type) is not aggregated: it counts as missing, and says why.
    let study: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("study.json")).unwrap()).unwrap();
    let other = study["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .find(|n| n != "advance_mps=0.5")
        .unwrap();
    let (done, fake) = (
        dir.join("cases/advance_mps=0.5"),
        dir.join("cases").join(&other),
    );
    std::fs::create_dir_all(fake.join("post")).unwrap();
    for f in [
        "run.json",
        "mesh.json",
        "loads.csv",
        "energy.csv",
        "scene.yaml",
        "post/post.json",
    ] {
        std::fs::copy(done.join(f), fake.join(f)).unwrap();
    }
    let run = std::fs::read_to_string(done.join("run.json")).unwrap();
    for (damaged, why) in [
        ("{}".to_string(), "run.json has no `hexes`"),
        (
            run.replacen("\"steps\": ", "\"steps\": \"many\", \"was\": ", 1),
            "no `steps`",
        ),
    ] {
        std::fs::write(fake.join("run.json"), damaged).unwrap();
        let o = icemill(&["study", "collect", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let out = text(&o.stdout);
        assert!(out.contains("1 cases aggregated, 2 missing"), "{out}");
        let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
        assert!(md.contains(&other) && md.contains(why), "{why}: {md}");
        assert_eq!(table(&dir.join("study.csv")).1.len(), 1);
    }
}

/// `submit.sh` with Slurm's `sbatch` and `squeue` stood in for by scripts that log what
/// they are asked: with case 1 finished, it submits tasks 0 and 2 and a collect that runs
/// after the array however it ends (afterany); run again while those jobs are queued it
/// submits nothing; once they are gone it submits the unfinished tasks again.
fn submit_is_idempotent(dir: &Path, tmp: &Path) {
    let bin = tmp.join("fake-slurm");
    std::fs::create_dir_all(&bin).unwrap();
    let log = tmp.join("sbatch.log");
    let alive = tmp.join("alive");
    let counter = tmp.join("next-id");
    std::fs::write(&counter, "1001").unwrap();
    let sbatch = format!(
        "#!/usr/bin/env bash\necho \"$*\" >> {log:?}\nid=$(cat {counter:?})\necho $((id + 1)) > {counter:?}\necho \"$id;cluster\"\n"
    );
    let squeue = format!("#!/usr/bin/env bash\ncat {alive:?} 2>/dev/null || true\n");
    for (name, body) in [("sbatch", sbatch), ("squeue", squeue)] {
        let p = bin.join(name);
        std::fs::write(&p, body).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let submit = || {
        let o = std::process::Command::new("bash")
            .arg(dir.join("submit.sh"))
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
    };
    let calls = || -> Vec<String> {
        std::fs::read_to_string(&log)
            .unwrap_or_default()
            .lines()
            .map(String::from)
            .collect()
    };
    let out = submit();
    assert!(
        out.contains("array job 1001 (2 of 3 cases), collect job 1002"),
        "{out}"
    );
    assert_eq!(
        calls(),
        [
            "--parsable --array=0,2 slurm.sh",
            "--parsable --dependency=afterany:1001 collect.sh"
        ]
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("jobs.txt")).unwrap(),
        "1001 1002\n"
    );
    // The collect job still pending: nothing more is submitted.
    std::fs::write(&alive, "1002\n").unwrap();
    let out = submit();
    assert!(out.contains("nothing submitted"), "{out}");
    assert_eq!(calls().len(), 2);
    // Gone (a task timed out, collect ran): the unfinished cases again, one collect.
    std::fs::remove_file(&alive).unwrap();
    let out = submit();
    assert!(
        out.contains("array job 1003 (2 of 3 cases), collect job 1004"),
        "{out}"
    );
    assert_eq!(calls()[2], "--parsable --array=0,2 slurm.sh");
    assert_eq!(calls().len(), 4);
    std::fs::remove_file(dir.join("jobs.txt")).unwrap();
}

/// Copies of a scene a nanometre apart: one case per copy, their clearances 1 nm apart; the
/// shift reaches the loads (the copies' loads.csv differ) but not the energy (the
/// propeller's work agrees within 1%); and the spread table is the spread of the cases'
/// own statistics.
#[test]
fn a_scatter_study_gives_the_spread_of_copies_a_nanometre_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("scatter");
    let o = study("scatter", &dir, &["--copies", "3"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let t = table(&dir.join("study.csv"));
    assert_eq!(t.1.len(), 3);
    let c: Vec<f64> = (0..3)
        .map(|r| field(&t, r, "ice.clearance_mm").parse().unwrap())
        .collect();
    for k in 0..2 {
        assert!((c[k + 1] - c[k] - 1e-6).abs() < 1e-12, "{c:?}");
    }
    let case = |r: usize| dir.join("cases").join(&t.1[r][0]);
    let loads = |r: usize| std::fs::read_to_string(case(r).join("loads.csv")).unwrap();
    assert_ne!(
        loads(0),
        loads(1),
        "a 1 nm shift must reach the computation"
    );
    // The raw mean of blade 0's F over each case, from its own post/stats.csv.
    let means: Vec<f64> = (0..3)
        .map(|r| {
            let s = table(&case(r).join("post/stats.csv"));
            let row = s.1.iter().position(|l| l[0] == "blade0" && l[1] == "F_N");
            field(&s, row.unwrap(), "mean").parse().unwrap()
        })
        .collect();
    assert!(
        means.iter().all(|&m| m > 0.0),
        "the blade must cut: {means:?}"
    );
    let mean = means.iter().sum::<f64>() / 3.0;
    let sd = (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let s = table(&dir.join("spread.csv"));
    let row = |q: &str, what: &str| {
        s.1.iter()
            .position(|l| l[0] == q && l[1] == what)
            .unwrap_or_else(|| panic!("{q} {what}"))
    };
    let num = |r: usize, n: &str| field(&s, r, n).parse::<f64>().unwrap();
    let r = row("F_N", "mean");
    assert_eq!(field(&s, r, "copies"), "3");
    assert!(
        (num(r, "mean") - mean).abs() <= 1e-5 * mean,
        "{} vs {mean}",
        num(r, "mean")
    );
    assert!(
        (num(r, "sd") - sd).abs() <= 1e-5 * mean + 1e-9,
        "{} vs {sd}",
        num(r, "sd")
    );
    let w = row("energy_J", "propeller work");
    assert!(num(w, "mean") > 0.0);
    assert!(
        num(w, "sd_pct_of_mean") < 1.0,
        "{}",
        num(w, "sd_pct_of_mean")
    );
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(
        md.contains("## Spread over the 3 copies") && md.contains("1.000 nm"),
        "{md}"
    );
    // Bad input is named.
    let o = study("scatter", &dir, &["--copies", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--copies 1"),
        "{}",
        text(&o.stderr)
    );
    let o = study("scatter", &dir, &["--set", "motion.rotation_rps=4,5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("motion.rotation_rps=4,5"),
        "{}",
        text(&o.stderr)
    );
}

/// A study runs its own copy of the scene (`DIR/scene.yaml`, resolved), so an edit of the
/// user's file after the study began cannot change the cases still to run: a study
/// directory begun from another version of the scene is refused.
#[test]
fn a_study_keeps_its_own_copy_of_the_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let user = tmp.path().join("user.yaml");
    let yaml = std::fs::read_to_string("assets/scenes/quick.yaml").unwrap();
    std::fs::write(&user, &yaml).unwrap();
    let dir = tmp.path().join("s");
    let emit = |scene: &std::path::Path| {
        icemill(&[
            "study",
            "sweep",
            scene.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--set",
            "motion.advance_mps=0.3,0.5",
            "--emit",
            "slurm",
        ])
    };
    let o = emit(&user);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let copy = std::fs::canonicalize(dir.join("scene.yaml")).unwrap();
    let cases = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
    assert!(
        cases.lines().all(|l| l.contains(copy.to_str().unwrap())),
        "{cases}"
    );
    // The same scene again: accepted. Another version of it: refused, naming both.
    assert!(emit(&user).status.success());
    std::fs::write(&user, yaml.replace("advance_mps: 0.5", "advance_mps: 0.6")).unwrap();
    let o = emit(&user);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("another version of") && err.contains("user.yaml"),
        "{err}"
    );
}

/// `--window-revolutions`: each case of a rotation sweep runs to, and is analysed over,
/// the same revolutions of its propeller (the same blade angles), and a study that also
/// sets the end or the window itself is refused before anything runs.
#[test]
fn a_window_in_revolutions_follows_each_cases_rotation() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("revs");
    let mut a = vec![
        "study",
        "sweep",
        "assets/scenes/quick.yaml",
        "-o",
        dir.to_str().unwrap(),
        "--set",
        "ice.length_y_mm=120",
        "--set",
        "motion.rotation_rps=4,5,8",
        "--window-revolutions",
        "0.75,1",
        "--emit",
        "slurm",
    ];
    let o = icemill(&a);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cases = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
    let lines: Vec<&str> = cases.lines().collect();
    assert_eq!(lines.len(), 3);
    // 4 rps: a revolution is 0.25 s; 8 rps: 0.125 s. At 5 rps the window is exactly
    // SPEC's [0.15, 0.2] (0.75 / 5, not 0.75 x 0.2 = 0.15000000000000002), so a run of
    // the baseline itself is the study's base case.
    for (line, end, window) in [
        (lines[0], "time.end_s=0.25", "post.window_s=[0.1875, 0.25]"),
        (lines[1], "time.end_s=0.2", "post.window_s=[0.15, 0.2]"),
        (
            lines[2],
            "time.end_s=0.125",
            "post.window_s=[0.09375, 0.125]",
        ),
    ] {
        let args = shlex::split(line).unwrap();
        assert!(args.iter().any(|a| a == end), "{line}");
        assert!(args.iter().any(|a| a == window), "{line}");
    }
    // Also setting the end is ambiguous: refused, nothing written.
    let other = tmp.path().join("both");
    a[4] = other.to_str().unwrap();
    a.extend(["--set", "time.end_s=0.1"]);
    let o = icemill(&a);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("time.end_s"),
        "{}",
        text(&o.stderr)
    );
    assert!(!other.join("cases.txt").exists());
}

/// A case line's window, checked to be one blade pass (`pass` s long, starting a whole
/// number of passes after t = 0) that the case runs to the end of.
fn one_blade_pass(line: &str, pass: f64) -> [f64; 2] {
    blade_passes(line, pass, 1)
}

/// A case line's window, checked to be `n` blade passes of `pass` s, starting a whole
/// number of passes after t = 0, that the case runs to the end of.
fn blade_passes(line: &str, pass: f64, n: u32) -> [f64; 2] {
    let args = shlex::split(line).unwrap();
    let get = |p: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(p))
            .unwrap_or_else(|| panic!("{p} in {line}"))
            .to_string()
    };
    let end: f64 = get("time.end_s=").parse().unwrap();
    let w: Vec<f64> = get("post.window_s=")
        .trim_matches(['[', ']'])
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    assert_eq!(end, w[1], "{line}");
    let long = f64::from(n) * pass;
    assert!(
        (w[1] - w[0] - long).abs() < 1e-12,
        "{n} blade passes: {line}"
    );
    let j = w[0] / pass;
    assert!((j - j.round()).abs() < 1e-9, "blade phase of t = 0: {line}");
    [w[0], w[1]]
}

/// `--window-advance MM`: each case's window is one blade pass, 1/(Z n) s long, at the
/// blades' phase of t = 0 (its start a whole number of passes), centred within half a
/// pass of the time the propeller has advanced MM, and the case runs to its end. The
/// baseline's is exactly SPEC's [0.15, 0.2] at 87.5 mm. Both window rules at once, or an
/// advance of 0, are refused before anything is written.
#[test]
fn a_window_at_an_advance_is_the_blade_pass_there() {
    let tmp = tempfile::tempdir().unwrap();
    let emit = |dir: &Path, sets: &[&str], extra: &[&str]| emit_sweep("baseline", dir, sets, extra);
    let mut seen_base = false;
    for (sweep, key) in [
        ("motion.rotation_rps=3,4,5,6,7", "rotation"),
        ("motion.advance_mps=0.2,0.35,0.5,0.65,0.8", "advance"),
    ] {
        let dir = tmp.path().join(key);
        let o = emit(&dir, &[sweep], &["--window-advance", "87.5"]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let values: Vec<f64> = sweep
            .split_once('=')
            .unwrap()
            .1
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let cases = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
        for (line, v) in cases.lines().zip(&values) {
            let (n, speed) = if key == "rotation" {
                (*v, 0.5)
            } else {
                (5.0, *v)
            };
            let pass = 1.0 / (4.0 * n);
            let w = one_blade_pass(line, pass);
            let centre = 0.5 * (w[0] + w[1]);
            let at = 0.0875 / speed;
            assert!(
                (centre - at).abs() <= 0.5 * pass + 1e-12,
                "{line}: centre {centre} s, advanced 87.5 mm at {at} s"
            );
            if n == 5.0 && speed == 0.5 {
                assert!(line.contains("post.window_s=[0.15, 0.2]"), "{line}");
                seen_base = true;
            }
        }
    }
    assert!(seen_base);
    // Both rules, no advance, or nothing swept: refused, nothing written (not even the
    // study directory).
    for (what, sets, extra) in [
        ("nothing swept", &["mesh.size=S4"][..], &[][..]),
        (
            "both rules",
            &["motion.rotation_rps=4,5"][..],
            &["--window-advance", "87.5", "--window-revolutions", "0.75,1"][..],
        ),
        (
            "no advance",
            &["motion.advance_mps=0,0.5"][..],
            &["--window-advance", "87.5"][..],
        ),
    ] {
        let dir = tmp.path().join(what.replace(' ', "_"));
        let o = emit(&dir, sets, extra);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o.stderr));
        assert!(!dir.exists(), "{what}");
    }
}

/// `--window-steady`: each case's window is the first blade pass, 1/(Z n) s long at the
/// blades' phase of t = 0, that starts once the disc is into the ice by the blades' depth
/// in the cut radii (`mesh::full_engagement`): the pass before it starts earlier, so no
/// later pass is chosen, and the study notes no case as the entry's. On the model test's
/// sheet the blades reach 37.2 mm along the advance there, so at 5 rps the slow advances
/// that `--window-revolutions 0.5,0.75` saw in their entry get later passes.
/// `--window-steady 2` is one pass later. Without an advance the rule has nothing to go
/// by, and pass 0 is not a pass: refused, nothing written.
#[test]
fn a_steady_window_is_the_first_pass_after_full_engagement() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("steady");
    let speeds = [0.2, 0.35, 0.5, 0.65, 0.8];
    let o = emit_sweep(
        "model_test",
        &dir,
        &["motion.advance_mps=0.2,0.35,0.5,0.65,0.8"],
        &["--window-steady"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        !text(&o.stderr).contains("note:"),
        "no case is the entry's: {}",
        text(&o.stderr)
    );
    let scene =
        icemill::scene::Scene::load(Path::new("assets/scenes/model_test.yaml"), &[]).unwrap();
    let prop = icemill::mesh::build_propeller(&scene).unwrap();
    let cases = std::fs::read_to_string(dir.join("cases.txt")).unwrap();
    let pass = 1.0 / (4.0 * 5.0);
    let mut starts = Vec::new();
    for (line, v) in cases.lines().zip(speeds) {
        let w = one_blade_pass(line, pass);
        let mut s = scene.clone();
        s.motion.advance_mps = v;
        let (depth, engaged) = icemill::mesh::full_engagement(&s, &prop).unwrap();
        assert!(
            w[0] >= engaged && w[0] - pass < engaged,
            "{line}: the first pass from full engagement at {engaged} s"
        );
        assert!((depth - 0.0372).abs() < 5e-4, "blades' depth {depth} m");
        starts.push(w[0]);
    }
    // Slower advances are engaged later, so their first steady pass is no earlier; 0.2 m/s
    // is engaged at 0.191 s: its pass is the fifth, [0.2, 0.25].
    assert!(starts.windows(2).all(|p| p[0] >= p[1]), "{starts:?}");
    assert_eq!(starts[0], 0.2);
    // The second pass: one pass later in every case, so the pass before the window is a
    // steady one too; at 0.5 m/s that is SPEC's window, [0.15, 0.2].
    let second = tmp.path().join("second");
    let o = emit_sweep(
        "model_test",
        &second,
        &["motion.advance_mps=0.2,0.35,0.5,0.65,0.8"],
        &["--window-steady", "2"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cases = std::fs::read_to_string(second.join("cases.txt")).unwrap();
    for (line, first) in cases.lines().zip(&starts) {
        let w = one_blade_pass(line, pass);
        assert!((w[0] - (first + pass)).abs() < 1e-12, "{line}");
    }
    assert!(
        cases
            .lines()
            .nth(2)
            .unwrap()
            .contains("post.window_s=[0.15, 0.2]")
    );
    // Three passes from the first: the same start, three passes long, run to its end.
    let three = tmp.path().join("three");
    let o = emit_sweep(
        "model_test",
        &three,
        &["motion.advance_mps=0.2,0.35,0.5,0.65,0.8"],
        &["--window-steady", "--passes", "3"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cases = std::fs::read_to_string(three.join("cases.txt")).unwrap();
    for (line, first) in cases.lines().zip(&starts) {
        let w = blade_passes(line, pass, 3);
        assert!((w[0] - first).abs() < 1e-12, "{line}");
    }
    assert!(
        cases
            .lines()
            .nth(2)
            .unwrap()
            .contains("post.window_s=[0.1, 0.25]")
    );
    // No passes, or passes without a pass rule: refused, nothing written.
    for (what, extra) in [
        ("zero", &["--window-steady", "--passes", "0"][..]),
        ("no rule", &["--passes", "3"][..]),
    ] {
        let dir = tmp.path().join(what.replace(' ', "_"));
        let o = emit_sweep("model_test", &dir, &["motion.advance_mps=0.2,0.5"], extra);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("--passes") || text(&o.stderr).contains("--window-steady"),
            "{what}"
        );
        assert!(!dir.join("cases.txt").exists(), "{what}");
    }
    let refused = tmp.path().join("refused");
    let o = emit_sweep(
        "model_test",
        &refused,
        &["motion.advance_mps=0,0.5"],
        &["--window-steady"],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("advance_mps=0") && err.contains("--window-steady"),
        "{err}"
    );
    assert!(!refused.join("cases.txt").exists());
}

#[test]
fn a_window_whose_window_before_is_the_entry_is_flagged_not_steady() {
    // Windows of 1.5 ms from 1.5 ms: the window before, 0 to 1.5 ms, is before blade 0
    // enters the ice (2.3 ms), so no blade carries there what the key blade carries in
    // the window: the check finds the transient.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let o = study(
        "sweep",
        &dir,
        &[
            "--set",
            "ice.cutting_depth_mm=28,35",
            "--set",
            "post.window_s=[1.5e-3, 3e-3]",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let t = table(&dir.join("study.csv"));
    assert_eq!(t.1.len(), 2);
    for r in 0..2 {
        let num = |n: &str| field(&t, r, n).parse::<f64>().unwrap();
        assert!(
            num("F_N_mean") > 0.0,
            "row {r}: the key blade never reached the ice"
        );
        for c in ["previous_window_F_pct", "previous_window_M_pct"] {
            assert!(num(c) < 85.0, "row {r}: {c} = {}", num(c));
        }
        let case = dir.join("cases").join(field(&t, r, "case"));
        let report = std::fs::read_to_string(case.join("report.md")).unwrap();
        assert!(
            report.contains("The window before, t = 0 to 0.001500 s")
                && report.contains("not those of steady milling"),
            "{report}"
        );
    }
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("**Not steady (more than 15% apart)"), "{md}");
    // The study directory moved (as into a repository): `collect` reads the study's own
    // copy of the scene, so the base case is still the scene's own depth, 35 mm.
    let moved = tmp.path().join("moved");
    std::fs::rename(&dir, &moved).unwrap();
    let o = icemill(&["study", "collect", moved.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let t = table(&moved.join("study.csv"));
    let base = (0..2)
        .find(|&r| field(&t, r, "ice.cutting_depth_mm") == "35")
        .unwrap();
    let pct = field(&t, base, "Fx_N_mean_pct_of_base")
        .parse::<f64>()
        .unwrap();
    assert!(
        (pct - 100.0).abs() < 1e-9,
        "the base row is at {pct}% of the base"
    );
    let other = field(&t, 1 - base, "Fx_N_mean_pct_of_base")
        .parse::<f64>()
        .unwrap();
    assert!(
        (other - 100.0).abs() > 1e-6,
        "the 28 mm case is the base: {other}%"
    );
    let md = std::fs::read_to_string(moved.join("study.md")).unwrap();
    assert!(
        md.contains("of the base case (cutting_depth_mm=35)"),
        "{md}"
    );
}

/// A case whose window starts before the disc is into the ice by the blades' depth is
/// named before anything runs, with the time from which its passes are whole; a later
/// window, or a faster advance, is not.
#[test]
fn a_window_during_the_blades_entry_is_named_before_the_study_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let emit = |name: &str, revs: &str| {
        let o = emit_sweep(
            "quick",
            &tmp.path().join(name),
            &["motion.advance_mps=0.2,0.5"],
            &["--window-revolutions", revs],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        text(&o.stdout)
            .lines()
            .filter(|l| l.starts_with("note:"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    // 0.10-0.15 s at 5 rps: at 0.2 m/s the disc is 19 mm into the block by 0.1 s, less
    // than the blades' depth; at 0.5 m/s, 49 mm.
    let notes = emit("early", "0.5,0.75");
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("advance_mps=0.2:"), "{notes:?}");
    // The time it names is (depth + clearance) / V, with the quick scene's 1 mm clearance;
    // the depth is that of a blade of the baseline's, some tens of millimetres.
    let num_after = |key: &str| -> f64 {
        let rest = notes[0].split(key).nth(1).unwrap();
        rest.trim_start()
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let depth_mm = num_after("cut radii (");
    let t = num_after("m/s: t =");
    assert!(depth_mm > 20.0 && depth_mm < 60.0, "{notes:?}");
    assert!(
        ((depth_mm + 1.0) / 1e3 / 0.2 - t).abs() < 1e-3 * t,
        "{notes:?}"
    );
    // From that time on, no note.
    assert!(emit("late", "1,1.25").is_empty());
}

/// SIGTERM to a study (a cluster's time limit, `kill`) is forwarded to its running case,
/// which writes a checkpoint and stops; no other case starts; the study exits 143 and
/// names what it left. The same study command again resumes the stopped case from that
/// checkpoint and runs the one not started.
#[test]
fn a_signal_stops_a_study_and_the_same_command_resumes_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let sweep = [
        "--jobs",
        "1",
        "--set",
        "motion.advance_mps=0.3,0.5",
        "--set",
        "time.checkpoint_interval_s=1.0",
    ];
    let args = study_args("sweep", &dir, &sweep);
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let first = dir.join("cases/advance_mps=0.3");
    let mut child = common::spawn_icemill(&a);
    common::wait_for_rows(&mut child, &first.join("energy.csv"), 5);
    common::signal(&child, libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    assert!(
        err.contains("stopped with a checkpoint: advance_mps=0.3")
            && err.contains("not started: advance_mps=0.5"),
        "{err}"
    );
    assert!(first.join("checkpoint.bin").is_file());
    assert!(!first.join("post/post.json").exists());
    assert!(!dir.join("cases/advance_mps=0.5/energy.csv").exists());

    let o = icemill(&a);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("resumed from its checkpoint"), "{err}");
    assert_eq!(err.matches("done in").count(), 2, "{err}");
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("2 of 2 cases finished"), "{md}");
    assert!(
        md.contains("Resumed from a checkpoint: advance_mps=0.3"),
        "{md}"
    );
}

/// Cases whose windows start alike before the blades are into the ice share one note,
/// which names them all; cases at other speeds get a note each.
#[test]
fn a_window_note_is_said_once_for_the_cases_it_is_about() {
    let tmp = tempfile::tempdir().unwrap();
    let notes = |dir: &str, sets: &[&str]| -> Vec<String> {
        let o = emit_sweep("quick", &tmp.path().join(dir), sets, &[]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let all = format!("{}{}", text(&o.stdout), text(&o.stderr));
        all.lines()
            .filter(|l| l.starts_with("note:"))
            .map(String::from)
            .collect()
    };
    let same = notes(
        "same",
        &[
            "post.window_s=[0.0,0.02]",
            "contact.propeller_ice_friction=0.1,0.2,0.3",
        ],
    );
    assert_eq!(same.len(), 1, "{same:?}");
    assert!(
        same[0].contains("their window starts at t = 0 s"),
        "{same:?}"
    );
    for v in ["0.1", "0.2", "0.3"] {
        assert!(
            same[0].contains(&format!("propeller_ice_friction={v}")),
            "{same:?}"
        );
    }
    let apart = notes(
        "apart",
        &["post.window_s=[0.0,0.02]", "motion.advance_mps=0.4,0.5"],
    );
    assert_eq!(apart.len(), 2, "{apart:?}");
}
