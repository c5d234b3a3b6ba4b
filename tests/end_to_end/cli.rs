//! End-to-end: the real `icemill` binary in temporary directories.

use crate::common::{cell_i32, icemill, read_grid, text};
use std::process::Command;

#[test]
fn mesh_writes_every_file_and_they_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = icemill(&[
        "mesh",
        "assets/scenes/baseline.yaml",
        "--set",
        "mesh.size=10",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("mesh.json")).unwrap()).unwrap();
    let ice = &summary["ice"];
    assert_eq!(ice["elements_per_axis"], serde_json::json!([7, 30, 7]));
    let hexes = ice["hexes"].as_u64().unwrap() as usize;
    let cohesive = ice["cohesive_elements"].as_u64().unwrap() as usize;
    assert_eq!(hexes, 7 * 30 * 7);
    assert_eq!(cohesive, 6 * 30 * 7 + 7 * 29 * 7 + 7 * 30 * 6);
    assert!((ice["mass_kg"].as_f64().unwrap() - 0.3 * 0.07 * 0.07 * 910.0).abs() < 1e-9);
    // Extrinsic fracture: the step starts at the bulk one; milling crushes hexes to the
    // failure strain, e^-0.5 of their length, and the steps are counted at that step.
    let est = &summary["estimate"];
    let f = |k: &str| est[k].as_f64().unwrap();
    assert_eq!(f("dt_s"), f("dt_bulk_s"));
    assert!(f("dt_cohesive_s") > f("dt_s"));
    let ratio = f("dt_milling_s") / f("dt_s");
    assert!(
        (0.55..0.61).contains(&ratio),
        "milling step {ratio} of the bulk one"
    );
    // The baseline's time.end_s: 0.2 s.
    assert_eq!(
        est["steps"].as_u64().unwrap(),
        (0.2 / f("dt_milling_s")).ceil() as u64
    );

    // ice.vtu: hexes with ids, through vtkio.
    let g = read_grid(&out.join("ice.vtu"));
    assert_eq!(g.cells.types.len(), hexes);
    assert_eq!(g.points.len(), 3 * 8 * hexes);
    let ids = cell_i32(&g, "element_id");
    assert_eq!(ids, (0..hexes as i32).collect::<Vec<_>>());
    let k = cell_i32(&g, "k");
    assert_eq!(*k.iter().max().unwrap(), 6);
    // cohesive.vtu: one quad per cohesive element.
    let c = read_grid(&out.join("cohesive.vtu"));
    assert_eq!(c.cells.types.len(), cohesive);
    // propeller.vtu and .stl agree.
    let p = read_grid(&out.join("propeller.vtu"));
    let tris = summary["propeller"]["triangles"].as_u64().unwrap() as usize;
    assert_eq!(p.cells.types.len(), tris);
    let blade = cell_i32(&p, "blade_id");
    assert_eq!(*blade.iter().max().unwrap(), 4);
    let mut f = std::fs::File::open(out.join("propeller.stl")).unwrap();
    let stl = stl_io::read_stl(&mut f).unwrap();
    assert_eq!(stl.faces.len(), tris);
    // No temporary files are left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp-"), "{name}");
    }

    // An independent reader: Python's meshio (CI installs it; required there).
    let probe = Command::new("python3")
        .args(["-c", "import meshio"])
        .output();
    let have_meshio = probe.map(|o| o.status.success()).unwrap_or(false);
    if std::env::var_os("CI").is_some() {
        assert!(have_meshio, "CI must have Python's meshio (see .ci/run)");
    }
    if have_meshio {
        let script = format!(
            "import meshio, sys\n\
             m = meshio.read('{d}/ice.vtu'); assert m.cells_dict['hexahedron'].shape == ({h}, 8), m\n\
             for g in (m, meshio.read('{d}/cohesive.vtu'), meshio.read('{d}/propeller.vtu')):\n\
             \x20   k = g.cells[0].data; assert k.dtype.kind == 'i', k.dtype; g.points[k]\n\
             assert sorted(m.cell_data_dict['element_id']['hexahedron']) == list(range({h}))\n\
             c = meshio.read('{d}/cohesive.vtu'); assert c.cells_dict['quad'].shape == ({c}, 4)\n\
             p = meshio.read('{d}/propeller.vtu'); assert p.cells_dict['triangle'].shape == ({t}, 3)\n\
             s = meshio.read('{d}/propeller.stl'); assert len(s.cells_dict['triangle']) == {t}\n\
             print('meshio ok')",
            d = out.display(),
            h = hexes,
            c = cohesive,
            t = tris
        );
        let o = Command::new("python3")
            .args(["-c", &script])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "meshio: {}{}",
            text(&o.stdout),
            text(&o.stderr)
        );
    } else {
        eprintln!("note: Python's meshio is not installed here; checked with vtkio only");
    }
}

