//! Contact points on the free ice faces (scene `contact.ice_face_points`): a punch that
//! presses a face between its nodes is stopped by them and not by the nodes alone, the
//! force on the ice is the punch's load (the ice's momentum is the load's impulse), the
//! ledger closes, and a face that erosion exposes inside the punch does not spring.

use crate::common::*;
use icemill::scene::Hand;
use icemill::solve::contact::Propeller;

const H: f64 = 0.01;
/// The punch's speed along -x (m/s).
const SPEED: f64 = 0.5;

/// `layers` x 2 x 2 hexes of 10 mm, their +x faces at x = 0 (elastic ice, fracture when
/// `fracture`), held at their -x face when `held`, and an 8 mm square punch whose front
/// is at `front` (m), moving along -x at `speed`: it covers one +x face but its rim (0.5
/// mm), so none of its nodes (they sit at the corners).
fn punched(
    layers: usize,
    points: usize,
    fracture: bool,
    held: bool,
    front: f64,
    speed: f64,
) -> icemill::solve::Model {
    let len = layers as f64 * H;
    let mesh = icemill::mesh::ice::mesh_block(
        icemill::mesh::ice::Block {
            min: [-len, 0.0, 0.0],
            max: [0.0, 2.0 * H, 2.0 * H],
        },
        H,
        fracture,
    );
    let mut names = vec!["propeller_contact"];
    if fracture {
        names.push("fracture");
    }
    let mut m = model(&mesh, &names);
    if held {
        let back = nodes_at(&m, 0, -len);
        m.fix_nodes(&back);
    }
    let punch = box_surface([front, 5e-4, 5e-4], [0.02, H - 5e-4, H - 5e-4]);
    m.add_propeller(
        Propeller::new(&punch, 0.0, 1, Hand::Right, 0.0, speed).unwrap(),
        None,
    );
    if points > 0 {
        m.add_face_points(points);
    }
    m
}

/// The ice's momentum along x.
fn momentum_x(m: &icemill::solve::Model) -> f64 {
    m.v().iter().zip(m.mass()).map(|(v, &w)| w * v[0]).sum()
}

/// A slab held at its back, punched 0.4 mm deep at 0.5 m/s between the nodes of its face
/// (less than the 0.63 mm from the 3 x 3 points to the punch's sides, so that every point
/// is pushed back along the punch's front).
/// (Held: a small block free in space blows up under icemill's step, with or without
/// contact or face points; see docs/validation.md, 2026-12-24.)
#[test]
fn a_punch_between_the_nodes_is_stopped_by_the_face_points_alone() {
    let end = 1.2e-3;
    // The nodes alone: the punch goes into the face and nothing pushes back.
    let mut m = punched(1, 0, false, true, 2e-4, SPEED);
    while m.time() < end {
        let l = m.step_with_ledger().unwrap();
        assert_eq!(m.counters().contact_active, 0, "a node inside the punch");
        assert_eq!(l.external_work, 0.0, "work without contact");
    }

    // With n x n points per face the face pushes back, through its points alone. The
    // punch's work from its load, the integral of F V dt, is the propeller work the
    // ledger books, and the ledger closes.
    let mut peaks = Vec::new();
    for points in [2, 3] {
        let mut m = punched(1, points, false, true, 2e-4, SPEED);
        let (mut work, mut peak) = (0.0, 0.0f64);
        let mut worst = 0.0f64;
        while m.time() < end {
            let l = m.step_with_ledger().unwrap();
            // The penalty books each step's work with the step's end force, so the work
            // leads the stored k g^2 / 2 by a share that falls as 1/steps in contact (the
            // nodes' own contact punched the same way: -4.6% 20 steps in, -0.08% at the
            // end): the last tenth of the run.
            if m.time() > 0.9 * end {
                worst = worst.max(l.balance_error().abs());
            }
            // The load held over this step (taken every step: the mean over one step is
            // that step's force), along +x on the punch, which moves along -x.
            let (loads, span) = m.contact_mut().unwrap().take_mean_loads().unwrap();
            work += loads[0][0] * SPEED * span;
            peak = peak.max(loads[0][0]);
            // No node of the face is in the punch's footprint: the points carry it all.
            assert_eq!(m.counters().contact_active, 0);
        }
        assert!(peak > 0.0, "{points}: the face did not push back");
        let booked = m.propeller_work();
        assert!(
            (work - booked).abs() <= 1e-9 * booked.abs() && booked > 0.0,
            "{points}: the load's work {work:.9e} J against the ledger's {booked:.9e} J"
        );
        assert!(worst < 0.01, "{points}: balance error up to {worst:.3e}");
        // The points' penetration is the penalty's give, a fraction of the hex.
        let depth = m
            .face_point_contact()
            .unwrap()
            .hits
            .iter()
            .filter(|h| h.active)
            .map(|h| h.depth)
            .fold(0.0, f64::max);
        assert!(
            depth > 0.0 && depth < 0.1 * H,
            "{points}: depth {depth:.3e} m"
        );
        eprintln!(
            "{points} x {points} points: peak {peak:.1} N, work {work:.3e} J, depth {depth:.2e} m, balance up to {worst:.1e}"
        );
        peaks.push(peak);
    }
    // A face's points carry the penalty mass of its nodes' shares whatever their number
    // (the sum of m_p over a face is the sum of m_i / c_i), so on a flat face pressed
    // evenly the force is the same with 2 x 2 and 3 x 3 points.
    assert!(
        (peaks[0] - peaks[1]).abs() < 0.02 * peaks[0],
        "peaks {peaks:?}"
    );
}

