use super::*;

/// A pair, and whether it touched.
type Touching = ([u32; 2], bool);

/// The pairs of the broad phase after one evaluation, and which of them touched at
/// it; then the pairs of a second broad phase with nodes `0..held` held (or none
/// held), as the first after a sleep rebuild or not.
fn broad_phase(
    x: &[Vec3],
    conn: &[[u32; 8]],
    held: Option<usize>,
    after_sleep: bool,
) -> (Vec<Touching>, Vec<[u32; 2]>) {
    let v = vec![[0.0; 3]; x.len()];
    let mass = vec![1e-6; x.len()];
    let (alive, free) = (|_: usize| true, |_: usize, _: usize| true);
    let shared = |_: usize, _: usize| None;
    let held_fn = |n: usize| held.is_some_and(|h| n < h);
    let view = |held: bool| IceView {
        x,
        x0: x,
        v: &v,
        mass: &mass,
        conn,
        alive: &alive,
        free: &free,
        shared_face: &shared,
        disjoint: false,
        held: held.then_some(&held_fn as &(dyn Fn(usize) -> bool + Sync)),
    };
    let mut ic = IceContact::new(x, conn, None);
    ic.rebuild(&view(false), 1.0);
    let mut f = vec![[0.0; 3]; x.len()];
    ic.evaluate(&view(false), &mut f, 1e-7);
    let first = ic
        .pairs
        .iter()
        .zip(&ic.hits)
        .map(|(&p, h)| (p, h.active))
        .collect();
    ic.after_sleep = after_sleep;
    ic.rebuild(&view(held.is_some()), 1.0);
    (first, ic.pairs.clone())
}

/// Three 1 mm cubes: A at the origin, B above A by `gap` (m; negative: into it), C
/// along x at `xc`. Nodes 0-7 are A's, 8-15 B's, 16-23 C's.
fn three_cubes(gap: Real, xc: Real) -> (Vec<Vec3>, Vec<[u32; 8]>) {
    let h = 1e-3;
    cubes(h, &[[0.0, 0.0, 0.0], [0.0, 0.0, h + gap], [xc, 0.0, 0.0]])
}

/// Cubes of edge `h` with their first corners at `origins`, 8 nodes each in order.
fn cubes(h: Real, origins: &[Vec3]) -> (Vec<Vec3>, Vec<[u32; 8]>) {
    let mut x = Vec::new();
    let mut conn = Vec::new();
    for o in origins {
        let first = x.len() as u32;
        x.extend(
            crate::mesh::ice::HEX_CORNERS
                .iter()
                .map(|c| [0, 1, 2].map(|a| o[a] + h * c[a] as Real)),
        );
        conn.push(std::array::from_fn(|c| first + c as u32));
    }
    (x, conn)
}

/// With sleeping ice the broad phase leaves out the pairs of held ice that are apart,
/// and nothing else: held ice apart has no pair (it cannot meet before the next sleep
/// rebuild), held ice in contact keeps its pairs, moving ice near held ice finds it,
/// and the first broad phase after a sleep rebuild leaves nothing out.
#[test]
fn the_broad_phase_leaves_out_only_held_ice_apart() {
    let held_pair = |p: &[u32; 2]| p[0] < 16 && p[1] < 2;
    // A and B held, 0.1 mm apart (inside the 0.5 mm margin); C moving, far.
    let (x, conn) = three_cubes(1e-4, 10e-3);
    let (all, kept) = broad_phase(&x, &conn, Some(16), false);
    assert!(all.iter().any(|(p, _)| held_pair(p)), "{all:?}");
    assert!(all.iter().all(|&(_, touching)| !touching));
    assert!(kept.is_empty(), "{kept:?}");
    // The same, just after a sleep rebuild, and with nothing held: every pair.
    let (all, kept) = broad_phase(&x, &conn, Some(16), true);
    assert_eq!(kept, all.iter().map(|&(p, _)| p).collect::<Vec<_>>());
    let (all, kept) = broad_phase(&x, &conn, None, false);
    assert_eq!(kept, all.iter().map(|&(p, _)| p).collect::<Vec<_>>());
    // B held 0.1 mm into A: the pairs that touch stay.
    let (x, conn) = three_cubes(-1e-4, 10e-3);
    let (all, kept) = broad_phase(&x, &conn, Some(16), false);
    let touching: Vec<[u32; 2]> = all.iter().filter(|(_, t)| *t).map(|&(p, _)| p).collect();
    assert!(!touching.is_empty(), "{all:?}");
    assert!(
        touching.iter().all(|p| kept.contains(p)),
        "{touching:?} not in {kept:?}"
    );
    // C moving 0.1 mm beside A (held): every pair with C stays.
    let (x, conn) = three_cubes(1e-4, 1.1e-3);
    let (all, kept) = broad_phase(&x, &conn, Some(16), false);
    let moving: Vec<[u32; 2]> = all
        .iter()
        .map(|&(p, _)| p)
        .filter(|p| !held_pair(p))
        .collect();
    assert!(
        moving.iter().any(|p| p[0] >= 16) && moving.iter().any(|p| p[1] == 2),
        "{all:?}"
    );
    // (held pairs near moving ice may stay in the list: apart, they are evaluated and
    // touch nothing)
    assert!(
        moving.iter().all(|p| kept.contains(p)),
        "{moving:?} not in {kept:?}"
    );
    assert!(kept.iter().all(|p| all.iter().any(|(q, _)| q == p)));
}

