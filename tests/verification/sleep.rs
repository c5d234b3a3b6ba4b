//! Sleeping ice (`numerics.sleep`, `src/solve/model/sleep.rs`): ice that the propeller
//! cannot reach before the next check is held at rest, and wakes before a blade can
//! touch it.

use crate::common;

use std::path::Path;

use crate::common::{icemill, text};
use icemill::scene::Scene;

/// The baseline on a d/40 mesh, a 120 mm wide block, with `extra` settings.
fn scene(extra: &[&str]) -> Scene {
    let mut sets: Vec<String> = ["mesh.size=d/40", "ice.length_y_mm=120"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(Path::new("assets/scenes/baseline.yaml"), &sets).unwrap()
}

/// The propeller's surface points at time `t` (rotated about x through its centre, which
/// advances along -x).
fn propeller_points(set: &icemill::mesh::MeshSet, s: &Scene, t: f64) -> Vec<[f64; 3]> {
    let w = icemill::solve::contact::angular_velocity(s.propeller.hand, s.motion.rotation_rps);
    let (sn, cs) = (w * t).sin_cos();
    let cx = -s.motion.advance_mps * t;
    set.propeller
        .surface
        .vertices
        .iter()
        .map(|v| [v[0] + cx, cs * v[1] - sn * v[2], sn * v[1] + cs * v[2]])
        .collect()
}

/// A 200 mm sheet, the propeller advancing at 2 m/s for 12 ms (24 mm into the ice): at
/// every check no held node is nearer to the propeller's surface than the look-ahead
/// (the rule's bound: a blade cannot reach a sleeping node before the ice wakes), held
/// nodes are at rest, and the far ice, asleep all along, has not moved a bit.
#[test]
fn sleeping_ice_is_never_within_reach_and_is_held_at_rest() {
    let look_ahead = 0.010;
    let s = scene(&[
        "ice.thickness_x_mm=200",
        "motion.advance_mps=2",
        "time.end_s=0.012",
        "post.window_s=[0, 0.012]",
        "numerics.sleep.enabled=true",
        "numerics.sleep.look_ahead_mm=10",
    ]);
    let set = icemill::mesh::build(&s).unwrap();
    let mut m = icemill::run::build_model(&s, &set).unwrap();
    m.step().unwrap();
    let ne = m.hex_count();
    let first = m.sleeping_hexes();
    assert!(
        first > ne / 2,
        "most of a 200 mm sheet sleeps at the start: {first} of {ne}"
    );
    let held_at_start: Vec<bool> = (0..m.node_count()).map(|n| m.is_held(n)).collect();
    let mut woke = 0;
    let mut checks = 0;
    let mut awake = 0.0;
    while m.time() < s.time.end {
        for _ in 0..200 {
            m.step().unwrap();
        }
        checks += 1;
        awake += (ne - m.sleeping_hexes()) as f64 / ne as f64;
        let points = propeller_points(&set, &s, m.time());
        // One copy per grid point is enough: copies at a point share their position.
        let mut held: Vec<[f64; 3]> = (0..m.node_count())
            .filter(|&n| m.is_held(n))
            .map(|n| {
                assert_eq!(m.v()[n], [0.0; 3], "held node {n} moves");
                m.x()[n]
            })
            .collect();
        held.sort_by(|a, b| a.partial_cmp(b).unwrap());
        held.dedup();
        for p in &held {
            let d2 = points
                .iter()
                .map(|q| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d2.sqrt() >= look_ahead,
                "a held node at {p:?} is {:.2} mm from the propeller at t = {:.4} s",
                1e3 * d2.sqrt(),
                m.time()
            );
        }
        woke = (0..m.node_count())
            .filter(|&n| held_at_start[n] && !m.is_held(n))
            .count();
    }
    assert!(checks >= 10);
    assert!(woke > 0, "the ice ahead of the advancing disc woke");
    // The cost prediction charges the awake share that it works out from the rule at
    // rest (`mean_awake_share`); the run's own share is within a fifth of it.
    let cal = icemill::solve::calibrate::Calibration {
        cpu: "test".into(),
        cpus: 1,
        ns_per_hex_step: 1000.0,
        kernels: "baseline".into(),
    };
    let predicted = icemill::solve::calibrate::predict_run(&cal, &s, &set, 1)
        .unwrap()
        .awake_share
        .expect("the scene sleeps");
    let measured = awake / checks as f64;
    eprintln!("awake share: run {measured:.4}, predicted {predicted:.4}");
    assert!(
        (predicted / measured - 1.0).abs() < 0.2,
        "awake share: the run {measured:.4}, the prediction {predicted:.4}"
    );
    let far: Vec<usize> = (0..m.node_count())
        .filter(|&n| held_at_start[n] && m.is_held(n))
        .collect();
    assert!(!far.is_empty());
    for &n in &far {
        assert_eq!(m.x()[n], m.x0()[n], "far node {n} moved");
    }
    // The frame shows which hexes sleep: every live hex that sleeps, each with its nodes
    // at rest, and no other.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ice.vtu");
    icemill::run::frames::ice_frame(&m, 0.35)
        .write_vtu(&path)
        .unwrap();
    let g = common::read_grid(&path);
    let (ids, asleep) = (
        common::cell_i32(&g, "element_id"),
        common::cell_i32(&g, "asleep"),
    );
    let sleeping = m.asleep().unwrap();
    assert_eq!(ids.len(), asleep.len());
    let mut shown = 0;
    for (&e, &a) in ids.iter().zip(&asleep) {
        assert_eq!(
            a == 1,
            sleeping[e as usize],
            "hex {e}: asleep {a} in the frame"
        );
        if a == 1 {
            shown += 1;
            for &n in &m.conn()[e as usize] {
                // Held, or fixed by the scene (the lateral ends): at rest either way.
                assert_eq!(
                    m.v()[n as usize],
                    [0.0; 3],
                    "hex {e} sleeps, its node {n} moves"
                );
            }
        }
    }
    assert_eq!(
        shown,
        m.sleeping_hexes(),
        "the frame shows every sleeping hex"
    );
}

/// The blade 0 force statistics of `loads.csv` rows: mean, standard deviation, peak.
fn stats(dir: &Path, column: &str) -> [f64; 3] {
    let t = std::fs::read_to_string(dir.join("loads.csv")).unwrap();
    let mut lines = t.lines();
    let i = lines
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == column)
        .unwrap();
    let v: Vec<f64> = lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    [mean, std, v.iter().cloned().fold(0.0, f64::max)]
}