/// Two hexes along x with fracture, and a punch whose front is already 12 mm into them
/// at t = 0, withdrawing along +x. The outer hex's free face starts inside the punch and
/// the inner hex's face becomes free inside it when the outer hex is eroded: the points of
/// both are buried, so they take no force (nothing else touches: the nodes are outside
/// the punch's footprint), and the ice stays at rest with no penalty energy.
#[test]
fn faces_that_become_free_inside_the_punch_do_not_spring() {
    let mut m = punched(2, 2, true, false, -0.012, -SPEED);
    let outer = (0..m.hex_count())
        .find(|&e| {
            m.conn()[e]
                .iter()
                .all(|&n| m.x0()[n as usize][0] >= -H - 1e-12)
        })
        .unwrap();
    let mut seen = false;
    while m.time() < 4e-3 {
        if m.time() >= 1e-3 && m.hex()[outer].alive {
            m.erode_hex(outer);
        }
        let l = m.step_with_ledger().unwrap();
        seen |= !m.face_point_contact().unwrap().nodes.is_empty();
        assert_eq!(
            m.counters().face_points_active,
            0,
            "a buried point pushed at t = {:.4e} s",
            m.time()
        );
        assert_eq!(l.contact, 0.0, "penalty energy at t = {:.4e} s", m.time());
        assert_eq!(momentum_x(&m), 0.0, "the ice set moving");
    }
    assert!(!m.hex()[outer].alive);
    assert!(seen, "no face point was near the punch");
}

/// A slab held at its back whose face is 0.5 mm inside the punch at t = 0, the punch
/// pressing on at 0.5 m/s: the face's points are buried at their first depth, so the
/// first steps push nothing (no spring out of the punch), and from then on they resist
/// the penetration past it, with the stored energy of that alone: the ledger closes.
#[test]
fn a_buried_face_resists_penetration_past_its_first() {
    let mut m = punched(1, 2, false, true, -5e-4, SPEED);
    let end = 1.0e-3;
    let (mut first, mut last, mut worst) = (None, 0.0f64, 0.0f64);
    while m.time() < end {
        let l = m.step_with_ledger().unwrap();
        let (loads, _) = m.contact_mut().unwrap().take_mean_loads().unwrap();
        first.get_or_insert(loads[0][0]);
        last = loads[0][0];
        if m.time() > 0.9 * end {
            worst = worst.max(l.balance_error().abs());
        }
    }
    assert_eq!(first, Some(0.0), "the buried face sprang at the first step");
    // 0.5 mm more of travel against the penalty of the face's points: a force of the
    // order of the same punch's from outside over the same travel (1054 N at 0.4 mm).
    assert!(last > 100.0, "the buried face does not resist: {last:.1} N");
    let hits = &m.face_point_contact().unwrap().hits;
    let past = hits
        .iter()
        .filter(|h| h.active)
        .map(|h| h.depth)
        .fold(0.0, f64::max);
    assert!(
        past > 5e-4,
        "the points are inside by their offset and more: {past:.2e}"
    );
    assert!(worst < 0.01, "balance error up to {worst:.3e}");
}