#[test]
fn bilinear_weights_recover_a_point_of_a_skewed_quad() {
    let q = [
        [0.0, 0.0, 0.0],
        [2.0, 0.2, 0.0],
        [2.3, 1.9, 0.0],
        [-0.1, 1.5, 0.0],
    ];
    let (xi, eta) = (0.3, -0.55);
    let w = [
        0.25 * (1.0 - xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 + eta),
        0.25 * (1.0 - xi) * (1.0 + eta),
    ];
    let p = [0, 1, 2].map(|k| (0..4).map(|i| w[i] * q[i][k]).sum::<Real>());
    let (got, _, _) = bilinear_weights(&q, [p[0], p[1], p[2] + 0.7]);
    for i in 0..4 {
        assert!((got[i] - w[i]).abs() < 1e-10, "{got:?} vs {w:?}");
    }
}

/// A node that was 1 um into face 0 with an offset of 0.9 um (penetration 0.1 um) and
/// that now lies behind face 0 no more but 0.39 mm behind face 2: its contact goes
/// on through face 2 with the same 0.1 um of penetration, not 0.39 mm. Going on
/// through face 0, the offset follows the depth down and never up.
#[test]
fn a_contact_that_moves_to_another_face_carries_its_penetration() {
    let before = Some(Before {
        offset: 0.9e-6,
        penetration: 0.1e-6,
        k: 1.0,
    });
    let hit = |face: u8, depth: Real, continuing: bool, before| IceHit {
        active: true,
        face,
        depth,
        continuing,
        before,
        ..Default::default()
    };
    let pairs = [[7, 1], [7, 2]];
    // The previous step's pair (hex 1) is now clear; the node is behind hex 2.
    let mut hits = [
        IceHit {
            before,
            ..Default::default()
        },
        hit(2, 0.39e-3, false, None),
    ];
    keep_one_hit_per_node(&pairs, &mut hits);
    let g = hits[1].depth - hits[1].offset;
    assert!((g - 0.1e-6).abs() < 1e-12, "penetration {g}");
    // The same pair, through another of its faces.
    let mut hits = [hit(2, 0.39e-3, false, before)];
    keep_one_hit_per_node(&pairs[..1], &mut hits);
    assert!((hits[0].depth - hits[0].offset - 0.1e-6).abs() < 1e-12);
    // Going on through the same face: deeper keeps the offset, shallower lowers it.
    let mut hits = [hit(0, 1.5e-6, true, before)];
    keep_one_hit_per_node(&pairs[..1], &mut hits);
    assert_eq!(hits[0].offset, 0.9e-6);
    let mut hits = [hit(0, 0.5e-6, true, before)];
    keep_one_hit_per_node(&pairs[..1], &mut hits);
    assert_eq!(hits[0].offset, 0.5e-6);
    // A node that was in no contact begins at no force.
    let mut hits = [hit(2, 0.39e-3, false, None)];
    keep_one_hit_per_node(&pairs[..1], &mut hits);
    assert_eq!(hits[0].offset, hits[0].depth);
}

#[test]
fn face_neighbours_of_a_two_hex_bar() {
    // Two unit hexes along x sharing the face x = 1 (VTK corner order).
    let conn = [[0, 1, 2, 3, 4, 5, 6, 7], [1, 8, 9, 2, 5, 10, 11, 6]];
    let nb = face_neighbours(&conn);
    assert_eq!(nb[0][1], 1);
    assert_eq!(nb[1][0], 0);
    assert_eq!(nb[0].iter().filter(|&&n| n != u32::MAX).count(), 1);
    assert_eq!(nb[1].iter().filter(|&&n| n != u32::MAX).count(), 1);
}

