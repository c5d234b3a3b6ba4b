//! The fully integrated hexahedron (`numerics.element: full`): the trilinear hex at the
//! 2x2x2 Gauss points, selectively reduced (LS-DYNA's ELFORM 2 in kind), with no hourglass
//! modes and so no hourglass control. A reference against which the one-point hex and its
//! hourglass control can be judged, and the default; it costs about twice the one-point
//! hex's bulk kernel per hex.
//!
//! # Kinematics
//! At Gauss point $g$ ($\xi, \eta, \zeta = \pm 1/\sqrt3$), the Jacobian
//! $J_{ij} = \sum_I x_{Ii}\,\partial N_I/\partial\xi_j$ gives the gradients
//! $\nabla N_I = J^{-T}\partial N_I/\partial\boldsymbol\xi$ and the point's volume
//! $V_g = \det J$ (weight 1). The velocity gradient $\mathbf L_g = \sum_I \mathbf v_I\otimes\nabla N_I$
//! keeps its deviatoric part and takes the element's mean volumetric rate
//! ($\bar{\mathbf L}_g = \mathbf L_g + \tfrac13(\mathrm{tr}\,\mathbf L_0 - \mathrm{tr}\,\mathbf L_g)\mathbf I$,
//! $\mathbf L_0 = \sum_g V_g\mathbf L_g / V$): a plastically incompressible crush law would
//! lock the volume of a fully integrated hex otherwise. Each point updates its own stress
//! with the crush law.
//!
//! # Forces
//! The transpose of that rate: $\mathbf f_I = -\sum_g V_g\,\mathrm{dev}\,\boldsymbol\sigma_g\,\nabla N_I(g)
//! - \bar\sigma_m\,\mathbf b_I$ with the mean pressure part $\bar\sigma_m = \sum_g V_g\,\mathrm{tr}\,\boldsymbol\sigma_g / 3V$
//! and $\mathbf b_I = \sum_g V_g\nabla N_I(g)$ (the one-point B-vector, exactly), so the
//! internal power is $\sum_g V_g\,\boldsymbol\sigma_g : \bar{\mathbf L}_g$.
//!
//! # How it is computed
//! Not with the shape function gradients: in the modes of the trilinear field
//! ([`modes`]), the Jacobian's entries at a point are 4 terms ([`jacobian`]), the same for
//! the velocity's parametric gradient $\mathbf G$, and $V_g\mathbf L_g = \mathbf G\,(\mathrm{cof}\,\mathbf J)^T$
//! with $V_g\nabla N_I = (\mathrm{cof}\,\mathbf J)\,\partial N_I/\partial\boldsymbol\xi$ ([`cofactors`]). The forces are
//! summed per mode over the points ([`add_force_modes`]) and turned into nodal forces once
//! ([`nodal`]). The tests check all of it against the gradients. Four hexes run as the
//! lanes of one call (`model::full_batch`), as the one-point hex does.

use crate::math::Real;
use crate::solve::hex8::{Lanes, Voigt};

/// State of one Gauss point: stress, effective plastic strain, and its volume at the last
/// update (for the stored energy).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GaussPoint {
    pub stress: Voigt,
    pub eps_p: Real,
    pub volume: Real,
}

