//! The ice mesher and its cohesive insertion, checked by counting and measuring.

use std::collections::HashSet;

use icemill::mesh::ice::{Block, HEX_FACES, corner_jacobians, hex_volume, mesh_block};

fn block() -> Block {
    Block {
        min: [-0.09, -0.15, 0.115],
        max: [-0.02, 0.15, 0.185],
    }
}

#[test]
fn cohesive_counts_and_node_duplication() {
    let m = mesh_block(block(), 0.01, true);
    let [nx, ny, nz] = m.dims;
    assert_eq!([nx, ny, nz], [7, 30, 7]);
    assert_eq!(m.hex_count(), nx * ny * nz);
    assert_eq!(m.node_count(), 8 * m.hex_count());
    let expected = (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1);
    assert_eq!(m.cohesive_count(), expected);
    // Every node belongs to exactly one hex.
    let mut owner = vec![u32::MAX; m.node_count()];
    for (e, h) in m.hexes.iter().enumerate() {
        for &n in h {
            assert_eq!(owner[n as usize], u32::MAX, "node {n} in two hexes");
            owner[n as usize] = e as u32;
        }
    }
    let c = m.cohesive.as_ref().unwrap();
    let mut faces = HashSet::new();
    for q in 0..c.len() {
        // Node pairs coincide at creation and sit on the two named hexes.
        for p in 0..4 {
            let (a, b) = (c.side_a[q][p] as usize, c.side_b[q][p] as usize);
            assert_eq!(m.nodes[a], m.nodes[b], "cohesive {q} pair {p}");
            assert_eq!(owner[a], c.hexes[q][0]);
            assert_eq!(owner[b], c.hexes[q][1]);
        }
        // Normal from a to b, area = face area.
        let [ha, hb] = c.hexes[q];
        let (ia, ib) = (m.ijk[ha as usize], m.ijk[hb as usize]);
        let ax = c.axis[q] as usize;
        assert_eq!(ib[ax], ia[ax] + 1);
        assert_eq!(c.normal[q][ax], 1.0);
        let area = m.h[(ax + 1) % 3] * m.h[(ax + 2) % 3];
        assert!((c.area[q] - area).abs() < 1e-15);
        // Each internal face once.
        assert!(faces.insert((ha, hb)), "face {ha}-{hb} twice");
    }
    // Every pair of face neighbours has its cohesive element.
    for e in 0..m.hex_count() {
        let [i, j, k] = m.ijk[e];
        for ax in 0..3 {
            let mut up = [i as usize, j as usize, k as usize];
            up[ax] += 1;
            if up[ax] < m.dims[ax] {
                let b = m.hex_index(up[0], up[1], up[2]) as u32;
                assert!(faces.contains(&(e as u32, b)));
            }
        }
    }
}

#[test]
fn colour_groups_never_share_a_node() {
    let m = mesh_block(block(), 0.01, true);
    let c = m.cohesive.as_ref().unwrap();
    let mut covered = 0;
    for g in &c.groups {
        let mut seen = HashSet::new();
        for q in g.clone() {
            for &n in c.side_a[q].iter().chain(&c.side_b[q]) {
                assert!(seen.insert(n), "node {n} twice in a colour group");
            }
        }
        covered += g.len();
    }
    assert_eq!(covered, c.len());
    // Each node is touched by at most three cohesive faces (one per axis).
    let mut touches = vec![0u8; m.node_count()];
    for q in 0..c.len() {
        for &n in c.side_a[q].iter().chain(&c.side_b[q]) {
            touches[n as usize] += 1;
        }
    }
    assert!(touches.iter().all(|&t| t <= 3));
    assert_eq!(*touches.iter().max().unwrap(), 3);
}

#[test]
fn volume_jacobians_and_boundary() {
    for cohesive in [true, false] {
        let b = block();
        let m = mesh_block(b, 0.0097, cohesive);
        let mut vol = 0.0;
        for h in &m.hexes {
            let x = h.map(|n| m.nodes[n as usize]);
            vol += hex_volume(&x);
            for j in corner_jacobians(&x) {
                assert!(j > 0.0);
            }
        }
        let exact = (b.max[0] - b.min[0]) * (b.max[1] - b.min[1]) * (b.max[2] - b.min[2]);
        assert!((vol - exact).abs() < 1e-12 * exact, "{vol} vs {exact}");
        // The actual sizes fit whole elements and are reported.
        for a in 0..3 {
            assert!((m.h[a] * m.dims[a] as f64 - (b.max[a] - b.min[a])).abs() < 1e-15);
        }
        // Boundary faces: the block's surface area, every face outward.
        let [nx, ny, nz] = m.dims;
        assert_eq!(m.boundary.len(), 2 * (nx * ny + ny * nz + nz * nx));
        let mut area = 0.0;
        for f in &m.boundary {
            let h = m.hexes[f.hex as usize];
            let q = HEX_FACES[f.face as usize].map(|c| m.nodes[h[c] as usize]);
            let n = icemill::math::cross(
                icemill::math::sub(q[2], q[0]),
                icemill::math::sub(q[3], q[1]),
            );
            let c = icemill::math::scale(icemill::math::add(q[0], q[2]), 0.5);
            let mid = [
                0.5 * (b.min[0] + b.max[0]),
                0.5 * (b.min[1] + b.max[1]),
                0.5 * (b.min[2] + b.max[2]),
            ];
            assert!(
                icemill::math::dot(n, icemill::math::sub(c, mid)) > 0.0,
                "inward boundary face"
            );
            area += 0.5 * icemill::math::norm(n);
        }
        let (lx, ly, lz) = (
            b.max[0] - b.min[0],
            b.max[1] - b.min[1],
            b.max[2] - b.min[2],
        );
        assert!((area - 2.0 * (lx * ly + ly * lz + lz * lx)).abs() < 1e-12);
        // Fixed nodes: exactly those on the faces normal to Y.
        let on_end = |n: usize| m.nodes[n][1] == b.min[1] || m.nodes[n][1] == b.max[1];
        let expect: Vec<u32> = (0..m.node_count())
            .filter(|&n| on_end(n))
            .map(|n| n as u32)
            .collect();
        assert_eq!(m.fixed_nodes, expect);
        assert!(!m.fixed_nodes.is_empty());
    }
}

#[test]
fn without_fracture_nodes_are_shared_and_there_are_no_cohesive_arrays() {
    let m = mesh_block(block(), 0.01, false);
    let [nx, ny, nz] = m.dims;
    assert!(m.cohesive.is_none());
    assert_eq!(m.node_count(), (nx + 1) * (ny + 1) * (nz + 1));
    // Neighbouring hexes share their face's 4 nodes.
    let a = m.hexes[m.hex_index(0, 0, 0)];
    let b = m.hexes[m.hex_index(1, 0, 0)];
    assert_eq!([a[1], a[2], a[6], a[5]], [b[0], b[3], b[7], b[4]]);
}
