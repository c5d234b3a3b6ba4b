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
