//! Hard cases stay finite with a closed ledger; fatal events name element, step and time;
//! results do not depend on the thread count; effects that a scene does not name cost
//! nothing.

use crate::common::*;
use icemill::solve::model::Element;
use icemill::solve::{Model, SolveError};

fn finite(m: &Model) -> bool {
    m.x()
        .iter()
        .chain(m.v())
        .all(|p| p.iter().all(|c| c.is_finite()))
        && m.hex()
            .iter()
            .all(|h| h.stress.iter().all(|c| c.is_finite()))
}

/// A block with a fixed base hit by the rest of itself moving at `speed` (m/s) downward.
fn impact(
    mesh: &icemill::mesh::ice::IceMesh,
    names: &[&str],
    speed: f64,
    element: Element,
) -> Model {
    strike(model_with(mesh, names, element), speed)
}

/// The block's base fixed, the rest moving down at `speed`.
fn strike(mut m: Model, speed: f64) -> Model {
    let base = nodes_at(&m, 2, 0.0);
    m.fix_nodes(&base);
    let moving: Vec<u32> = (0..m.node_count() as u32)
        .filter(|n| !base.contains(n))
        .collect();
    m.set_velocity(&moving, [0.0, 0.0, -speed]);
    m
}

fn run(m: &mut Model, steps: usize) -> icemill::solve::Ledger {
    let mut worst: f64 = 0.0;
    let mut l = m.step_with_ledger().unwrap();
    for _ in 0..steps {
        l = m.step_with_ledger().unwrap();
        worst = worst.max(l.balance_error().abs());
    }
    assert!(finite(m), "non-finite state");
    assert!(
        worst < 0.05,
        "energy balance error reached {:.2}%",
        100.0 * worst
    );
    l
}

#[test]
fn block_hit_at_20_mps_crushes_fractures_and_erodes_with_a_closed_ledger() {
    let mesh = block([5, 5, 5], 0.005, true);
    for element in ELEMENTS {
        let mut m = impact(&mesh, &["crushing", "erosion", "fracture"], 20.0, element);
        let l = run(&mut m, 4000);
        assert!(l.plastic > 0.0 && l.fracture > 0.0, "{element:?}: {l:?}");
        assert!(
            m.counters().eroded_hexes > 0,
            "{element:?}: heavy impact must erode"
        );
        assert!(m.counters().deleted_cohesive > 0, "{element:?}");
        // Bulk viscosity and plasticity take most of the impact energy; nothing is created.
        assert!(l.kinetic < l.initial, "{element:?}");
    }
}

#[test]
fn strongly_distorted_mesh_stays_stable() {
    let h = 0.005;
    for (fracture, element) in [false, true]
        .into_iter()
        .flat_map(|f| ELEMENTS.map(|e| (f, e)))
    {
        let mut mesh = block([5, 5, 5], h, fracture);
        // Move every node that is not on the base by up to +-25% of h (per hex corner in
        // the fractured mesh: the corner copies stay coincident as they are moved alike).
        for x in mesh.nodes.iter_mut() {
            if x[2] > 1e-9 {
                let key = ((x[0] / h).round() as usize * 31
                    + (x[1] / h).round() as usize * 17
                    + (x[2] / h).round() as usize * 7)
                    % 97;
                let r = |k: usize| ((key * (k + 3) * 7919) % 1000) as f64 / 1000.0 - 0.5;
                for k in 0..3 {
                    x[k] += 0.5 * h * r(k);
                }
            }
        }
        let names: &[&str] = if fracture {
            &["crushing", "erosion", "fracture"]
        } else {
            &["crushing", "erosion"]
        };
        let mut m = impact(&mesh, names, 5.0, element);
        run(&mut m, 3000);
    }
}

#[test]
fn non_finite_state_names_the_element_step_and_time() {
    let mesh = block([3, 3, 3], 0.01, false);
    for element in ELEMENTS {
        let mut m = model_with(&mesh, &["crushing"], element);
        for _ in 0..5 {
            m.step().unwrap();
        }
        m.x_mut()[13] = [f64::NAN, 0.0, 0.0];
        match m.step() {
            Err(
                e @ SolveError::NonFinite {
                    what, step, time, ..
                },
            ) => {
                assert_eq!(what, "hex", "{element:?}");
                assert_eq!(step, 5, "{element:?}");
                assert!(time > 0.0);
                assert!(e.to_string().contains("step 5"), "{e}");
            }
            other => panic!("{element:?}: {other:?}"),
        }
    }
}

