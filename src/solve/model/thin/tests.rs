use super::*;
use crate::mesh::ice::{Block, mesh_block};
use crate::scene::Materials;
use crate::solve::hex8::tests::distorted;
use crate::solve::model::Element;

/// The elastic hex's forces: none for a rigid motion (translation, small rotation),
/// and for a uniform strain the traction on each face, a quarter on each of its nodes.
#[test]
fn the_elastic_hex_gives_the_tractions_of_a_uniform_strain_and_nothing_for_rigid_motion() {
    let (lambda, shear) = (2.0e9, 1.5e9);
    let l = 0.01;
    let cube: [Vec3; 8] = crate::mesh::ice::HEX_CORNERS.map(|o| o.map(|c| c as Real * l));
    for x in [cube, distorted()] {
        let rigid: [Vec3; 8] = x.map(|p| [1e-3 - 2e-4 * p[1], 3e-3 + 2e-4 * p[0], -1e-3]);
        let f = elastic_apply(&x, &rigid, lambda, shear);
        let scale = (lambda + 2.0 * shear) * 1e-3 * l;
        assert!(f.iter().flatten().all(|c| c.abs() < 1e-9 * scale), "{f:?}");
    }
    // u = eps x along x: sigma_xx = (lambda + 2G) eps, sigma_yy = sigma_zz = lambda eps.
    let eps = 1e-4;
    let u = cube.map(|p| [eps * p[0], 0.0, 0.0]);
    let f = elastic_apply(&cube, &u, lambda, shear);
    for (i, p) in cube.iter().enumerate() {
        let sx = if p[0] > 0.0 { 1.0 } else { -1.0 };
        let sy = if p[1] > 0.0 { 1.0 } else { -1.0 };
        let sz = if p[2] > 0.0 { 1.0 } else { -1.0 };
        let want = [
            sx * (lambda + 2.0 * shear) * eps * l * l / 4.0,
            sy * lambda * eps * l * l / 4.0,
            sz * lambda * eps * l * l / 4.0,
        ];
        for d in 0..3 {
            assert!(
                (f[i][d] - want[d]).abs() < 1e-9 * want[0].abs(),
                "node {i}: {:?} against {want:?}",
                f[i]
            );
        }
    }
}

/// A lone hex is the element bound: its patch's highest mode is the breathing mode,
/// $\omega^2 = 12K/(\rho l^2)$, so its factor is $r = 3K/(\lambda + 2G)$; a hex inside a
/// block of 3 x 3 x 3 is not thin (factor 1), nor is any hex of it.
#[test]
fn a_lone_hex_takes_the_element_bound_and_thick_ice_none() {
    let mats = Materials::spec_defaults();
    let b = BulkMaterial::new(&mats.ice, false);
    let r = 3.0 * b.bulk / (b.lambda + 2.0 * b.shear);
    for n in [1usize, 3] {
        let mesh = mesh_block(
            Block {
                min: [0.0; 3],
                max: [n as Real * 0.01; 3],
            },
            0.01,
            false,
        );
        let m = Model::new(&mesh, &mats, Effects::default(), SolverOptions::default());
        for c in &m.hexes.consts {
            let want = if n == 1 { r } else { 1.0 };
            assert!(
                (c.thin - want).abs() < 1e-3 * want,
                "{n}: {} against {want}",
                c.thin
            );
        }
    }
}

/// The bound of a waiting hex is the lone hex's: for a cube, $F^+ = r$ (to the margin).
#[test]
fn the_bound_of_a_cube_is_the_lone_hexs_factor() {
    let mats = Materials::spec_defaults();
    let b = BulkMaterial::new(&mats.ice, false);
    let r = 3.0 * b.bulk / (b.lambda + 2.0 * b.shear);
    let mesh = mesh_block(
        Block {
            min: [0.0; 3],
            max: [0.03; 3],
        },
        0.01,
        false,
    );
    let m = Model::new(&mesh, &mats, Effects::default(), SolverOptions::default());
    let thin = Thin {
        bound_omega2: m.lone_hex_bound(),
        ..Thin::new(m.hexes.conn.len(), &m.material)
    };
    for e in 0..m.hexes.conn.len() {
        let f = m.thin_upper(&thin, e);
        assert!((f / r - 1.0).abs() < 1e-5, "hex {e}: bound {f}, r = {r}");
    }
}