fn solve(dir: &Path, sets: &[&str], extra: &[&str]) -> std::process::Output {
    common::solve_baseline(dir, sets, extra)
}

const SHORT: [&str; 6] = [
    "mesh.size=d/40",
    "ice.length_y_mm=120",
    "time.end_s=0.008",
    "time.output_interval_s=1.0e-4",
    "time.field_interval_s=0.004",
    "post.window_s=[0, 0.008]",
];

/// Sleeping on, against the same scene without: on the short block the back of the
/// block sleeps until the disc comes near, and on a 200 mm sheet most of it sleeps; the
/// blade's loads stay within 0.5% over the first 8 ms (measured: at most 0.02%). Over a
/// whole revolution at d/40 (docs/validation.md) the 300 mm sheet stays within the
/// scatter of chance (0.06% in the worst 50 ms window at the default look-ahead), while
/// the short block moves by 1.2% on the key blade's mean: what sleeps there is its
/// corners towards the fixed ends, which stiffens its load path to them.
#[test]
fn sleeping_keeps_the_loads_of_the_run_without() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, extra) in [("block", None), ("sheet", Some("ice.thickness_x_mm=200"))] {
        let (plain, slept) = (
            tmp.path().join(format!("{name}-plain")),
            tmp.path().join(format!("{name}-slept")),
        );
        let mut sets = SHORT.to_vec();
        sets.extend(extra);
        let o = solve(&plain, &sets, &[]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        sets.push("numerics.sleep.enabled=true");
        let o = solve(&slept, &sets, &[]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let energy = std::fs::read_to_string(slept.join("energy.csv")).unwrap();
        let head: Vec<&str> = energy.lines().next().unwrap().split(',').collect();
        let at = |name: &str| head.iter().position(|c| *c == name).unwrap();
        let first: Vec<f64> = energy
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(first[at("sleeping_hexes")] > 0.0, "{name}: nothing slept");
        for column in ["blade0_F_N", "blade0_M_Nm"] {
            let (a, b) = (stats(&plain, column), stats(&slept, column));
            if column == "blade0_F_N" {
                assert!(a[0] > 1.0, "{name}: the blade milled ({a:?})");
            }
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() <= 5e-3 * a[k],
                    "{name}, {column} statistic {k}: {} without sleeping, {} with",
                    a[k],
                    b[k]
                );
            }
        }
    }
}

