//! Extrinsic fracture (`numerics.cohesive: extrinsic`) against known answers: an intact
//! block is the continuum (its wave speed and stable step are the hexes'), a face breaks
//! when the stress on it reaches the strength and dissipates A G_c, and the fragmenting
//! impact keeps its ledger and its bits on any thread count and through a checkpoint.

use crate::common::*;
use icemill::mesh::ice::IceMesh;
use icemill::solve::model::{CohesiveForm, Element};
use icemill::solve::{Model, SolverOptions};

fn with(mesh: &IceMesh, names: &[&str], element: Element, form: CohesiveForm) -> Model {
    let opts = SolverOptions {
        element,
        cohesive: form,
        ..SolverOptions::default()
    };
    Model::new(mesh, &materials(), effects(names), opts)
}

/// The confined bar of `tests/verification/elements.rs`, here with fracture: the block is one
/// continuum until a face is activated, so the dilatational wave runs at c_d (no cohesive
/// compliance), and the stable step is the hexes' own, to the bit.
#[test]
fn an_intact_block_is_one_continuum_with_the_hexes_wave_speed_and_step() {
    let h = 0.005;
    let n = 160;
    let mesh = block([n, 1, 1], h, true);
    let mut m = with(
        &mesh,
        &["fracture"],
        Element::Reduced,
        CohesiveForm::Extrinsic,
    );
    let left = nodes_at(&m, 0, 0.0);
    let rest: Vec<u32> = (0..m.node_count() as u32)
        .filter(|k| !left.contains(k))
        .collect();
    m.prescribe_velocity(&left, [0.1, 0.0, 0.0], [true; 3]);
    m.prescribe_velocity(&rest, [0.0; 3], [false, true, true]);
    let x_at = |frac: f64| (frac * n as f64).round() * h;
    let c = front_speed(&mut m, x_at(0.25), x_at(0.75), 0.05);
    let cd = m.material().wave_speed;
    assert!(
        ((c - cd) / cd).abs() < 0.01,
        "measured {c:.1} m/s, c_d = {cd:.1} m/s"
    );
    assert_eq!(
        m.cohesive().unwrap().activated().0,
        0,
        "a wave breaks nothing"
    );
    // A 3D block: interior hexes have a face on every side.
    for element in ELEMENTS {
        let cube = with(
            &block([4, 4, 4], h, true),
            &["fracture"],
            element,
            CohesiveForm::Extrinsic,
        );
        let plain = with(
            &block([4, 4, 4], h, false),
            &[],
            element,
            CohesiveForm::Extrinsic,
        );
        let intrinsic = with(
            &block([4, 4, 4], h, true),
            &["fracture"],
            element,
            CohesiveForm::Intrinsic,
        );
        assert_eq!(cube.dt(), plain.dt(), "{element:?}: the bulk step");
        // `icemill mesh`'s estimate of the extrinsic step is the bulk one.
        let est = cube_estimate(h, CohesiveForm::Extrinsic);
        assert!(
            (cube.dt() - est.dt_s).abs() < 1e-3 * est.dt_s,
            "{element:?}: dt {} against the estimate {}",
            cube.dt(),
            est.dt_s
        );
        assert!(
            est.dt_cohesive_s.unwrap() > est.dt_s,
            "a quarter of E/h is softer than the hex"
        );
        assert!(
            intrinsic.dt() < 0.25 * cube.dt(),
            "{element:?}: intrinsic {} s, extrinsic {} s",
            intrinsic.dt(),
            cube.dt()
        );
    }
}

/// What a column of two hexes does when its top is driven along `dir` (slowly: the load
/// takes dozens of wave transits to reach the strength), its base held, until the face
/// between them separates. Returns the peak reaction traction at the base along `dir`,
/// the reaction's (normal, shear) parts at the step the face was activated, the fracture
/// energy and the worst ledger error.
struct Pulled {
    peak: f64,
    at_activation: (f64, f64),
    fracture: f64,
    /// Largest |accounted - supplied| (J) and the work supplied by the end.
    worst: f64,
    supplied: f64,
    area: f64,
}

