//! The intrinsic cohesive element (`numerics.cohesive: intrinsic`, a cohesive element in
//! every internal face from t = 0) against known answers: the compliance and the step its
//! stiffness costs, one element driven through mode I, mode II, mixed mode and an
//! unload-reload (the area under each curve is its G_c), and a bar pulled apart.

use crate::common::*;

/// Cohesive layers add compliance: with fracture, the confined-bar wave is slower by
/// sqrt(1 + M / (alpha E)), M = lambda + 2G the constrained modulus; and the stable step
/// is smaller, as the mesh estimate says.
#[test]
fn cohesive_stiffness_costs_compliance_and_time_step_as_documented() {
    let h = 0.005;
    let n = 160;
    let mesh = block([n, 1, 1], h, true);
    let mut m = intrinsic(&mesh, &["fracture"]);
    let left = nodes_at(&m, 0, 0.0);
    for k in 0..m.node_count() as u32 {
        if left.contains(&k) {
            m.prescribe_velocity(&[k], [0.02, 0.0, 0.0], [true; 3]);
        } else {
            m.prescribe_velocity(&[k], [0.0; 3], [false, true, true]);
        }
    }
    // Time step of a 3D block (interior hexes have all six faces) against the estimate
    // of `icemill mesh`, and against the bulk step.
    let mats = materials();
    let cube = intrinsic(&block([4, 4, 4], h, true), &["fracture"]);
    let plain = model(&block([4, 4, 4], h, false), &[]);
    let est = cube_estimate(h, icemill::scene::CohesiveForm::Intrinsic);
    assert!(
        (cube.dt() - est.dt_s).abs() < 1e-3 * est.dt_s,
        "dt {} vs estimate {}",
        cube.dt(),
        est.dt_s
    );
    assert!((plain.dt() - est.dt_bulk_s).abs() < 1e-3 * est.dt_bulk_s);
    assert!(
        cube.dt() < 0.3 * plain.dt(),
        "cohesive dt {} vs bulk {}",
        cube.dt(),
        plain.dt()
    );
    // Wave speed through the layers.
    let x_at = |frac: f64| (frac * n as f64).round() * h;
    let c = front_speed(&mut m, x_at(0.25), x_at(0.75), 0.01);
    let e = mats.ice.youngs_modulus;
    let nu = mats.ice.poisson_ratio;
    let cm = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let expect = m.material().wave_speed / (1.0 + cm / (20.0 * e)).sqrt();
    assert!(
        ((c - expect) / expect).abs() < 0.02,
        "measured {c:.1} m/s, expected {expect:.1} m/s (c_d {:.1})",
        m.material().wave_speed
    );
}

/// Drive a single cohesive element by moving the upper hex rigidly. Returns the ledger
/// and the traction history (opening, traction along the drive direction).
fn drive_cohesive(
    dir: [f64; 3],
    speed: f64,
    reverse_at: Option<f64>,
) -> (icemill::solve::Ledger, Vec<(f64, f64)>, f64) {
    let h = 0.003;
    let mesh = block([1, 1, 2], h, true);
    let mut m = intrinsic(&mesh, &["fracture"]);
    let lower: Vec<u32> = (0..8).collect();
    let upper: Vec<u32> = (8..16).collect();
    m.prescribe_velocity(&lower, [0.0; 3], [true; 3]);
    let v = [dir[0] * speed, dir[1] * speed, dir[2] * speed];
    m.prescribe_velocity(&upper, v, [true; 3]);
    let area = h * h;
    let mut curve = Vec::new();
    let mut ledger = m.step_with_ledger().unwrap();
    // Open; with `reverse_at`, close back to zero opening once, then open to separation.
    let (mut closing, mut reopened) = (false, false);
    while m.cohesive().unwrap().state[0].alive {
        ledger = m.step_with_ledger().unwrap();
        let s = icemill::math::dot(icemill::math::sub(m.x()[8], m.x()[4]), dir);
        // Force on the upper hex along dir, per area = traction resisting the drive.
        let f: f64 = upper
            .iter()
            .map(|&n| icemill::math::dot(m.forces()[n as usize], dir))
            .sum();
        curve.push((s, -f / area));
        let turn = match reverse_at {
            Some(r) if !closing && !reopened && s >= r => Some([-v[0], -v[1], -v[2]]),
            _ if closing && s <= 0.0 => Some(v),
            _ => None,
        };
        if let Some(nv) = turn {
            for p in m.prescribed_mut().iter_mut().filter(|p| p.0 >= 8) {
                p.1 = nv;
            }
            reopened |= closing;
            closing = !closing;
        }
        assert!(curve.len() < 2_000_000, "the element never separated");
    }
    (ledger, curve, area)
}

#[test]
fn cohesive_mode_i_dissipates_g_ic_and_peaks_at_t0() {
    let (l, curve, area) = drive_cohesive([0.0, 0.0, 1.0], 0.05, None);
    let g = l.fracture / area;
    assert!((g - 30.0).abs() < 0.3, "G_I = {g} J/m2");
    // The work of the drive is the same energy (nothing is stored once separated).
    assert!(
        (l.external_work / area - 30.0).abs() < 0.3,
        "work {} J/m2",
        l.external_work / area
    );
    let peak = curve.iter().map(|c| c.1).fold(0.0, f64::max);
    assert!((peak - 500e3).abs() < 0.01 * 500e3, "peak {peak}");
    // Separation at delta_nf = 2 G / T0.
    let last = curve.last().unwrap().0;
    assert!((last - 1.2e-4).abs() < 0.01 * 1.2e-4, "separated at {last}");
}