/// A 200 mm sheet with sleeping ice: the same bits on 1 and 2 threads and through a
/// checkpoint written between checks, and a ledger closed to 2% with the slept energy in
/// it (as `milling.rs`: the blade's first touch at 2.3 ms costs 1.5% with or without
/// sleeping, measured).
#[test]
fn a_sleeping_sheet_is_the_same_on_any_thread_count_and_through_a_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let mut sets = SHORT.to_vec();
    sets.extend([
        "ice.thickness_x_mm=200",
        "numerics.sleep.enabled=true",
        "numerics.sleep.look_ahead_mm=10",
        "time.checkpoint_interval_s=0.0025",
    ]);
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    let cut = tmp.path().join("cut");
    let o = solve(&one, &sets, &["--threads", "1"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = solve(&two, &sets, &["--threads", "2"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let steps: u64 = {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(one.join("run.json")).unwrap()).unwrap();
        j["steps"].as_u64().unwrap()
    };
    let abort = (steps * 7 / 10).to_string();
    let o = solve(&cut, &sets, &["--abort-at-step", &abort]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let o = icemill(&["solve", "--resume", cut.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["energy.csv", "loads.csv"] {
        let a = std::fs::read(one.join(f)).unwrap();
        assert!(
            a == std::fs::read(two.join(f)).unwrap(),
            "{f}: 1 and 2 threads differ"
        );
        assert!(
            a == std::fs::read(cut.join(f)).unwrap(),
            "{f}: resumed run differs"
        );
    }
    let energy = std::fs::read_to_string(one.join("energy.csv")).unwrap();
    let head: Vec<&str> = energy.lines().next().unwrap().split(',').collect();
    let at = |name: &str| head.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<f64>> = energy
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let last = rows.last().unwrap();
    assert!(last[at("plastic_J")] > 0.0, "the blade crushed ice");
    assert!(last[at("sleeping_hexes")] > 0.0);
    let worst = rows
        .iter()
        .filter(|r| r[at("external_work_J")] > 1e-4)
        .map(|r| r[at("balance_error")].abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.02, "balance error {worst}");
}

/// Ice that falls asleep moving gives its kinetic energy to the ledger's `slept` term:
/// a 200 mm sheet thrown at 0.1 m/s, its far part asleep at the first check, books
/// exactly the stopped nodes' 1/2 m v^2 (the held ones and the copies tied to them),
/// and the ledger stays closed.
#[test]
fn ice_that_falls_asleep_moving_books_its_kinetic_energy() {
    let s = scene(&[
        "ice.thickness_x_mm=200",
        "effects=[crushing, erosion, fracture, propeller_contact]",
        "numerics.sleep.enabled=true",
    ]);
    let set = icemill::mesh::build(&s).unwrap();
    let mut m = icemill::run::build_model(&s, &set).unwrap();
    // Every node but the fixed lateral ends (y = +-60 mm).
    let free: Vec<u32> = (0..m.node_count() as u32)
        .filter(|&n| m.x0()[n as usize][1].abs() < 0.06 - 1e-6)
        .collect();
    m.set_velocity(&free, [0.0, 0.0, 0.1]);
    let before = m.ledger();
    let kinetic0 = before.kinetic;
    assert!(kinetic0 > 0.0);
    let l = m.step_with_ledger().unwrap();
    // The nodes that stopped: those held, and the copies tied to them.
    let held_mass: f64 = (0..m.node_count())
        .filter(|&n| m.x0()[n][1].abs() < 0.06 - 1e-6 && m.v()[n] == [0.0; 3])
        .map(|n| m.mass()[n])
        .sum();
    assert!(m.sleeping_hexes() > 0);
    let expected = 0.5 * held_mass * 0.1 * 0.1;
    assert!(
        (l.slept - expected).abs() <= 1e-9 * expected,
        "slept {} J, held nodes' kinetic energy {} J",
        l.slept,
        expected
    );
    assert!(
        l.slept < kinetic0,
        "the ice near the propeller stays awake and moving"
    );
    for n in (0..m.node_count()).filter(|&n| m.is_held(n)) {
        assert_eq!(m.v()[n], [0.0; 3]);
    }
    // The moving ice strikes the held boundary. A sudden stop at fixed nodes costs the
    // ledger a little by itself (measured after 200 steps: 0.39% here, 0.62% for the
    // same sheet without sleeping, which strikes only its fixed lateral ends).
    for _ in 0..200 {
        m.step().unwrap();
    }
    let l = m.step_with_ledger().unwrap();
    assert!(
        l.balance_error().abs() < 1e-2,
        "balance {}",
        l.balance_error()
    );
}
