//! The results committed in `validation/` are consistent with their data: for every study
//! there, each row of `study.csv` is recomputed from the committed per-case files (the key
//! blade's loads over the case's window from its `loads.csv`, the cost from its
//! `run.json`), and each case's ledger in `energy.csv` closes as its run.json says. So a
//! table can never drift from the data it summarises.

mod common;

use std::path::Path;

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = s.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (head, rows)
}

fn column(t: &(Vec<String>, Vec<Vec<String>>), name: &str) -> Vec<f64> {
    let k =
        t.0.iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"));
    t.1.iter().map(|r| r[k].parse().unwrap()).collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(
        &std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-12)
}

/// The peaks per pass that the pass tables commit, in their order.
const PASS_LOADS: [&str; 5] = [
    "F_N",
    "F_raw_N",
    "M_Nm",
    "spindle_M_Nm",
    "spindle_torque_Nm",
];

/// Whether three committed cells are `a`, `b` and `a / b` (each within `rel`).
fn a_b_ratio(cells: &[String], a: f64, b: f64, rel: f64) -> bool {
    let c: Vec<f64> = cells.iter().map(|v| v.parse().unwrap()).collect();
    close(c[0], a, rel) && close(c[1], b, rel) && close(c[2], a / b, rel)
}

/// The row a study compares with: in a mesh study the finest mesh; in a sweep the base
/// case, the one whose swept values are the study's scene's own.
fn reference_row(dir: &Path, t: &(Vec<String>, Vec<Vec<String>>)) -> usize {
    let size = column(t, "element_size_mm");
    if t.0.iter().any(|n| n.ends_with("_vs_finest")) {
        return (0..size.len())
            .min_by(|&a, &b| size[a].total_cmp(&size[b]))
            .unwrap();
    }
    let scene: yaml_serde::Value =
        yaml_serde::from_str(&std::fs::read_to_string(dir.join("scene.yaml")).unwrap()).unwrap();
    // The swept fields are the columns between `case` and `element_size_mm`.
    let end = t.0.iter().position(|n| n == "element_size_mm").unwrap();
    // A number, or null (a sweep whose base case has the option off, as mass scaling).
    let own: Vec<Option<f64>> = t.0[1..end]
        .iter()
        .map(|path| {
            let mut v = &scene;
            for k in path.split('.') {
                v = &v[k];
            }
            if v.is_null() {
                return None;
            }
            Some(
                v.as_f64()
                    .unwrap_or_else(|| panic!("{}: {path} in scene.yaml", dir.display())),
            )
        })
        .collect();
    t.1.iter()
        .position(|r| {
            r[1..end].iter().zip(&own).all(|(v, o)| match o {
                Some(o) => v.parse::<f64>().ok() == Some(*o),
                None => v == "null",
            })
        })
        .unwrap_or_else(|| panic!("{}: no base case in study.csv", dir.display()))
}

#[test]
fn committed_study_tables_match_their_cases() {
    let root = Path::new("validation");
    let mut studies = 0;
    for entry in std::fs::read_dir(root).unwrap() {
        let dir = entry.unwrap().path();
        if !dir.join("study.csv").is_file() {
            continue;
        }
        studies += 1;
        let t = table(&dir.join("study.csv"));
        let k_case = t.0.iter().position(|n| n == "case").unwrap();
        // The loads' DOFs: `F_N` and `M_Nm` in a mesh study, `Fx_N` and `My_Nm` in a sweep.
        let dofs: Vec<String> =
            t.0.iter()
                .filter_map(|n| n.strip_suffix("_mean"))
                .map(String::from)
                .collect();
        assert!(!dofs.is_empty(), "{}: no loads in study.csv", dir.display());
        let reference = reference_row(&dir, &t);
        for (i, row) in t.1.iter().enumerate() {
            let case = dir.join("cases").join(&row[k_case]);
            let post = json(&case.join("post/post.json"));
            let window = [
                post["window_s"][0].as_f64().unwrap(),
                post["window_s"][1].as_f64().unwrap(),
            ];
            let key = post["key_blade"].as_u64().unwrap();
            let loads = table(&case.join("loads.csv"));
            let time = column(&loads, "time_s");
            // A loads column's mean over the rows of w, as the window takes them.
            let mean_over = |name: &str, w: [f64; 2]| {
                let y = column(&loads, name);
                let v: Vec<f64> = (0..y.len())
                    .filter(|&j| time[j] >= w[0] && time[j] <= w[1])
                    .map(|j| y[j])
                    .collect();
                v.iter().sum::<f64>() / v.len() as f64
            };
            for dof in &dofs {
                let y = column(&loads, &format!("blade{key}_{dof}"));
                let w: Vec<f64> = (0..y.len())
                    .filter(|&j| time[j] >= window[0] && time[j] <= window[1])
                    .map(|j| y[j])
                    .collect();
                let n = w.len() as f64;
                let mean = w.iter().sum::<f64>() / n;
                let std = (w.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
                let (m, s) = (
                    column(&t, &format!("{dof}_mean"))[i],
                    column(&t, &format!("{dof}_std"))[i],
                );
                assert!(
                    close(m, mean, 1e-5) && close(s, std, 1e-5),
                    "{}: {dof} mean/std {m}/{s} in study.csv, {mean}/{std} from loads.csv",
                    case.display()
                );
                // Against the reference row: the finest mesh (a fraction off it) or the
                // sweep's base case (percent of it).
                let (rm, rs) = (
                    column(&t, &format!("{dof}_mean"))[reference],
                    column(&t, &format!("{dof}_std"))[reference],
                );
                let (label, a, b) = if t.0.contains(&format!("{dof}_mean_vs_finest")) {
                    ("vs_finest", m / rm - 1.0, s / rs - 1.0)
                } else {
                    ("pct_of_base", 100.0 * m / rm, 100.0 * s / rs)
                };
                let (ta, tb) = (
                    column(&t, &format!("{dof}_mean_{label}"))[i],
                    column(&t, &format!("{dof}_std_{label}"))[i],
                );
                assert!(
                    (ta - a).abs() <= 1e-5 * a.abs().max(1.0)
                        && (tb - b).abs() <= 1e-5 * b.abs().max(1.0),
                    "{}: {dof} {label} {ta}/{tb} in study.csv, {a}/{b} from its rows",
                    case.display()
                );
            }
            // The steady-milling check, where the study made it: over the window before
            // (the same length), the busiest blade's mean F and M, % of the key blade's
            // over the window.
            if t.0.iter().any(|n| n == "previous_window_F_pct") {
                let before = [window[0] - (window[1] - window[0]), window[0]];
                let blades = (0..)
                    .take_while(|b| loads.0.contains(&format!("blade{b}_F_N")))
                    .count();
                let f_before: Vec<f64> = (0..blades)
                    .map(|b| mean_over(&format!("blade{b}_F_N"), before))
                    .collect();
                let busiest =
                    (0..blades).fold(0, |a, b| if f_before[b] > f_before[a] { b } else { a });
                for (dof, col) in [
                    ("F_N", "previous_window_F_pct"),
                    ("M_Nm", "previous_window_M_pct"),
                ] {
                    let want = 100.0 * mean_over(&format!("blade{busiest}_{dof}"), before)
                        / mean_over(&format!("blade{key}_{dof}"), window);
                    let got = column(&t, col)[i];
                    assert!(
                        close(got, want, 1e-3),
                        "{}: {col} {got} in study.csv, {want} from loads.csv",
                        case.display()
                    );
                }
            }
            // The ice removed, where the study gives it: the hexes eroded over the window
            // (energy.csv's `live_hexes`, each of mesh.json's size) over the circular
            // segment beyond the cutting depth times the advance inside the block; the
            // blades' reach is post.json's, a share.
            if t.0.iter().any(|n| n == "eroded_share") {
                let scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[]).unwrap();
                let energy = table(&case.join("energy.csv"));
                let (et, live) = (column(&energy, "time_s"), column(&energy, "live_hexes"));
                let live_at = |x: f64| live[et.iter().rposition(|&v| v <= x + 1e-12).unwrap()];
                let size = &json(&case.join("mesh.json"))["ice"]["element_size_m"];
                let hex: f64 = (0..3).map(|k| size[k].as_f64().unwrap()).product();
                let eroded = (live_at(window[0]) - live_at(window[1])) * hex;
                let r = 0.5 * scene.propeller.diameter;
                let d = r - scene.ice.cutting_depth;
                let segment = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
                let ice = &scene.ice;
                let depth = |x: f64| {
                    (scene.motion.advance_mps * x - ice.clearance).clamp(0.0, ice.thickness_x)
                };
                let swept = segment * (depth(window[1]) - depth(window[0]));
                let got = column(&t, "eroded_share")[i];
                assert!(
                    close(got, eroded / swept, 5e-3),
                    "{}: eroded_share {got} in study.csv, {} from energy.csv",
                    case.display(),
                    eroded / swept
                );
                let reach = post["removal"]["reach_share"].as_f64().unwrap();
                assert!(close(column(&t, "reach_share")[i], reach, 1e-5));
                assert!(
                    reach > 0.0 && reach <= 1.0,
                    "{}: reach {reach}",
                    case.display()
                );
            }
            // The key blade's contact patch, where the study gives it: its mean ice nodes
            // in contact over the window times a quarter hex face, and its mean force
            // over that area.
            if t.0.iter().any(|n| n == "contact_area_m2") {
                let size = &json(&case.join("mesh.json"))["ice"]["element_size_m"];
                let face = (0..3)
                    .map(|k| size[k].as_f64().unwrap())
                    .product::<f64>()
                    .powf(2.0 / 3.0);
                let area = mean_over(&format!("blade{key}_contact_nodes"), window) * 0.25 * face;
                let force = mean_over(&format!("blade{key}_F_N"), window);
                let (a, p) = (
                    column(&t, "contact_area_m2")[i],
                    column(&t, "contact_pressure_pa")[i],
                );
                assert!(
                    close(a, area, 1e-5) && close(p, force / area, 1e-5),
                    "{}: contact {a} m^2, {p} Pa in study.csv; {area}, {} from loads.csv",
                    case.display(),
                    force / area
                );
            }
            let run = json(&case.join("run.json"));
            let wall = run["wall_s_whole_run"]
                .as_f64()
                .or_else(|| run["wall_s"].as_f64())
                .unwrap();
            assert!(
                close(column(&t, "wall_s")[i], wall, 1e-3),
                "{}: wall",
                case.display()
            );
            assert_eq!(column(&t, "steps")[i], run["steps"].as_f64().unwrap());
            // The ledger: energy.csv's last row is the run's final ledger.
            let energy = table(&case.join("energy.csv"));
            let ext = *column(&energy, "external_work_J").last().unwrap();
            let final_ext = run["final_ledger"]["external_work"].as_f64().unwrap();
            assert!(
                close(ext, final_ext, 1e-6),
                "{}: {ext} vs {final_ext}",
                case.display()
            );
        }
    }
    assert!(studies > 0, "no study in validation/");
}

