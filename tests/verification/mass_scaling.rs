//! Selective, dynamic mass scaling (`model::mass_scaling`): the mass the stable-step
//! formula asks for, when a hex first needs it; the wave speed of the scaled mass; the
//! ledger with the added mass's kinetic energy; the same bits on any threads and across
//! a checkpoint.

use crate::common::*;
use icemill::solve::hex8;
use icemill::solve::{Model, SolverOptions};

/// A lone hex (side `h`), elastic, its base fixed and its top driven down at 1 m/s, with
/// no bulk viscosity (so that its step is $s_f\,l/(c\sqrt F)$ exactly) and mass scaling
/// to `ratio` times its intact step, up to `max_share` of its mass.
fn crushed_hex(h: f64, ratio: f64, max_share: f64) -> (Model, Vec<u32>, Vec<u32>) {
    let mesh = block([1, 1, 1], h, false);
    let opts = SolverOptions {
        bulk_viscosity: (0.0, 0.0),
        mass_scaling_ratio: Some(ratio),
        mass_scaling_max_share: max_share,
        ..SolverOptions::default()
    };
    let mut m = Model::new(&mesh, &materials(), effects(&[]), opts);
    let top = nodes_at(&m, 2, h);
    let bottom = nodes_at(&m, 2, 0.0);
    m.prescribe_velocity(&top, [0.0, 0.0, -1.0], [true; 3]);
    m.prescribe_velocity(&bottom, [0.0; 3], [true; 3]);
    (m, top, bottom)
}

fn length(m: &Model) -> f64 {
    let x = m.conn()[0].map(|n| m.x()[n as usize]);
    let b = hex8::b_vectors(&x);
    hex8::characteristic_length(&x, hex8::volume_from_b(&x, &b))
}

/// A hex crushed to half its height under a target of half the intact hexes' step (the
/// lone hex's own is 0.73 of that, its thin factor): no mass while its step is above the
/// target; at the first step whose length puts it below, the mass
/// $8 m_c((\Delta t_t/\Delta t_e)^2 - 1)$ of the formula, to rounding, and that step is
/// the target; from there every step is the target, and at half height the hex's mass is
/// the formula's for the last length it was judged at.
#[test]
fn a_crushed_hex_takes_the_formulas_mass_when_it_first_needs_it() {
    let h = 0.01;
    let (mut m, top, bottom) = crushed_hex(h, 0.5, 1.0);
    let target = m.mass_scaling_target().expect("scaling on");
    let corner0 = m.hex_const()[0].corner_mass;
    let l0 = length(&m);
    let c = m.material().wave_speed;
    assert!(
        (target / (0.5 * 0.9 * l0 / c) - 1.0).abs() < 1e-12,
        "target {target:.6e} s"
    );
    // The first step (from rest) gives the hex's own step at its intact length.
    m.step().unwrap();
    let dt0 = m.dt();
    assert!(dt0 > target && m.added_mass() == 0.0);
    let mut first = None;
    let mut last_l = l0;
    while m.x()[top[0] as usize][2] - m.x()[bottom[0] as usize][2] > 0.5 * h {
        // The hex's own step at the length this step judges it at (2c sqrt(F) / l).
        let l = length(&m);
        let dt_e = dt0 * l / l0;
        let before = m.added_mass();
        m.step().unwrap();
        let added = m.added_mass() - before;
        if first.is_none() {
            if dt_e >= target {
                assert_eq!(added, 0.0, "mass added at dt_e = {dt_e:.4e} s");
            } else {
                let want = 8.0 * corner0 * ((target / dt_e).powi(2) - 1.0);
                assert!(
                    (added / want - 1.0).abs() < 1e-9,
                    "added {added:.6e} kg, the formula {want:.6e} kg"
                );
                first = Some(m.steps());
            }
        }
        if first.is_some() {
            assert!(
                (m.dt() / target - 1.0).abs() < 1e-12,
                "step {:.6e} s against the target {target:.6e} s",
                m.dt()
            );
            last_l = l;
        }
        assert!(m.steps() < 100_000);
    }
    assert!(first.is_some(), "the hex never needed mass");
    let mass: f64 = m.mass().iter().sum();
    let want = 8.0 * corner0 * (target * l0 / (dt0 * last_l)).powi(2);
    assert!(
        (mass / want - 1.0).abs() < 1e-9,
        "mass {mass:.6e} kg at length {last_l:.4e} m, the formula {want:.6e} kg"
    );
    assert_eq!(m.scaled_hexes(), 1);
    assert!((m.added_mass() - (mass - 8.0 * corner0)).abs() < 1e-12 * mass);
}

/// A confined bar (two hexes square, so not thin) scaled to twice its step everywhere
/// carries its wave at $c/\sqrt s$, $s = 4$: half the speed of the same bar unscaled,
/// within 1%.
#[test]
fn a_bar_of_scaled_mass_carries_its_wave_at_c_over_root_s() {
    let h = 0.005;
    let n = 160;
    let mesh = block([n, 2, 2], h, false);
    let speed = |ratio: Option<f64>| {
        let opts = SolverOptions {
            element: icemill::solve::model::Element::Reduced,
            mass_scaling_ratio: ratio,
            mass_scaling_max_share: 4.0,
            ..SolverOptions::default()
        };
        let mut m = Model::new(&mesh, &materials(), effects(&[]), opts);
        let c = confined_bar_speed(&mut m, n, h);
        (c, m.added_mass() / m.ice_mass())
    };
    let (c1, none) = speed(None);
    let (c4, share) = speed(Some(2.0));
    assert_eq!(none, 0.0);
    assert!(
        (share - 3.0).abs() < 1e-3,
        "added {share} of the mass, not 3"
    );
    assert!(
        (c4 / c1 - 0.5).abs() < 0.005,
        "scaled {c4:.1} m/s against {c1:.1} m/s unscaled: {:.4}",
        c4 / c1
    );
}

