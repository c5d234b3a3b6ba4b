//! The step of thin ice (`model::thin`): slivers, rods and small fragments one hex thin
//! have modes above the hexes' own estimate; the model's step must hold them, and must
//! not shorten where the ice is thick.

use crate::common::*;
use icemill::scene::CohesiveForm;
use icemill::solve::model::{BV_Q2, Element};
use icemill::solve::{Model, SolverOptions};

const H: f64 = 0.01;

/// A model of `mesh` with `element`, extrinsic fracture if `fracture`, no gravity.
fn build(mesh: &icemill::mesh::ice::IceMesh, element: Element, fracture: bool) -> Model {
    let opts = SolverOptions {
        element,
        cohesive: CohesiveForm::Extrinsic,
        gravity: [0.0; 3],
        ..SolverOptions::default()
    };
    let names: &[&str] = if fracture { &["fracture"] } else { &[] };
    Model::new(mesh, &materials(), effects(names), opts)
}

/// Small random velocities (1 mm/s) on every free node, the same for a node's copies.
fn shake(m: &mut Model, fixed: &[u32]) {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut seen = std::collections::HashMap::new();
    for n in 0..m.node_count() as u32 {
        if fixed.contains(&n) {
            continue;
        }
        // Copies of one grid point (the fractured mesh) take one velocity.
        let key = m.x0()[n as usize].map(|c| (c / H * 2.0).round() as i64);
        let v = *seen
            .entry(key)
            .or_insert_with(|| [rnd(), rnd(), rnd()].map(|c| 1e-3 * c));
        m.set_velocity(&[n], v);
    }
}

/// The largest kinetic energy over the first 500 and over the last 500 of 3000 steps. A
/// stable ring keeps (or, damped, loses) its amplitude; an unstable mode grows it by
/// orders of magnitude. (Leapfrog's half-step velocities of a mode near the stable limit
/// exceed its amplitude, so neither is compared with the starting energy.)
fn ring(m: &mut Model) -> (f64, f64) {
    let (mut early, mut late): (f64, f64) = (0.0, 0.0);
    for i in 0..3000 {
        m.step().expect("a stable step");
        let k = m.ledger().kinetic;
        if i < 500 {
            early = early.max(k);
        } else if i >= 2500 {
            late = late.max(k);
        }
    }
    (early, late)
}

/// The step of a hex of edge H at rest: 0.9 l / (c (Q2 + sqrt(1 + Q2^2))).
fn hex_step() -> f64 {
    let ice = materials().ice;
    let (e, nu) = (ice.youngs_modulus, ice.poisson_ratio);
    let c = (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * ice.density)).sqrt();
    0.9 * H / (c * (BV_Q2 + (1.0 + BV_Q2 * BV_Q2).sqrt()))
}

/// Free slivers, rods and a small block, and a rod standing on a fixed base: each rang
/// up without bound at the hexes' own step (rods by 10^20 within 3000 steps); at the
/// model's step none grows, with either element and with shared nodes or tied copies.
#[test]
fn thin_ice_rings_down_at_the_models_step() {
    for element in ELEMENTS {
        for fracture in [false, true] {
            for (dims, base) in [
                ([1, 1, 1], false),
                ([1, 1, 3], false),
                ([1, 2, 2], false),
                ([1, 4, 4], false),
                ([1, 1, 4], true),
                ([1, 4, 3], true),
            ] {
                let mut m = build(&block(dims, H, fracture), element, fracture);
                let fixed = if base { nodes_at(&m, 2, 0.0) } else { vec![] };
                m.fix_nodes(&fixed);
                shake(&mut m, &fixed);
                let (start, top) = ring(&mut m);
                assert!(
                    top <= 1.2 * start,
                    "{element:?}, fracture {fracture}, {dims:?} (on a base: {base}): largest kinetic energy {start:.3e} J early, {top:.3e} J late, at dt {:.4e} s",
                    m.dt()
                );
                assert!(
                    m.dt() < 0.95 * hex_step(),
                    "{dims:?}: a thin block's step {:.4e} s is the hexes' own {:.4e} s",
                    m.dt(),
                    hex_step()
                );
            }
        }
    }
}