impl Pulled {
    /// The ledger closed to 1% of the work supplied on the whole way.
    fn assert_ledger_closed(&self, what: &str) {
        assert!(
            self.worst < 0.01 * self.supplied,
            "{what}: imbalance {:.3e} J of {:.3e} J",
            self.worst,
            self.supplied
        );
    }
}

fn pull(dir: [f64; 3], v_max: f64, element: Element) -> Pulled {
    let h = 0.003;
    let mesh = block([1, 1, 2], h, true);
    let mut m = with(&mesh, &["fracture"], element, CohesiveForm::Extrinsic);
    let base = nodes_at(&m, 2, 0.0);
    let top = nodes_at(&m, 2, 2.0 * h);
    m.fix_nodes(&base);
    m.prescribe_velocity(&top, [0.0; 3], [true; 3]);
    let area = h * h;
    let ramp = 1e-3;
    let mut out = Pulled {
        peak: 0.0,
        at_activation: (0.0, 0.0),
        fracture: 0.0,
        worst: 0.0,
        supplied: 0.0,
        area,
    };
    m.step_with_ledger().unwrap();
    while m.cohesive().unwrap().state[0].alive {
        let v = v_max * (m.time() / ramp).min(1.0);
        for p in m.prescribed_mut().iter_mut() {
            p.1 = dir.map(|d| d * v);
        }
        let l = m.step_with_ledger().unwrap();
        out.worst = out.worst.max((l.accounted() - l.supplied()).abs());
        out.supplied = l.supplied();
        // The base's reaction: minus the internal force on the held nodes.
        let r = [0, 1, 2].map(|k| {
            base.iter()
                .map(|&n| -m.forces()[n as usize][k])
                .sum::<f64>()
        });
        let along = -icemill::math::dot(r, dir) / area;
        out.peak = out.peak.max(along);
        let (activated, _) = m.cohesive().unwrap().activated();
        if activated == 0 {
            assert_eq!(l.elastic_cohesive, 0.0, "no cohesive energy before onset");
            assert_eq!(l.fracture, 0.0);
        } else if out.at_activation == (0.0, 0.0) {
            out.at_activation = (-r[2] / area, (r[0] * r[0] + r[1] * r[1]).sqrt() / area);
        }
        out.fracture = l.fracture;
        assert!(m.time() < 0.1, "the face never separated");
    }
    out
}

/// (The fully integrated hex: a column of one-point hexes one element across has no
/// bending stiffness and opens as a hinge; `cohesive/intrinsic.rs` pulls a held bar of them.)
#[test]
fn a_column_pulled_apart_breaks_at_t0_and_dissipates_area_times_g_ic() {
    {
        let element = Element::Full;
        let p = pull([0.0, 0.0, 1.0], 0.01, element);
        let (tn, _) = p.at_activation;
        assert!(
            (tn - 500e3).abs() < 0.02 * 500e3,
            "{element:?}: activated at {tn:.0} Pa, T0 500 kPa"
        );
        assert!(
            (p.peak - 500e3).abs() < 0.02 * 500e3,
            "{element:?}: peak {:.0} Pa, T0 500 kPa",
            p.peak
        );
        let g = p.fracture / p.area;
        assert!(
            (g - 30.0).abs() < 0.03 * 30.0,
            "{element:?}: {g:.2} J/m2 against G_IC 30"
        );
        p.assert_ledger_closed(&format!("{element:?}"));
    }
}

#[test]
fn a_column_sheared_apart_breaks_at_s0_and_dissipates_area_times_g_iic() {
    let p = pull([1.0, 0.0, 0.0], 0.05, Element::Full);
    let (tn, ts) = p.at_activation;
    assert!(
        (ts - 100e3).abs() < 0.02 * 100e3 && tn.abs() < 0.05 * 100e3,
        "activated at t_s {ts:.0} Pa, t_n {tn:.0} Pa: S0 100 kPa"
    );
    // After the cut the column rings about the softening traction (the face holds S0
    // while it slides 600 um): within a tenth of it.
    assert!(p.peak < 1.12 * 100e3, "peak {:.0} Pa, S0 100 kPa", p.peak);
    let g = p.fracture / p.area;
    assert!(
        (g - 30.0).abs() < 0.03 * 30.0,
        "{g:.2} J/m2 against G_IIC 30"
    );
    p.assert_ledger_closed("");
}