/// A committed case's run files copied into a temporary directory and post-processed
/// there with this commit's `icemill post`.
/// Two CSV tables of numbers are the same: the same header, rows and first column (a
/// name), every other cell within 1e-9 (an empty cell empty in both).
fn same_table(committed: &Path, again: &Path) {
    let (committed, again) = (table(committed), table(again));
    assert_eq!(committed.0, again.0);
    assert_eq!(committed.1.len(), again.1.len(), "rows found");
    for (a, b) in committed.1.iter().zip(&again.1) {
        assert_eq!(a[0], b[0]);
        for (x, y) in a[1..].iter().zip(&b[1..]) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => {
                    assert!(close(x, y, 1e-9), "{a:?} committed, {b:?} from loads.csv")
                }
                _ => assert_eq!(x, y, "{a:?} committed, {b:?} from loads.csv"),
            }
        }
    }
}

/// A committed case posted again over its committed window: the same peaks and peaks
/// per pass as it committed. Returns the new post's directory.
fn peaks_again(case: &Path) -> tempfile::TempDir {
    let post = json(&case.join("post/post.json"));
    let w = &post["window_s"];
    let dir = post_again_over(case, Some([w[0].as_f64().unwrap(), w[1].as_f64().unwrap()]));
    for name in ["peaks.csv", "pass_peaks.csv"] {
        same_table(
            &case.join("post").join(name),
            &dir.path().join("post").join(name),
        );
    }
    dir
}

fn post_again(case: &Path) -> tempfile::TempDir {
    post_again_over(case, None)
}

/// `post_again` over `window` (the scene's where `None`).
fn post_again_over(case: &Path, window: Option<[f64; 2]>) -> tempfile::TempDir {
    post_again_with(
        case,
        icemill::post::PostOptions {
            window,
            ..Default::default()
        },
    )
}

/// `post_again` with the options `opts`.
fn post_again_with(case: &Path, opts: icemill::post::PostOptions) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in [
        "scene.yaml",
        "loads.csv",
        "energy.csv",
        "run.json",
        "mesh.json",
    ] {
        // A run stopped with a checkpoint (to be resumed elsewhere) has no run.json yet.
        if f == "run.json" && !case.join(f).exists() {
            continue;
        }
        std::fs::copy(case.join(f), dir.path().join(f))
            .unwrap_or_else(|e| panic!("{}: {e}", case.join(f).display()));
    }
    icemill::post::post(dir.path(), &opts).unwrap();
    dir
}

/// The model test (`validation/model-test/`, the baseline on a 600 mm sheet for 1 s): its
/// committed peaks and peaks per pass are its committed loads' (post, run again on the
/// committed files over the committed window, finds the same), the key blade peaks once
/// per revolution of the propeller, five times in the second, and the blades' mean peaks
/// spread less than one blade's passes.
#[test]
fn committed_model_test_peaks_are_its_loads_once_per_revolution() {
    let case = Path::new("validation/model-test");
    let post = json(&case.join("post/post.json"));
    let dir = peaks_again(case);
    // Passes of different blades are fair samples of one another: over the steady second
    // (after blade 0's partial first bite), the blades' mean peaks differ by less than one
    // blade's passes do.
    let spread_json = json(&dir.path().join("post/post.json"));
    let spread = spread_json["pass_spread"].clone();
    for load in ["F_N", "M_Nm", "F_raw_N"] {
        let s = spread
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["load"] == load)
            .unwrap_or_else(|| panic!("{load}: {spread}"));
        let (between, within) = (
            s["between_blades_std"].as_f64().unwrap(),
            s["within_blade_std"].as_f64().unwrap(),
        );
        assert!(s["passes"].as_u64().unwrap() >= 16, "{s}");
        assert!(
            between < within,
            "{load}: between blades {between}, within {within}"
        );
    }
    // The cutoff sensitivity at the post's own cutoff is the key blade's mean peak, and
    // the raw peak is above every filtered one (a low-pass only rounds a peak off here).
    let rows = spread_json["cutoff_sensitivity"].as_array().unwrap();
    let at = |c: Option<f64>| {
        rows.iter()
            .find(|r| r["cutoff_hz"].as_f64() == c)
            .unwrap_or_else(|| panic!("{c:?}: {rows:?}"))["force"]
            .as_f64()
            .unwrap()
    };
    let key_mean = spread
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["load"] == "F_N")
        .unwrap()["key_mean"]
        .as_f64()
        .unwrap();
    assert!(close(at(Some(200.0)), key_mean, 1e-9));
    for c in [50.0, 100.0, 200.0, 400.0, 1000.0] {
        assert!(at(None) > at(Some(c)), "raw against {c} Hz");
    }
    let key = post["key_blade"].as_u64().unwrap();
    let scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[]).unwrap();
    let revolution = 1.0 / scene.motion.rotation_rps;
    for dof in ["F_N", "M_Nm"] {
        let name = format!("blade{key}_{dof}");
        let times: Vec<f64> = table(&case.join("post/peaks.csv"))
            .1
            .iter()
            .filter(|r| r[0] == name)
            .map(|r| r[2].parse().unwrap())
            .collect();
        let end = scene.time.end;
        assert_eq!(
            times.len(),
            (end / revolution).round() as usize,
            "{name}: one peak per revolution, at {times:?} s"
        );
        for w in times.windows(2) {
            assert!(
                ((w[1] - w[0]) / revolution - 1.0).abs() < 0.2,
                "{name}: peaks at {times:?} s, a revolution is {revolution} s"
            );
        }
    }
}