/// Many changes at once cost a walk each and a budget of patches per step: a block
/// eroded to a checkerboard (every hex left one hex thin every way) judges two rings
/// per erosion and estimates no patch until a step gives it a budget; each step then
/// estimates at most its budget, each thin hex once, never more than the hexes that
/// changed, and once the queue is served the factors are those of judging every hex at
/// once, bit for bit, each below the bound it waited with.
#[test]
fn many_changes_cost_a_walk_each_and_a_budget_of_patches_per_step() {
    let n = 6;
    let mesh = mesh_block(
        Block {
            min: [0.0; 3],
            max: [n as Real * 0.01; 3],
        },
        0.01,
        false,
    );
    let effects = Effects {
        erosion: true,
        gravity: false,
        ..Effects::default()
    };
    let mut m = Model::new(
        &mesh,
        &Materials::spec_defaults(),
        effects,
        SolverOptions::default(),
    );
    let per_step = m.thin.as_ref().unwrap().per_step;
    let odd: Vec<usize> = (0..m.hexes.conn.len())
        .filter(|&e| (e % n + e / n % n + e / (n * n)) % 2 == 1)
        .collect();
    let (patches0, judged0) = (m.counters.thin_patches, m.thin.as_ref().unwrap().judged);
    for &e in &odd {
        m.erode_hex(e);
    }
    let judged = m.thin.as_ref().unwrap().judged - judged0;
    assert!(
        judged <= 125 * odd.len() as u64,
        "{judged} hexes judged for {} erosions",
        odd.len()
    );
    assert_eq!(m.counters.thin_patches, patches0, "patches outside a step");
    let live: Vec<usize> = (0..m.hexes.conn.len())
        .filter(|&e| m.hexes.state[e].alive)
        .collect();
    let bounds: Vec<Real> = live.iter().map(|&e| m.hexes.consts[e].thin).collect();
    let waiting = m.thin.as_ref().unwrap().queue.len();
    assert_eq!(waiting, live.len(), "every hex left is thin and waits");
    let mut steps = 0;
    while !m.thin.as_ref().unwrap().queue.is_empty() {
        let before = m.counters.thin_patches;
        m.step().unwrap();
        let spent = m.counters.thin_patches - before;
        assert!(spent as usize <= per_step, "{spent} patches in one step");
        steps += 1;
        assert!(steps <= live.len(), "the queue is not served");
    }
    assert_eq!(
        (m.counters.thin_patches - patches0) as usize,
        live.len(),
        "each thin hex once"
    );
    let mut eager = m.clone();
    eager.rebuild_thin();
    for (k, &e) in live.iter().enumerate() {
        let (lazy, now) = (m.hexes.consts[e].thin, eager.hexes.consts[e].thin);
        assert_eq!(
            lazy.to_bits(),
            now.to_bits(),
            "hex {e}: {lazy} against {now}"
        );
        assert!(
            bounds[k] >= now && now > 1.0,
            "hex {e}: bound {} below {now}",
            bounds[k]
        );
    }
}

/// $\omega\Delta t/2$ of the highest mode of a block of `dims` hexes (fixed at z = 0 if
/// `base`) at the model's own step, by power iteration on the model's step (no bulk
/// viscosity or hourglass damping, so that two steps from a velocity $\mathbf u$ change it
/// by $-\Delta t^2\mathbf M^{-1}\mathbf K\mathbf u$).
fn highest_mode(dims: [usize; 3], element: Element, base: bool) -> Real {
    let h = 0.01;
    let mesh = mesh_block(
        Block {
            min: [0.0; 3],
            max: dims.map(|d| d as Real * h),
        },
        h,
        false,
    );
    let effects = Effects {
        gravity: false,
        ..Effects::default()
    };
    let opts = SolverOptions {
        element,
        bulk_viscosity: (0.0, 0.0),
        hourglass_qh: 0.0,
        ..SolverOptions::default()
    };
    let mut m0 = Model::new(&mesh, &Materials::spec_defaults(), effects, opts);
    let fixed: Vec<u32> = (0..m0.nodes.x.len() as u32)
        .filter(|&i| base && m0.nodes.x0[i as usize][2] < 1e-9)
        .collect();
    m0.fix_nodes(&fixed);
    let n = m0.nodes.x.len();
    let mut s = 12345u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as Real / (1u64 << 53) as Real - 0.5
    };
    let mut u: Vec<Vec3> = (0..n).map(|_| [rnd(), rnd(), rnd()]).collect();
    let norm = |u: &[Vec3]| -> Real {
        (0..n)
            .map(|i| m0.nodes.mass[i] * crate::math::dot(u[i], u[i]))
            .sum()
    };
    let (mut lam, mut dt) = (0.0, 0.0);
    for _ in 0..300 {
        let k = 1e-6 / norm(&u).sqrt();
        u.iter_mut().for_each(|w| *w = w.map(|c| c * k));
        for &i in &fixed {
            u[i as usize] = [0.0; 3];
        }
        let mut m = m0.clone();
        m.nodes.v.copy_from_slice(&u);
        m.step().unwrap();
        dt = m.dt_prev();
        m.step().unwrap();
        let w: Vec<Vec3> = (0..n)
            .map(|i| crate::math::sub(u[i], m.nodes.v[i]))
            .collect();
        let uw: Real = (0..n)
            .map(|i| m0.nodes.mass[i] * crate::math::dot(u[i], w[i]))
            .sum();
        lam = uw / norm(&u) / (dt * dt);
        u = w;
    }
    lam.max(0.0).sqrt() * dt / 2.0
}

/// At the model's step the highest mode of ice one hex thin has the safety factor
/// (0.9; without the thin estimate 1.0 to 1.23: unstable), and thick ice stays below
/// the stability limit (0.92 to 0.97 with the hexes' own estimate).
#[test]
fn the_highest_mode_of_thin_ice_has_the_safety_factor() {
    for element in [Element::Full, Element::Reduced] {
        for (dims, base, thin) in [
            ([1, 1, 1], false, true),
            ([1, 1, 4], false, true),
            ([1, 2, 2], false, true),
            ([1, 3, 3], false, true),
            ([1, 6, 6], false, true),
            ([1, 1, 4], true, true),
            ([2, 2, 2], false, false),
            ([3, 3, 3], false, false),
        ] {
            let w = highest_mode(dims, element, base);
            let bound = if thin { 0.905 } else { 0.975 };
            assert!(
                w <= bound,
                "{element:?} {dims:?} (on a base: {base}): omega dt / 2 = {w:.4}"
            );
            if thin {
                assert!(
                    w > 0.85,
                    "{element:?} {dims:?}: omega dt / 2 = {w:.4}, far below the safety factor"
                );
            }
        }
    }
}
