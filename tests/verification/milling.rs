//! The paper's case while the blade mills, not only as it enters: the baseline scene
//! (every effect, the default fully integrated hex) on a coarse d/40 mesh and a 120 mm
//! block, from t = 0 to 15 ms. The first blade enters after about 2 ms; by 15 ms it has
//! cut through the block's face, crushing and eroding it. The ledger must stay
//! closed to 2% the whole time (on the d/70 mesh the cohesive forces' missing normal term
//! and the damaged pairs' compression penalty held at K_n let it drift to 36% by 20 ms:
//! docs/validation.md).

use std::path::Path;

use icemill::scene::Scene;

#[test]
fn the_baseline_milling_for_15_ms_keeps_its_ledger_within_2_percent() {
    let scene = Scene::load(
        Path::new("assets/scenes/baseline.yaml"),
        &[
            "mesh.size=d/40".into(),
            "ice.length_y_mm=120".into(),
            "time.end_s=0.015".into(),
            "post.window_s=[0, 0.015]".into(),
        ],
    )
    .unwrap();
    let set = icemill::mesh::build(&scene).unwrap();
    let mut m = icemill::run::build_model(&scene, &set).unwrap();
    let (mut worst, mut worst_at) = (0.0f64, 0.0);
    let mut work_at_5ms = None;
    let mut l = m.step_with_ledger().unwrap();
    while m.time() < scene.time.end {
        for _ in 0..99 {
            m.step().unwrap();
        }
        l = m.step_with_ledger().unwrap();
        // Judged once the propeller has done work worth judging against.
        if l.external_work > 1e-4 && l.balance_error().abs() > worst {
            worst = l.balance_error().abs();
            worst_at = l.time;
        }
        if work_at_5ms.is_none() && l.time >= 0.005 {
            work_at_5ms = Some(l.external_work);
        }
    }
    assert!(
        m.x()
            .iter()
            .chain(m.v())
            .all(|p| p.iter().all(|c| c.is_finite()))
    );
    // Milling, not entering: most of the work after 5 ms, crushing, fracture and erosion.
    let w5 = work_at_5ms.unwrap();
    assert!(
        l.external_work > 3.0 * w5,
        "work {:.3e} J, {w5:.3e} J at 5 ms",
        l.external_work
    );
    // Crushing; with extrinsic fracture (the default) no face is activated this early:
    // the crushed hexes' stress is held to sigma_Y = 200 kPa, under T0 = 500 kPa, and a
    // face's shear reaches S0 = 100 kPa only where the yielded stress is nearly pure
    // shear on the mesh's planes (docs/validation.md). So fracture is asserted where it
    // happens: `tests/verification/cohesive/extrinsic.rs`.
    assert!(l.plastic > 0.0, "{l:?}");
    assert!(
        m.counters().eroded_hexes > 0,
        "the blade erodes the ice it crushes"
    );
    assert!(
        worst < 0.02,
        "balance error {:.2}% at {:.2} ms",
        100.0 * worst,
        1e3 * worst_at
    );
}