#[test]
fn inverted_hex_without_erosion_stops_with_its_id() {
    let mesh = block([2, 2, 2], 0.01, false);
    for el in ELEMENTS {
        let mut m = model_with(&mesh, &[], el);
        // Push one corner through the opposite face of hex 0.
        m.x_mut()[0] = [0.02, 0.02, 0.02];
        let e = m.step().unwrap_err();
        match &e {
            SolveError::Inverted { element, step, .. } => {
                assert_eq!(*element, 0, "{el:?}");
                assert_eq!(*step, 0, "{el:?}");
            }
            other => panic!("{el:?}: {other:?}"),
        }
        assert!(e.to_string().contains("hex 0 inverted") && e.to_string().contains("erosion"));
        // With erosion the same element is deleted and the run goes on.
        let mut m = model_with(&mesh, &["erosion"], el);
        m.x_mut()[0] = [0.02, 0.02, 0.02];
        m.step().unwrap();
        assert!(!m.hex()[0].alive, "{el:?}");
        assert_eq!(m.counters().eroded_hexes, 1, "{el:?}");
    }
}

/// The fully integrated hex through the 20 m/s impact with crushing, erosion and fracture:
/// finite, the ledger within 5%, and bitwise the same with one and two threads.
#[test]
fn the_fully_integrated_hex_takes_the_impact_the_same_on_any_thread_count() {
    let mesh = block([6, 4, 5], 0.005, true);
    let opts = icemill::solve::SolverOptions {
        element: icemill::solve::model::Element::Full,
        ..Default::default()
    };
    let go = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let names = ["crushing", "erosion", "fracture"];
                let m = Model::new(&mesh, &materials(), effects(&names), opts);
                let mut m = strike(m, 20.0);
                let l = run(&mut m, 600);
                (m, l)
            })
    };
    let (a, la) = go(1);
    let (b, lb) = go(2);
    assert_eq!(la, lb, "ledgers differ");
    assert!(a.x() == b.x() && a.v() == b.v() && a.hex() == b.hex() && a.gauss() == b.gauss());
    assert_eq!(la.hourglass, 0.0);
    assert!(la.plastic > 0.0, "the case must crush");
}

#[test]
fn results_are_bitwise_identical_with_one_and_two_threads() {
    let mesh = block([6, 4, 5], 0.005, true);
    let go = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut m = impact(
                    &mesh,
                    &["crushing", "erosion", "fracture"],
                    20.0,
                    Element::Reduced,
                );
                // Ledger steps and plain steps both (they take different node paths).
                let mut ledgers = Vec::new();
                for i in 0..600 {
                    if i % 7 == 0 {
                        ledgers.push(m.step_with_ledger().unwrap());
                    } else {
                        m.step().unwrap();
                    }
                }
                (m, ledgers)
            })
    };
    let (a, la) = go(1);
    let (b, lb) = go(2);
    assert_eq!(la, lb, "ledgers differ");
    assert!(a.x() == b.x() && a.v() == b.v(), "nodal state differs");
    assert!(a.hex() == b.hex(), "element state differs");
    assert_eq!(a.cohesive().unwrap().state, b.cohesive().unwrap().state);
    assert!(
        a.counters().eroded_hexes > 0,
        "the case must exercise erosion"
    );
}

