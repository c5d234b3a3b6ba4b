//! Propeller-ice contact: friction against a known answer, a fast blade pass that leaves
//! no node inside the blade, and the live surface growing as the blade cuts.

use std::path::Path;

use crate::common::*;
use icemill::scene::{Hand, Scene};
use icemill::solve::contact::Propeller;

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
    let total_mass: f64 = m.mass().iter().sum();
    let mean_vx = |m: &icemill::solve::Model| -> f64 {
        m.v()
            .iter()
            .zip(m.mass())
            .map(|(v, &w)| v[0] * w)
            .sum::<f64>()
            / total_mass
    };
    // Let the block settle onto the plane, then measure over 0.1 s.
    while m.time() < 0.01 {
        m.step().unwrap();
    }
    let (t0, u0) = (m.time(), mean_vx(&m));
    let mut fx_sum = 0.0;
    // The split: the friction part of the force and the rest, the normal pressure.
    let (mut friction_sum, mut normal_sum) = ([0.0; 3], [0.0; 3]);
    let mut n = 0;
    // The block's bottom face: 3 x 3 nodes on the plane, and no other node.
    let (mut fewest, mut most, mut on_plane) = (f64::MAX, 0.0_f64, 0.0);
    while m.time() < 0.11 {
        m.step().unwrap();
        let loads = icemill::solve::contact::blade_loads(
            m.propeller().unwrap(),
            &m.contact().unwrap().hits,
            m.time(),
        );
        fx_sum += loads[0][0];
        for k in 0..3 {
            friction_sum[k] += loads[0][6 + k];
            normal_sum[k] += loads[0][k] - loads[0][6 + k];
        }
        let nodes = loads[0][icemill::solve::contact::CONTACT_NODES];
        (fewest, most) = (fewest.min(nodes), most.max(nodes));
        on_plane += nodes;
        n += 1;
    }
    // The friction's moment about the block's centre lifts its trailing row at times
    // (6 nodes left on the plane); never less than two rows, nearly always all three.
    let on_plane = on_plane / n as f64;
    assert!(
        most == 9.0 && fewest >= 6.0 && on_plane > 8.9,
        "nodes on the plane: {fewest} to {most}, mean {on_plane}"
    );
    let decel = (u0 - mean_vx(&m)) / (m.time() - t0);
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
    // The friction part is the whole tangential load, mu m g forward, and none of the
    // weight; the normal part is the weight, m g down on the plane, and none of the drag.
    let weight = total_mass * g;
    let f = friction_sum.map(|v| v / n as f64);
    let p = normal_sum.map(|v| v / n as f64);
    assert!(((f[0] - expect) / expect).abs() < 0.05, "friction {f:?}");
    assert!(
        f[1].abs() < 1e-3 * expect && f[2].abs() < 1e-3 * expect,
        "friction {f:?}"
    );
    assert!(((-p[2] - weight) / weight).abs() < 0.05, "normal {p:?}");
    assert!(p[0].abs() < 1e-3 * weight, "normal {p:?}");
    let l = m.ledger();
    assert!(l.friction > 0.0);
    assert!(l.balance_error().abs() < 0.05, "{}", l.balance_error());
}