#[test]
fn without_fracture_there_is_no_cohesive_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = icemill(&[
        "mesh",
        "assets/scenes/baseline.yaml",
        "--set",
        "mesh.size=10",
        "--set",
        "effects=[crushing, erosion, propeller_contact, friction]",
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty(), "--quiet printed {}", text(&o.stdout));
    assert!(!out.join("cohesive.vtu").exists());
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("mesh.json")).unwrap()).unwrap();
    assert_eq!(summary["ice"]["cohesive_elements"], 0);
    assert_eq!(summary["ice"]["nodes"], 8 * 31 * 8);
    assert!(summary["estimate"]["dt_cohesive_s"].is_null());
    assert_eq!(
        summary["estimate"]["dt_s"],
        summary["estimate"]["dt_bulk_s"]
    );
}

#[test]
fn bad_scene_exits_2_names_the_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = icemill(&[
        "mesh",
        "assets/scenes/baseline.yaml",
        "--set",
        "ice.cutting_depth_mm=500",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("`ice.cutting_depth_mm` = 500") && err.contains("(0, 70]"),
        "{err}"
    );
    assert!(!out.exists());
    let o = icemill(&["check", "no/such/scene.yaml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("no/such/scene.yaml"));
    let o = icemill(&["check", "assets/scenes/baseline.yaml"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("ok"));
}

#[test]
fn sizes_table_lists_s1_to_s4_with_falling_cost() {
    let o = icemill(&["mesh", "assets/scenes/baseline.yaml", "--sizes"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let rows: Vec<Vec<&str>> = out
        .lines()
        .filter(|l| l.starts_with('S'))
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(
        rows.iter().map(|r| r[0]).collect::<Vec<_>>(),
        ["S1", "S2", "S3", "S4"]
    );
    let hexes: Vec<u64> = rows.iter().map(|r| r[2].parse().unwrap()).collect();
    assert_eq!(hexes[0], 28 * 120 * 28);
    assert!(hexes.windows(2).all(|w| w[0] > w[1]));
    let updates: Vec<f64> = rows
        .iter()
        .map(|r| r[r.len() - 2].parse().unwrap())
        .collect();
    assert!(updates.windows(2).all(|w| w[0] > w[1]));
}

/// A reader that goes away (`icemill ... | head -1`) neither panics the binary nor fails
/// it: the table's remaining lines are dropped and the command ends normally.
#[test]
fn a_closed_stdout_pipe_is_not_an_error() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_icemill"))
        .args(["mesh", "assets/scenes/baseline.yaml", "--sizes"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end before the binary writes anything.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = text(&o.stderr);
    assert!(o.status.success(), "{:?}: {err}", o.status);
    assert!(!err.contains("panicked"), "{err}");
}

/// What `icemill run` can know before solving it refuses before solving (a cutoff above
/// the Nyquist frequency of the output interval: nothing is written); a post that fails
/// after a whole run says the run is intact; each cause of an error is printed once.
#[test]
fn run_refuses_bad_post_options_first_and_says_a_finished_run_is_intact() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let d = dir.to_str().unwrap();
    let base = [
        "run",
        "assets/scenes/quick.yaml",
        "--set",
        "time.end_s=1e-3",
        "--set",
        "mesh.size=d/20",
        "-o",
        d,
        "--quiet",
    ];
    let mut args = base.to_vec();
    args.extend(["--cutoff", "99999"]);
    let o = icemill(&args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--cutoff 99999") && err.contains("Nyquist"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written before the refusal");
    // A measured series with a column of no unit: read by post, after the run.
    let measured = tmp.path().join("m.csv");
    std::fs::write(&measured, "time_s,F\n0,1\n0.001,2\n").unwrap();
    let mut args = base.to_vec();
    args.extend(["--measured", measured.to_str().unwrap()]);
    let o = icemill(&args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the run finished and its results are intact")
            && err.contains(&format!("icemill post {d}")),
        "{err}"
    );
    assert!(dir.join("run.json").is_file() && dir.join("loads.csv").is_file());
    // A cause quoted by its error's message is not printed again.
    let o = icemill(&["check", "no/such/scene.yaml"]);
    let err = text(&o.stderr);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

/// Shell completions name every command, and the manual pages are troff with a page per
/// command.
#[test]
fn completions_and_manual_pages_cover_every_command() {
    let o = icemill(&["completions", "bash"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let script = text(&o.stdout);
    for c in [
        "check", "mesh", "solve", "post", "run", "study", "bench", "export", "view",
    ] {
        assert!(script.contains(c), "completion of {c}");
    }
    let dir = tempfile::tempdir().unwrap();
    let o = icemill(&["man", "-o", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let page = std::fs::read_to_string(dir.path().join("icemill.1")).unwrap();
    assert!(
        page.starts_with(".ie") || page.contains(".TH icemill"),
        "{page}"
    );
    let run = std::fs::read_to_string(dir.path().join("icemill-run.1")).unwrap();
    assert!(run.contains("resume"), "icemill-run.1 documents --resume");
    // Every page another page refers to is written, and every page is reached from
    // icemill(1) through those references: the tree of commands, page for page.
    let page_of = |name: &str| {
        std::fs::read_to_string(dir.path().join(format!("{name}.1")))
            .unwrap_or_else(|_| panic!("{name}(1) is referred to but not written"))
    };
    let mut reached = vec!["icemill".to_string()];
    let mut at = 0;
    while at < reached.len() {
        let name = reached[at].clone();
        let page = page_of(&name);
        // The synopsis is the command as typed: `icemill study mesh`.
        let typed = name.replace('-', " ");
        let synopsis = page
            .split(".SH SYNOPSIS")
            .nth(1)
            .unwrap_or_else(|| panic!("{name}: no synopsis"));
        assert!(
            synopsis
                .trim_start()
                .starts_with(&format!("\\fB{typed}\\fR")),
            "{name}: the synopsis is not `{typed}`: {}",
            &synopsis[..synopsis.len().min(80)]
        );
        for line in page.lines() {
            if let Some(sub) = line.strip_suffix("(1)") {
                let sub = sub.replace("\\-", "-");
                if sub.starts_with("icemill-") && !reached.contains(&sub) {
                    reached.push(sub);
                }
            }
        }
        at += 1;
    }
    let mut written: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .trim_end_matches(".1")
                .to_string()
        })
        .collect();
    written.sort();
    reached.sort();
    assert_eq!(written, reached, "pages written against pages reached");
    for (name, flags) in [
        (
            "icemill-study-mesh",
            &["--sizes", "--emit", "--window-advance"][..],
        ),
        ("icemill-study-sweep", &["--set", "--emit"][..]),
        ("icemill-study-scatter", &["--copies"][..]),
        ("icemill-study-collect", &[][..]),
        ("icemill-bench-solve", &[][..]),
    ] {
        let page = page_of(name).replace("\\-", "-");
        for f in flags {
            assert!(page.contains(f), "{name}(1) does not document {f}");
        }
    }
}

/// With sleeping ice (the model test's 600 mm sheet), `--sizes` costs only the awake
/// hexes: each size's element updates are its steps x hexes x the awake share it notes,
/// a small part of the sheet (the disc and its look-ahead of a 600 mm sheet).
#[test]
fn sizes_table_costs_only_the_awake_ice_when_it_sleeps() {
    let o = icemill(&["mesh", "assets/scenes/model_test.yaml", "--sizes"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    for label in ["S1", "S2", "S3", "S4"] {
        let row: Vec<&str> = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(label))
            .expect(label)
            .split_whitespace()
            .collect();
        let hexes: f64 = row[2].parse().unwrap();
        let steps: f64 = row[row.len() - 4].parse().unwrap();
        let updates: f64 = row[row.len() - 3].parse().unwrap();
        let note = out
            .lines()
            .find(|l| l.starts_with(&format!("note: {label} with sleeping ice")))
            .expect("a note of the awake share");
        let share: f64 = note
            .split(": ")
            .nth(2)
            .and_then(|s| s.split('%').next())
            .unwrap()
            .parse()
            .unwrap();
        assert!((2.0..50.0).contains(&share), "{label}: {share}% awake");
        let measured = 100.0 * updates / (steps * hexes);
        assert!(
            (measured - share).abs() < 0.06 + 1e-3 * share,
            "{label}: elem-updates say {measured}% awake, the note {share}%"
        );
    }
}

/// `icemill bench solve --from DIR` times the step from a run's last checkpoint with its
/// scene: the quick scene stopped with the blade in the ice, its steps then counted on
/// from there (the bench reads the state, it does not start afresh), every stage named.
#[test]
fn bench_solve_from_a_runs_checkpoint_times_that_state() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let o = icemill(&[
        "solve",
        "assets/scenes/quick.yaml",
        "-o",
        run.to_str().unwrap(),
        "--quiet",
        "--set",
        "time.end_s=0.004",
        "--set",
        "time.checkpoint_interval_s=0.004",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    let o = icemill(&[
        "bench",
        "solve",
        "--from",
        run.to_str().unwrap(),
        "--steps",
        "5",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains(&format!("(step {steps})")),
        "the bench starts from the checkpoint's step {steps}:\n{out}"
    );
    for stage in ["bulk", "cohesive", "contact", "ice-ice", "thin", "ns/hex"] {
        assert!(out.contains(stage), "no {stage} in:\n{out}");
    }
    // A directory without a checkpoint is named in the error.
    let o = icemill(&["bench", "solve", "--from", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("scene.yaml"));
}

/// A bad `-o` is the user's input, for every command that takes one: a directory that is
/// a file, a path under a file, a file that is a directory. Each exits 2 naming `-o`
/// before any work, and nothing is made.
#[test]
fn a_bad_output_place_exits_2_for_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("sub");
    let (f, u, d) = (
        file.to_str().unwrap(),
        under.to_str().unwrap(),
        tmp.path().to_str().unwrap(),
    );
    let q = "assets/scenes/quick.yaml";
    let cases: Vec<Vec<&str>> = vec![
        vec!["mesh", q, "-o", f],
        vec!["solve", q, "-o", u],
        vec!["run", q, "-o", f],
        vec!["export", q, "-o", u],
        vec![
            "study",
            "sweep",
            q,
            "--set",
            "motion.rotation_rps=4,5",
            "-o",
            f,
        ],
        vec!["man", "-o", f],
        vec!["schema", "-o", d],
        vec!["view", "validation/model-test", "-o", u],
        vec!["import", "validation/model-test/loads.csv", "-o", d],
    ];
    for args in cases {
        let o = icemill(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("-o ") && err.contains("choose another `-o`"),
            "{args:?}: {err}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the file the test made");
}
