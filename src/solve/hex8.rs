//! The 8-node hexahedron with one-point (uniform strain) integration, after
//! Flanagan & Belytschko (1981), "A uniform strain hexahedron and quadrilateral with
//! orthogonal hourglass control", IJNME 17.
//!
//! # Uniform strain operator
//! The B-vectors are the derivatives of the exact trilinear volume,
//! $$\mathbf b_I = \int_V \nabla N_I\,dV = \frac{\partial V}{\partial \mathbf x_I},$$
//! so for any (distorted) hex the mean velocity gradient
//! $\mathbf L = \frac1V\sum_I \mathbf v_I \otimes \mathbf b_I$ is exact for linear velocity
//! fields and the assembled internal forces $\mathbf f_I = -\boldsymbol\sigma\,\mathbf b_I$
//! of a constant stress cancel at interior nodes (the patch test), because
//! $\sum_e \partial V_e / \partial \mathbf x_I = \partial V / \partial \mathbf x_I = 0$ there.
//! $V$ is a homogeneous cubic in the coordinates, so $V = \frac13 \sum_I \mathbf x_I\cdot\mathbf b_I$.
//!
//! Each $\mathbf b_I$ is a sum over the three faces meeting at node $I$ of a closed
//! bilinear-face formula (the one LULESH uses in `VoluDer`), checked here against finite
//! differences of the volume integrated by 2x2x2 Gauss quadrature.

use crate::math::{Real, Vec3};

/// Derivative of the trilinear volume with respect to one node, from that node's
/// neighbourhood `p` (six nodes in a fixed cyclic order, see [`b_vectors`]).
#[inline(always)]
fn volume_derivative(p: [Vec3; 6]) -> Vec3 {
    let [x0, x1, x2, x3, x4, x5] = p.map(|q| q[0]);
    let [y0, y1, y2, y3, y4, y5] = p.map(|q| q[1]);
    let [z0, z1, z2, z3, z4, z5] = p.map(|q| q[2]);
    let dx = (y1 + y2) * (z0 + z1) - (y0 + y1) * (z1 + z2) + (y0 + y4) * (z3 + z4)
        - (y3 + y4) * (z0 + z4)
        - (y2 + y5) * (z3 + z5)
        + (y3 + y5) * (z2 + z5);
    let dy = -(x1 + x2) * (z0 + z1) + (x0 + x1) * (z1 + z2) - (x0 + x4) * (z3 + z4)
        + (x3 + x4) * (z0 + z4)
        + (x2 + x5) * (z3 + z5)
        - (x3 + x5) * (z2 + z5);
    let dz = -(y1 + y2) * (x0 + x1) + (y0 + y1) * (x1 + x2) - (y0 + y4) * (x3 + x4)
        + (y3 + y4) * (x0 + x4)
        + (y2 + y5) * (x3 + x5)
        - (y3 + y5) * (x2 + x5);
    const TWELFTH: Real = 1.0 / 12.0;
    [dx * TWELFTH, dy * TWELFTH, dz * TWELFTH]
}

/// For each node I, the six nodes whose coordinates enter dV/dx_I, in the order
/// [`volume_derivative`] expects (VTK hexahedron numbering).
const NEIGHBOURHOOD: [[usize; 6]; 8] = [
    [1, 2, 3, 4, 5, 7],
    [2, 3, 0, 5, 6, 4],
    [3, 0, 1, 6, 7, 5],
    [0, 1, 2, 7, 4, 6],
    [7, 6, 5, 0, 3, 1],
    [4, 7, 6, 1, 0, 2],
    [5, 4, 7, 2, 1, 3],
    [6, 5, 4, 3, 2, 0],
];

/// The uniform-strain B-vectors $\mathbf b_I = \partial V/\partial \mathbf x_I$.
#[inline]
pub fn b_vectors(x: &[Vec3; 8]) -> [Vec3; 8] {
    let mut b = [[0.0; 3]; 8];
    for (i, nb) in NEIGHBOURHOOD.iter().enumerate() {
        b[i] = volume_derivative(nb.map(|k| x[k]));
    }
    b
}

/// Trilinear volume from the B-vectors (Euler's theorem for a homogeneous cubic).
#[inline]
pub fn volume_from_b(x: &[Vec3; 8], b: &[Vec3; 8]) -> Real {
    let mut v = 0.0;
    for i in 0..8 {
        v += x[i][0] * b[i][0] + x[i][1] * b[i][1] + x[i][2] * b[i][2];
    }
    v / 3.0
}

/// Mean velocity gradient $L_{ij} = \frac1V \sum_I v_{iI} b_{jI}$.
#[inline]
pub fn velocity_gradient(v: &[Vec3; 8], b: &[Vec3; 8], volume: Real) -> [[Real; 3]; 3] {
    let mut l = [[0.0; 3]; 3];
    for n in 0..8 {
        for i in 0..3 {
            for j in 0..3 {
                l[i][j] += v[n][i] * b[n][j];
            }
        }
    }
    let inv = 1.0 / volume;
    for row in &mut l {
        for c in row.iter_mut() {
            *c *= inv;
        }
    }
    l
}