/// Finite state, no node deeper in the blade than a tenth of its 1 mm edge, the fastest
/// node under three times the tip speed, the ledger within 5%. Returns the ledger.
fn assert_stable(
    m: &mut icemill::solve::Model,
    tip: f64,
    max_depth: f64,
    max_speed: f64,
) -> icemill::solve::Ledger {
    assert!(
        m.x()
            .iter()
            .chain(m.v())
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
    l
}

/// Run the baseline scene with `sets` at 7 rps and 0.8 m/s; returns the model, the tip
/// speed, the deepest penetration, the fastest node, how many contacts were made by
/// nodes not on the block's initial surface, and whether the blade touched at all.
fn fast_pass(sets: &[&str]) -> (icemill::solve::Model, f64, f64, f64, usize, bool) {
    let sets: Vec<String> = ["motion.rotation_rps=7", "motion.advance_mps=0.8"]
        .iter()
        .chain(sets)
        .map(|s| s.to_string())
        .collect();
    let scene = Scene::load(Path::new("assets/scenes/baseline.yaml"), &sets).unwrap();
    let set = icemill::mesh::build(&scene).unwrap();
    let mut m = icemill::run::build_model(&scene, &set).unwrap();
    let initial: std::collections::HashSet<u32> =
        m.contact().unwrap().nodes.iter().copied().collect();
    let tip = 7.0 * std::f64::consts::PI * 0.3 + 0.8;
    let (mut max_depth, mut max_speed, mut new_in_contact, mut touched): (f64, f64, usize, bool) =
        (0.0, 0.0, 0, false);
    // The propeller's power from the mean loads, -omega Mx + advance Fx over every part,
    // times each mean's time: it must account for the work booked per contact hit.
    let (omega, advance) = {
        let p = m.propeller().unwrap();
        (p.omega, p.advance)
    };
    let mut work_from_loads = 0.0;
    let mut take = |m: &mut icemill::solve::Model| {
        if let Some((mean, span)) = m.contact_mut().unwrap().take_mean_loads() {
            for l in &mean {
                work_from_loads += (-omega * l[3] + advance * l[0]) * span;
            }
        }
    };
    while m.time() < scene.time.end {
        m.step().unwrap();
        if m.steps() % 97 == 0 {
            take(&mut m);
        }
        let c = m.contact().unwrap();
        for (hit, n) in c.hits.iter().zip(&c.nodes) {
            if hit.active {
                touched = true;
                max_depth = max_depth.max(hit.depth);
                if !initial.contains(n) {
                    new_in_contact += 1;
                }
            }
        }
        if m.steps() % 50 == 0 {
            for (v, &w) in m.v().iter().zip(m.mass()) {
                if w > 0.0 {
                    max_speed = max_speed.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
                }
            }
        }
    }
    take(&mut m);
    let booked = m.propeller_work();
    assert!(booked > 0.0);
    assert!(
        (work_from_loads - booked).abs() <= 1e-9 * booked,
        "work from the mean loads {work_from_loads:e} J, booked {booked:e} J"
    );
    (m, tip, max_depth, max_speed, new_in_contact, touched)
}

/// A thin slab of 4 mm hexes that a blade cuts through in 12 ms (with `fast_pass`'s
/// 7 rps and 0.8 m/s).
const THIN_SLAB: [&str; 8] = [
    "mesh.size=4",
    "ice.length_y_mm=120",
    "ice.thickness_x_mm=12",
    "ice.height_z_mm=40",
    "ice.cutting_depth_mm=30",
    "effects=[crushing, erosion, fracture, propeller_contact, friction]",
    "time.end_s=0.012",
    "post.window_s=[0, 0.012]",
];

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
    let (mut m, tip, max_depth, max_speed, new_in_contact, touched) = fast_pass(&THIN_SLAB);
    assert!(touched, "the blade never reached the slab");
    assert!(
        m.counters().eroded_hexes + m.counters().deleted_cohesive > 0,
        "no path was cut"
    );
    assert!(new_in_contact > 0, "interior nodes never came into contact");
    let travel = icemill::solve::contact::max_travel_per_step(m.propeller().unwrap(), m.dt(), 0.0);
    assert!(
        travel < 0.01e-3,
        "travel per step {travel:e} m against a 1 mm edge"
    );
    assert_stable(&mut m, tip, max_depth, max_speed);
}