/// The bound: a target that needs more than `time.mass_scaling_max_share` stops the run
/// with an error that names the time and the share.
#[test]
fn mass_beyond_the_bound_stops_the_run_by_name() {
    let (mut m, _, _) = crushed_hex(0.01, 1.5, 0.05);
    let err = m.step().expect_err("mass over the 5% bound");
    let text = err.to_string();
    // The lone hex's own step is 0.73 of the intact hexes': (1.5 / 0.734)^2 - 1 of its mass.
    let share = m.added_mass() / m.ice_mass();
    assert!(share > 2.0, "{share}");
    assert!(
        text.contains(&format!("{:.3}%", 100.0 * share))
            && text.contains("t = 0")
            && text.contains("mass_scaling_max_share"),
        "{text}"
    );
}

/// The quick scene milled with scaling on: mass is added while the blade crushes, the
/// ledger (with the added mass's kinetic energy supplied) closes to 0.1%, and the run is
/// bitwise the same on one thread and on two, and ended and resumed from its checkpoint to
/// a later end.
#[test]
fn the_quick_scene_with_mass_scaling_closes_its_ledger_and_repeats_its_bits() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, end: &str, threads: &str, resume: bool| {
        let out = dir.path().join(name);
        let end = format!("time.end_s={end}");
        let mut args = vec![
            "solve",
            "assets/scenes/quick.yaml",
            "-o",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            threads,
            "--set",
            &end,
            "--set",
            "time.mass_scaling_ratio=1.0",
            "--set",
            "time.checkpoint_interval_s=0.002",
        ];
        if resume {
            // `run` goes on from the checkpoint to a later end.
            args[0] = "run";
            args.push("--resume");
        }
        let o = icemill(&args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        out
    };
    let a = run("a", "0.006", "2", false);
    let b = run("b", "0.004", "1", false);
    run("b", "0.006", "1", true);
    let csv = |d: &std::path::Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(csv(&a, "energy.csv"), csv(&b, "energy.csv"), "energy.csv");
    assert_eq!(csv(&a, "loads.csv"), csv(&b, "loads.csv"), "loads.csv");
    let energy = csv(&a, "energy.csv");
    let header: Vec<&str> = energy.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = energy
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |name: &str| last[header.iter().position(|h| *h == name).unwrap()];
    assert!(col("added_mass_kg") > 0.0 && col("scaled_hexes") > 0.0);
    assert!(col("mass_scaling_J") > 0.0);
    assert!(
        col("balance_error").abs() < 1e-3,
        "balance {}",
        col("balance_error")
    );
    let summary: serde_json::Value = serde_json::from_str(&csv(&a, "run.json")).expect("run.json");
    // run.json at the run's end, a step or more past the last row.
    let added = summary["added_mass_kg"].as_f64().unwrap();
    assert!((added / col("added_mass_kg") - 1.0).abs() < 0.1, "{added}");
    assert!(summary["scaled_hexes"].as_u64().unwrap() > 0);
    assert!(summary["mass_scaling_target_s"].as_f64().unwrap() > 0.0);
}

/// A thin hex that took mass keeps the thin factor of its topology: judged again after a
/// change nearby, its patch is taken without the added mass, so its factor is the one an
/// unscaled model of the same topology gives (taken with the heavier hex against its
/// lighter patch, the factor grew with the mass and asked for more without end).
#[test]
fn a_scaled_thin_hex_keeps_its_topologys_factor() {
    let h = 0.01;
    let mesh = block([1, 1, 3], h, false);
    let build = |ratio: Option<f64>| {
        let opts = SolverOptions {
            mass_scaling_ratio: ratio,
            mass_scaling_max_share: 10.0,
            ..SolverOptions::default()
        };
        let mut m = Model::new(&mesh, &materials(), effects(&["erosion"]), opts);
        let top = nodes_at(&m, 2, 3.0 * h);
        let bottom = nodes_at(&m, 2, 0.0);
        m.prescribe_velocity(&top, [0.0, 0.0, -1.0], [true; 3]);
        m.prescribe_velocity(&bottom, [0.0; 3], [true; 3]);
        m
    };
    let top_hex = (0..3)
        .find(|&e| {
            let m = build(None);
            m.conn()[e].iter().all(|&n| m.x0()[n as usize][2] > 0.5 * h)
                && m.conn()[e].iter().any(|&n| m.x0()[n as usize][2] > 2.5 * h)
        })
        .unwrap();
    let bottom_hex = (0..3)
        .find(|&e| {
            let m = build(None);
            m.conn()[e].iter().all(|&n| m.x0()[n as usize][2] < 1.5 * h)
        })
        .unwrap();
    let mut m = build(Some(0.6));
    let base = m.hex_const()[top_hex].corner_mass;
    while m.hex_const()[top_hex].corner_mass < 2.0 * base {
        m.step().unwrap();
        assert!(m.steps() < 100_000, "the top hex never took twice its mass");
    }
    // The same topology unscaled: the bottom hex eroded, every hex judged.
    let mut fresh = build(None);
    fresh.erode_hex(bottom_hex);
    fresh.step().unwrap();
    m.erode_hex(bottom_hex);
    m.step().unwrap();
    let (scaled, own) = (m.hex_const()[top_hex].thin, fresh.hex_const()[top_hex].thin);
    assert!(own > 1.0, "the rod is thin: {own}");
    assert!(
        (scaled / own - 1.0).abs() < 1e-6,
        "the scaled hex's factor {scaled} against its topology's {own}"
    );
}