/// Stress in Voigt order [xx, yy, zz, xy, yz, xz] (VTK's tensor order).
pub type Voigt = [Real; 6];

/// Internal nodal forces $\mathbf f_I = -\boldsymbol\sigma \mathbf b_I$ of a (Cauchy) stress.
#[inline]
pub fn stress_forces(s: &Voigt, b: &[Vec3; 8], f: &mut [Vec3; 8]) {
    for i in 0..8 {
        let [bx, by, bz] = b[i];
        f[i][0] = -(s[0] * bx + s[3] * by + s[5] * bz);
        f[i][1] = -(s[3] * bx + s[1] * by + s[4] * bz);
        f[i][2] = -(s[5] * bx + s[4] * by + s[2] * bz);
    }
}

/// Characteristic length $V / A_{max}$ with $A_{max}$ the largest face area (LS-DYNA's
/// choice for solids); face areas from the cross product of the face diagonals.
#[inline]
pub fn characteristic_length(x: &[Vec3; 8], volume: Real) -> Real {
    use crate::mesh::ice::HEX_FACES;
    let mut a2max: Real = 0.0;
    for f in &HEX_FACES {
        let d1 = crate::math::sub(x[f[2]], x[f[0]]);
        let d2 = crate::math::sub(x[f[3]], x[f[1]]);
        let c = crate::math::cross(d1, d2);
        a2max = a2max.max(0.25 * crate::math::dot(c, c));
    }
    volume / a2max.sqrt()
}

/// Nodal coordinates (or velocities, forces) of one hex, coordinate-major:
/// `c[k][I]` is component k of node I. The kernel works in this layout so that every
/// sum over the 8 nodes is a short vector loop.
pub type Coords = [[Real; 8]; 3];

/// Gather node-major vectors into [`Coords`].
#[inline(always)]
pub fn to_coords(p: &[Vec3; 8]) -> Coords {
    let mut c = [[0.0; 8]; 3];
    for i in 0..8 {
        for k in 0..3 {
            c[k][i] = p[i][k];
        }
    }
    c
}

/// One component of dV/dx_I from the two other coordinate rows `p`, `q` and the node's
/// neighbourhood `n` (the bilinear-face formula of [`volume_derivative`]).
#[inline(always)]
fn voluder(p: &[Real; 8], q: &[Real; 8], n: &[usize; 6]) -> Real {
    let [n0, n1, n2, n3, n4, n5] = *n;
    (p[n1] + p[n2]) * (q[n0] + q[n1]) - (p[n0] + p[n1]) * (q[n1] + q[n2])
        + (p[n0] + p[n4]) * (q[n3] + q[n4])
        - (p[n3] + p[n4]) * (q[n0] + q[n4])
        - (p[n2] + p[n5]) * (q[n3] + q[n5])
        + (p[n3] + p[n5]) * (q[n2] + q[n5])
}

/// [`b_vectors`] in coordinate-major form, `b[k][I]` = dV/dx_kI.
#[inline(always)]
pub fn b_coords(c: &Coords) -> Coords {
    let [x, y, z] = c;
    let mut b = [[0.0; 8]; 3];
    const TWELFTH: Real = 1.0 / 12.0;
    for (i, nb) in NEIGHBOURHOOD.iter().enumerate() {
        b[0][i] = voluder(y, z, nb) * TWELFTH;
        b[1][i] = voluder(z, x, nb) * TWELFTH;
        b[2][i] = voluder(x, y, nb) * TWELFTH;
    }
    b
}

/// Volume from coordinate-major positions and B.
#[inline(always)]
pub fn volume_coords(c: &Coords, b: &Coords) -> Real {
    let mut v = 0.0;
    for k in 0..3 {
        for i in 0..8 {
            v += c[k][i] * b[k][i];
        }
    }
    v / 3.0
}

/// Velocity gradient from coordinate-major velocities.
#[inline(always)]
pub fn velocity_gradient_coords(v: &Coords, b: &Coords, volume: Real) -> [[Real; 3]; 3] {
    let inv = 1.0 / volume;
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = 0.0;
            for n in 0..8 {
                s += v[i][n] * b[j][n];
            }
            l[i][j] = s * inv;
        }
    }
    l
}

/// Internal forces of a stress, coordinate-major: $f_{kI} = -\sigma_{kj} b_{jI}$.
#[inline(always)]
pub fn stress_forces_coords(s: &Voigt, b: &Coords) -> Coords {
    let rows = [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]];
    let mut f = [[0.0; 8]; 3];
    for k in 0..3 {
        for i in 0..8 {
            f[k][i] = -(rows[k][0] * b[0][i] + rows[k][1] * b[1][i] + rows[k][2] * b[2][i]);
        }
    }
    f
}