/// The candidate list leaves out only nodes that no query could find: while a blade at
/// 7 rps and 0.8 m/s cuts through a thin slab, at every fifth step until the next
/// rebuild, every ice node with mass that is not a candidate is farther than the search
/// margin from the propeller's surface (inside or outside), so the contact over the list
/// is the contact over every node. And the list is not every node near a blade: the
/// surface's pad leaves out most of the blades' boxes.
#[test]
fn a_node_left_out_of_the_contact_candidates_is_beyond_the_search_margin() {
    use icemill::solve::contact::SEARCH_MARGIN;
    use parry3d_f64::math::Vector;
    use parry3d_f64::query::PointQueryWithLocation;
    let sets: Vec<String> = ["motion.rotation_rps=7", "motion.advance_mps=0.8"]
        .iter()
        .chain(&THIN_SLAB)
        .map(|s| s.to_string())
        .collect();
    let scene = Scene::load(Path::new("assets/scenes/baseline.yaml"), &sets).unwrap();
    let set = icemill::mesh::build(&scene).unwrap();
    let mut m = icemill::run::build_model(&scene, &set).unwrap();
    let (mut checked, mut in_contact, mut near_left_out) = (0usize, 0usize, 0usize);
    let mut candidate = vec![false; m.x().len()];
    while m.time() < scene.time.end {
        m.step().unwrap();
        let c = m.contact().unwrap();
        in_contact += c.hits.iter().filter(|h| h.active).count();
        if !m.steps().is_multiple_of(5) || m.steps() >= c.next_rebuild {
            continue;
        }
        candidate.iter_mut().for_each(|f| *f = false);
        for &n in &c.nodes {
            candidate[n as usize] = true;
        }
        let p = m.propeller().unwrap();
        let (theta, centre) = p.pose(m.time());
        let (s, co) = theta.sin_cos();
        for (n, (x, &w)) in m.x().iter().zip(m.mass()).enumerate() {
            if w <= 0.0 || candidate[n] {
                continue;
            }
            // Into the propeller's frame: the inverse of its rotation about +x.
            let r = [x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]];
            let local = Vector::new(r[0], co * r[1] + s * r[2], -s * r[1] + co * r[2]);
            let found = p.mesh.project_local_point_and_get_location_with_max_dist(
                local,
                false,
                SEARCH_MARGIN,
            );
            assert!(
                found.is_none(),
                "step {}: node {n}, not a candidate, is within {SEARCH_MARGIN} m of the blade",
                m.steps()
            );
            let in_box = p.part_boxes.iter().any(|b| {
                let l = [local.x, local.y, local.z];
                (0..3).all(|k| l[k] >= b[0][k] && l[k] <= b[1][k])
            });
            near_left_out += usize::from(in_box);
            checked += 1;
        }
    }
    assert!(in_contact > 0, "the blade never touched the slab");
    assert!(checked > 0);
    assert!(
        near_left_out > 0,
        "no node in a blade's box was left out: the pad saves nothing"
    );
}

/// A rigid flat indenter, wider than the block, pushed slowly into an ice column whose far
/// end is fixed (frictionless, so the loaded face expands freely: uniaxial stress): the
/// contact force peaks at sigma_Y times the contact area (within 10%) when the ice starts
/// to crush, and the load on the indenter equals the force the ice receives, all of it on
/// the side that faces the ice ahead (a blade's back, `contact::Side`).
#[test]
fn flat_indenter_crushes_the_ice_at_sigma_y_times_area() {
    flat_indenter(icemill::solve::model::Element::Reduced);
}

/// The same with the fully integrated hex.
#[test]
fn flat_indenter_crushes_fully_integrated_ice_at_sigma_y_times_area() {
    flat_indenter(icemill::solve::model::Element::Full);
}

