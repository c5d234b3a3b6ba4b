use crate::mesh::ice::{Block, mesh_block};
use crate::scene::{Effects, Materials};
use crate::solve::model::{CohesiveForm, Element, Model, SolverOptions};

/// A block with a random part of its faces activated (partly loose hexes: some corners
/// alone, others tied), given random small velocities and no load: at the model's own
/// step no mode may grow, so late in the run the kinetic energy is below the start's
/// (returns both).
fn free_vibration(element: Element, share: f64, seed: u64) -> (f64, f64) {
    let h = 0.005;
    let n = 4;
    let mesh = mesh_block(
        Block {
            min: [0.0; 3],
            max: [n as f64 * h; 3],
        },
        h,
        true,
    );
    let mut effects = Effects::default();
    effects.fracture = true;
    let opts = SolverOptions {
        element,
        cohesive: CohesiveForm::Extrinsic,
        ..SolverOptions::default()
    };
    let mut m = Model::new(&mesh, &Materials::spec_defaults(), effects, opts);
    let mut s = seed;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let coh = m.cohesive.as_mut().unwrap();
    for st in coh.state.iter_mut() {
        if rnd() < share {
            st.active = true;
        }
    }
    m.rebuild_extrinsic();
    // Random velocities, the same for the copies of a group.
    for k in 0..m.nodes.v.len() {
        m.nodes.v[k] = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5].map(|c| 1e-3 * c);
    }
    if let Some(t) = m.cohesive.as_ref().unwrap().ties.as_ref() {
        let group_of = t.group_of.clone();
        let mut first = std::collections::HashMap::new();
        for k in 0..m.nodes.v.len() {
            let v0 = *first.entry(group_of[k]).or_insert(m.nodes.v[k]);
            m.nodes.v[k] = v0;
        }
    }
    let e0 = m.ledger();
    let start = e0.kinetic + e0.elastic_bulk + e0.elastic_cohesive;
    // The kinetic energy late in the run: an unstable mode grows it without bound.
    let mut top: f64 = 0.0;
    for i in 0..2500 {
        m.step().unwrap();
        if i >= 2000 {
            top = top.max(m.ledger().kinetic);
        }
    }
    (start, top)
}

#[test]
fn partly_loose_hexes_have_no_growing_mode_at_the_models_step() {
    for element in [Element::Full, Element::Reduced] {
        for (share, seed) in [
            (0.0, 5u64),
            (0.3, 1u64),
            (0.5, 2),
            (0.7, 3),
            (0.9, 4),
            (1.0, 6),
        ] {
            let (start, top) = free_vibration(element, share, seed);
            assert!(
                top < start,
                "{element:?}, {share} of the faces active: kinetic energy {start:.3e} -> {top:.3e} J"
            );
        }
    }
}