/// Corner signs in VTK order.
const SIGNS: [[Real; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// The basis of the trilinear field, $\psi_k \in \{1, \xi, \eta, \zeta, \xi\eta, \eta\zeta, \xi\zeta, \xi\eta\zeta\}$:
/// a nodal field $u_I$ is $u(\boldsymbol\xi) = \sum_k a_k\psi_k(\boldsymbol\xi)$ with
/// $a_k = \tfrac18\sum_I \varphi_k(I)\,u_I$, $\varphi_k(I)$ the same product of corner I's
/// signs. [`modes`] finds the $a_k$ of 8 nodal values (per lane) in 24 additions, as three
/// butterflies (along $\xi$, $\eta$, $\zeta$) instead of an 8x8 product.
#[inline(always)]
pub fn modes<const N: usize>(x: &[Lanes<N>; 8]) -> [Lanes<N>; 8] {
    let mut a = [[0.0; N]; 8];
    for l in 0..N {
        // Along xi: the pairs (0,1), (3,2), (4,5), (7,6) differ in s_xi only.
        let (u0, d0) = (x[1][l] + x[0][l], x[1][l] - x[0][l]);
        let (u1, d1) = (x[2][l] + x[3][l], x[2][l] - x[3][l]);
        let (u2, d2) = (x[5][l] + x[4][l], x[5][l] - x[4][l]);
        let (u3, d3) = (x[6][l] + x[7][l], x[6][l] - x[7][l]);
        // Along eta, then zeta.
        let (uu0, ud0, du0, dd0) = (u1 + u0, u1 - u0, d1 + d0, d1 - d0);
        let (uu1, ud1, du1, dd1) = (u3 + u2, u3 - u2, d3 + d2, d3 - d2);
        let m = [
            uu1 + uu0,
            du1 + du0,
            ud1 + ud0,
            uu1 - uu0,
            dd1 + dd0,
            ud1 - ud0,
            du1 - du0,
            dd1 - dd0,
        ];
        for k in 0..8 {
            a[k][l] = 0.125 * m[k];
        }
    }
    a
}

/// The transpose of [`modes`] without its 1/8: $u_I = \sum_k \varphi_k(I)\,a_k$, so that
/// `nodal(modes(u)) = u`.
#[inline(always)]
pub fn nodal<const N: usize>(a: &[Lanes<N>; 8]) -> [Lanes<N>; 8] {
    let mut x = [[0.0; N]; 8];
    for l in 0..N {
        let m = |k: usize| a[k][l];
        let (uu1, uu0) = (m(0) + m(3), m(0) - m(3));
        let (ud1, ud0) = (m(2) + m(5), m(2) - m(5));
        let (du1, du0) = (m(1) + m(6), m(1) - m(6));
        let (dd1, dd0) = (m(4) + m(7), m(4) - m(7));
        let (u1, u0, d1, d0) = (uu0 + ud0, uu0 - ud0, du0 + dd0, du0 - dd0);
        let (u3, u2, d3, d2) = (uu1 + ud1, uu1 - ud1, du1 + dd1, du1 - dd1);
        x[0][l] = u0 - d0;
        x[1][l] = u0 + d0;
        x[2][l] = u1 + d1;
        x[3][l] = u1 - d1;
        x[4][l] = u2 - d2;
        x[5][l] = u2 + d2;
        x[6][l] = u3 + d3;
        x[7][l] = u3 - d3;
    }
    x
}

/// Gauss point `g`: the one nearest corner `g`, at $\xi_j = \pm 1/\sqrt3$.
#[inline(always)]
pub fn point(g: usize) -> [Real; 3] {
    let a = 1.0 / Real::sqrt(3.0);
    SIGNS[g].map(|s| s * a)
}

/// $J_{rc} = \partial u_r/\partial\xi_c$ at `p` of a field with modes `m[r]` (positions give
/// the Jacobian, velocities the velocity's parametric gradient).
#[inline(always)]
pub fn jacobian<const N: usize>(m: &[[Lanes<N>; 8]; 3], p: [Real; 3]) -> [[Lanes<N>; 3]; 3] {
    let [p0, p1, p2] = p;
    let (p12, p02, p01) = (p1 * p2, p0 * p2, p0 * p1);
    let mut j = [[[0.0; N]; 3]; 3];
    for r in 0..3 {
        let a = &m[r];
        for l in 0..N {
            j[r][0][l] = a[1][l] + a[4][l] * p1 + a[6][l] * p2 + a[7][l] * p12;
            j[r][1][l] = a[2][l] + a[4][l] * p0 + a[5][l] * p2 + a[7][l] * p02;
            j[r][2][l] = a[3][l] + a[5][l] * p1 + a[6][l] * p0 + a[7][l] * p01;
        }
    }
    j
}

/// The cofactors of `j` (`cof[k][c]` of entry $J_{kc}$) and its determinant: the point's
/// volume $V_g = \det J$ (weight 1), and $V_g\nabla N_I = \mathrm{cof}\,\partial N_I/\partial\boldsymbol\xi$.
#[inline(always)]
pub fn cofactors<const N: usize>(j: &[[Lanes<N>; 3]; 3]) -> ([[Lanes<N>; 3]; 3], Lanes<N>) {
    let mut c = [[[0.0; N]; 3]; 3];
    let mut det = [0.0; N];
    for l in 0..N {
        let m = |r: usize, k: usize| j[r][k][l];
        c[0][0][l] = m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
        c[0][1][l] = m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2);
        c[0][2][l] = m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0);
        c[1][0][l] = m(0, 2) * m(2, 1) - m(0, 1) * m(2, 2);
        c[1][1][l] = m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0);
        c[1][2][l] = m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1);
        c[2][0][l] = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
        c[2][1][l] = m(0, 2) * m(1, 0) - m(0, 0) * m(1, 2);
        c[2][2][l] = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
        det[l] = m(0, 0) * c[0][0][l] + m(0, 1) * c[0][1][l] + m(0, 2) * c[0][2][l];
    }
    (c, det)
}

