//! `icemill run` end to end on a tiny scene, then `icemill post` on its directory: every
//! output is there and readable, the statistics are the ones computed here from
//! loads.csv, a measured series is compared peak by peak, and bad options or files are
//! refused with their name.

use crate::common;

use crate::common::{icemill, read_grid, text};
use icemill::post::num;
use std::path::Path;

/// loads.csv (or any icemill CSV) as header and columns.
fn columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let s = std::fs::read_to_string(path).unwrap();
    let mut lines = s.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (k, v) in l.split(',').enumerate() {
            cols[k].push(v.parse::<f64>().unwrap());
        }
    }
    (names, cols)
}

fn col<'a>(t: &'a (Vec<String>, Vec<Vec<f64>>), name: &str) -> &'a [f64] {
    let k =
        t.0.iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name}"));
    &t.1[k]
}

#[test]
fn run_writes_the_whole_run_directory_and_post_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    // The quick scene for its first 4 ms: blade 0 enters the ice at about 2.3 ms.
    let o = icemill(&[
        "run",
        "assets/scenes/quick.yaml",
        "-o",
        d,
        "--quiet",
        "--set",
        "time.end_s=4.0e-3",
        "--set",
        "post.window_s=[0, 4.0e-3]",
        "--cutoff",
        "1000",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in [
        "scene.yaml",
        "mesh/ice.vtu",
        "mesh/propeller.stl",
        "mesh.json",
        "energy.csv",
        "loads.csv",
        "run.json",
        "run.log",
        "ice.pvd",
        "cohesive.pvd",
        "propeller.pvd",
        "report.md",
        "post/stats.csv",
        "post/peaks.csv",
        "post/loads_filtered.csv",
        "post/post.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // One frame per millisecond and at t = 0, every one readable.
    let pvd = std::fs::read_to_string(dir.join("ice.pvd")).unwrap();
    let frames: Vec<&str> = pvd
        .lines()
        .filter_map(|l| l.split("file=\"").nth(1)?.split('"').next())
        .collect();
    assert_eq!(frames.len(), 5, "{pvd}");
    for f in &frames {
        let g = read_grid(&dir.join(f));
        let cells = g.cells.types.len();
        assert!(cells > 3200 && cells <= 3240, "{f}: {cells} hexes");
        assert_eq!(common::cell_f64(&g, "von_mises").len(), cells);
    }
    // The report embeds plots that exist and are PNG images.
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let pngs: Vec<&str> = report
        .lines()
        .filter_map(|l| l.split("](").nth(1)?.strip_suffix(')'))
        .collect();
    assert!(pngs.len() >= 17, "{} plots", pngs.len());
    for p in &pngs {
        let b = std::fs::read(dir.join(p)).unwrap();
        assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{p}");
        assert!(dir.join(p).with_extension("svg").is_file());
    }
    // Statistics of blade 0's resultant force, computed here from loads.csv.
    let loads = columns(&dir.join("loads.csv"));
    let f = col(&loads, "blade0_F_N");
    assert!(f.iter().any(|&v| v > 0.0), "blade 0 never touched the ice");
    let n = f.len() as f64;
    let mean = f.iter().sum::<f64>() / n;
    let std = (f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let max = f.iter().copied().fold(f64::MIN, f64::max);
    let stats = std::fs::read_to_string(dir.join("post/stats.csv")).unwrap();
    let row: Vec<f64> = stats
        .lines()
        .find(|l| l.starts_with("blade0,F_N,"))
        .unwrap()
        .split(',')
        .skip(2)
        .map(|v| v.parse().unwrap())
        .collect();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-5 * b.abs().max(1e-9);
    assert!(
        close(row[0], mean) && close(row[1], std) && close(row[2], max),
        "{row:?} vs {mean} {std} {max}"
    );
    assert_eq!(row[8] as usize, f.len());
    // Eight loads per group, the friction part of the force and the ice nodes in contact;
    // and a blade's five about its spindle point.
    assert_eq!(stats.lines().count(), 1 + 5 * 10 + 4 * 5);
    assert!(
        stats
            .lines()
            .any(|l| l.starts_with("blade3,spindle_torque_Nm,"))
    );
    assert!(stats.lines().any(|l| l.starts_with("blade0,friction_F_N,")));
    // The friction part: there while the blade is in the ice (mu = 0.2), never without it.
    let fr = col(&loads, "blade0_friction_F_N");
    assert!(fr.iter().zip(f).any(|(&a, &b)| a > 0.0 && b > 0.0));
    assert!(fr.iter().zip(f).all(|(&a, &b)| b > 0.0 || a == 0.0));
    // The ice nodes in contact: some exactly where the blade carries load. The patch of
    // post.json is their mean over the window times a quarter hex face (every hex has its
    // own nodes with fracture), its pressure the blade's mean force over that area.
    let nodes = col(&loads, "blade0_contact_nodes");
    assert!(nodes.iter().zip(f).all(|(&c, &b)| (c > 0.0) == (b > 0.0)));
    let post: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("post/post.json")).unwrap())
            .unwrap();
    let mesh: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("mesh.json")).unwrap()).unwrap();
    let h = &mesh["ice"]["element_size_m"];
    let face = (0..3)
        .map(|k| h[k].as_f64().unwrap())
        .product::<f64>()
        .powf(2.0 / 3.0);
    let c = &post["contact"];
    let nodes_mean = nodes.iter().sum::<f64>() / n;
    let area = nodes_mean * 0.25 * face;
    assert_eq!(c["blade"].as_u64(), Some(0));
    assert!(close(c["nodes_mean"].as_f64().unwrap(), nodes_mean), "{c}");
    assert!(
        close(c["area_m2"].as_f64().unwrap(), area),
        "{c} against {area}"
    );
    assert!(
        close(c["pressure_pa"].as_f64().unwrap(), mean / area),
        "{c}"
    );
    // The report gives them as an engineer writes numbers (never `8.2754e0`), with the
    // ledger's balance error at the end as energy.csv has it; the window ends 1.7 ms
    // into blade 0's pass, which it says; only blade 0 carried load, so no table of the
    // sum of all blades.
    let line = report.lines().find(|l| l.starts_with("| F_N |")).unwrap();
    assert!(
        line.starts_with(&format!(
            "| F_N | {} | {} | {} |",
            num(mean),
            num(std),
            num(max)
        )),
        "{line}"
    );
    assert!(
        !report.contains("e0 ") && !report.contains("e0,"),
        "{report}"
    );
    let energy = columns(&dir.join("energy.csv"));
    let end = *col(&energy, "balance_error").last().unwrap();
    assert!(
        report.contains(&format!("{:+.3}% at the end", 100.0 * end)),
        "{report}"
    );
    assert!(
        report.contains("blade0_F_N's last pass runs past the window's end"),
        "{report}"
    );
    assert!(!report.contains("All blades together"), "{report}");

    // Filtered resultants are the lengths of the filtered components (never negative,
    // where a low-pass of the length would ring below zero at the blade's entry).
    let filtered = columns(&dir.join("post/loads_filtered.csv"));
    for prefix in ["blade0_", "total_"] {
        let c = |n: &str| col(&filtered, &format!("{prefix}{n}"));
        let (fx, fy, fz, f) = (c("Fx_N"), c("Fy_N"), c("Fz_N"), c("F_N"));
        for i in 0..f.len() {
            let len = (fx[i] * fx[i] + fy[i] * fy[i] + fz[i] * fz[i]).sqrt();
            assert!(
                f[i] >= 0.0 && (f[i] - len).abs() <= 1e-5 * len.max(1e-12),
                "{prefix} row {i}"
            );
        }
    }
    // A "measured" series: the run's own blade-0 force and spindle torque made 10% larger,
    // the force in kN: read +10% (measured / simulated 1.1), filtered alike or both raw.
    let raw = columns(&dir.join("loads.csv"));
    let (t, fb, tq) = (
        col(&raw, "time_s"),
        col(&raw, "blade0_F_N"),
        col(&raw, "blade0_spindle_torque_Nm"),
    );
    let mut csv = String::from("time_ms,F_kN,spindle_torque_Nm\n");
    for i in 0..t.len() {
        csv.push_str(&format!(
            "{},{},{}\n",
            t[i] * 1e3,
            fb[i] * 1.1e-3,
            tq[i] * 1.1
        ));
    }
    let measured = tmp.path().join("measured.csv");
    std::fs::write(&measured, csv).unwrap();
    for compare in ["filtered", "raw"] {
        let o = icemill(&[
            "post",
            d,
            "--cutoff",
            "1000",
            "--measured",
            measured.to_str().unwrap(),
            "--compare",
            compare,
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert!(dir.join("post/comparison.csv").is_file());
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("post/post.json")).unwrap()).unwrap();
        let rows = s["comparison"].as_array().unwrap();
        assert!(!rows.is_empty());
        for r in rows {
            let e = r["measured_over_simulated"].as_f64().unwrap();
            assert!((e - 1.1).abs() < 1e-6, "{compare}: {r}");
            let dt = r["simulated_time"].as_f64().unwrap() - r["measured_time"].as_f64().unwrap();
            assert!(dt.abs() < 1e-9);
        }
        let means = s["peak_means"].as_array().unwrap();
        let columns: Vec<&str> = means
            .iter()
            .map(|m| m["column"].as_str().unwrap())
            .collect();
        assert_eq!(columns, ["blade0_F_N", "blade0_spindle_torque_Nm"]);
        for m in means {
            assert_eq!(m["compared"], compare);
            assert!((m["relative_error"].as_f64().unwrap() - (1.0 / 1.1 - 1.0)).abs() < 1e-6);
        }
    }
    assert!(dir.join("post/plots/comparison_blade0_F_N.png").is_file());

    // Bad input: named, exit 2, and the report of the good run is left as it was.
    let before = std::fs::read(dir.join("report.md")).unwrap();
    std::fs::write(&measured, "time_s,F_furlongs\n0,1\n1,2\n").unwrap();
    let o = icemill(&["post", d, "--measured", measured.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("measured.csv") && err.contains("F_furlongs") && err.contains("_kN"),
        "{err}"
    );
    // A measured series: time backwards, a NaN time, or no sample in the window.
    for (bad, want) in [
        ("time_s,F_kN\n0.002,1\n0.001,2\n0.003,1\n", "increase"),
        ("time_s,F_kN\n0.001,1\nnan,2\n0.003,1\n", "line 3"),
        (
            "time_s,F_kN\n5,1\n6,2\n7,1\n",
            "0 of its samples fall in the analysis window",
        ),
    ] {
        std::fs::write(&measured, bad).unwrap();
        let o = icemill(&["post", d, "--measured", measured.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("measured.csv") && err.contains(want),
            "{bad}: {err}"
        );
    }
    let missing = dir.join("no_such_measured.csv");
    let o = icemill(&["post", d, "--measured", missing.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no_such_measured.csv"), "{err}");
    let o = icemill(&["post", d, "--window", "1,2"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("window") && err.contains("lie within"),
        "{err}"
    );
    // A window past the run's loads, to infinity, or before its start: refused before any
    // work, not a report of loads never written (nor a walk without end).
    for w in ["0,inf", "0,1e12", "0.0001,0.9", "-0.1,0.003", "nan,0.003"] {
        let o = icemill(&["post", d, &format!("--window={w}")]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{w}: {err}");
        assert!(
            err.contains("window") && err.contains("lie within"),
            "{w}: {err}"
        );
    }
    let never = tmp.path().join("never");
    let o = icemill(&[
        "run",
        "assets/scenes/quick.yaml",
        "-o",
        never.to_str().unwrap(),
        "--window",
        "0,inf",
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("lie within") && !never.exists(), "{err}");
    let o = icemill(&["post", d, "--cutoff", "6000"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("loads.csv") && err.contains("Nyquist"),
        "{err}"
    );
    // A damaged run.json, or the loads of a propeller scene missing: refused by name, not
    // a report made without them.
    for (file, damage) in [("run.json", Some("{garbage")), ("loads.csv", None)] {
        let p = dir.join(file);
        let good = std::fs::read(&p).unwrap();
        match damage {
            Some(d) => std::fs::write(&p, d).unwrap(),
            None => std::fs::remove_file(&p).unwrap(),
        }
        let o = icemill(&["post", d]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(file), "{file}: {err}");
        std::fs::write(&p, good).unwrap();
    }
    // A series with rows 10-20 cut out, or with no rows: refused, naming the file and
    // where, not posted with a hole in time.
    for (file, want) in [
        ("loads.csv", "rows missing between line 10"),
        ("energy.csv", "no rows"),
    ] {
        let p = dir.join(file);
        let good = std::fs::read_to_string(&p).unwrap();
        let damaged: String = if file == "loads.csv" {
            good.lines()
                .enumerate()
                .filter(|(i, _)| !(10..=20).contains(i))
                .map(|(_, l)| format!("{l}\n"))
                .collect()
        } else {
            format!("{}\n", good.lines().next().unwrap())
        };
        std::fs::write(&p, damaged).unwrap();
        let o = icemill(&["post", d]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(file) && err.contains(want), "{file}: {err}");
        std::fs::write(&p, good).unwrap();
    }
    assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), before);
    // Without post/loads_filtered.csv (the committed studies keep only loads.csv), the
    // filtered loads are made again from loads.csv at post.json's cutoff and order: the
    // same table, to the file's six digits.
    let kept = columns(&dir.join("post/loads_filtered.csv"));
    std::fs::remove_file(dir.join("post/loads_filtered.csv")).unwrap();
    let again = icemill::post::filtered_table(&dir).unwrap();
    assert_eq!(again.names, kept.0);
    for (k, (a, b)) in again.cols.iter().zip(&kept.1).enumerate() {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1e-5 * y.abs() + 1e-9 * scale,
                "{}: {x} made again, {y} kept",
                kept.0[k]
            );
        }
    }
}

/// A scene without a propeller has no loads: `icemill run` still finishes, with a report
/// of the run and its energy ledger.
#[test]
fn a_run_without_propeller_contact_reports_its_ledger() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let o = icemill(&[
        "run",
        "assets/scenes/quick.yaml",
        "-o",
        dir.to_str().unwrap(),
        "--quiet",
        "--set",
        "effects=[crushing, gravity]",
        "--set",
        "time.end_s=2.0e-4",
        "--set",
        "post.window_s=[0, 2.0e-4]",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(!dir.join("loads.csv").exists());
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("No loads") && report.contains("post/plots/energy.png"),
        "{report}"
    );
    let png = std::fs::read(dir.join("post/plots/energy.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
}

/// A run directory of the quick scene whose loads.csv is made by hand over 1 s: blade k
/// passes the ice once a revolution (5 rps), a Hann bump of force 100 N peaking at
/// 0.03 + 0.05 k + 0.2 i s, with a moment My of -0.1 m times the force (mostly negative);
/// the other loads 0. With `spindle`, the spindle point's columns too (its My the same).
fn hand_made_run(dir: &Path, spindle: bool) -> Vec<f64> {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy("assets/scenes/quick.yaml", dir.join("scene.yaml")).unwrap();
    let header = icemill::run::loads_header(
        4,
        icemill::post::columns::Layout {
            spindle,
            sides: true,
        },
    );
    let names: Vec<&str> = header.split(',').collect();
    let bump = |t: f64, k: usize| -> f64 {
        let phase = (t - 0.03 - 0.05 * k as f64).rem_euclid(0.2);
        let u = if phase > 0.1 { phase - 0.2 } else { phase };
        if u.abs() < 0.02 {
            100.0 * (0.5 + 0.5 * (std::f64::consts::PI * u / 0.02).cos())
        } else {
            0.0
        }
    };
    let mut csv = format!("{header}\n");
    let times: Vec<f64> = (0..=10_000).map(|i| i as f64 * 1e-4).collect();
    for &t in &times {
        let row: Vec<String> = names
            .iter()
            .map(|n| {
                if *n == "time_s" {
                    return format!("{t:e}");
                }
                let Some(k) = (0..4).find(|k| n.starts_with(&format!("blade{k}_"))) else {
                    return "0".into();
                };
                let f = bump(t, k);
                let v = match &n[7..] {
                    "Fx_N" => -0.6 * f,
                    "Fz_N" => 0.8 * f,
                    "F_N" => f,
                    "My_Nm" | "spindle_My_Nm" => -0.1 * f,
                    "M_Nm" | "spindle_M_Nm" => 0.1 * f,
                    _ => 0.0,
                };
                format!("{v:e}")
            })
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    std::fs::write(dir.join("loads.csv"), csv).unwrap();
    // A ledger that holds nothing (a time column; the loads are what is compared).
    std::fs::write(dir.join("energy.csv"), "time_s,kinetic_J\n0,0\n1,0\n").unwrap();
    times
}

/// `--measured` compares like with like: a measured series 1.1 times the simulated one,
/// its clock half a revolution (half a key-blade pass period) late, reads +10% within
/// 0.5% pass for pass, raw and filtered, for the force and for a negative moment (whose
/// peaks are its most negative values on both). The spindle point's moments are refused,
/// by name, for a run that did not write them.
#[test]
fn a_measured_series_is_compared_like_with_like_pass_for_pass() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    let times = hand_made_run(&dir, true);
    let table = columns(&dir.join("loads.csv"));
    let (f, my) = (col(&table, "blade0_F_N"), col(&table, "blade0_My_Nm"));
    let late = 0.1;
    let mut csv = String::from("time_s,F_N,My_Nm\n");
    for i in 0..times.len() {
        csv.push_str(&format!(
            "{},{},{}\n",
            times[i] + late,
            1.1 * f[i],
            1.1 * my[i]
        ));
    }
    let measured = tmp.path().join("measured.csv");
    std::fs::write(&measured, &csv).unwrap();
    for compare in ["filtered", "raw"] {
        let o = icemill(&[
            "post",
            d,
            "--window",
            "0,1",
            "--key-blade",
            "0",
            "--moment-point",
            "centre",
            "--measured",
            measured.to_str().unwrap(),
            "--compare",
            compare,
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("post/post.json")).unwrap()).unwrap();
        assert_eq!(s["moment_point"], "centre");
        for m in s["peak_means"].as_array().unwrap() {
            let ratio = m["measured_over_simulated"].as_f64().unwrap();
            assert!((ratio - 1.1).abs() < 0.005 * 1.1, "{compare}: {m}");
            // The passes in the window: the measured record's five less the one it starts
            // late for (its first at 0.13 s, its last at 0.93 s).
            assert_eq!(m["pairs"], 5, "{compare}: {m}");
            let negative = m["column"] == "blade0_My_Nm";
            assert_eq!(
                m["sign"].as_f64().unwrap(),
                if negative { -1.0 } else { 1.0 }
            );
            assert_eq!(m["simulated"].as_f64().unwrap() < 0.0, negative, "{m}");
        }
        for r in s["comparison"].as_array().unwrap() {
            let lag = r["simulated_time"].as_f64().unwrap() - r["measured_time"].as_f64().unwrap();
            assert!(
                (lag + late).abs() < 2e-3,
                "{compare}: pass paired {lag} s apart: {r}"
            );
        }
    }
    // About the spindle point by default where the run wrote it: there too 1.1.
    let o = icemill(&[
        "post",
        d,
        "--window",
        "0,1",
        "--key-blade",
        "0",
        "--measured",
        measured.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("post/post.json")).unwrap()).unwrap();
    assert_eq!(s["moment_point"], "spindle");
    let cols: Vec<&str> = s["peak_means"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["column"].as_str().unwrap())
        .collect();
    assert_eq!(cols, ["blade0_F_N", "blade0_spindle_My_Nm"]);
    // A run without the spindle point's columns: asked for, refused by name.
    let bare = tmp.path().join("bare");
    hand_made_run(&bare, false);
    let o = icemill(&[
        "post",
        bare.to_str().unwrap(),
        "--window",
        "0,1",
        "--measured",
        measured.to_str().unwrap(),
        "--moment-point",
        "spindle",
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("measured.csv")
            && err.contains("spindle")
            && err.contains("--moment-point centre"),
        "{err}"
    );
}

/// A Fortran `E13.5` field, as LS-DYNA writes its ASCII files: ` -1.23456E+00`.
fn e13(v: f64) -> String {
    let s = format!("{v:.5E}");
    let (m, e) = s.split_once('E').unwrap();
    let e: i32 = e.parse().unwrap();
    format!(
        "{:>13}",
        format!("{m}E{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
    )
}

/// LS-DYNA's rcforc back in (`icemill export`'s deck run in LS-DYNA): a file in its
/// layout, a header and per output time a `master` and a `slave` line per contact (the
/// hub 1, blade b b + 2), whose blade-0 main side is 1.1 times the run's own blade-0
/// load with its moment about the origin (the centre advancing along -x), reads 1.1 about
/// the centre, force and moment; `icemill import` writes it as a CSV; a damaged line is
/// refused by its number; a glstat's energies come out as columns.
#[test]
fn an_lsdyna_rcforc_is_compared_as_measured_and_a_glstat_imported() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let d = dir.to_str().unwrap();
    let times = hand_made_run(&dir, true);
    let table = columns(&dir.join("loads.csv"));
    let scene = icemill::scene::Scene::load(&dir.join("scene.yaml"), &[]).unwrap();
    let v = scene.motion.advance_mps;
    assert!(v > 0.0);
    let mut rc = String::from(
        " r c f o r c   f i l e\n\n ls-dyna mpp d R13.1      date 12/24/2026\n\n {BEGIN LEGEND}\n Entity #        Title\n        1 ice nodes on hub\n {END LEGEND}\n\n",
    );
    let blade = |b: usize, name: &str| col(&table, &format!("blade{b}_{name}")).to_vec();
    let f: Vec<[Vec<f64>; 3]> = (0..4)
        .map(|b| [blade(b, "Fx_N"), blade(b, "Fy_N"), blade(b, "Fz_N")])
        .collect();
    let m: Vec<[Vec<f64>; 3]> = (0..4)
        .map(|b| [blade(b, "Mx_Nm"), blade(b, "My_Nm"), blade(b, "Mz_Nm")])
        .collect();
    for (i, &t) in times.iter().enumerate() {
        for id in 1..=5usize {
            let (fv, mo) = if id == 1 {
                ([0.0; 3], [0.0; 3])
            } else {
                let b = id - 2;
                let fv = [f[b][0][i], f[b][1][i], f[b][2][i]].map(|x| 1.1 * x);
                // About the origin: M_o = M_c + c x F, c = (-V t, 0, 0).
                let c = [-v * t, 0.0, 0.0];
                let cf = [
                    c[1] * fv[2] - c[2] * fv[1],
                    c[2] * fv[0] - c[0] * fv[2],
                    c[0] * fv[1] - c[1] * fv[0],
                ];
                let mo = [0, 1, 2].map(|k| 1.1 * m[b][k][i] + cf[k]);
                (fv, mo)
            };
            for (side, sign) in [("master", 1.0), ("slave", -1.0)] {
                rc.push_str(&format!(
                    "{side:>8}{id:>10} time{} x{} y{} z{} mass{} mx{} my{} mz{}\n",
                    e13(t),
                    e13(sign * fv[0]),
                    e13(sign * fv[1]),
                    e13(sign * fv[2]),
                    e13(0.0),
                    e13(sign * mo[0]),
                    e13(sign * mo[1]),
                    e13(sign * mo[2]),
                ));
            }
        }
    }
    let rcforc = tmp.path().join("rcforc");
    std::fs::write(&rcforc, &rc).unwrap();
    let o = icemill(&[
        "post",
        d,
        "--window",
        "0,1",
        "--key-blade",
        "0",
        "--measured",
        rcforc.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("post/post.json")).unwrap()).unwrap();
    assert_eq!(s["moment_point"], "centre");
    let mut compared: Vec<&str> = Vec::new();
    for pm in s["peak_means"].as_array().unwrap() {
        let ratio = pm["measured_over_simulated"].as_f64().unwrap();
        assert!((ratio - 1.1).abs() < 0.005 * 1.1, "{pm}");
        assert_eq!(pm["pairs"], 5, "{pm}");
        compared.push(pm["column"].as_str().unwrap());
    }
    compared.sort();
    assert_eq!(
        compared,
        [
            "blade0_F_N",
            "blade0_Fx_N",
            "blade0_Fz_N",
            "blade0_M_Nm",
            "blade0_My_Nm"
        ]
    );
    // Its moments are about the centre: the spindle point is refused, by name.
    let o = icemill(&[
        "post",
        d,
        "--window",
        "0,1",
        "--moment-point",
        "spindle",
        "--measured",
        rcforc.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("rcforc"), "{}", text(&o.stderr));

    // As a CSV: time, then each contact's force and moment by blade.
    let csv = tmp.path().join("rcforc.csv");
    let o = icemill(&[
        "import",
        rcforc.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let back = columns(&csv);
    assert_eq!(back.0[0], "time_s");
    assert_eq!(back.0.len(), 1 + 5 * 6);
    assert_eq!(col(&back, "time_s").len(), times.len());
    let fz = col(&back, "blade2_Fz_N");
    let peak = fz.iter().cloned().fold(0.0, f64::max);
    assert!((peak / (1.1 * 0.8 * 100.0) - 1.0).abs() < 1e-4, "{peak}");

    // A damaged line: refused with the file and its line number.
    let mut lines: Vec<&str> = rc.lines().collect();
    let bad = lines[20].replace(" x ", " x oops");
    lines[20] = &bad;
    std::fs::write(&rcforc, lines.join("\n")).unwrap();
    let o = icemill(&[
        "import",
        rcforc.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("rcforc") && err.contains("line 21"), "{err}");

    // glstat: a block of `label ..... value` per output time.
    let mut gl = String::from(" g l s t a t   f i l e\n\n");
    for i in 0..3 {
        let t = 1e-4 * i as f64;
        gl.push_str(&format!(
            "\n dt of cycle      {i} is controlled by solid       12 of part        1\n\n time...........................{}\n time step......................{}\n kinetic energy.................{}\n internal energy................{}\n total energy / initial energy..{}\n",
            e13(t), e13(1e-7), e13(2.0 - 0.5 * i as f64), e13(0.5 * i as f64), e13(1.0)
        ));
    }
    let glstat = tmp.path().join("glstat");
    std::fs::write(&glstat, gl).unwrap();
    let out = tmp.path().join("glstat.csv");
    let o = icemill(&[
        "import",
        glstat.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let g = columns(&out);
    assert_eq!(
        g.0,
        [
            "time_s",
            "time_step_s",
            "kinetic_energy_J",
            "internal_energy_J",
            "total_energy_over_initial_energy"
        ]
    );
    let sum: Vec<f64> = (0..3)
        .map(|i| col(&g, "kinetic_energy_J")[i] + col(&g, "internal_energy_J")[i])
        .collect();
    assert_eq!(sum, [2.0, 2.0, 2.0]);
}
