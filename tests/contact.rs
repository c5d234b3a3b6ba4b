//! Propeller-ice contact: friction against a known answer, a fast blade pass that leaves
//! no node inside the blade, and the live surface growing as the blade cuts.

mod common;

use std::path::Path;

use common::*;
use icemill::mesh::surface::TriSurface;
use icemill::scene::{Hand, Scene};
use icemill::solve::contact::Propeller;

/// A closed, outward box [min, max] as a triangle surface.
fn box_surface(min: [f64; 3], max: [f64; 3]) -> TriSurface {
    let c = |i: usize| -> [f64; 3] {
        [
            if i & 1 == 0 { min[0] } else { max[0] },
            if i & 2 == 0 { min[1] } else { max[1] },
            if i & 4 == 0 { min[2] } else { max[2] },
        ]
    };
    let vertices: Vec<[f64; 3]> = (0..8).map(c).collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut triangles = Vec::new();
    for q in quads {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    }
    let mut s = TriSurface {
        vertices,
        part: vec![0; triangles.len()],
        triangles,
    };
    let n = s.triangles.len();
    s.orient_outward(0..n);
    assert!(s.topology().is_closed_and_oriented());
    s
}

/// A block sliding on a rigid plane under gravity decelerates at mu g, and the plane feels
/// the friction force mu m g forward (Newton's third law through the loads).
#[test]
fn sliding_block_decelerates_at_mu_g() {
    let h = 0.01;
    let mesh = block([2, 2, 2], h, false);
    let mut m = model(&mesh, &["propeller_contact", "friction", "gravity"]);
    // The plane: a box whose top face is at z = 0, under the block (block from z = 0).
    let plane = box_surface([-1.0, -1.0, -0.05], [1.0, 1.0, 0.0]);
    let prop = Propeller::new(&plane, 0.0, 1, Hand::Right, 0.0, 0.0).unwrap();
    let mu = 0.2;
    m.add_propeller(prop, Some(mu));
    let all: Vec<u32> = (0..m.node_count() as u32).collect();
    let v0 = 1.0;
    m.set_velocity(&all, [v0, 0.0, 0.0]);
    let total_mass: f64 = m.mass.iter().sum();
    let mean_vx = |m: &icemill::solve::Model| -> f64 {
        m.v.iter().zip(&m.mass).map(|(v, &w)| v[0] * w).sum::<f64>() / total_mass
    };
    // Let the block settle onto the plane, then measure over 0.1 s.
    while m.time < 0.01 {
        m.step().unwrap();
    }
    let (t0, u0) = (m.time, mean_vx(&m));
    let mut fx_sum = 0.0;
    let mut n = 0;
    while m.time < 0.11 {
        m.step().unwrap();
        let loads = icemill::solve::contact::blade_loads(
            m.propeller.as_ref().unwrap(),
            &m.contact.as_ref().unwrap().hits,
            m.time,
        );
        fx_sum += loads[0][0];
        n += 1;
    }
    let decel = (u0 - mean_vx(&m)) / (m.time - t0);
    let g = 9.81;
    assert!(
        ((decel - mu * g) / (mu * g)).abs() < 0.05,
        "deceleration {decel:.4} m/s2, mu g = {:.4}",
        mu * g
    );
    let fx = fx_sum / n as f64;
    let expect = mu * total_mass * g;
    assert!(
        ((fx - expect) / expect).abs() < 0.05,
        "friction load on the plane {fx:.5} N vs {expect:.5} N"
    );
    let l = m.ledger();
    assert!(l.friction > 0.0);
    assert!(l.balance_error().abs() < 0.05, "{}", l.balance_error());
}

/// The fast-pass case: 7 rps and 0.8 m/s through a thin slab on a 4 mm mesh.
fn fast_pass() -> (icemill::solve::Model, f64, f64, f64, usize, bool) {
    let sets: Vec<String> = [
        "mesh.size=4",
        "motion.rotation_rps=7",
        "motion.advance_mps=0.8",
        "ice.length_y_mm=120",
        "ice.thickness_x_mm=12",
        "ice.height_z_mm=40",
        "ice.cutting_depth_mm=30",
        "effects=[crushing, erosion, fracture, propeller_contact, friction]",
        "time.end_s=0.012",
        "post.window_s=[0, 0.012]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let scene = Scene::load(Path::new("assets/scenes/baseline.yaml"), &sets).unwrap();
    let set = icemill::mesh::build(&scene).unwrap();
    let mut m = icemill::solve::run::build_model(&scene, &set).unwrap();
    let initial: std::collections::HashSet<u32> =
        m.contact.as_ref().unwrap().nodes.iter().copied().collect();
    let tip = 7.0 * std::f64::consts::PI * 0.3 + 0.8;
    let (mut max_depth, mut max_speed, mut new_in_contact, mut touched): (f64, f64, usize, bool) =
        (0.0, 0.0, 0, false);
    while m.time < scene.time.end {
        m.step().unwrap();
        let c = m.contact.as_ref().unwrap();
        for (hit, n) in c.hits.iter().zip(&c.nodes) {
            if hit.active {
                touched = true;
                max_depth = max_depth.max(hit.depth);
                if !initial.contains(n) {
                    new_in_contact += 1;
                }
            }
        }
        if m.step % 50 == 0 {
            for (v, &w) in m.v.iter().zip(&m.mass) {
                if w > 0.0 {
                    max_speed = max_speed.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
                }
            }
        }
    }
    (m, tip, max_depth, max_speed, new_in_contact, touched)
}

/// A blade at 7 rps and 0.8 m/s through a thin slab: the blade cuts a path (erosion and
/// separation), nodes that were inside the ice come into contact, no node ever sinks into
/// the blade by a tenth of its 1 mm edge, the fastest node stays under three times the tip
/// speed, nothing goes non-finite and the ledger closes within 5%.
///
/// (Regression: with only the live surface as candidates, a blade edge sliced into faces
/// between surface nodes, interior nodes were found 0.3 mm deep once exposed and thrown off
/// at 14x the tip speed, and the ledger missed 60%.)
#[test]
fn fast_blade_pass_cuts_a_path_without_letting_nodes_into_the_blade() {
    let (mut m, tip, max_depth, max_speed, new_in_contact, touched) = fast_pass();
    assert!(touched, "the blade never reached the slab");
    assert!(
        m.counters.eroded_hexes + m.counters.deleted_cohesive > 0,
        "no path was cut"
    );
    assert!(new_in_contact > 0, "interior nodes never came into contact");
    let travel =
        icemill::solve::contact::max_travel_per_step(m.propeller.as_ref().unwrap(), m.dt, 0.0);
    assert!(
        travel < 0.01e-3,
        "travel per step {travel:e} m against a 1 mm edge"
    );
    assert!(
        m.x.iter()
            .chain(&m.v)
            .all(|p| p.iter().all(|c| c.is_finite()))
    );
    assert!(
        max_depth < 0.1e-3,
        "a node went {max_depth:.2e} m into the blade"
    );
    assert!(
        max_speed < 3.0 * tip,
        "fastest node {max_speed:.2} m/s against tip speed {tip:.2} m/s"
    );
    let l = m.ledger();
    assert!(
        l.balance_error().abs() < 0.05,
        "balance error {}",
        l.balance_error()
    );
}