/// $V_g\mathbf L_g = \mathbf G\,\mathrm{cof}^T$ from the velocity's parametric gradient
/// `gv` ($\mathbf L = \mathbf G\,\mathbf J^{-1}$).
#[inline(always)]
pub fn rate_times_volume<const N: usize>(
    gv: &[[Lanes<N>; 3]; 3],
    cof: &[[Lanes<N>; 3]; 3],
) -> [[Lanes<N>; 3]; 3] {
    let mut t = [[[0.0; N]; 3]; 3];
    for r in 0..3 {
        for k in 0..3 {
            for l in 0..N {
                t[r][k][l] = gv[r][0][l] * cof[k][0][l]
                    + gv[r][1][l] * cof[k][1][l]
                    + gv[r][2][l] * cof[k][2][l];
            }
        }
    }
    t
}

/// Add Gauss point `p`'s share to the force modes `fm[r][k]`, from its stress `s` (Voigt)
/// and cofactors: with $\mathbf M = \boldsymbol\sigma\,\mathrm{cof}$,
/// $\sum_I \mathbf f_I\cdot\delta\mathbf x_I = -\mathbf M:\partial\,\delta\mathbf x/\partial\boldsymbol\xi$,
/// so mode k takes $\sum_c M_{rc}\,\partial\psi_k/\partial\xi_c(p)$; [`nodal`] of
/// $-\tfrac18$ of them gives the nodal forces.
#[inline(always)]
pub fn add_force_modes<const N: usize>(
    fm: &mut [[Lanes<N>; 8]; 3],
    s: &[Lanes<N>; 6],
    cof: &[[Lanes<N>; 3]; 3],
    p: [Real; 3],
) {
    let [p0, p1, p2] = p;
    let (p12, p02, p01) = (p1 * p2, p0 * p2, p0 * p1);
    let rows = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];
    for r in 0..3 {
        let [r0, r1, r2] = rows[r];
        let f = &mut fm[r];
        for l in 0..N {
            let mut m = [0.0; 3];
            for c in 0..3 {
                m[c] = s[r0][l] * cof[0][c][l] + s[r1][l] * cof[1][c][l] + s[r2][l] * cof[2][c][l];
            }
            f[1][l] += m[0];
            f[2][l] += m[1];
            f[3][l] += m[2];
            f[4][l] += m[0] * p1 + m[1] * p0;
            f[5][l] += m[1] * p2 + m[2] * p1;
            f[6][l] += m[0] * p2 + m[2] * p0;
            f[7][l] += m[0] * p12 + m[1] * p02 + m[2] * p01;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::solve::hex8::{b_vectors, tests::distorted, volume_from_b};

    /// The gradients $\nabla N_I$ at Gauss point `g` (the one nearest corner `g`) and its
    /// volume $\det J$.
    fn gradients(x: &[Vec3; 8], g: usize) -> ([Vec3; 8], Real) {
        let a = 1.0 / Real::sqrt(3.0);
        let p = SIGNS[g].map(|s| s * a);
        let mut dn = [[0.0; 3]; 8];
        for (i, s) in SIGNS.iter().enumerate() {
            let f = [1.0 + s[0] * p[0], 1.0 + s[1] * p[1], 1.0 + s[2] * p[2]];
            dn[i] = [
                0.125 * s[0] * f[1] * f[2],
                0.125 * s[1] * f[0] * f[2],
                0.125 * s[2] * f[0] * f[1],
            ];
        }
        let mut j = [[0.0; 3]; 3];
        for i in 0..8 {
            for r in 0..3 {
                for c in 0..3 {
                    j[r][c] += x[i][r] * dn[i][c];
                }
            }
        }
        let cof = [
            [
                j[1][1] * j[2][2] - j[1][2] * j[2][1],
                j[1][2] * j[2][0] - j[1][0] * j[2][2],
                j[1][0] * j[2][1] - j[1][1] * j[2][0],
            ],
            [
                j[0][2] * j[2][1] - j[0][1] * j[2][2],
                j[0][0] * j[2][2] - j[0][2] * j[2][0],
                j[0][1] * j[2][0] - j[0][0] * j[2][1],
            ],
            [
                j[0][1] * j[1][2] - j[0][2] * j[1][1],
                j[0][2] * j[1][0] - j[0][0] * j[1][2],
                j[0][0] * j[1][1] - j[0][1] * j[1][0],
            ],
        ];
        let det = j[0][0] * cof[0][0] + j[0][1] * cof[0][1] + j[0][2] * cof[0][2];
        // J^{-1} = cof^T / det, and grad N_k = sum_j dN/dxi_j (J^{-1})_{jk} = sum_j dn_j cof_kj / det.
        let mut grad = [[0.0; 3]; 8];
        for i in 0..8 {
            for k in 0..3 {
                grad[i][k] =
                    (dn[i][0] * cof[k][0] + dn[i][1] * cof[k][1] + dn[i][2] * cof[k][2]) / det;
            }
        }
        (grad, det)
    }

    /// $\mathbf L = \sum_I \mathbf v_I\otimes\nabla N_I$.
    fn velocity_gradient(v: &[Vec3; 8], grad: &[Vec3; 8]) -> [[Real; 3]; 3] {
        let mut l = [[0.0; 3]; 3];
        for i in 0..8 {
            for r in 0..3 {
                for c in 0..3 {
                    l[r][c] += v[i][r] * grad[i][c];
                }
            }
        }
        l
    }

    /// The lane kinematics (modes, Jacobian, cofactors) against the direct gradients: the
    /// points' volumes, velocity gradients and the forces of a stress field per point.
    #[test]
    fn modal_kinematics_match_the_shape_function_gradients() {
        let x = distorted();
        let v: [Vec3; 8] = std::array::from_fn(|i| {
            let t = i as Real;
            [0.3 * t.sin(), -0.2 + 0.1 * t * t, (1.7 * t).cos()]
        });
        let lanes = |u: &[Vec3; 8]| -> [[Lanes<1>; 8]; 3] {
            std::array::from_fn(|r| modes(&std::array::from_fn(|i| [u[i][r]])))
        };
        let (xm, vm) = (lanes(&x), lanes(&v));
        // nodal(modes(u)) = u.
        for r in 0..3 {
            let back = nodal(&xm[r]);
            for i in 0..8 {
                assert!((back[i][0] - x[i][r]).abs() < 1e-14, "{r} {i}");
            }
        }
        let mut fm = [[[0.0; 1]; 8]; 3];
        let mut f_ref = [[0.0; 3]; 8];
        for g in 0..8 {
            let (grad, det) = gradients(&x, g);
            let (cof, d) = cofactors(&jacobian(&xm, point(g)));
            assert!((d[0] - det).abs() < 1e-13 * det, "{g}: {} vs {det}", d[0]);
            let t = rate_times_volume(&jacobian(&vm, point(g)), &cof);
            let l = velocity_gradient(&v, &grad);
            for r in 0..3 {
                for k in 0..3 {
                    assert!((t[r][k][0] / d[0] - l[r][k]).abs() < 1e-12, "{g} {r} {k}");
                }
            }
            // A different stress at each point.
            let sg: Voigt = std::array::from_fn(|k| (1.0 + k as Real) * (g as Real - 3.5));
            add_force_modes(&mut fm, &sg.map(|v| [v]), &cof, point(g));
            let row = [
                [sg[0], sg[3], sg[5]],
                [sg[3], sg[1], sg[4]],
                [sg[5], sg[4], sg[2]],
            ];
            for i in 0..8 {
                for r in 0..3 {
                    for k in 0..3 {
                        f_ref[i][r] -= det * row[r][k] * grad[i][k];
                    }
                }
            }
        }
        for r in 0..3 {
            let f = nodal(&fm[r].map(|a| [-0.125 * a[0]]));
            for i in 0..8 {
                assert!(
                    (f[i][0] - f_ref[i][r]).abs() < 1e-12,
                    "{i} {r}: {} vs {}",
                    f[i][0],
                    f_ref[i][r]
                );
            }
        }
    }

    #[test]
    fn gauss_gradients_integrate_to_the_b_vectors_and_the_volume() {
        let x = distorted();
        let b = b_vectors(&x);
        let vol = volume_from_b(&x, &b);
        let mut sum_b = [[0.0; 3]; 8];
        let mut sum_v = 0.0;
        for g in 0..8 {
            let (grad, det) = gradients(&x, g);
            sum_v += det;
            for i in 0..8 {
                for k in 0..3 {
                    sum_b[i][k] += det * grad[i][k];
                }
            }
        }
        assert!((sum_v - vol).abs() < 1e-12 * vol, "{sum_v} vs {vol}");
        for i in 0..8 {
            for k in 0..3 {
                assert!((sum_b[i][k] - b[i][k]).abs() < 1e-12, "{i} {k}");
            }
        }
        // A linear velocity field has the same gradient at every point.
        let g0 = [[0.3, -0.1, 0.2], [0.05, 0.4, -0.7], [0.0, 0.25, -0.15]];
        let v = x.map(|p| {
            let mut w = [0.0; 3];
            for r in 0..3 {
                for c in 0..3 {
                    w[r] += g0[r][c] * p[c];
                }
            }
            w
        });
        for g in 0..8 {
            let l = velocity_gradient(&v, &gradients(&x, g).0);
            for r in 0..3 {
                for c in 0..3 {
                    assert!((l[r][c] - g0[r][c]).abs() < 1e-12);
                }
            }
        }
    }
}
