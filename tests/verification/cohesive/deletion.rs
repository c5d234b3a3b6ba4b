//! When a cohesive element is deleted (`failed_points_to_delete`, LS-DYNA's INTFAIL): at
//! the given count of fully damaged points, with the energy its other points still hold
//! booked as eroded, so that the ledger stays closed through the deletion.
//!
//! The case is a hinge: two hexes stacked along z, the lower one held, the upper one
//! turned about the vertical edge through one corner of the face between them. The pairs
//! of that face slip by their distance from the axis times the angle, so the far corner's
//! pair (at sqrt 2 h) fails in mode II at 0.6 mm of slip, the two side pairs (at h) only
//! at sqrt 2 times the angle, and the pair on the axis never.

use crate::common::*;
use icemill::solve::Model;
use icemill::solve::model::Element;

const H: f64 = 0.005;
/// Turning speed of the upper hex (rad/s), reached over [`RAMP`] s so that no shear
/// wave from the start breaks the face (an impulsive 0.1 m/s is a shear stress
/// rho c_s v = 130 kPa, over S0 = 100 kPa).
const OMEGA: f64 = 5.0;
const RAMP: f64 = 2e-3;

/// The two hexes, the lower one's base held, the upper one's top face turned about the
/// vertical line x = y = 0.
fn hinge(failed_points_to_delete: u32, element: Element) -> (Model, Vec<u32>) {
    let mesh = block([1, 1, 2], H, true);
    let mut mat = materials();
    mat.cohesive.failed_points_to_delete = failed_points_to_delete;
    // The intrinsic form: the element is there from the start (its failure is the case).
    let opts = icemill::solve::SolverOptions {
        element,
        cohesive: icemill::solve::model::CohesiveForm::Intrinsic,
        ..Default::default()
    };
    let mut m = Model::new(&mesh, &mat, effects(&["fracture"]), opts);
    let base = nodes_at(&m, 2, 0.0);
    m.fix_nodes(&base);
    let top = nodes_at(&m, 2, 2.0 * H);
    m.prescribe_velocity(&top, [0.0; 3], [true; 3]);
    (m, top)
}

/// Step until the element is deleted or the top has turned by `angle`; the prescribed
/// velocities follow the rigid turn. Returns the largest imbalance (J) on the way, and
/// the damage of the four pairs at the last step the element was alive.
/// The angle the top has turned by at time t.
fn turned(t: f64) -> f64 {
    if t < RAMP {
        0.5 * OMEGA * t * t / RAMP
    } else {
        OMEGA * (t - 0.5 * RAMP)
    }
}

fn turn(m: &mut Model, top: &[u32], angle: f64) -> (f64, [f64; 4]) {
    let mut worst: f64 = 0.0;
    let mut damage = [0.0; 4];
    m.step_with_ledger().unwrap();
    while turned(m.time()) < angle {
        let w = OMEGA * (m.time() / RAMP).min(1.0);
        let x = m.x().to_vec();
        for p in m.prescribed_mut().iter_mut() {
            let x = x[p.0 as usize];
            p.1 = [-w * x[1], w * x[0], 0.0];
        }
        let l = m.step_with_ledger().unwrap();
        worst = worst.max((l.accounted() - l.supplied()).abs());
        let s = m.cohesive().unwrap().state[0];
        if !s.alive {
            break;
        }
        damage = s.damage;
    }
    assert!(
        top.iter()
            .all(|&n| m.v()[n as usize].iter().all(|c| c.is_finite()))
    );
    (worst, damage)
}

#[test]
fn a_cohesive_element_is_deleted_at_its_first_failed_point_and_its_energy_is_booked() {
    // The fully integrated hex (the default) turns as one: the one-point hex twists in
    // its hourglass modes and the face slips later. The cohesive pass is the same.
    {
        let element = Element::Full;
        let (mut m, top) = hinge(1, element);
        // The side pairs fail at 0.6 mm / h = 0.12 rad; stop before.
        let (worst, damage) = turn(&mut m, &top, 0.11);
        let s = m.cohesive().unwrap().state[0];
        assert!(!s.alive, "{element:?}: deleted once its corner pair failed");
        let failed_before = damage.iter().filter(|&&d| d >= 1.0).count();
        assert_eq!(
            failed_before, 0,
            "{element:?}: alive with no failed pair until the step it went: {damage:?}"
        );
        // It went at the far corner's failure, near 0.6 mm / (sqrt 2 h) = 0.085 rad,
        // with the pair on the axis undamaged.
        let angle = turned(m.time());
        assert!(
            (angle - 0.0849).abs() < 0.01,
            "{element:?}: deleted at {angle:.4} rad"
        );
        assert!(damage.iter().any(|&d| d < 1e-3), "{element:?}: {damage:?}");
        // What the other pairs held left with it, booked: the ledger stays closed.
        let l = m.ledger();
        assert!(s.stored > 0.0, "{element:?}: held energy at deletion");
        assert!(l.eroded >= s.stored, "{element:?}: {l:?}");
        assert!(
            worst < 0.01 * l.supplied(),
            "{element:?}: imbalance {worst:.3e} J against {:.3e} J of work",
            l.supplied()
        );
        assert!(
            l.balance_error().abs() < 0.01,
            "{element:?}: balance error {:.3}% after deletion",
            100.0 * l.balance_error()
        );
    }
}

#[test]
fn with_four_failed_points_to_delete_the_hinge_stays() {
    let (mut m, top) = hinge(4, Element::Full);
    let (_, damage) = turn(&mut m, &top, 0.11);
    let s = m.cohesive().unwrap().state[0];
    assert!(s.alive, "the pair on the axis never fails");
    assert_eq!(
        damage.iter().filter(|&&d| d >= 1.0).count(),
        1,
        "only the far corner's pair has failed: {damage:?}"
    );
}
