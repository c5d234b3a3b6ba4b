//! `icemill run` end to end on a tiny scene, then `icemill post` on its directory: every
//! output is there and readable, the statistics are the ones computed here from
//! loads.csv, a measured series is compared peak by peak, and bad options or files are
//! refused with their name.

mod common;

use common::{icemill, read_grid, text};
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
    // Eight loads per group, the friction part of the force and the ice nodes in contact.
    assert_eq!(stats.lines().count(), 1 + 5 * 10);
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
    // A "measured" series: the simulated filtered blade-0 force made 10% larger, in kN.
    let (t, fb) = (col(&filtered, "time_s"), col(&filtered, "blade0_F_N"));
    let mut csv = String::from("time_ms,F_kN\n");
    for (ti, fi) in t.iter().zip(fb) {
        csv.push_str(&format!("{},{}\n", ti * 1e3, fi * 1.1e-3));
    }
    let measured = tmp.path().join("measured.csv");
    std::fs::write(&measured, csv).unwrap();
    let o = icemill(&[
        "post",
        d,
        "--cutoff",
        "1000",
        "--measured",
        measured.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(dir.join("post/comparison.csv").is_file());
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("post/post.json")).unwrap()).unwrap();
    let rows = s["comparison"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        assert_eq!(r["column"], "blade0_F_N");
        let e = r["relative_error"].as_f64().unwrap();
        assert!((e - (1.0 / 1.1 - 1.0)).abs() < 1e-6, "relative error {e}");
        let dt = r["simulated_time"].as_f64().unwrap() - r["measured_time"].as_f64().unwrap();
        assert!(dt.abs() < 1e-9);
    }
    let means = &s["peak_means"][0];
    assert!((means["relative_error"].as_f64().unwrap() - (1.0 / 1.1 - 1.0)).abs() < 1e-6);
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
    assert!(err.contains("window") && err.contains("overlap"), "{err}");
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
