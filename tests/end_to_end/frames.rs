//! Field frames read back: a frame of a known small state, through vtkio, holds the
//! solver's displacements, velocities and stresses (in VTK's tensor order), the derived
//! von Mises stress and pressure, each hex's hourglass work, and leaves eroded hexes out.

use crate::common::*;
use icemill::run::frames::{cohesive_frame, ice_frame};

#[test]
fn an_ice_frame_reads_back_as_the_solver_state() {
    let h = 0.01;
    let mesh = block([3, 2, 2], h, true);
    let mut m = model(&mesh, &["fracture", "crushing", "erosion"]);
    // A known state: each hex its own stress (components distinct, so that an order
    // mix-up shows), plastic strains across the states, one hex eroded, and moved nodes.
    for e in 0..m.hex_count() {
        let s = e as f64 + 1.0;
        m.hex_mut()[e].stress = [1e3 * s, 2e3 * s, 3e3 * s, 4e3 * s, 5e3 * s, 6e3 * s];
        m.hex_mut()[e].eps_p = [0.0, 0.1, 0.4][e % 3];
        m.hex_mut()[e].hourglass = 1e-3 * s;
    }
    m.erode_hex(5);
    for n in 0..m.node_count() {
        m.x_mut()[n][0] += 1e-4 * n as f64;
        m.v_mut()[n] = [0.5, -0.25 * n as f64, 2.0];
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ice.vtu");
    ice_frame(&m, 0.35).write_vtu(&path).unwrap();
    let g = read_grid(&path);
    let ids = cell_i32(&g, "element_id");
    let live: Vec<i32> = (0..m.hex_count() as i32).filter(|&e| e != 5).collect();
    assert_eq!(ids, live, "eroded hex 5 must be left out");
    let stress = cell_f64(&g, "stress");
    let vm = cell_f64(&g, "von_mises");
    let p = cell_f64(&g, "pressure");
    let state = cell_i32(&g, "state");
    let hourglass = cell_f64(&g, "hourglass_energy");
    for (c, &e) in ids.iter().enumerate() {
        let s = e as f64 + 1.0;
        let (xx, yy, zz, xy, yz, xz) = (1e3 * s, 2e3 * s, 3e3 * s, 4e3 * s, 5e3 * s, 6e3 * s);
        assert_eq!(&stress[6 * c..6 * c + 6], &[xx, yy, zz, xy, yz, xz]);
        let von_mises = (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
            + 3.0 * (xy * xy + yz * yz + xz * xz))
            .sqrt();
        assert!((vm[c] - von_mises).abs() < 1e-9 * von_mises);
        assert!((p[c] + (xx + yy + zz) / 3.0).abs() < 1e-9 * xx);
        assert_eq!(state[c], (e % 3) as i32);
        assert_eq!(hourglass[c], 1e-3 * s);
    }
    let u = point_f64(&g, "displacement");
    let v = point_f64(&g, "velocity");
    for n in 0..m.node_count() {
        for k in 0..3 {
            assert_eq!(u[3 * n + k], m.x()[n][k] - m.x0()[n][k]);
            assert_eq!(v[3 * n + k], m.v()[n][k]);
        }
    }
    // The cohesive layer: the live elements only (those on hex 5's faces went with it).
    let coh = m.cohesive().unwrap();
    let alive = coh.state.iter().filter(|s| s.alive).count();
    assert!(alive < coh.state.len());
    let cpath = dir.path().join("cohesive.vtu");
    cohesive_frame(&m).unwrap().write_vtu(&cpath).unwrap();
    let cg = read_grid(&cpath);
    assert_eq!(cell_f64(&cg, "damage").len(), alive);
    // Which faces are cracks: the activated ones (extrinsic) marked 1, the others 0.
    let active = cell_i32(&cg, "active");
    let ids = cell_i32(&cg, "cohesive_id");
    for (a, q) in active.iter().zip(&ids) {
        let want = !coh.is_extrinsic() || coh.state[*q as usize].active;
        assert_eq!(*a, i32::from(want), "face {q}");
    }
}