fn flat_indenter(element: icemill::solve::model::Element) {
    let h = 0.01;
    let n = 3;
    let len = n as f64 * h;
    // Column along x from -len to 0; the indenter comes from +x moving along -x.
    let mesh = icemill::mesh::ice::mesh_block(
        icemill::mesh::ice::Block {
            min: [-len, 0.0, 0.0],
            max: [0.0, len, len],
        },
        h,
        false,
    );
    let opts = icemill::solve::SolverOptions {
        element,
        ..Default::default()
    };
    let names = ["crushing", "propeller_contact"];
    let mut m = icemill::solve::Model::new(&mesh, &materials(), effects(&names), opts);
    let far = nodes_at(&m, 0, -len);
    m.fix_nodes(&far);
    let indenter = box_surface([1e-6, -0.05, -0.05], [0.05, 0.08, 0.08]);
    let speed = 0.005; // rho c V = 12 kPa, 6% of sigma_Y: quasi-static enough
    m.add_propeller(
        Propeller::new(&indenter, 0.0, 1, Hand::Right, 0.0, speed).unwrap(),
        None,
    );
    let area = len * len;
    let sigma_y = materials().ice.yield_stress;
    let (mut peak, mut peak_t, mut yielded): (f64, f64, bool) = (0.0, 0.0, false);
    while m.time() < 2e-3 {
        m.step().unwrap();
        let state = m.contact().unwrap();
        let on_ice: f64 = state
            .hits
            .iter()
            .filter(|h| h.active)
            .map(|h| h.force[0])
            .sum();
        let loads =
            icemill::solve::contact::blade_loads(m.propeller().unwrap(), &state.hits, m.time());
        // Newton's third law through the loads.
        assert!((loads[0][0] + on_ice).abs() <= 1e-9 * on_ice.abs().max(1.0));
        // The indenter's face toward the ice (its normal -x) is a blade's back: every node
        // in contact, and the whole force, is on that side.
        use icemill::solve::contact::{CONTACT_NODES, SIDE_F, SIDE_NODES, Side};
        let l = &loads[0];
        assert_eq!(l[SIDE_NODES + Side::Back as usize], l[CONTACT_NODES]);
        for d in 0..3 {
            assert_eq!(
                l[SIDE_F + 3 * Side::Back as usize + d],
                l[d],
                "the back's force"
            );
        }
        let f = -on_ice; // the ice pushes the indenter along +x
        if f > peak {
            peak = f;
            peak_t = m.time();
        }
        yielded |= m.hex().iter().any(|e| e.eps_p > 0.0);
        if yielded && m.time() > peak_t + 2e-4 {
            break;
        }
    }
    assert!(yielded, "the ice never crushed");
    let expect = sigma_y * area;
    eprintln!(
        "indenter ({element:?}): peak {peak:.2} N at {peak_t:.2e} s, sigma_Y A = {expect:.2} N"
    );
    assert!(
        ((peak - expect) / expect).abs() < 0.1,
        "peak force {peak:.1} N, sigma_Y A = {expect:.1} N"
    );
}

/// The hard case of the issue on a coarse mesh and a short window: 7 rps, 0.8 m/s, the
/// full 35 mm cutting depth into the baseline block with every effect: finite state, the
/// ledger within 5%, the fastest node under three times the tip speed.
#[test]
fn hard_case_7_rps_0_8_mps_35_mm_stays_stable() {
    let (mut m, tip, max_depth, max_speed, _, touched) = fast_pass(&[
        "mesh.size=d/40",
        // The block shortened along the blade path (the cost of the test, not its physics:
        // the blade enters the same ice).
        "ice.length_y_mm=120",
        "ice.cutting_depth_mm=35",
        "time.end_s=0.005",
        "post.window_s=[0, 0.005]",
    ]);
    assert!(touched);
    let l = assert_stable(&mut m, tip, max_depth, max_speed);
    assert!(l.plastic > 0.0 && l.friction > 0.0);
}