/// The crush band at d/40 (`validation/crush-band/`): the run used the law scaled to its
/// hexes (the strains its log states are the scene's times L / h, h from its mesh), its
/// committed statistics are its committed loads', and over the window its plastic work
/// per eroded volume is the scaled law's area to erosion (1 to 1.5 times: the eroded hexes
/// take the area, the layer they leave crushed the rest). With SPEC's unscaled strains
/// the ratio would be 2.3.
#[test]
fn committed_crush_band_case_ran_the_scaled_law() {
    let case = Path::new("validation/crush-band");
    let scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[]).unwrap();
    let ice = &scene.materials.ice;
    let band = ice
        .crushed_layer
        .expect("the case sets materials.ice.crushed_layer_mm");
    let mesh = json(&case.join("mesh.json"));
    let h: Vec<f64> = common::element_size_m(&mesh);
    let hex_volume = h[0] * h[1] * h[2];
    assert!(close(band.element, hex_volume.cbrt(), 1e-12));
    let log = std::fs::read_to_string(case.join("run.log")).unwrap();
    let stated = format!(
        "crushed strain {:.4}, failure strain {:.4}",
        ice.crushed_strain, ice.failure_strain
    );
    assert!(log.contains(&stated), "run.log does not state `{stated}`");

    let dir = post_again(case);
    let (committed, again) = (
        table(&case.join("post/stats.csv")),
        table(&dir.path().join("post/stats.csv")),
    );
    assert_eq!(committed, again, "post/stats.csv is not its loads.csv's");

    let e = table(&case.join("energy.csv"));
    let (t, live, plastic) = (
        column(&e, "time_s"),
        column(&e, "live_hexes"),
        column(&e, "plastic_J"),
    );
    let [t0, t1] = [scene.post.window[0], scene.post.window[1]];
    let at = |x: f64| t.iter().rposition(|&s| s <= x + 1e-12).unwrap();
    let (a, b) = (at(t0), at(t1));
    let eroded = (live[a] - live[b]) * hex_volume;
    let sy = ice.yield_stress;
    let sr = ice.residual_yield_ratio * sy;
    let area =
        0.5 * (sy + sr) * ice.crushed_strain + sr * (ice.failure_strain - ice.crushed_strain);
    let ratio = (plastic[b] - plastic[a]) / eroded / area;
    assert!(
        eroded > 0.0 && (1.0..1.5).contains(&ratio),
        "plastic work per eroded volume {ratio:.3} x the law's area ({:.1} cm3 eroded)",
        eroded * 1e6
    );
}

/// A case's next pass (`validation/*/pass2/CASE`: the same run resumed from its last
/// checkpoint to one blade pass later, posted over that pass) is the case's run continued:
/// its `loads.csv` and `energy.csv` begin with the case's, row for row (the resume is
/// bitwise the run straight there), and its committed stats are its own loads' over its
/// window, as post finds them again.
#[test]
fn committed_next_passes_continue_their_cases() {
    let mut seen = 0;
    for study in std::fs::read_dir("validation").unwrap() {
        let pass2 = study.unwrap().path().join("pass2");
        let Ok(entries) = std::fs::read_dir(&pass2) else {
            continue;
        };
        for entry in entries {
            let next = entry.unwrap().path();
            let case = pass2
                .parent()
                .unwrap()
                .join("cases")
                .join(next.file_name().unwrap());
            for f in ["loads.csv", "energy.csv"] {
                let a = std::fs::read_to_string(case.join(f)).unwrap();
                let b = std::fs::read_to_string(next.join(f)).unwrap();
                assert!(
                    b.len() > a.len() && b.starts_with(&a),
                    "{}: does not continue {}",
                    next.join(f).display(),
                    case.join(f).display()
                );
            }
            let (w_case, w_next) = (
                json(&case.join("post/post.json"))["window_s"][1]
                    .as_f64()
                    .unwrap(),
                json(&next.join("post/post.json"))["window_s"][0]
                    .as_f64()
                    .unwrap(),
            );
            assert!(
                (w_case - w_next).abs() < 1e-12,
                "{}: its window starts where the case's ends",
                next.display()
            );
            let again = post_again(&next);
            let (committed, redone) = (
                table(&next.join("post/stats.csv")),
                table(&again.path().join("post/stats.csv")),
            );
            assert_eq!(committed, redone, "{}", next.display());
            // Over both windows at once, pass by pass: each pass is its own window's key
            // blade, with its mean and std.
            let window = |p: &Path| {
                let w = &json(&p.join("post/post.json"))["window_s"];
                [w[0].as_f64().unwrap(), w[1].as_f64().unwrap()]
            };
            let both = post_again_over(&next, Some([window(&case)[0], window(&next)[1]]));
            let passes = table(&both.path().join("post/passes.csv"));
            assert_eq!(passes.1.len(), 2, "{}", next.display());
            for (k, one) in [&case, &next].into_iter().enumerate() {
                let post = json(&one.join("post/post.json"));
                let key = post["key_blade"].as_u64().unwrap();
                assert_eq!(column(&passes, "blade")[k], key as f64, "{}", one.display());
                assert!(
                    (column(&passes, "start_s")[k] - window(one)[0]).abs() < 1e-9,
                    "{}",
                    one.display()
                );
                let s = post["stats"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|s| s["group"] == format!("blade{key}").as_str() && s["dof"] == "F_N")
                    .unwrap()
                    .clone();
                for stat in ["mean", "std"] {
                    let (a, b) = (
                        column(&passes, &format!("F_N_{stat}"))[k],
                        s["raw"][stat].as_f64().unwrap(),
                    );
                    assert!(close(a, b, 1e-6), "{}: {stat} {a} vs {b}", one.display());
                }
            }
            seen += 1;
        }
    }
    assert!(seen > 0, "no validation/*/pass2/ case");
}