/// Thick ice keeps the hexes' own step, to the bit: no hex of a 3 x 3 x 3 block is thin.
#[test]
fn thick_ice_keeps_the_hexes_step() {
    for element in ELEMENTS {
        for fracture in [false, true] {
            let m = build(&block([3, 3, 3], H, fracture), element, fracture);
            let rel = (m.dt() - hex_step()).abs() / hex_step();
            assert!(
                rel < 1e-12,
                "{element:?}: dt {:.6e} against {:.6e}",
                m.dt(),
                hex_step()
            );
        }
    }
}

/// A 3 x 3 x 3 block with `erosion` (and `fracture`) on a fixed base (z = 0), and its
/// fixed nodes.
fn block_on_base(element: Element, fracture: bool) -> (Model, Vec<u32>) {
    let mut names = vec!["erosion"];
    if fracture {
        names.push("fracture");
    }
    let opts = SolverOptions {
        element,
        gravity: [0.0; 3],
        ..SolverOptions::default()
    };
    let mut m = Model::new(
        &block([3, 3, 3], H, fracture),
        &materials(),
        effects(&names),
        opts,
    );
    let fixed = nodes_at(&m, 2, 0.0);
    m.fix_nodes(&fixed);
    (m, fixed)
}

/// Erode every hex above the base layer but the middle column: a rod of two hexes is
/// left standing on the base.
fn leave_a_rod(m: &mut Model) {
    for e in 0..m.hex_count() {
        let c = (0..8)
            .map(|k| m.x0()[m.conn()[e][k] as usize])
            .fold([0.0; 3], |s, p| {
                [s[0] + p[0] / 8.0, s[1] + p[1] / 8.0, s[2] + p[2] / 8.0]
            });
        let middle = (c[0] - 1.5 * H).abs() < 1e-9 && (c[1] - 1.5 * H).abs() < 1e-9;
        if c[2] > H && !middle {
            m.erode_hex(e);
        }
    }
}

/// Erosion that leaves a rod (`leave_a_rod`): the step follows the rod at once, and the
/// rod rings down.
#[test]
fn erosion_that_leaves_a_rod_shortens_the_step_and_the_rod_stays_bounded() {
    for element in ELEMENTS {
        for fracture in [false, true] {
            let (mut m, fixed) = block_on_base(element, fracture);
            m.step().unwrap();
            let thick = m.dt();
            leave_a_rod(&mut m);
            shake(&mut m, &fixed);
            m.step().unwrap();
            let rod = m.dt();
            assert!(
                rod < 0.9 * thick,
                "{element:?}, fracture {fracture}: the step with a rod {rod:.4e} s against {thick:.4e} s before"
            );
            let (start, top) = ring(&mut m);
            assert!(
                top <= 1.2 * start,
                "{element:?}, fracture {fracture}: the rod's largest kinetic energy {start:.3e} J early, {top:.3e} J late"
            );
        }
    }
}

/// The thin factors follow from the topology alone: a checkpoint written with the rod
/// standing resumes to the same bits and the same steps.
#[test]
fn a_checkpoint_with_thin_ice_resumes_to_the_same_bits() {
    use icemill::solve::checkpoint::{Schedule, read, write};
    for fracture in [false, true] {
        let (mut a, fixed) = block_on_base(Element::Full, fracture);
        let thick = a.dt();
        leave_a_rod(&mut a);
        shake(&mut a, &fixed);
        for _ in 0..100 {
            a.step().unwrap();
        }
        assert!(a.dt() < 0.9 * thick, "the rod sets the step");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint.bin");
        write(&path, &mut a, &Schedule::default(), 3).unwrap();
        let (mut b, _) = block_on_base(Element::Full, fracture);
        read(&path, &mut b, &[3]).unwrap();
        for _ in 0..500 {
            a.step().unwrap();
            b.step().unwrap();
            assert_eq!(
                a.dt().to_bits(),
                b.dt().to_bits(),
                "fracture {fracture}: the step"
            );
        }
        assert!(
            a.x() == b.x() && a.v() == b.v(),
            "fracture {fracture}: nodal state"
        );
        assert_eq!(a.ledger(), b.ledger());
    }
}