/// The baseline's propeller of `hand` (`right` or `left`), meshed and set turning at 5 rps
/// and 0.5 m/s.
fn propeller_of_hand(hand: &str) -> (Scene, icemill::mesh::Propeller, Propeller) {
    let scene = Scene::load(
        Path::new("assets/scenes/baseline.yaml"),
        &[format!("propeller.hand={hand}")],
    )
    .unwrap();
    let p = icemill::mesh::build_propeller(&scene).unwrap();
    let prop = Propeller::new(&p.surface, p.phase, 4, scene.propeller.hand, 5.0, 0.5).unwrap();
    (scene, p, prop)
}

/// The frame turning with blade k sees that blade the same way at all times and for every
/// k: blade k's centroid, carried by the propeller's motion and expressed in blade k's
/// frame, is one fixed vector.
#[test]
fn blade_frames_turn_with_their_blades() {
    for hand in ["right", "left"] {
        let (scene, p, prop) = propeller_of_hand(hand);
        let mut reference: Option<[f64; 3]> = None;
        for k in 0..4u32 {
            let (c0, _) = p.surface.part_centroid(k);
            for &t in &[0.0, 0.013, 0.071] {
                let (theta, _) = prop.pose(t);
                let (s, co) = theta.sin_cos();
                // Centroid relative to the centre, turned with the propeller (the advance
                // only translates it).
                let ct = [c0[0], co * c0[1] - s * c0[2], s * c0[1] + co * c0[2]];
                let b = icemill::solve::contact::to_blade_frame(
                    &prop,
                    &[ct[0], ct[1], ct[2], 0.0, 0.0, 0.0],
                    k,
                    t,
                    scene.propeller.hand,
                );
                let r = reference.get_or_insert([b[0], b[1], b[2]]);
                for d in 0..3 {
                    assert!(
                        (b[d] - r[d]).abs() < 1e-12,
                        "{hand} blade {k} t {t}: {b:?} vs {r:?}"
                    );
                }
            }
        }
    }
}

/// Milling results do not depend on the thread count: the state after the first blade
/// has entered the ice is bitwise the same with 1 and 2 threads.
#[test]
fn milling_is_bitwise_identical_with_one_and_two_threads() {
    let scene = early_milling();
    let set = icemill::mesh::build(&scene).unwrap();
    let go = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut m = icemill::run::build_model(&scene, &set).unwrap();
                while m.time() < scene.time.end {
                    m.step().unwrap();
                }
                m
            })
    };
    let (a, b) = (go(1), go(2));
    let hits = a
        .contact()
        .unwrap()
        .hits
        .iter()
        .filter(|h| h.active)
        .count();
    assert!(hits > 0, "the blade must be in the ice by the end");
    assert!(a.x() == b.x() && a.v() == b.v(), "nodal state differs");
    assert!(a.hex() == b.hex(), "element state differs");
    assert_eq!(a.contact().unwrap().hits, b.contact().unwrap().hits);
    assert_eq!(a.propeller_work(), b.propeller_work());
}

/// Both hands turn the way their blades are made: the contact's propeller moves each
/// blade's leading edge (its most forward point at 0.7 R, toward the ice at -x) ahead of
/// its trailing edge, for a right- and a left-handed propeller alike. The mesher mirrors
/// the blades and the contact signs the spin, each from `Hand::sense`; were the two to
/// disagree, the blades would cut the ice with their trailing edges.
#[test]
fn both_hands_turn_leading_edge_first() {
    for hand in ["right", "left"] {
        let (_, p, prop) = propeller_of_hand(hand);
        let s = &p.surface;
        let r07 = 0.7 * p.radius;
        for blade in 0..4u32 {
            // The blade's vertices in a thin band about 0.7 R.
            let mut band: Vec<[f64; 3]> = Vec::new();
            for (t, tri) in s.triangles.iter().enumerate() {
                if s.part[t] != blade {
                    continue;
                }
                for &v in tri {
                    let x = s.vertices[v as usize];
                    if ((x[1] * x[1] + x[2] * x[2]).sqrt() - r07).abs() < 0.02 * p.radius {
                        band.push(x);
                    }
                }
            }
            assert!(
                band.len() > 10,
                "{hand} blade {blade}: {} points",
                band.len()
            );
            let lead = band
                .iter()
                .copied()
                .min_by(|a, b| a[0].total_cmp(&b[0]))
                .unwrap();
            let trail = band
                .iter()
                .copied()
                .max_by(|a, b| a[0].total_cmp(&b[0]))
                .unwrap();
            let v = prop.velocity_at(lead, 0.0);
            let ahead = v[1] * (lead[1] - trail[1]) + v[2] * (lead[2] - trail[2]);
            assert!(
                ahead > 0.0,
                "{hand} blade {blade}: the trailing edge leads (v {v:?}, lead {lead:?}, trail {trail:?})"
            );
        }
    }
}

