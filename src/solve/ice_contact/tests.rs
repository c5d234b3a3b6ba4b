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
    let mut x = Vec::new();
    let mut conn = Vec::new();
    for o in [[0.0, 0.0, 0.0], [0.0, 0.0, h + gap], [xc, 0.0, 0.0]] {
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
    let before = Some((0.9e-6, 0.1e-6));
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