#[test]
fn cohesive_mode_ii_dissipates_g_iic() {
    let (l, curve, area) = drive_cohesive([1.0, 0.0, 0.0], 0.02, None);
    let g = l.fracture / area;
    assert!((g - 30.0).abs() < 0.3, "G_II = {g} J/m2");
    let peak = curve.iter().map(|c| c.1).fold(0.0, f64::max);
    assert!((peak - 100e3).abs() < 0.01 * 100e3, "peak {peak}");
}

/// Mixed mode at a fixed ratio beta = delta_II / delta_I = 1: the power law with a = 1
/// gives G = (1 + beta^2) / (K_n / G_IC + K_t beta^2 / G_IIC) * (K_n + K_t beta^2) / (1 + beta^2)
/// = G_I + G_II with G_I / G_IC + G_II / G_IIC = 1.
#[test]
fn cohesive_mixed_mode_follows_the_power_law() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let (l, _, area) = drive_cohesive([s, 0.0, s], 0.05, None);
    let g = l.fracture / area;
    let mats = materials();
    let law = icemill::solve::cohesive::CohesiveLaw::new(&mats.cohesive, 0.003);
    let (kn, kt) = (law.k_n, law.k_t);
    // Shares of the dissipated energy by mode at beta = 1: G_I : G_II = K_n : K_t.
    let g_i = g * kn / (kn + kt);
    let g_ii = g * kt / (kn + kt);
    let criterion = g_i / 30.0 + g_ii / 30.0;
    assert!(
        (criterion - 1.0).abs() < 0.01,
        "G = {g} J/m2, criterion {criterion}"
    );
}

/// Open into the softening branch, close to zero, reopen: the unloading and reloading
/// follow the damaged secant through the origin.
#[test]
fn cohesive_unload_reload_follows_the_damaged_secant() {
    let (_, curve, _) = drive_cohesive([0.0, 0.0, 1.0], 0.05, Some(4e-5));
    // The turning point: the first step where the opening decreases.
    let i_turn = curve
        .windows(2)
        .position(|w| w[1].0 < w[0].0)
        .expect("the drive reverses");
    let (s_turn, t_turn) = curve[i_turn];
    let slope = t_turn / s_turn;
    let mut checked = 0;
    for &(s, t) in curve
        .iter()
        .filter(|c| c.0 > 0.1 * s_turn && c.0 < 0.9 * s_turn)
    {
        // On the way down and back up (until the turning opening): on the secant.
        let on = (t - slope * s).abs() < 0.01 * t_turn;
        // The first loading branch passes here too, but at the peak traction (above the secant).
        if on {
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} points on the secant");
    // Damage is irreversible: the peak on reloading never exceeds the traction at the turn.
    let after: Vec<&(f64, f64)> = curve.iter().skip_while(|c| c.0 < s_turn * 0.999).collect();
    let reload_peak = curve
        .iter()
        .rev()
        .take_while(|c| c.0 > 0.0)
        .map(|c| c.1)
        .fold(0.0, f64::max);
    assert!(!after.is_empty());
    assert!(
        reload_peak <= t_turn * 1.01,
        "reload {reload_peak} above turn {t_turn}"
    );
}

/// A bar pulled apart across its cohesive layers breaks when the stress reaches T0, and
/// the fracture energy booked is the cross-section area times G_IC. The bar is one hex
/// across, so its lateral motion is held (a one-point hex column has no bending
/// stiffness and would open the crack as a hinge).
#[test]
fn bar_pulled_apart_breaks_at_t0_and_books_area_times_g_ic() {
    let h = 0.003;
    let n = 10;
    let mesh = block([1, 1, n], h, true);
    let mut m = model(&mesh, &["fracture"]);
    let base = nodes_at(&m, 2, 0.0);
    let top = nodes_at(&m, 2, n as f64 * h);
    m.fix_nodes(&base);
    let rest: Vec<u32> = (0..m.node_count() as u32)
        .filter(|k| !base.contains(k) && !top.contains(k))
        .collect();
    m.prescribe_velocity(&rest, [0.0; 3], [true, true, false]);
    let first_top = m.prescribed().len();
    m.prescribe_velocity(&top, [0.0; 3], [true; 3]);
    let area = h * h;
    let (v_max, ramp) = (0.05, 2e-4);
    let mut peak: f64 = 0.0;
    let mut l = m.step_with_ledger().unwrap();
    while m.time() < 5e-3 {
        let v = v_max * (m.time() / ramp).min(1.0);
        for p in m.prescribed_mut()[first_top..].iter_mut() {
            p.1 = [0.0, 0.0, v];
        }
        l = m.step_with_ledger().unwrap();
        // Reaction at the base: minus the internal force on the fixed nodes.
        let r: f64 = base.iter().map(|&k| -m.forces()[k as usize][2]).sum();
        peak = peak.max(-r / area);
        if m.cohesive().unwrap().state.iter().any(|s| !s.alive) {
            break;
        }
    }
    let broken = m
        .cohesive()
        .as_ref()
        .unwrap()
        .state
        .iter()
        .filter(|s| !s.alive)
        .count();
    assert_eq!(broken, 1, "one layer separates");
    assert!(
        (peak - 500e3).abs() < 0.05 * 500e3,
        "peak stress {peak:.0} Pa vs T0 500 kPa"
    );
    let g = l.fracture / area;
    assert!(
        (g - 30.0).abs() < 0.05 * 30.0,
        "fracture energy {g:.2} J/m2 vs G_IC 30"
    );
}