/// Coulomb's cone holds in milling, node by node and step by step: the stick force lies in
/// the contact's tangent plane, never exceeds mu times the normal force, and equals it
/// (to rounding) whenever the step slipped and booked friction dissipation. (In milling
/// every contact slips, the blade moving at metres per second against the ice; the stick
/// branch is `sliding_block_decelerates_at_mu_g`'s.)
#[test]
fn friction_stays_in_the_coulomb_cone_while_milling() {
    let scene = early_milling();
    let mu = scene.contact.propeller_ice_friction;
    let set = icemill::mesh::build(&scene).unwrap();
    let mut m = icemill::run::build_model(&scene, &set).unwrap();
    while m.time() < 0.8 * scene.time.end {
        m.step().unwrap();
    }
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let (mut stick, mut slip) = (0, 0);
    while m.time() < scene.time.end {
        m.step().unwrap();
        let c = m.contact().unwrap();
        for (h, ft) in c.hits.iter().zip(&c.tangential).filter(|(h, _)| h.active) {
            let fnv = [h.force[0] - ft[0], h.force[1] - ft[1], h.force[2] - ft[2]];
            let (t, n) = (norm(*ft), norm(fnv));
            assert!(n > 0.0, "an active contact pushes");
            let along = (ft[0] * fnv[0] + ft[1] * fnv[1] + ft[2] * fnv[2]).abs();
            assert!(along <= 1e-9 * t * n, "stick force off the tangent plane");
            assert!(
                t <= mu * n * (1.0 + 1e-12),
                "|f_t| {t:e} > mu |f_n| {:e}",
                mu * n
            );
            if h.friction > 0.0 {
                slip += 1;
                assert!(
                    (t - mu * n).abs() <= 1e-9 * mu * n,
                    "a slip off the cone's edge"
                );
            } else if t > 0.0 {
                stick += 1;
            }
        }
    }
    assert!(
        slip > 100,
        "stick {stick}, slip {slip}: the blade must be milling"
    );
}

