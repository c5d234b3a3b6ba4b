//! Ice-ice contact ("eroding single surface"): an elastic impact of two ice bars exchanges
//! their momentum as the 1D theory says, conserves total momentum exactly and keeps the
//! energy ledger closed, on crack faces (fracture) and on faces freed by erosion (no
//! fracture); without the effect the bars pass through each other, and a scene that does
//! not name it has no ice-ice state and runs no search.

use crate::common::*;
use icemill::solve::Model;
use std::path::Path;

fn momentum(m: &Model, left: impl Fn(usize) -> bool) -> ([f64; 3], [f64; 3]) {
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    for n in 0..m.node_count() {
        let p = if left(n) { &mut a } else { &mut b };
        for k in 0..3 {
            p[k] += m.mass()[n] * m.v()[n][k];
        }
    }
    (a, b)
}

struct Impact {
    /// Axial momentum of the striker and the target at the end, over the striker's initial.
    striker: f64,
    target: f64,
    /// Largest drift of the total momentum over the run, over the initial.
    drift: f64,
    worst_balance: f64,
    max_depth: f64,
    /// Kinetic energy at the end over the initial.
    kinetic: f64,
    pairs_touched: bool,
}

impl Impact {
    /// Newton's cradle: the striker stopped and the target carries its momentum (within
    /// 15%), the total momentum exact, the ledger within 1%, no node deeper than `depth`.
    fn assert_exchanged(&self, depth: f64) {
        assert!(
            self.striker.abs() < 0.15 && (self.target - 1.0).abs() < 0.15,
            "momentum not exchanged: striker {:.3}, target {:.3}",
            self.striker,
            self.target
        );
        assert!(
            self.drift < 1e-9,
            "total momentum drifted by {:e}",
            self.drift
        );
        assert!(
            self.worst_balance < 0.01,
            "balance error {:.3}%",
            100.0 * self.worst_balance
        );
        assert!(self.max_depth < depth, "penetration {:e} m", self.max_depth);
    }
}

/// Drive `m` until `end`; `left` tells the striker's nodes (moving at +v0 along x).
fn impact(m: &mut Model, left: &dyn Fn(usize) -> bool, v0: f64, end: f64) -> Impact {
    let striker: Vec<u32> = (0..m.node_count() as u32)
        .filter(|&n| left(n as usize))
        .collect();
    m.set_velocity(&striker, [v0, 0.0, 0.0]);
    let (p0, _) = momentum(m, left);
    let (mut drift, mut worst, mut depth, mut touched): (f64, f64, f64, bool) =
        (0.0, 0.0, 0.0, false);
    let e0 = m.ledger().kinetic;
    while m.time() < end {
        let l = m.step_with_ledger().unwrap();
        worst = worst.max(l.balance_error().abs());
        let (a, b) = momentum(m, left);
        drift = drift.max(((a[0] + b[0]) - p0[0]).abs() / p0[0]);
        if let Some(ic) = &m.ice_contact() {
            for h in ic.hits.iter().filter(|h| h.active) {
                touched = true;
                depth = depth.max(h.depth);
            }
        }
    }
    let (a, b) = momentum(m, left);
    Impact {
        striker: a[0] / p0[0],
        target: b[0] / p0[0],
        drift,
        worst_balance: worst,
        max_depth: depth,
        kinetic: m.ledger().kinetic / e0,
        pairs_touched: touched,
    }
}

/// Bar speed sqrt(E/rho) of SPEC's ice.
fn bar_speed() -> f64 {
    (5e9f64 / 910.0).sqrt()
}

/// Two equal ice bars (4 x 2 x 2 hexes of 5 mm each) along x, the cohesive layer between
/// them deleted: one strikes the other at 0.02 m/s (stress 21 kPa, elastic). After the
/// contact time 2L/c the striker stops and the target carries the momentum (Newton's
/// cradle), the total momentum never drifts, the ledger closes, no node sinks into a face.
#[test]
fn equal_bars_exchange_momentum_across_a_separated_crack() {
    let h = 0.005;
    let run = |contact: bool| {
        let mesh = block([8, 2, 2], h, true);
        let names: &[&str] = if contact {
            &["fracture", "ice_ice_contact"]
        } else {
            &["fracture"]
        };
        // Intrinsic: the crack is made by deleting the cohesive elements on its plane.
        let mut m = intrinsic(&mesh, names);
        // Separate the bars: delete every cohesive element on the plane x = 4h.
        let coh = m.cohesive_mut().unwrap();
        let mut cut = 0;
        for q in 0..coh.state.len() {
            let ha = coh.hexes[q][0] as usize;
            if coh.axis[q] == 0 && mesh.ijk[ha][0] == 3 {
                coh.state[q].alive = false;
                cut += 1;
            }
        }
        assert_eq!(cut, 4);
        if contact {
            m.add_ice_contact(None);
        }
        let ijk = mesh.ijk.clone();
        let left = move |n: usize| ijk[n / 8][0] < 4;
        let l = 4.0 * h;
        let r = impact(&mut m, &left, 0.02, 2.5 * l / bar_speed());
        (m, r)
    };
    let (m, r) = run(true);
    assert!(r.pairs_touched, "the crack faces never met");
    r.assert_exchanged(1e-3 * h);
    // Elastic: the energy that is not kinetic is in elastic waves, not lost.
    assert!(r.kinetic > 0.7, "kinetic energy left {:.3}", r.kinetic);
    let c = &m.counters();
    assert!(c.ice_contact_calls == c.steps && c.ice_contact_rebuilds >= 1);
    // Without the effect the striker passes into the target and keeps its momentum.
    let (_, free) = run(false);
    assert!(
        free.striker > 0.95 && free.target.abs() < 0.05,
        "without contact: striker {:.3}, target {:.3}",
        free.striker,
        free.target
    );
}