/// Pulled at 45 degrees between opening and shear: the face is activated on the quadratic
/// criterion (t_n/T0)^2 + (t_s/S0)^2 = 1, and dissipates the power law's energy. With
/// SPEC's G_IC = G_IIC the power law with a = 1 (G_I/G_IC + G_II/G_IIC = 1) gives
/// G_I + G_II = 30 J/m2 for every mix.
#[test]
fn a_column_pulled_at_45_degrees_breaks_on_the_quadratic_criterion() {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let p = pull([s, 0.0, s], 0.02, Element::Full);
    let (tn, ts) = p.at_activation;
    let criterion = (tn / 500e3).powi(2) + (ts / 100e3).powi(2);
    assert!(
        (criterion - 1.0).abs() < 0.02,
        "t_n {tn:.0} Pa, t_s {ts:.0} Pa: criterion {criterion:.4}"
    );
    let g = p.fracture / p.area;
    assert!((g - 30.0).abs() < 0.03 * 30.0, "{g:.2} J/m2 against 30");
    p.assert_ledger_closed("");
}

/// A block hit at 20 m/s (its base held): crushed, fractured and eroded. Returns the model
/// after `steps` and the worst ledger error on the way.
fn fragment(steps: usize, element: Element) -> (Model, f64) {
    let mesh = block([5, 5, 5], 0.005, true);
    let mut m = with(
        &mesh,
        &["crushing", "erosion", "fracture"],
        element,
        CohesiveForm::Extrinsic,
    );
    let base = nodes_at(&m, 2, 0.0);
    m.fix_nodes(&base);
    let moving: Vec<u32> = (0..m.node_count() as u32)
        .filter(|n| !base.contains(n))
        .collect();
    m.set_velocity(&moving, [0.0, 0.0, -20.0]);
    let mut worst: f64 = 0.0;
    for i in 0..steps {
        if i % 5 == 0 {
            let l = m.step_with_ledger().unwrap();
            worst = worst.max(l.balance_error().abs());
        } else {
            m.step().unwrap();
        }
    }
    (m, worst)
}

#[test]
fn a_fragmenting_impact_keeps_its_ledger_and_its_bits_on_any_thread_count() {
    for element in ELEMENTS {
        let go = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| fragment(3000, element))
        };
        let (a, worst) = go(1);
        let (b, _) = go(2);
        let coh = a.cohesive().unwrap();
        assert!(
            coh.activated().0 > 0,
            "{element:?}: the impact must break faces"
        );
        assert!(
            a.counters().eroded_hexes > 0,
            "{element:?}: and erode hexes"
        );
        // 2%: nearly all 300 faces are activated within seven steps as the wave front
        // passes, and the sudden cuts cost the leapfrog balance 1-2% (0.4% at a third
        // of the step: a discretization error, not a hole; the intrinsic form loses 1%).
        assert!(
            worst < 0.025,
            "{element:?}: ledger {:.3}% ({} faces activated)",
            100.0 * worst,
            coh.activated().0
        );
        assert!(a.x() == b.x() && a.v() == b.v(), "{element:?}: nodal state");
        assert_eq!(coh.state, b.cohesive().unwrap().state, "{element:?}");
        assert!(coh.tie_groups() > 216, "{element:?}: the cuts made groups");
    }
}

/// A checkpoint written after the first activations holds the topology: the resumed model
/// goes on to the same bits as the one that never stopped.
#[test]
fn a_checkpoint_after_the_first_activations_resumes_to_the_same_bits() {
    use icemill::solve::checkpoint::{Schedule, read, write};
    let (mut a, _) = fragment(600, Element::Full);
    assert!(
        a.cohesive().unwrap().activated().0 > 0,
        "faces activated before the write"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.bin");
    write(&path, &mut a, &Schedule::default(), 7).unwrap();
    let (mut b, _) = fragment(0, Element::Full);
    read(&path, &mut b, &[7]).unwrap();
    for _ in 0..800 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(a.x() == b.x() && a.v() == b.v(), "nodal state");
    assert_eq!(a.cohesive().unwrap().state, b.cohesive().unwrap().state);
    assert_eq!(a.ledger(), b.ledger());
}