/// Two 1 mm cubes, B over A and shifted a quarter along x and y, so that one corner of
/// each lies over the other's face: A held, B a rigid body (its nodes move as one, under
/// the sum of their forces, so that its faces stay flat as a hex's do) falls onto A at
/// 1 m/s, sliding at 0.3 m/s, and the penalty throws it back while the step changes under
/// it (0.1 us, then 0.06 us, by turns
/// every three steps; the model's central differences) and the contact point slides over
/// face nodes of unequal masses: both change the pairs' stiffness k = s m / (dt^2 L). The
/// energy that stiffening supplies (`IceHit::stiffening`, the ledger's
/// `contact_stiffening_J`) is the stored energy's change less the work the contact forces
/// did on the nodes (the trapezoid's, the work central differences let a force do), to
/// 1e-9 of the largest stored energy, at every step while both corners touch (the step a
/// pair leaves releases its spring past what the trapezoid samples, the penalty's own
/// error, as without a change of step); and it swings by more than a tenth of the stored
/// energy, so a ledger without it would miss it.
#[test]
fn the_ice_penalty_stiffening_is_the_energy_it_supplies() {
    let h = 1e-3;
    let (mut x, conn) = cubes(h, &[[0.0, 0.0, 0.0], [0.25 * h, 0.25 * h, h + 0.2e-6]]);
    let x0 = x.clone();
    let mass: Vec<Real> = (0..16).map(|i| 1e-6 * (1.0 + 0.4 * i as Real)).collect();
    let mut v: Vec<Vec3> = (0..16)
        .map(|i| if i < 8 { [0.0; 3] } else { [0.3, 0.0, -1.0] })
        .collect();
    let body: Real = mass[8..].iter().sum();
    let (alive, free) = (|_: usize| true, |_: usize, _: usize| true);
    let shared = |_: usize, _: usize| None;
    let mut ic = IceContact::new(&x, &conn, None);
    let (mut dt_prev, mut f_prev, mut x_prev) = (1e-7, vec![[0.0; 3]; 16], x.clone());
    let (mut supplied, mut work) = (0.0, 0.0);
    // The largest miss, stored energy and |supplied| while both corners touch, and the
    // steps they did.
    let (mut miss, mut most, mut swing, mut both) = (0.0 as Real, 0.0 as Real, 0.0 as Real, 0);
    let mut parted = false;
    for step in 0..400 {
        let dt = if (step / 3) % 2 == 0 { 1e-7 } else { 0.6e-7 };
        let view = IceView {
            x: &x,
            x0: &x0,
            v: &v,
            mass: &mass,
            conn: &conn,
            alive: &alive,
            free: &free,
            shared_face: &shared,
            disjoint: false,
            held: None,
        };
        if ic.stale {
            ic.rebuild(&view, 0.0);
        }
        let mut f = vec![[0.0; 3]; 16];
        ic.evaluate(&view, &mut f, dt_prev);
        supplied += ic.stiffening;
        work += (0..16)
            .map(|i| {
                let df = [0, 1, 2].map(|c| f_prev[i][c] + f[i][c]);
                0.5 * dot(sub(x[i], x_prev[i]), df)
            })
            .sum::<Real>();
        parted |= both > 0 && ic.active < 2;
        if ic.active == 2 && !parted {
            both += 1;
            most = most.max(ic.stored);
            swing = swing.max(supplied.abs());
            miss = miss.max((ic.stored - supplied + work).abs());
        }
        ic.advance(dt);
        x_prev.clone_from(&x);
        let pull: Vec3 = [0, 1, 2].map(|c| f[8..].iter().map(|fi| fi[c]).sum::<Real>());
        for i in 8..16 {
            for c in 0..3 {
                v[i][c] += 0.5 * (dt_prev + dt) * pull[c] / body;
                x[i][c] += dt * v[i][c];
            }
        }
        (f_prev, dt_prev) = (f, dt);
    }
    assert!(both > 8 && parted, "{both} steps in contact, then apart");
    assert!(v[8][2] > 0.5 && v[8][0] > 0.29, "thrown back: {:?}", v[8]);
    assert!(miss < 1e-9 * most, "missed {miss} of {most}");
    assert!(
        swing > 0.1 * most,
        "the stiffening swung by {swing} of {most}"
    );
}
