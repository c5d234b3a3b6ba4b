//! The bulk kernel of the fully integrated hex ([`Element::Full`], see `full`).
#![allow(clippy::needless_range_loop)]

use super::*;

/// [`full_batch`] through [`simd::dispatch`], unless the whole batch is dead.
pub(super) fn run_full(
    p: &BulkParams,
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    g: &mut [[GaussPoint; 8]],
    out: &mut [Vec3],
) -> Pass {
    if h.iter().all(|h| !h.alive) {
        out.fill([0.0; 3]);
        return Pass::default();
    }
    let k = FullBatch {
        e0,
        node,
        h,
        c,
        g,
        p,
        out,
    };
    simd::dispatch(p.simd, k)
}

/// The arguments of one [`full_batch`] call.
pub(super) struct FullBatch<'a, F> {
    pub(super) e0: usize,
    pub(super) node: F,
    pub(super) h: &'a mut [HexState],
    pub(super) c: &'a [HexConst],
    pub(super) g: &'a mut [[GaussPoint; 8]],
    pub(super) p: &'a BulkParams<'a>,
    pub(super) out: &'a mut [Vec3],
}

impl<F: Fn(usize, usize) -> (Vec3, Vec3)> simd::Kernel for FullBatch<'_, F> {
    type Output = Pass;
    #[inline(always)]
    fn run(self) -> Pass {
        full_batch(self.e0, self.node, self.h, self.c, self.g, self.p, self.out)
    }
}