/// A bar of 10 x 2 x 2 hexes of edge h, shared nodes (no fracture), with its fifth and
/// sixth layers eroded: two bars 2h apart, with ice-ice contact.
fn bars_apart(h: f64) -> Model {
    let mesh = block([10, 2, 2], h, false);
    let mut m = model(&mesh, &["ice_ice_contact", "erosion"]);
    for e in 0..m.hex_count() {
        if (4..6).contains(&mesh.ijk[e][0]) {
            m.erode_hex(e);
        }
    }
    m.add_ice_contact(None);
    m
}

/// Without fracture, faces become free when their neighbour erodes: a bar (10 x 2 x 2
/// hexes, shared nodes) with its fifth and sixth layers eroded is two bars 10 mm apart; the
/// striker at 2 m/s closes the gap and the impact exchanges the momentum as above. The
/// bars meet node to node, so every contact node lies on the edges of the faces around
/// it: this is the case that needs one face per node, kept while the contact lasts. The
/// penalty's compliance stretches the contact past 2L/c (to about twice it, measured),
/// so the momentum is read 6L/c after the gap closes.
#[test]
fn faces_freed_by_erosion_take_part_without_fracture() {
    let h = 0.005;
    let mut m = bars_apart(h);
    let x0 = m.x0().to_vec();
    let left = move |n: usize| x0[n][0] < 5.0 * h;
    let gap_time = 2.0 * h / 2.0;
    let r = impact(&mut m, &left, 2.0, gap_time + 6.0 * 4.0 * h / bar_speed());
    assert!(r.pairs_touched, "the freed faces never met");
    r.assert_exchanged(0.01 * h);
}

/// Bonded neighbours never touch: in a block under a compressive impact with every
/// cohesive element intact (the corner nodes of each hex on its neighbours' faces, and
/// pressed past them by the cohesive penalty's compliance) no pair of hexes is even a
/// candidate, and no ice-ice contact is made.
#[test]
fn intact_interfaces_make_no_contact() {
    let mesh = block([4, 4, 4], 0.005, true);
    let mut m = intrinsic(&mesh, &["fracture", "ice_ice_contact"]);
    m.add_ice_contact(None);
    let base = nodes_at(&m, 2, 0.0);
    m.fix_nodes(&base);
    let moving: Vec<u32> = (0..m.node_count() as u32)
        .filter(|n| !base.contains(n))
        .collect();
    m.set_velocity(&moving, [0.01, 0.0, -0.005]);
    for _ in 0..300 {
        m.step().unwrap();
        let ic = m.ice_contact().unwrap();
        assert!(ic.pairs.is_empty(), "bonded hexes are candidates");
        assert_eq!(
            ic.active,
            0,
            "contact between bonded hexes at step {}",
            m.steps()
        );
    }
}

/// A scene that does not name `ice_ice_contact` has no ice-ice state and never searches;
/// one that does evaluates it every step.
#[test]
fn ice_ice_contact_exists_only_when_named() {
    let sets = |effects: &str| -> Vec<String> {
        vec![
            "mesh.size=d/40".into(),
            format!("effects={effects}"),
            "time.end_s=1e-4".into(),
            "post.window_s=[0, 1e-4]".into(),
        ]
    };
    for (effects, on) in [
        (
            "[crushing, erosion, fracture, propeller_contact, friction]",
            false,
        ),
        (
            "[crushing, erosion, fracture, propeller_contact, friction, ice_ice_contact]",
            true,
        ),
    ] {
        let scene =
            icemill::scene::Scene::load(Path::new("assets/scenes/baseline.yaml"), &sets(effects))
                .unwrap();
        let set = icemill::mesh::build(&scene).unwrap();
        let mut m = icemill::run::build_model(&scene, &set).unwrap();
        for _ in 0..20 {
            m.step().unwrap();
        }
        assert_eq!(m.ice_contact().is_some(), on);
        assert_eq!(m.face_neighbours().is_some(), false);
        assert_eq!(m.counters().ice_contact_calls, if on { 20 } else { 0 });
        assert_eq!(m.counters().ice_contact_rebuilds > 0, on);
        if on {
            // The block is whole: every two hexes are bonded, no pair is a candidate.
            assert!(m.ice_contact().unwrap().pairs.is_empty());
        }
    }
}

/// A contact that appears deep begins at no force: the striker of the erosion test put
/// a tenth of an element inside the target at rest (as when erosion exposes a face that a
/// crushed neighbour's node had passed) stays at rest, and no penalty energy appears; each
/// node's ignored depth is the one it started with. Springing to k g at once would throw
/// the bars apart with energy made from nothing.
#[test]
fn a_contact_that_appears_deep_begins_at_no_force() {
    let h = 0.005;
    let mut m = bars_apart(h);
    for n in 0..m.node_count() {
        if m.x0()[n][0] < 5.0 * h {
            m.x_mut()[n][0] += 2.1 * h;
        }
    }
    for _ in 0..200 {
        let l = m.step_with_ledger().unwrap();
        assert!(l.contact < 1e-15, "penalty energy {:e} J", l.contact);
        assert!(l.kinetic < 1e-15, "kinetic energy {:e} J", l.kinetic);
    }
    let ic = m.ice_contact().unwrap();
    let deep: Vec<f64> = ic
        .hits
        .iter()
        .filter(|h| h.active)
        .map(|h| h.depth)
        .collect();
    assert!(!deep.is_empty(), "the overlap was not found");
    assert!(
        deep.iter().all(|&d| (d - 0.1 * h).abs() < 1e-3 * h),
        "{deep:?}"
    );
}