/// A point force on a blade, by hand: at a point a distance L out along blade k's spindle
/// axis from its spindle point (the generator line at the hub radius, r_h = 45 mm) and b
/// along the turning direction, a force f along the shaft gives, about the spindle point,
/// the moment (L e_r + b e_t) x f e_x, of size f (L^2 + b^2)^(1/2), and the spindle torque
/// b f (e_t x e_x = e_r); about the centre, the arm is r_h longer. Both hands, at three
/// times, every blade; and the hub's load is taken about the centre.
#[test]
fn a_point_force_gives_its_moments_about_the_centre_and_the_spindle_point_by_hand() {
    use icemill::math::{cross, dot};
    use icemill::solve::contact::{CONTACT_NODES, ContactHit, SPINDLE_M, blade_loads};
    for hand in ["right", "left"] {
        let (scene, p, _) = propeller_of_hand(hand);
        let prop = Propeller::of_scene(&scene, &p).unwrap();
        let r_h = 0.5 * 0.3 * 0.3;
        let (l, b, f) = (0.06, 0.012, 40.0);
        for k in 0..4u32 {
            for &t in &[0.0, 0.013, 0.071] {
                let (theta, c) = prop.pose(t);
                // Blade k's direction: blade 0's at t = 0 (+Z turned by the phase), turned
                // by the blade's place and the propeller's angle.
                let phi = p.phase
                    + theta
                    + scene.propeller.hand.sense() * 2.0 * std::f64::consts::PI * k as f64 / 4.0;
                let e_r = [0.0, -phi.sin(), phi.cos()];
                let e_x = [1.0, 0.0, 0.0];
                let e_t = cross(e_x, e_r);
                let spindle = [c[0], c[1] + r_h * e_r[1], c[2] + r_h * e_r[2]];
                let at = prop.moment_point(k, t);
                for d in 0..3 {
                    assert!(
                        (at[d] - spindle[d]).abs() < 1e-12,
                        "{hand} blade {k} t {t}: {at:?}"
                    );
                }
                // It is blade k's: inside the blade's box (its root runs into the hub).
                let [lo, hi] = prop.part_boxes[k as usize];
                let at0 = prop.moment_point(k, 0.0);
                assert!(
                    (0..3).all(|d| lo[d] <= at0[d] && at0[d] <= hi[d]),
                    "{hand} {k}"
                );
                let axis = prop.spindle_axis(k, t).unwrap();
                assert!((dot(axis, e_r) - 1.0).abs() < 1e-12);
                let x = [
                    spindle[0] + l * e_r[0] + b * e_t[0],
                    spindle[1] + l * e_r[1] + b * e_t[1],
                    spindle[2] + l * e_r[2] + b * e_t[2],
                ];
                // The force on the ice is minus the blade's.
                let hit = ContactHit {
                    force: [-f, 0.0, 0.0],
                    point: x,
                    blade: k,
                    active: true,
                    ..Default::default()
                };
                let hub = ContactHit { blade: 4, ..hit };
                let loads = blade_loads(&prop, &[hit, hub], t);
                let (on_blade, on_hub) = (&loads[k as usize], &loads[4]);
                assert_eq!(on_blade[CONTACT_NODES], 1.0);
                let size = |m: &[f64]| (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                let ms = &on_blade[SPINDLE_M..SPINDLE_M + 3];
                let mc = &on_blade[3..6];
                let close = |a: f64, e: f64| (a - e).abs() < 1e-12 * e.abs().max(1.0);
                assert!(close(size(ms), f * (l * l + b * b).sqrt()), "{ms:?}");
                assert!(
                    close(size(mc), f * ((r_h + l).powi(2) + b * b).sqrt()),
                    "{mc:?}"
                );
                assert!(close(dot([ms[0], ms[1], ms[2]], axis), b * f));
                // About the spindle axis the centre's moment has the same component: the
                // hub radius lies along the axis.
                assert!(close(dot([mc[0], mc[1], mc[2]], axis), b * f));
                // The moment has no part along the shaft (the force is along it).
                assert!(ms[0].abs() < 1e-12 && mc[0].abs() < 1e-12);
                for d in 0..3 {
                    assert!(close(on_hub[SPINDLE_M + d], on_hub[3 + d]));
                }
            }
        }
    }
}

/// A node caught 0.2 mm inside a standing blade, pushed out by the soft-constraint penalty
/// k = 0.1 m / dt^2 while the step changes under it (1 us, then 0.6 us, by turns every three
/// steps, the model's central differences): the penalty's stored energy gains as its
/// stiffness follows the step. The energy that stiffening supplies
/// (`ContactHit::stiffening`, the ledger's `contact_stiffening_J`) is the stored energy's
/// change less the work its forces did on the node (the trapezoid's, the work central
/// differences let a force do), to 1e-9 of the stored energy at the start, at every step
/// in contact;
/// and it is a third of what the node flies off with: without it, a ledger would miss it.
#[test]
fn the_penalty_stiffening_as_the_step_changes_is_the_energy_it_supplies() {
    let (_, p, _) = propeller_of_hand("right");
    // Standing still: the propeller does no work, so the energy moves only by the penalty.
    let prop = Propeller::new(&p.surface, p.phase, 4, Hand::Right, 0.0, 0.0).unwrap();
    let s = &p.surface;
    use icemill::math::{cross, dot, sub};
    // Blade 0's largest triangle, and a point 0.2 mm to one side of it that is inside.
    let normal = |i: usize| {
        let [a, b, c] = s.triangles[i].map(|v| s.vertices[v as usize]);
        cross(sub(b, a), sub(c, a))
    };
    let tri = (0..s.triangles.len())
        .filter(|&i| s.part[i] == 0)
        .max_by(|&a, &b| dot(normal(a), normal(a)).total_cmp(&dot(normal(b), normal(b))))
        .unwrap();
    let [a, b, c] = s.triangles[tri].map(|v| s.vertices[v as usize]);
    let n = normal(tri);
    let len = dot(n, n).sqrt();
    let mass = vec![1e-5];
    // (the largest |stored change - stiffening + work| over the run, the stored energy at
    // the start, the stiffening booked, the kinetic energy at the end), or None if the
    // point is outside.
    let run = |side: f64| -> Option<(f64, f64, f64, f64)> {
        let x0: [f64; 3] =
            std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0 + side * 2e-4 * n[k] / len);
        let mut state = icemill::solve::contact::ContactState::default();
        icemill::solve::contact::rebuild_candidates(
            &prop,
            &mut state,
            &[x0],
            &mass,
            &[],
            0.0,
            1e-6,
            0,
        );
        let (mut x, mut v) = ([x0], [[0.0; 3]]);
        let (mut dt_prev, mut t) = (1e-6, 0.0);
        let (mut supplied, mut work, mut miss) = (0.0, 0.0, 0.0f64);
        let (mut before, mut stored0) = (None::<([f64; 3], [f64; 3])>, 0.0);
        for step in 0..400 {
            let dt = if (step / 3) % 2 == 0 { 1e-6 } else { 0.6e-6 };
            let mut f = [[0.0; 3]];
            let active = icemill::solve::contact::propeller_contact(
                &prop, &mut state, &x, &v, &mass, &mut f, t, dt_prev, None,
            );
            if step == 0 {
                if active == 0 {
                    return None;
                }
                stored0 = state.hits[0].stored;
            }
            let h = state.hits[0];
            if h.active {
                supplied += h.stiffening;
            }
            if let Some((x_prev, f_prev)) = before {
                let dx = sub(x[0], x_prev);
                work += 0.5 * (dot(f_prev, dx) + dot(f[0], dx));
            }
            // While in contact: the step that leaves it releases the spring across the
            // surface, past what the trapezoid samples (the penalty's own, as without a
            // change of step).
            if h.active {
                miss = miss.max((h.stored - stored0 - supplied + work).abs());
            }
            before = Some((x[0], f[0]));
            // The model's central differences: the velocity over the mean of the two
            // steps, the position over the next.
            for k in 0..3 {
                v[0][k] += 0.5 * (dt_prev + dt) * f[0][k] / mass[0];
                x[0][k] += dt * v[0][k];
            }
            (dt_prev, t) = (dt, t + dt);
        }
        assert!(!state.hits[0].active, "pushed out in 400 steps");
        Some((miss, stored0, supplied, 0.5 * mass[0] * dot(v[0], v[0])))
    };
    let (miss, stored0, supplied, kinetic) = run(-1.0)
        .or_else(|| run(1.0))
        .expect("a point inside the blade");
    assert!(miss < 1e-9 * stored0, "missed {miss} of {stored0}");
    assert!(
        supplied > 0.1 * kinetic && supplied < kinetic,
        "the stiffening supplied {supplied} of the {kinetic} the node flew off with"
    );
}