/// The model test at S4 (`validation/model-test-s4/`): its committed peaks and peaks per
/// pass are its committed loads' (post run again over the committed window finds the
/// same), and its moments about the spindle point are its moments about the centre moved
/// to that point, row by row: M_s = M_c - (P - c) x F, with P the blade's spindle point
/// and c the centre at the middle of the row's interval (to the rows' six digits and the
/// turn within an interval).
#[test]
fn committed_model_test_at_s4_is_its_loads_about_both_points() {
    let case = Path::new("validation/model-test-s4");
    let _dir = peaks_again(case);
    let scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[]).unwrap();
    let mesh = icemill::mesh::build_propeller(&scene).unwrap();
    let prop = icemill::solve::contact::Propeller::of_scene(&scene, &mesh).unwrap();
    let loads = table(&case.join("loads.csv"));
    let t = column(&loads, "time_s");
    let mut checked = 0;
    for k in 0..scene.propeller.blades {
        let c = |n: &str| column(&loads, &format!("blade{k}_{n}"));
        let (f, mc, ms) = (
            [c("Fx_N"), c("Fy_N"), c("Fz_N")],
            [c("Mx_Nm"), c("My_Nm"), c("Mz_Nm")],
            [c("spindle_Mx_Nm"), c("spindle_My_Nm"), c("spindle_Mz_Nm")],
        );
        for i in 1..t.len() {
            let fi = [f[0][i], f[1][i], f[2][i]];
            if icemill::math::norm(fi) < 5.0 {
                continue;
            }
            let mid = 0.5 * (t[i - 1] + t[i]);
            let (_, centre) = prop.pose(mid);
            let arm = icemill::math::sub(prop.moment_point(k, mid), centre);
            let shift = icemill::math::cross(arm, fi);
            let size = icemill::math::norm([mc[0][i], mc[1][i], mc[2][i]]);
            for d in 0..3 {
                let moved = mc[d][i] - shift[d];
                assert!(
                    (ms[d][i] - moved).abs() <= 2e-3 * size + 1e-5,
                    "blade {k} t {}: spindle M{d} {} against {moved}",
                    t[i],
                    ms[d][i]
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked} rows in the ice");
}

/// Each sweep case's work over its window, split (`validation/*/work_split.csv`, written
/// by `validation/work_split.py`): recomputed here from the committed energy.csv (the
/// rows nearest the window's ends) and post.json. And what the table is committed for:
/// fracture takes under 1% of the propeller's work in every case, so chips broken off by
/// fracture do not take the load away at large chips; crushing and friction take the rest
/// (over 90%); and the larger the chip per blade pass, the larger friction's share, while
/// the eroded volume per pass stops following the swept volume (largest at 0.5-0.65 m/s
/// and at 4-5 rps, less at the largest chips) as the share of the swept ice that any blade
/// section passes through falls.
#[test]
fn committed_sweeps_split_their_work_over_each_pass() {
    let terms = [
        "external_work_J",
        "plastic_J",
        "friction_J",
        "fracture_J",
        "eroded_J",
    ];
    for (study, chip_grows_down_the_table) in [
        ("validation/sheet-advance-steady", true),
        ("validation/sheet-rotation", false),
    ] {
        let committed = table(&Path::new(study).join("work_split.csv"));
        let mut friction_share = Vec::new();
        let mut eroded = Vec::new();
        for row in &committed.1 {
            let case = Path::new(study).join("cases").join(&row[0]);
            let energy = table(&case.join("energy.csv"));
            let times = column(&energy, "time_s");
            let removal = &json(&case.join("post/post.json"))["removal"];
            let w = [
                removal["window_s"][0].as_f64().unwrap(),
                removal["window_s"][1].as_f64().unwrap(),
            ];
            let nearest = |x: f64| {
                (0..times.len())
                    .min_by(|&a, &b| (times[a] - x).abs().total_cmp(&(times[b] - x).abs()))
                    .unwrap()
            };
            let (ia, ib) = (nearest(w[0]), nearest(w[1]));
            let mut work = Vec::new();
            for (k, n) in terms.iter().enumerate() {
                let c = column(&energy, n);
                let again = c[ib] - c[ia];
                let said: f64 = row[3 + k].parse().unwrap();
                assert!(
                    close(again, said, 1e-6),
                    "{}: {n} {again} against {said}",
                    row[0]
                );
                work.push(again);
            }
            for (k, (key, scale)) in [("swept_m3", 1e6), ("eroded_m3", 1e6), ("reach_share", 1.0)]
                .iter()
                .enumerate()
            {
                let again = removal[key].as_f64().unwrap() * scale;
                let said: f64 = row[8 + k].parse().unwrap();
                assert!(
                    (again - said).abs() < 1e-4 * said.abs().max(1.0),
                    "{}: {key}",
                    row[0]
                );
            }
            assert!(
                work[3] < 0.01 * work[0],
                "{}: fracture {} of {} J",
                row[0],
                work[3],
                work[0]
            );
            assert!(
                work[1] + work[2] > 0.9 * work[0],
                "{}: crushing and friction {} of {} J",
                row[0],
                work[1] + work[2],
                work[0]
            );
            friction_share.push(work[2] / work[0]);
            eroded.push(row[9].parse::<f64>().unwrap());
        }
        // In order of the chip per pass, smallest first.
        if !chip_grows_down_the_table {
            friction_share.reverse();
            eroded.reverse();
        }
        assert!(
            friction_share.windows(2).all(|p| p[1] > p[0]),
            "{study}: friction's share {friction_share:?}"
        );
        let largest = eroded.iter().cloned().fold(0.0, f64::max);
        assert!(
            eroded[eroded.len() - 1] < 0.85 * largest && eroded[0] < largest,
            "{study}: eroded per pass {eroded:?}"
        );
    }
}

/// Two runs' passes paired (written by `validation/pass_pairs.py` into
/// `A/against_B.csv`): each uncut pass of `a` with `b`'s pass of the same blade whose force
/// peaks within a quarter of a blade pass of it, from their committed `pass_peaks.csv`.
/// Every committed pair's peaks and ratios, and the mean row's ratios, are recomputed; at
/// least `least` pairs. Returns the means over the pairs of [`PASS_LOADS`], `a`'s and `b`'s.
fn paired_passes(a: &Path, b: &Path, least: usize) -> Vec<(f64, f64)> {
    paired_passes_after(a, b, least, f64::NEG_INFINITY)
}

/// [`paired_passes`] of `a`'s passes whose force peaks after `after` s alone (`--after`).
fn paired_passes_after(a: &Path, b: &Path, least: usize, after: f64) -> Vec<(f64, f64)> {
    let uncut = |run: &Path| {
        let t = table(&run.join("post/pass_peaks.csv"));
        let cut = t.0.iter().position(|n| n == "cut").unwrap();
        (
            t.0.clone(),
            t.1.into_iter()
                .filter(|r| r[cut] == "false")
                .collect::<Vec<_>>(),
        )
    };
    let (fine, coarse) = (uncut(a), uncut(b));
    let at = |t: &(Vec<String>, Vec<Vec<String>>), r: &[String], name: &str| -> f64 {
        r[t.0.iter().position(|n| n == name).unwrap()]
            .parse()
            .unwrap()
    };
    let scene = icemill::scene::Scene::load(&b.join("scene.yaml"), &[]).unwrap();
    let quarter =
        0.25 / icemill::post::blade_pass_rate(scene.propeller.blades, scene.motion.rotation_rps);
    let mut pairs = Vec::new();
    for x in fine.1.iter().filter(|x| at(&fine, x, "F_N_time_s") > after) {
        for y in &coarse.1 {
            if x[0] == y[0]
                && (at(&fine, x, "F_N_time_s") - at(&coarse, y, "F_N_time_s")).abs() < quarter
            {
                pairs.push((x.clone(), y.clone()));
            }
        }
    }
    assert!(
        pairs.len() >= least,
        "{}: {} pairs, at least {least}",
        a.display(),
        pairs.len()
    );
    let name = b.file_name().unwrap().to_str().unwrap();
    let committed = table(&a.join(format!("against_{name}.csv")));
    assert_eq!(
        committed.1.len(),
        pairs.len() + 1,
        "the pairs and their mean"
    );
    for (row, (x, y)) in committed.1.iter().zip(&pairs) {
        assert_eq!(row[0], x[0], "blade");
        for (k, l) in PASS_LOADS.iter().enumerate() {
            let (p, q) = (at(&fine, x, l), at(&coarse, y, l));
            let cells = &row[2 + 3 * k..5 + 3 * k];
            assert!(
                a_b_ratio(cells, p, q, 1e-5),
                "{l} blade {}: {cells:?} against {p} {q}",
                x[0]
            );
        }
    }
    let mean = committed.1.last().unwrap();
    assert_eq!(mean[0], "mean");
    let mut means = Vec::new();
    for (k, l) in PASS_LOADS.iter().enumerate() {
        let n = pairs.len() as f64;
        let p = pairs.iter().map(|(x, _)| at(&fine, x, l)).sum::<f64>() / n;
        let q = pairs.iter().map(|(_, y)| at(&coarse, y, l)).sum::<f64>() / n;
        let ratio: f64 = mean[4 + 3 * k].parse().unwrap();
        assert!(
            close(ratio, p / q, 1e-5),
            "{l}: mean ratio {ratio} against {}",
            p / q
        );
        means.push((p, q));
    }
    means
}

/// The model test at S3 against S4, pass for pass (`validation/model-test-s3/`, written by
/// `validation/pass_pairs.py`): S3's pass peaks recomputed from its loads, then each of its
/// uncut passes paired with S4's pass of the same blade whose force peaks within a quarter
/// of a blade pass of it. The committed table is those pairs' peaks and ratios, and the
/// mean over the pairs; and what it is committed for: at least the goal's five pairs, and
/// S3's mean paired peak within 5% of S4's for the force and for the moment about each
/// point (the raw force below S4's by under 8%): refining from S4 moves the peaks by
/// under 5%.
#[test]
fn committed_model_test_at_s3_pairs_its_passes_with_s4s() {
    let (s3, s4) = (
        Path::new("validation/model-test-s3"),
        Path::new("validation/model-test-s4"),
    );
    let _dir = peaks_again(s3);
    let means = paired_passes(s3, s4, 5);
    for (l, (x, y)) in PASS_LOADS.iter().zip(means) {
        // The goal: within 5% for the force and the moment about each point; the raw
        // force (S3's sharper contact noise filtered by neither) below S4 by under 8%.
        let bound = match *l {
            "F_raw_N" => 0.92..1.0,
            "spindle_torque_Nm" => continue,
            _ => 0.95..1.05,
        };
        assert!(
            bound.contains(&(x / y)),
            "{l}: S3's mean paired peak is {:.4} of S4's, outside {bound:?}",
            x / y
        );
    }
}

/// The key blade's mean loads and the propeller's work of a sweep's turn
/// (`validation/turns_s3.py`), by (size, value) and (size, value, DOF).
struct Turn {
    table: (Vec<String>, Vec<Vec<String>>),
    means: std::collections::BTreeMap<(String, String, String), f64>,
    works: std::collections::BTreeMap<(String, String), f64>,
}

impl Turn {
    fn col(&self, name: &str) -> usize {
        self.table.0.iter().position(|n| n == name).unwrap()
    }

    /// The committed row of `size` and `value` (a case's value, or `V/BASE` for a ratio).
    fn row(&self, size: &str, value: &str) -> &Vec<String> {
        self.table
            .1
            .iter()
            .find(|r| r[0] == size && r[1] == value)
            .unwrap_or_else(|| panic!("{size} {value} in the table"))
    }

    fn ratio(&self, size: &str, value: &str, base: &str, dof: &str) -> f64 {
        let m = |v: &str| self.means[&(size.to_string(), v.to_string(), dof.to_string())];
        m(value) / m(base)
    }
}

/// A sweep's turn (written by `validation/turns_s3.py`): every case, posted again from its
/// committed loads over its window, gives the committed row (the key blade, its Fx, My, F
/// and M means, the eroded share, the propeller's work over the window and its crushing,
/// friction and fracture shares from `energy.csv`), and each ratio row `V/BASE` is the
/// cases' ratio.
fn turn_table(path: &str, cases: &[(&str, &str, &str, [f64; 2])], base: &str) -> Turn {
    let mut turn = Turn {
        table: table(Path::new(path)),
        means: Default::default(),
        works: Default::default(),
    };
    let (mut means, mut works) = (
        std::collections::BTreeMap::new(),
        std::collections::BTreeMap::new(),
    );
    let dofs = ["Fx_N", "My_Nm", "F_N", "M_Nm"];
    for &(size, value, case, window) in cases {
        let dir = post_again_over(Path::new(case), Some(window));
        let post = json(&dir.path().join("post/post.json"));
        let key = post["key_blade"].as_u64().unwrap();
        let row = turn.row(size, value).clone();
        let cell = |name: &str| -> f64 { row[turn.col(name)].parse().unwrap() };
        assert_eq!(
            row[turn.col("key_blade")],
            key.to_string(),
            "{size} {value}"
        );
        let eroded = post["removal"]["eroded_share"].as_f64().unwrap();
        assert!(
            close(cell("eroded_share"), eroded, 1e-5),
            "{size} {value} eroded share: {} against {eroded}",
            cell("eroded_share")
        );
        // The propeller's work over the window and its crushing, friction and fracture
        // shares, from energy.csv's rows nearest the window's ends.
        let energy = table(&Path::new(case).join("energy.csv"));
        let times = column(&energy, "time_s");
        let at = |name: &str, x: f64| {
            let i = (0..times.len())
                .min_by(|&a, &b| (times[a] - x).abs().total_cmp(&(times[b] - x).abs()))
                .unwrap();
            column(&energy, name)[i]
        };
        let work = |name: &str| at(name, window[1]) - at(name, window[0]);
        let total = work("external_work_J");
        assert!(
            close(cell("work_J"), total, 1e-5),
            "{size} {value} work: {} against {total}",
            cell("work_J")
        );
        for (share, term) in [
            ("crushing_share", "plastic_J"),
            ("friction_share", "friction_J"),
            ("fracture_share", "fracture_J"),
        ] {
            // Written to six decimals.
            let x = work(term) / total;
            assert!(
                (cell(share) - x).abs() < 1e-6,
                "{size} {value} {share}: {} against {x}",
                cell(share)
            );
        }
        works.insert((size.to_string(), value.to_string()), total);
        for dof in dofs {
            let m = post["stats"]
                .as_array()
                .unwrap()
                .iter()
                .find(|s| s["group"] == format!("blade{key}") && s["dof"] == dof)
                .unwrap()["filtered"]["mean"]
                .as_f64()
                .unwrap();
            let c = cell(&format!("{dof}_mean"));
            assert!(close(c, m, 1e-5), "{size} {value} {dof}: {c} against {m}");
            means.insert((size.to_string(), value.to_string(), dof.to_string()), m);
        }
    }
    (turn.means, turn.works) = (means, works);
    for &(size, value, _, _) in cases.iter().filter(|c| c.1 != base) {
        let row = turn.row(size, &format!("{value}/{base}")).clone();
        let cell = |name: &str| -> f64 { row[turn.col(name)].parse().unwrap() };
        for dof in dofs {
            let ratio = turn.ratio(size, value, base, dof);
            let c = cell(&format!("{dof}_mean"));
            assert!(
                close(c, ratio, 1e-5),
                "{size} {value}/{base} {dof}: {c} against {ratio}"
            );
        }
        let work = |v: &str| turn.works[&(size.to_string(), v.to_string())];
        let ratio = work(value) / work(base);
        assert!(
            close(cell("work_J"), ratio, 1e-5),
            "{size} {value}/{base} work ratio: {} against {ratio}",
            cell("work_J")
        );
    }
    turn
}

/// The advance's turn at S3 (`validation/advance-s3/`): the key blade's mean loads over the
/// first steady pass at 0.8 m/s (the committed S3 run, 0.05-0.10 s) and at 0.5 m/s (the
/// model test at S3, 0.10-0.15 s), and S4's same cases (`sheet-advance-steady/`), are the
/// committed table's ([`turn_table`]); and what it is committed for: the plateau (0.8 m/s
/// carries less than 0.5 m/s's mean force) at both sizes, no shallower at S3, with the
/// eroded share falling by more than 40%.
#[test]
fn committed_advance_at_s3_is_its_loads() {
    let turn = turn_table(
        "validation/advance-s3/advance.csv",
        &[
            ("S3", "0.5", "validation/model-test-s3", [0.10, 0.15]),
            (
                "S3",
                "0.8",
                "validation/advance-s3/advance_mps=0.8",
                [0.05, 0.10],
            ),
            (
                "S4",
                "0.5",
                "validation/sheet-advance-steady/cases/advance_mps=0.5",
                [0.10, 0.15],
            ),
            (
                "S4",
                "0.8",
                "validation/sheet-advance-steady/cases/advance_mps=0.8",
                [0.05, 0.10],
            ),
        ],
        "0.5",
    );
    let ratio = |size| turn.ratio(size, "0.8", "0.5", "F_N");
    assert!(
        ratio("S3") < 1.0 && ratio("S4") < 1.0,
        "{} {}",
        ratio("S3"),
        ratio("S4")
    );
    assert!(
        ratio("S3") <= ratio("S4"),
        "{} {}",
        ratio("S3"),
        ratio("S4")
    );
    for size in ["S3", "S4"] {
        let eroded: f64 = turn.row(size, "0.8/0.5")[turn.col("eroded_share")]
            .parse()
            .unwrap();
        assert!(eroded < 0.6, "{size}: the eroded share's ratio {eroded}");
    }
}

/// The water's load on the model test's peaks (`validation/hydrodynamic/`): each committed
/// model test posted over its committed window as committed and with `--hydrodynamic`
/// gives the committed passes and means. The water's share is one force of known size on
/// every blade, so no raw peak moves by more than it, and because the ice's force on a
/// blade in the ice points nearly as the water's does (forward, against the rotation), the
/// mean peak rises by most of it; the spindle torque, to which a share on the spindle axis
/// adds nothing, stays.
#[test]
fn committed_water_load_is_the_open_water_share_on_the_model_tests_peaks() {
    let root = Path::new("validation/hydrodynamic");
    let passes = table(&root.join("passes.csv"));
    let means = table(&root.join("means.csv"));
    let loads = PASS_LOADS;
    for (size, case) in [
        ("S4", "validation/model-test-s4"),
        ("S3", "validation/model-test-s3"),
    ] {
        let case = Path::new(case);
        let post = json(&case.join("post/post.json"));
        let w = &post["window_s"];
        let window = Some([w[0].as_f64().unwrap(), w[1].as_f64().unwrap()]);
        let uncut = |opts: icemill::post::PostOptions| {
            let dir = post_again_with(case, opts);
            let t = table(&dir.path().join("post/pass_peaks.csv"));
            let at =
                |r: &[String], name: &str| r[t.0.iter().position(|n| n == name).unwrap()].clone();
            t.1.iter()
                .filter(|r| at(r, "cut") == "false")
                .map(|r| {
                    let key = (at(r, "blade"), at(r, "pass"));
                    let v: Vec<f64> = loads.iter().map(|l| at(r, l).parse().unwrap()).collect();
                    (key, (at(r, "F_N_time_s"), v))
                })
                .collect::<std::collections::BTreeMap<_, _>>()
        };
        let dry = uncut(icemill::post::PostOptions {
            window,
            ..Default::default()
        });
        let wet = uncut(icemill::post::PostOptions {
            window,
            hydrodynamic: true,
            ..Default::default()
        });
        let dry_scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[]).unwrap();
        let named = format!(
            "effects=[{}, hydrodynamic_load]",
            dry_scene.effects.names().join(", ")
        );
        let scene = icemill::scene::Scene::load(&case.join("scene.yaml"), &[named]).unwrap();
        let water = icemill::solve::hydrodynamic::OpenWater::of_scene(&scene).unwrap();
        let z = water.blades as f64;
        let share = ((water.thrust_n / z).powi(2)
            + (water.torque_nm / (z * water.radius_m)).powi(2))
        .sqrt();
        let committed: Vec<&Vec<String>> = passes.1.iter().filter(|r| r[0] == size).collect();
        let both: Vec<_> = dry.keys().filter(|k| wet.contains_key(*k)).collect();
        assert_eq!(
            committed.len(),
            both.len(),
            "{size}: the passes neither post cuts"
        );
        assert!(both.len() >= 5, "{size}: {} passes", both.len());
        let mut sum = [[0.0; 2]; 5];
        for (row, k) in committed.iter().zip(&both) {
            assert_eq!((&row[1], &row[2]), (&k.0, &k.1), "{size}: the pass");
            let (d, w) = (&dry[*k], &wet[*k]);
            assert_eq!(row[3], d.0, "{size} {k:?}: the peak's time");
            for (i, l) in loads.iter().enumerate() {
                let c: [f64; 2] = [
                    row[4 + 2 * i].parse().unwrap(),
                    row[5 + 2 * i].parse().unwrap(),
                ];
                assert!(
                    close(c[0], d.1[i], 1e-6) && close(c[1], w.1[i], 1e-6),
                    "{size} {k:?} {l}: committed {c:?}, posted {} {}",
                    d.1[i],
                    w.1[i]
                );
                sum[i][0] += d.1[i];
                sum[i][1] += w.1[i];
            }
            // The raw force's peak moves by at most the share (|a + h| <= |a| + |h|).
            let raw = w.1[1] - d.1[1];
            assert!(
                raw.abs() <= share * (1.0 + 1e-4),
                "{size} {k:?}: raw F moved by {raw}, the share is {share}"
            );
            assert!(
                close(w.1[4], d.1[4], 1e-5),
                "{size} {k:?}: the spindle torque"
            );
        }
        let n = both.len() as f64;
        let gain = (sum[0][1] - sum[0][0]) / n;
        assert!(
            gain > 0.8 * share && gain <= share * (1.0 + 1e-3),
            "{size}: the mean filtered F peak rose by {gain}, the share is {share}"
        );
        let m = means.1.iter().find(|r| r[0] == size).unwrap();
        assert_eq!(m[1], both.len().to_string());
        for i in 0..5 {
            let (a, b) = (sum[i][0] / n, sum[i][1] / n);
            // Committed dry, wet, and wet / dry.
            let cells = &m[2 + 3 * i..5 + 3 * i];
            assert!(
                a_b_ratio(
                    &[cells[1].clone(), cells[0].clone(), cells[2].clone()],
                    b,
                    a,
                    1e-5
                ),
                "{size} {}: committed {cells:?} against {a} {b}",
                loads[i]
            );
        }
    }
}

/// The rotation's turn at S3 (`validation/rotation-s3/`): the key blade's mean loads over
/// the first steady pass at 3 and 4 rps (the committed S3 runs) and at 5 rps (the model
/// test at S3, 0.10-0.15 s), and S4's same cases (`sheet-rotation/`), are the committed
/// table's ([`turn_table`]); and what it is committed for: the turn survives refinement
/// (at both sizes 3 rps carries less than 5 rps's mean force and 4 rps more), and the
/// eroded share of the swept ice, which the turn follows, is the same at both sizes
/// within 5% at every speed, falling by more than half from 5 to 3 rps.
#[test]
fn committed_rotation_at_s3_is_its_loads() {
    let turn = turn_table(
        "validation/rotation-s3/rotation.csv",
        &[
            (
                "S3",
                "3",
                "validation/rotation-s3/rotation_rps=3",
                [1.0 / 12.0, 1.0 / 6.0],
            ),
            (
                "S3",
                "4",
                "validation/rotation-s3/rotation_rps=4",
                [0.125, 0.1875],
            ),
            ("S3", "5", "validation/model-test-s3", [0.10, 0.15]),
            (
                "S4",
                "3",
                "validation/sheet-rotation/cases/rotation_rps=3",
                [1.0 / 12.0, 1.0 / 6.0],
            ),
            (
                "S4",
                "4",
                "validation/sheet-rotation/cases/rotation_rps=4",
                [0.125, 0.1875],
            ),
            (
                "S4",
                "5",
                "validation/sheet-rotation/cases/rotation_rps=5",
                [0.10, 0.15],
            ),
        ],
        "5",
    );
    for size in ["S3", "S4"] {
        let (slow, mid) = (
            turn.ratio(size, "3", "5", "F_N"),
            turn.ratio(size, "4", "5", "F_N"),
        );
        assert!(slow < 1.0 && mid > 1.0, "{size}: 3/5 {slow}, 4/5 {mid}");
        let eroded: f64 = turn.row(size, "3/5")[turn.col("eroded_share")]
            .parse()
            .unwrap();
        assert!(
            eroded < 0.5,
            "{size}: the eroded share's ratio 3/5 {eroded}"
        );
    }
    for rps in ["3", "4", "5"] {
        let share = |size| -> f64 {
            turn.row(size, rps)[turn.col("eroded_share")]
                .parse()
                .unwrap()
        };
        assert!(
            close(share("S3"), share("S4"), 0.05),
            "{rps} rps: the eroded share {} at S3, {} at S4",
            share("S3"),
            share("S4")
        );
    }
}

/// A case's key blade (its `post.json`'s) and the mean over the case's window of any of
/// that blade's `loads.csv` columns, named without the `bladeK_` prefix.
fn key_blade_mean(case: &Path) -> (u64, impl Fn(&str) -> f64) {
    let post = json(&case.join("post/post.json"));
    let key = post["key_blade"].as_u64().unwrap();
    let w = &post["window_s"];
    let (a, b) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
    let loads = table(&case.join("loads.csv"));
    let times = column(&loads, "time_s");
    let mean = move |name: &str| {
        let v = column(&loads, &format!("blade{key}_{name}"));
        let inside: Vec<f64> = (0..times.len())
            .filter(|&i| times[i] >= a && times[i] <= b)
            .map(|i| v[i])
            .collect();
        inside.iter().sum::<f64>() / inside.len() as f64
    };
    (key, mean)
}

/// Where the blade meets the ice (`validation/contact-sides/`, written by
/// `validation/contact_sides.py`): each case's committed side means are its committed
/// loads' over its window on its key blade, the sides' nodes add up to the blade's nodes
/// in contact, and their forces' sum is at least the blade's force.
#[test]
fn committed_contact_by_side_is_its_loads() {
    // S3's cases are `advance-s3/`'s 0.8 m/s run and `model-test-s3/`'s first 0.15 s run
    // again with the contact by side: every column those runs wrote, the same bits.
    for (case, earlier) in [
        ("advance_mps=0.8", "validation/advance-s3/advance_mps=0.8"),
        ("advance_mps=0.5", "validation/model-test-s3"),
    ] {
        let by_side = table(
            &Path::new("validation/contact-sides/S3")
                .join(case)
                .join("loads.csv"),
        );
        let before = table(&Path::new(earlier).join("loads.csv"));
        assert!(by_side.1.len() <= before.1.len() && by_side.1.len() >= 1000);
        for (k, name) in before.0.iter().enumerate() {
            let j = by_side.0.iter().position(|n| n == name).unwrap();
            for (a, b) in by_side.1.iter().zip(&before.1) {
                assert_eq!(a[j], b[k], "{case}: {name} at {}", b[0]);
            }
        }
    }
    let t = table(Path::new("validation/contact-sides/sides.csv"));
    let col = |name: &str| t.0.iter().position(|n| n == name).unwrap();
    assert!(t.1.len() >= 2, "0.5 and 0.8 m/s");
    for row in &t.1 {
        let case = Path::new("validation/contact-sides").join(&row[col("case")]);
        let (key, mean) = key_blade_mean(&case);
        assert_eq!(row[col("key_blade")], key.to_string());
        let cell = |name: &str| -> f64 { row[col(name)].parse().unwrap() };
        let mut nodes = 0.0;
        let mut forces = 0.0;
        for side in ["back", "face", "edge"] {
            let (n, f) = (
                mean(&format!("{side}_contact_nodes")),
                mean(&format!("{side}_F_N")),
            );
            let c = cell(&format!("{side}_contact_nodes_mean"));
            assert!(
                close(c, n, 1e-5) || (c == 0.0 && n == 0.0),
                "{} {side}: {c} against {n}",
                row[1]
            );
            let c = cell(&format!("{side}_F_N_mean"));
            assert!(
                close(c, f, 1e-5) || (c == 0.0 && f == 0.0),
                "{} {side} F: {c} against {f}",
                row[1]
            );
            nodes += n;
            forces += f;
        }
        let all = mean("contact_nodes");
        assert!(
            close(nodes, all, 1e-4),
            "{}: the sides' {nodes} against {all}",
            row[1]
        );
        assert!(close(cell("contact_nodes_mean"), all, 1e-5));
        let force = mean("F_N");
        assert!(close(cell("F_N_mean"), force, 1e-5));
        assert!(
            forces >= force * (1.0 - 1e-6),
            "{}: {forces} < {force}",
            row[1]
        );
    }
    // What S3 against S4 is committed for: the face's mean pressure lower at S3 by the
    // same share at both advances; its area the same at 0.5 m/s (the band about three
    // hexes wide) and smaller at 0.8 m/s (under two at S4).
    let face = |size: &str, case: &str| -> (f64, f64) {
        let r =
            t.1.iter()
                .find(|r| r[col("size")] == size && r[col("case")].ends_with(case))
                .unwrap();
        let v = |name: &str| -> f64 { r[col(name)].parse().unwrap() };
        (v("face_area_mm2"), v("face_F_N_mean") / v("face_area_mm2"))
    };
    let ratio = |case: &str| {
        let ((a3, p3), (a4, p4)) = (face("S3", case), face("S4", case));
        (a3 / a4, p3 / p4)
    };
    let (area05, pressure05) = ratio("advance_mps=0.5");
    let (area08, pressure08) = ratio("advance_mps=0.8");
    assert!(
        (area05 - 1.0).abs() < 0.05,
        "0.5 m/s: S3's face area {area05} of S4's"
    );
    assert!(area08 < 0.95, "0.8 m/s: S3's face area {area08} of S4's");
    assert!(
        pressure05 < 1.0 && pressure08 < 1.0 && close(pressure05, pressure08, 0.03),
        "S3's face pressure {pressure05} and {pressure08} of S4's"
    );
}

/// Confinement on the model test's sheet at S4 (`validation/confinement/`, written by
/// `validation/confinement.py`): the first steady pass at 0.5 and 0.8 m/s with SPEC's law
/// (`contact-sides/S4/`) and with `confined_crushing`, whose scenes differ by the effect
/// alone. Each case's means, shares and work are the committed table's ([`turn_table`]),
/// and so are its crushing work per eroded volume and the key blade's pass peaks, posted
/// again; and what it is committed for: at both advances the confined ice carries more
/// mean force and more peak force than SPEC's, by less than the surface's widest (1.54),
/// crushes at more work per eroded volume, and breaks more (its fracture share of the
/// work is larger). On the model test's passes after the first
/// ([`paired_passes`], `confinement/model-test-s4/against_model-test-s4.csv`, against the
/// SPEC run of the same scene, `model-test-s4/`): at least the goal's five pairs, whose mean peak
/// force, and moments about both points, rise by more than nothing and less than 1.54.
#[test]
fn committed_confinement_is_its_loads() {
    let cases = [
        (
            "0.5",
            "spec",
            "validation/contact-sides/S4/advance_mps=0.5",
            [0.10, 0.15],
        ),
        (
            "0.5",
            "confined",
            "validation/confinement/model-test-s4",
            [0.10, 0.15],
        ),
        (
            "0.8",
            "spec",
            "validation/contact-sides/S4/advance_mps=0.8",
            [0.05, 0.10],
        ),
        (
            "0.8",
            "confined",
            "validation/confinement/advance_mps=0.8",
            [0.05, 0.10],
        ),
    ];
    let turn = turn_table("validation/confinement/confinement.csv", &cases, "spec");
    // The physics a checkpoint belongs to: without the run's end and its post.
    let physics = |case: &str| {
        icemill::scene::Scene::load(&Path::new(case).join("scene.yaml"), &[])
            .unwrap()
            .physics_yaml()
    };
    let mut peaks = std::collections::BTreeMap::new();
    for &(advance, effects, case, window) in &cases {
        let row = turn.row(advance, effects).clone();
        let cell = |name: &str| -> f64 { row[turn.col(name)].parse().unwrap() };
        // The scenes differ by the effect alone (and how long they ran).
        if effects == "confined" {
            let spec = cases
                .iter()
                .find(|c| c.0 == advance && c.1 == "spec")
                .unwrap()
                .2;
            assert_eq!(
                physics(case).replace("- confined_crushing\n", ""),
                physics(spec),
                "{advance}: the scenes differ by more than the effect"
            );
        }
        let dir = post_again_over(Path::new(case), Some(window));
        let post = json(&dir.path().join("post/post.json"));
        let key = post["key_blade"].as_u64().unwrap();
        let removal = &post["removal"];
        let per_volume =
            cell("work_J") * cell("crushing_share") / removal["eroded_m3"].as_f64().unwrap() / 1e3;
        assert!(
            close(cell("crushing_kJpm3"), per_volume, 1e-5),
            "{advance} {effects}: crushing per eroded volume {} against {per_volume}",
            cell("crushing_kJpm3")
        );
        // The key blade's longest pass in the window.
        let pass = post["pass_peaks"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["blade"].as_u64() == Some(key))
            .max_by(|a, b| {
                let len = |p: &serde_json::Value| {
                    p["end"].as_f64().unwrap() - p["start"].as_f64().unwrap()
                };
                len(a).total_cmp(&len(b))
            })
            .unwrap();
        let filtered = pass["peaks"].as_array().unwrap();
        let again = [
            filtered[0]["value"].as_f64().unwrap(),
            pass["raw_force"]["value"].as_f64().unwrap(),
            filtered[1]["value"].as_f64().unwrap(),
            filtered[2]["value"].as_f64().unwrap(),
            filtered[3]["value"].as_f64().unwrap(),
        ];
        for (name, x) in PASS_LOADS.iter().zip(again) {
            let name = format!("peak_{name}");
            assert!(
                close(cell(&name), x, 1e-5),
                "{advance} {effects} {name}: {} against {x}",
                cell(&name)
            );
        }
        peaks.insert((advance, effects), (again, per_volume));
    }
    for advance in ["0.5", "0.8"] {
        let row = turn.row(advance, "confined/spec").clone();
        let cell = |name: &str| -> f64 { row[turn.col(name)].parse().unwrap() };
        let ((a, wa), (b, wb)) = (peaks[&(advance, "confined")], peaks[&(advance, "spec")]);
        assert!(close(cell("crushing_kJpm3"), wa / wb, 1e-5));
        let f = turn.ratio(advance, "confined", "spec", "F_N");
        assert!(f > 1.0 && f < 1.54, "{advance}: mean F confined/spec {f}");
        assert!(
            a[0] > b[0] && a[0] < 1.54 * b[0],
            "{advance}: peak F {} against {}",
            a[0],
            b[0]
        );
        assert!(
            wa > wb,
            "{advance}: crushing work per eroded volume {wa} against {wb}"
        );
        let share = |e: &str| -> f64 {
            turn.row(advance, e)[turn.col("fracture_share")]
                .parse()
                .unwrap()
        };
        assert!(
            share("confined") > share("spec"),
            "{advance}: fracture's share {} against {}",
            share("confined"),
            share("spec")
        );
        for (k, name) in PASS_LOADS.iter().enumerate() {
            let c = cell(&format!("peak_{name}"));
            assert!(
                close(c, a[k] / b[k], 1e-5),
                "{advance} {name}: {c} against {}",
                a[k] / b[k]
            );
        }
    }
    let (confined, spec) = (
        Path::new("validation/confinement/model-test-s4"),
        Path::new("validation/model-test-s4"),
    );
    let _dir = peaks_again(confined);
    let means = paired_passes(confined, spec, 5);
    for (l, (x, y)) in PASS_LOADS.iter().zip(means) {
        if ["F_N", "F_raw_N", "M_Nm", "spindle_M_Nm"].contains(l) {
            assert!(
                x > y && x < 1.54 * y,
                "{l}: the mean paired peak {x} confined against {y}"
            );
        }
    }
}

/// The ice the passes before leave damaged (`validation/damaged-ice/`): each healed case is
/// its control resumed from the control's checkpoint at the heal time with every hex's
/// plastic strain set to zero (`validation/heal_checkpoint.py`). It is the control's scene
/// (the physics alike), resumed at the heal time, and its loads before it are the
/// control's to the bit. Its pass peaks are its loads', and its passes that peak after
/// the heal are paired with the control's (`against_CONTROL.csv`, recomputed). What the
/// study found, as bounds: healed, the mean paired force peak rises (intact ice is
/// crushed harder than the softened ice the passes before left), by under 15%: the
/// damage left behind is not the third of the peak the model misses.
#[test]
fn committed_healed_ice_is_its_loads() {
    let s4 = Path::new("validation/model-test-s4");
    let d40 = Path::new("validation/damaged-ice/d40");
    let _dir = peaks_again(d40);
    // The physics, with the frames' interval alike (the healed runs wrote a frame every
    // 10 ms, the S4 control every 50: an output's schedule, not the physics).
    let physics = |case: &Path| {
        let frames = ["time.field_interval_s=0.01".to_string()];
        icemill::scene::Scene::load(&case.join("scene.yaml"), &frames)
            .unwrap()
            .physics_yaml()
    };
    let rows = |case: &Path| {
        let mut r = csv::Reader::from_path(case.join("loads.csv")).unwrap();
        let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let body: Vec<Vec<String>> = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        (head, body)
    };
    for (case, control, heal) in [
        ("validation/damaged-ice/S4-healed-0.10", s4, 0.10),
        ("validation/damaged-ice/S4-healed-0.15", s4, 0.15),
        ("validation/damaged-ice/d40-healed-0.10", d40, 0.10),
        ("validation/damaged-ice/d40-healed-0.15", d40, 0.15),
    ] {
        let case = Path::new(case);
        assert_eq!(physics(case), physics(control), "{}", case.display());
        let run = json(&case.join("run.json"));
        let from = run["resumed_from_time_s"].as_f64().unwrap();
        assert!(
            (from - heal).abs() < 1e-4,
            "{}: resumed at {from}",
            case.display()
        );
        // Before the heal, the control's loads to the bit (in the columns both wrote: the
        // S4 control was written before the loads by side).
        let (a, b) = (rows(case), rows(control));
        let mut checked = 0;
        for (x, y) in a.1.iter().zip(&b.1) {
            if x[0].parse::<f64>().unwrap() >= from {
                break;
            }
            for (k, name) in a.0.iter().enumerate() {
                if let Some(j) = b.0.iter().position(|n| n == name) {
                    assert_eq!(x[k], y[j], "{}: {name} at {}", case.display(), x[0]);
                }
            }
            checked += 1;
        }
        assert!(
            checked > 900,
            "{}: {checked} rows before the heal",
            case.display()
        );
        let _dir = peaks_again(case);
        let means = paired_passes_after(case, control, 1, heal);
        let (x, y) = means[0];
        assert!(
            x > y && x < 1.15 * y,
            "{}: the mean paired F peak {x} healed against {y}",
            case.display()
        );
    }
}

/// What the ribs between the blades' bands could add (`validation/ribs/`): `ribs.csv` is
/// `advance-s3/advance.csv`'s cases (each recomputed from its run by
/// [`committed_advance_at_s3_is_its_loads`]) with the ice a pass leaves crushed at the
/// plastic work per eroded volume the case measured: `c W (1 - e) / e` added to the work
/// `W`. What it is committed for: at one rotation speed the key blade's mean force follows
/// the work per pass (0.5 to 0.8 m/s, to 2% at both sizes), so the work's factor bounds the
/// force's; and at the model test's 0.5 m/s the bound is no artefact of one mesh (S3 and S4
/// within 5%, between 1.2 and 1.6).
#[test]
fn committed_rib_bound_is_its_work_split() {
    let source = table(Path::new("validation/advance-s3/advance.csv"));
    let ribs = table(Path::new("validation/ribs/ribs.csv"));
    let cell = |t: &(Vec<String>, Vec<Vec<String>>), row: &[String], name: &str| -> f64 {
        let k = t.0.iter().position(|n| n == name).unwrap();
        row[k].parse().unwrap()
    };
    let cases: Vec<&Vec<String>> = source.1.iter().filter(|r| !r[1].contains('/')).collect();
    assert_eq!(cases.len(), 4);
    assert_eq!(ribs.1.len(), cases.len());
    let mut factor_at_05 = Vec::new();
    for (c, r) in cases.iter().zip(&ribs.1) {
        assert_eq!((&c[0], &c[1]), (&r[0], &r[1]));
        let e = cell(&source, c, "eroded_share");
        let share = cell(&source, c, "crushing_share");
        let w = cell(&source, c, "work_J");
        let f = cell(&source, c, "F_N_mean");
        let added = share * w * (1.0 - e) / e;
        let factor = (w + added) / w;
        let base = cases
            .iter()
            .find(|b| b[0] == c[0] && b[1] == "0.5")
            .unwrap();
        let follows = (f / cell(&source, base, "F_N_mean")) / (w / cell(&source, base, "work_J"));
        for (name, value) in [
            ("eroded_share", e),
            ("left_share", 1.0 - e),
            ("crushing_share", share),
            ("work_J", w),
            ("ribs_crushing_J", added),
            ("work_factor", factor),
            ("F_N_mean", f),
            ("F_N_mean_ribs_crushed", f * factor),
            ("F_over_work_against_0.5", follows),
        ] {
            assert!(
                close(cell(&ribs, r, name), value, 1e-5),
                "{} {}: {name} {} against {value}",
                r[0],
                r[1],
                cell(&ribs, r, name)
            );
        }
        assert!((follows - 1.0).abs() < 0.02, "{} {}: {follows}", r[0], r[1]);
        if c[1] == "0.5" {
            factor_at_05.push(factor);
        }
    }
    assert_eq!(factor_at_05.len(), 2);
    assert!(
        factor_at_05.iter().all(|f| (1.2..1.6).contains(f)),
        "{factor_at_05:?}"
    );
    assert!(
        close(factor_at_05[0], factor_at_05[1], 0.05),
        "{factor_at_05:?}"
    );
}

/// The key blade's whole contact patch, S3 against S4 (`validation/contact-sides/patch.csv`):
/// each row's mean F, nodes in contact and their area (nodes x h^2) over the case's window
/// are its loads'.
#[test]
fn committed_contact_patches_are_their_loads() {
    let t = table(Path::new("validation/contact-sides/patch.csv"));
    let col = |name: &str| t.0.iter().position(|n| n == name).unwrap();
    assert!(t.1.len() >= 6, "0.5 and 0.8 m/s and 3 rps at S3 and S4");
    for row in &t.1 {
        let case = Path::new(&row[col("dir")]);
        let (key, mean) = key_blade_mean(&case);
        assert_eq!(row[col("key_blade")], key.to_string());
        let h = &json(&case.join("mesh.json"))["ice"]["element_size_m"];
        let face = h[0].as_f64().unwrap() * h[1].as_f64().unwrap();
        let cell = |name: &str| -> f64 { row[col(name)].parse().unwrap() };
        let nodes = mean("contact_nodes");
        assert!(close(cell("F_N_mean"), mean("F_N"), 1e-5), "{}", row[2]);
        assert!(close(cell("contact_nodes_mean"), nodes, 1e-5), "{}", row[2]);
        assert!(
            close(cell("area_mm2"), nodes * face * 1e6, 1e-5),
            "{}",
            row[2]
        );
    }
    // What the table is committed for: at 3 rps (a band narrower than 0.8 m/s's for
    // nearly the same chip) S3's patch and force are S4's within 5%; at 0.8 m/s both
    // are more than 5% smaller.
    let ratio = |case: &str, name: &str| {
        let at = |size: &str| -> f64 {
            let r =
                t.1.iter()
                    .find(|r| r[col("case")] == case && r[col("size")] == size)
                    .unwrap();
            r[col(name)].parse().unwrap()
        };
        at("S3") / at("S4")
    };
    for name in ["area_mm2", "F_N_mean"] {
        assert!((ratio("3 rps", name) - 1.0).abs() < 0.05, "3 rps {name}");
        assert!(ratio("0.8 m/s", name) < 0.95, "0.8 m/s {name}");
    }
}