/// [`characteristic_length`] from coordinate-major positions.
#[inline(always)]
pub fn characteristic_length_coords(c: &Coords, volume: Real) -> Real {
    use crate::mesh::ice::HEX_FACES;
    let mut a2max: Real = 0.0;
    for f in &HEX_FACES {
        let d1 = [
            c[0][f[2]] - c[0][f[0]],
            c[1][f[2]] - c[1][f[0]],
            c[2][f[2]] - c[2][f[0]],
        ];
        let d2 = [
            c[0][f[3]] - c[0][f[1]],
            c[1][f[3]] - c[1][f[1]],
            c[2][f[3]] - c[2][f[1]],
        ];
        let cr = crate::math::cross(d1, d2);
        a2max = a2max.max(0.25 * crate::math::dot(cr, cr));
    }
    volume / a2max.sqrt()
}

/// Trilinear volume by 2x2x2 Gauss quadrature (exact); used to check [`b_vectors`].
pub fn gauss_volume(x: &[Vec3; 8]) -> Real {
    use crate::mesh::ice::HEX_CORNERS;
    let g = 1.0 / 3.0_f64.sqrt();
    let mut vol = 0.0;
    for &xi in &[-g, g] {
        for &eta in &[-g, g] {
            for &zeta in &[-g, g] {
                let mut j = [[0.0; 3]; 3];
                for (n, c) in HEX_CORNERS.iter().enumerate() {
                    let s = [
                        2.0 * c[0] as Real - 1.0,
                        2.0 * c[1] as Real - 1.0,
                        2.0 * c[2] as Real - 1.0,
                    ];
                    let dn = [
                        s[0] * (1.0 + s[1] * eta) * (1.0 + s[2] * zeta) / 8.0,
                        s[1] * (1.0 + s[0] * xi) * (1.0 + s[2] * zeta) / 8.0,
                        s[2] * (1.0 + s[0] * xi) * (1.0 + s[1] * eta) / 8.0,
                    ];
                    for a in 0..3 {
                        for d in 0..3 {
                            j[a][d] += dn[d] * x[n][a];
                        }
                    }
                }
                vol += j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
                    - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
                    + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
            }
        }
    }
    vol
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::mesh::ice::HEX_CORNERS;

    /// A strongly distorted hex (warped faces, no parallel edges).
    pub fn distorted() -> [Vec3; 8] {
        let mut x: [Vec3; 8] = HEX_CORNERS.map(|c| [c[0] as Real, c[1] as Real, c[2] as Real]);
        let d = [
            [0.1, -0.05, 0.02],
            [0.2, 0.1, -0.1],
            [-0.15, 0.25, 0.05],
            [0.05, -0.1, 0.15],
            [-0.1, 0.05, 0.2],
            [0.3, -0.2, 0.1],
            [0.1, 0.3, 0.35],
            [-0.2, 0.1, -0.05],
        ];
        for i in 0..8 {
            for k in 0..3 {
                x[i][k] += d[i][k];
            }
        }
        x
    }

    #[test]
    fn b_vectors_are_the_volume_derivative() {
        let x = distorted();
        let b = b_vectors(&x);
        let h = 1e-6;
        for i in 0..8 {
            for k in 0..3 {
                let (mut p, mut m) = (x, x);
                p[i][k] += h;
                m[i][k] -= h;
                let fd = (gauss_volume(&p) - gauss_volume(&m)) / (2.0 * h);
                assert!(
                    (fd - b[i][k]).abs() < 1e-8,
                    "node {i} dir {k}: {fd} vs {}",
                    b[i][k]
                );
            }
        }
        assert!((volume_from_b(&x, &b) - gauss_volume(&x)).abs() < 1e-13);
    }

    #[test]
    fn coordinate_major_kernels_agree_with_node_major() {
        let x = distorted();
        let b = b_vectors(&x);
        let c = to_coords(&x);
        let bc = b_coords(&c);
        for i in 0..8 {
            for k in 0..3 {
                assert!((b[i][k] - bc[k][i]).abs() < 1e-15);
            }
        }
        let v1 = volume_from_b(&x, &b);
        assert!((volume_coords(&c, &bc) - v1).abs() < 1e-15);
        assert!(
            (characteristic_length_coords(&c, v1) - characteristic_length(&x, v1)).abs() < 1e-15
        );
        let s = [1.0, 2.0, 3.0, 0.5, -0.4, 0.3];
        let mut f = [[0.0; 3]; 8];
        stress_forces(&s, &b, &mut f);
        let fc = stress_forces_coords(&s, &bc);
        for i in 0..8 {
            for k in 0..3 {
                assert!((f[i][k] - fc[k][i]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn linear_velocity_gives_its_gradient_exactly() {
        let x = distorted();
        let b = b_vectors(&x);
        let vol = volume_from_b(&x, &b);
        let g = [[0.3, -1.2, 0.5], [2.0, 0.1, -0.7], [0.4, 0.9, -0.2]];
        let v: [Vec3; 8] = x.map(|p| {
            [
                g[0][0] * p[0] + g[0][1] * p[1] + g[0][2] * p[2] + 1.0,
                g[1][0] * p[0] + g[1][1] * p[1] + g[1][2] * p[2] - 2.0,
                g[2][0] * p[0] + g[2][1] * p[1] + g[2][2] * p[2],
            ]
        });
        let l = velocity_gradient(&v, &b, vol);
        for i in 0..3 {
            for j in 0..3 {
                assert!((l[i][j] - g[i][j]).abs() < 1e-12);
            }
        }
    }
}