/// The fully integrated hex (see [`full`]) for up to [`LANES`] hexes at once, laid out as
/// [`hex_batch`]'s arguments, with their Gauss points `gp`: each point's stress update,
/// the nodal forces in `out`, and bulk viscosity and the stable frequency as the one-point
/// hex. Each lane's arithmetic is the IEEE sequence of its hex alone.
///
/// The kinematics work in the trilinear field's modes ([`full::modes`]): the Jacobian and
/// the velocity's parametric gradient at a point take 4 terms per entry where the shape
/// function gradients take 8, and the forces are summed per mode over the points and
/// turned into nodal forces once ([`full::nodal`]).
#[inline(always)]
pub(super) fn full_batch(
    e0: usize,
    node: impl Fn(usize, usize) -> (Vec3, Vec3),
    h: &mut [HexState],
    c: &[HexConst],
    gp: &mut [[GaussPoint; 8]],
    p: &BulkParams,
    out: &mut [Vec3],
) -> Pass {
    const N: usize = LANES;
    let BulkParams {
        mat,
        times,
        erosion,
        scale_w2,
        ..
    } = *p;
    let n = h.len();
    debug_assert!((1..=N).contains(&n) && c.len() == n && gp.len() == n && out.len() == 8 * n);
    let dt = times.half;
    // Padding lanes repeat the first hex.
    let lane = |l: usize| if l < n { l } else { 0 };
    let xc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).0);
    let vc: Coords<N> = hex8::to_coords(|l, i| node(lane(l), i).1);
    let xm = [
        full::modes(&xc[0]),
        full::modes(&xc[1]),
        full::modes(&xc[2]),
    ];
    let vm = [
        full::modes(&vc[0]),
        full::modes(&vc[1]),
        full::modes(&vc[2]),
    ];
    // Each point's cofactors and velocity gradient are written whole below: left
    // uninitialised until then (zeroing them first cost two 2.3 kB memsets per batch).
    type Tensor = [[Lanes<LANES>; 3]; 3];
    let mut cof = [std::mem::MaybeUninit::<Tensor>::uninit(); 8];
    let mut lg = [std::mem::MaybeUninit::<Tensor>::uninit(); 8];
    let mut det = [[0.0; N]; 8];
    let mut vol = [0.0; N];
    let mut trace = [0.0; N];
    let mut inverted = [false; N];
    for g in 0..8 {
        let pt = full::point(g);
        let (cg, dg) = full::cofactors(&full::jacobian(&xm, pt));
        det[g] = dg;
        let t = full::rate_times_volume(&full::jacobian(&vm, pt), &cg);
        cof[g].write(cg);
        let mut lgg = [[[0.0; N]; 3]; 3];
        for l in 0..N {
            let d = det[g][l];
            vol[l] += d;
            trace[l] += t[0][0][l] + t[1][1][l] + t[2][2][l];
            inverted[l] |= !(d > 0.0);
            let inv = 1.0 / d;
            for r in 0..3 {
                for k in 0..3 {
                    lgg[r][k][l] = t[r][k][l] * inv;
                }
            }
        }
        lg[g].write(lgg);
    }
    // SAFETY: every element was written in the loop above; MaybeUninit<T> has T's layout
    // (read in place: no copy).
    let (cof, lg) = unsafe {
        (
            &*(cof.as_ptr() as *const [Tensor; 8]),
            &*(lg.as_ptr() as *const [Tensor; 8]),
        )
    };
    // The element's mean volumetric rate, and each point's deviatoric one.
    let mut ev = [0.0; N];
    for l in 0..N {
        ev[l] = trace[l] / vol[l];
    }
    let mut stress = [[[0.0; N]; 6]; 8];
    let mut eps_p = [[0.0; N]; 8];
    for l in 0..N {
        let g = &gp[lane(l)];
        for q in 0..8 {
            for k in 0..6 {
                stress[q][k][l] = g[q].stress[k];
            }
            eps_p[q][l] = g[q].eps_p;
        }
    }
    let mut dwp = [[0.0; N]; 8];
    for g in 0..8 {
        let mut lb = lg[g];
        for l in 0..N {
            let shift = (ev[l] - (lb[0][0][l] + lb[1][1][l] + lb[2][2][l])) / 3.0;
            for r in 0..3 {
                lb[r][r][l] += shift;
            }
        }
        dwp[g] = crushing::update_stress_lanes(&mut stress[g], &mut eps_p[g], &lb, dt, mat);
    }
    // Volume averages: the hex's stress and plastic strain, the plastic work.
    let mut mean = [[0.0; N]; 6];
    let mut eps = [0.0; N];
    let mut plastic = [0.0; N];
    for g in 0..8 {
        for l in 0..N {
            let d = det[g][l];
            for k in 0..6 {
                mean[k][l] += d * stress[g][k][l];
            }
            eps[l] += d * eps_p[g][l];
            plastic[l] += d * dwp[g][l];
        }
    }
    for l in 0..N {
        for k in 0..6 {
            mean[k][l] /= vol[l];
        }
        eps[l] /= vol[l];
    }
    // Bulk viscosity and the stable frequency as in `hex_batch`.
    let len = hex8::characteristic_length_coords(&xc, &vol);
    let Viscosity {
        q, viscous, omega2, ..
    } = {
        // Spelled out for N = 4, as in `hex_batch`.
        let hs: [&HexState; N] = [&h[0], &h[lane(1)], &h[lane(2)], &h[lane(3)]];
        let cs: [&HexConst; N] = [&c[0], &c[lane(1)], &c[lane(2)], &c[lane(3)]];
        viscosity(&hs, &cs, &vol, &len, &ev, p)
    };
    // Forces: each point's deviatoric stress, and the element's mean pressure and bulk
    // viscosity on the mean volumetric rate.
    let mut fm = [[[0.0; N]; 8]; 3];
    for g in 0..8 {
        let mut s = stress[g];
        for l in 0..N {
            let shift = (mean[0][l] + mean[1][l] + mean[2][l]) / 3.0
                - q[l]
                - (s[0][l] + s[1][l] + s[2][l]) / 3.0;
            for k in 0..3 {
                s[k][l] += shift;
            }
        }
        full::add_force_modes(&mut fm, &s, &cof[g], full::point(g));
    }
    let mut fc = [[[0.0; N]; 8]; 3];
    for r in 0..3 {
        for k in 0..8 {
            for l in 0..N {
                fm[r][k][l] *= -0.125;
            }
        }
        fc[r] = full::nodal(&fm[r]);
    }
    let dt_e = stable_steps(&omega2, c);
    let mut pass = Pass::default();
    for l in 0..n {
        let h = &mut h[l];
        let o = &mut out[8 * l..8 * l + 8];
        if !accept(h, o, vol[l], inverted[l], &mut pass) {
            continue;
        }
        for (g, st) in gp[l].iter_mut().enumerate() {
            for k in 0..6 {
                st.stress[k] = stress[g][k][l];
            }
            st.eps_p = eps_p[g][l];
            st.volume = det[g][l];
        }
        for k in 0..6 {
            h.stress[k] = mean[k][l];
        }
        h.eps_p = eps[l];
        h.plastic += plastic[l];
        h.viscous = viscous[l];
        h.bv_qv = q[l] * vol[l];
        h.bv_ev = ev[l];
        for i in 0..8 {
            o[i] = [fc[0][i][l], fc[1][i][l], fc[2][i][l]];
        }
        h.omega2 = omega2[l];
        judge(h, &c[l], e0 + l, erosion, mat, dt_e[l], scale_w2, &mut pass);
    }
    pass
}