#[test]
fn taking_the_ledger_changes_nothing_and_a_sampled_ledger_is_the_same() {
    // The steps without a ledger skip the cohesive stored energy and take the vector node
    // pass; the ledger's steps take neither. Neither may change a bit of the motion, and a
    // ledger taken every 50th step must be the one taken at every step (erosion books the
    // energy its cohesive faces hold either way).
    let mesh = block([6, 4, 5], 0.005, true);
    for element in ELEMENTS {
        let names = ["crushing", "erosion", "fracture", "gravity"];
        let mut every = impact(&mesh, &names, 20.0, element);
        let mut sampled = impact(&mesh, &names, 20.0, element);
        for i in 0..600 {
            let a = every.step_with_ledger().unwrap();
            if i % 50 == 49 {
                let b = sampled.step_with_ledger().unwrap();
                assert_eq!(a, b, "{element:?}: ledgers differ at step {i}");
                assert!(a.balance_error().abs() < 0.05, "{element:?}: {a:?}");
            } else {
                sampled.step().unwrap();
            }
        }
        assert!(
            every.x() == sampled.x() && every.v() == sampled.v(),
            "{element:?}"
        );
        assert!(every.hex() == sampled.hex(), "{element:?}");
        let (ca, cb) = (every.cohesive().unwrap(), sampled.cohesive().unwrap());
        for (a, b) in ca.state.iter().zip(&cb.state) {
            assert_eq!(
                (a.damage, a.dissipated, a.alive),
                (b.damage, b.dissipated, b.alive),
                "{element:?}"
            );
        }
        assert!(every.counters().eroded_hexes > 0 && every.counters().deleted_cohesive > 0);
        assert_eq!(
            every.counters().eroded_hexes,
            sampled.counters().eroded_hexes
        );
    }
}

#[test]
fn effects_not_named_allocate_and_run_nothing() {
    // Without fracture: the plain mesh, no cohesive state, the cohesive kernel never runs.
    let plain = block([4, 4, 4], 0.005, false);
    assert!(plain.cohesive.is_none());
    assert_eq!(plain.node_count(), 5 * 5 * 5);
    let mut m = impact(&plain, &["crushing"], 20.0, Element::Reduced);
    for _ in 0..50 {
        m.step().unwrap();
    }
    assert!(m.cohesive().is_none());
    assert_eq!(m.counters().cohesive_calls, 0);
    assert_eq!(m.counters().bulk_calls, 50);
    // Naming fracture on a plain mesh is a wiring error the model refuses to hide: the
    // mesher is the one that inserts cohesive elements.
    // Without crushing: an elastic bulk law, no plastic work however hard the impact.
    let mut e = impact(&plain, &[], 20.0, Element::Reduced);
    for _ in 0..200 {
        e.step().unwrap();
    }
    assert!(e.material().crush.is_none());
    assert_eq!(e.counters().plastic_calls, 0);
    assert_eq!(e.ledger().plastic, 0.0);
    assert!(e.hex().iter().all(|h| h.eps_p == 0.0));
    // With both: the kernels run every step.
    let frac = block([4, 4, 4], 0.005, true);
    let mut f = impact(&frac, &["crushing", "fracture"], 20.0, Element::Reduced);
    for _ in 0..50 {
        f.step().unwrap();
    }
    assert_eq!(f.counters().cohesive_calls, 50);
    assert_eq!(f.counters().plastic_calls, 50);
    assert!(f.ledger().plastic > 0.0);
}

/// The kernels read nodes and cohesive elements without bounds checks, relying on lengths
/// fixed when the model was built. From outside the crate the node and element arrays are
/// slices (`x_mut()`, `hex_mut()`: their length cannot change), but the cohesive states
/// are a public `Vec` of [`Model::cohesive_mut`]: the step must refuse a model whose
/// states changed length (a panic that names the cause) before any unchecked access.
#[test]
fn a_model_whose_arrays_changed_length_refuses_to_step() {
    let mesh = block([2, 2, 2], 0.01, true);
    let breaks: [(&str, fn(&mut Model)); 2] = [
        ("cohesive state shortened", |m| {
            m.cohesive_mut().unwrap().state.pop();
        }),
        ("cohesive state grown", |m| {
            let c = m.cohesive_mut().unwrap();
            let last = *c.state.last().unwrap();
            c.state.push(last);
        }),
    ];
    for element in ELEMENTS {
        for (what, damage) in breaks {
            let mut m = impact(&mesh, &["fracture"], 1.0, element);
            m.step().unwrap();
            damage(&mut m);
            let got = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| m.step()));
            let message = match got {
                Err(p) => p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default(),
                Ok(r) => panic!("{element:?}, {what}: stepped anyway ({r:?})"),
            };
            assert!(
                message.contains("changed length since it was built"),
                "{element:?}, {what}: {message}"
            );
        }
    }
}
