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

// Lane loops index several arrays in lockstep by lane (and node) number: that is the
// form the compiler vectorizes, so clippy's iterator advice does not apply here.
#![allow(clippy::needless_range_loop)]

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

/// Nodal coordinates (or velocities, forces) of `N` hexes at once, coordinate-major and
/// lane-minor: `c[k][I][l]` is component k of node I of the hex in lane l. The kernels
/// work in this layout so that every operation is one short loop over the lanes, which
/// the compiler turns into SIMD instructions (the solver runs 4 hexes per call; `N = 1`
/// is the plain scalar kernel). Each lane's arithmetic is the same sequence of IEEE
/// operations whatever `N` is, so a hex's result does not depend on its batch.
pub type Coords<const N: usize> = [[[Real; N]; 8]; 3];

/// One value per lane.
pub type Lanes<const N: usize> = [Real; N];

/// Gather node-major vectors of `N` hexes into [`Coords`] (`p(l, I)` is node I of lane l).
#[inline(always)]
pub fn to_coords<const N: usize>(p: impl Fn(usize, usize) -> Vec3) -> Coords<N> {
    let mut c = [[[0.0; N]; 8]; 3];
    for l in 0..N {
        for i in 0..8 {
            let q = p(l, i);
            for k in 0..3 {
                c[k][i][l] = q[k];
            }
        }
    }
    c
}

/// The twelve edges of the hexahedron.
const EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [1, 2],
    [2, 3],
    [3, 0],
    [4, 5],
    [5, 6],
    [6, 7],
    [7, 4],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// The index in [`EDGES`] of the edge joining nodes `a` and `b`.
const fn edge(a: usize, b: usize) -> usize {
    let mut e = 0;
    while e < 12 {
        let [p, q] = EDGES[e];
        if (p == a && q == b) || (p == b && q == a) {
            return e;
        }
        e += 1;
    }
    panic!("not an edge");
}

/// Per node, the six edges whose coordinate sums [`voluder`] multiplies, in its order:
/// (n1 n2), (n0 n1), (n0 n4), (n3 n4), (n2 n5), (n3 n5) of the node's neighbourhood (the
/// edges that do not touch the node).
const NODE_EDGES: [[usize; 6]; 8] = {
    let mut t = [[0; 6]; 8];
    let mut i = 0;
    while i < 8 {
        let n = NEIGHBOURHOOD[i];
        t[i] = [
            edge(n[1], n[2]),
            edge(n[0], n[1]),
            edge(n[0], n[4]),
            edge(n[3], n[4]),
            edge(n[2], n[5]),
            edge(n[3], n[5]),
        ];
        i += 1;
    }
    t
};

/// One coordinate row's sums along the twelve edges.
#[inline(always)]
fn edge_sums<const N: usize>(p: &[Lanes<N>; 8]) -> [Lanes<N>; 12] {
    let mut s = [[0.0; N]; 12];
    for (e, &[a, b]) in EDGES.iter().enumerate() {
        for l in 0..N {
            s[e][l] = p[a][l] + p[b][l];
        }
    }
    s
}

/// One component of dV/dx_I from the edge sums `p`, `q` ([`edge_sums`]) of the two other
/// coordinate rows and the node's six edges `e` ([`NODE_EDGES`]): the bilinear-face formula
/// of [`volume_derivative`], whose pair sums are all edge sums, so the 8 nodes share 12 sums
/// per coordinate in place of 48 (the same IEEE additions: the same bits).
#[inline(always)]
fn voluder_edges<const N: usize>(
    p: &[Lanes<N>; 12],
    q: &[Lanes<N>; 12],
    e: &[usize; 6],
) -> Lanes<N> {
    let [e12, e01, e04, e34, e25, e35] = *e;
    let mut r = [0.0; N];
    for l in 0..N {
        r[l] = p[e12][l] * q[e01][l] - p[e01][l] * q[e12][l] + p[e04][l] * q[e34][l]
            - p[e34][l] * q[e04][l]
            - p[e25][l] * q[e35][l]
            + p[e35][l] * q[e25][l];
    }
    r
}

/// [`b_vectors`] in coordinate-major form, `b[k][I]` = dV/dx_kI.
#[inline(always)]
pub fn b_coords<const N: usize>(c: &Coords<N>) -> Coords<N> {
    let [x, y, z] = c;
    let (ex, ey, ez) = (edge_sums(x), edge_sums(y), edge_sums(z));
    let mut b = [[[0.0; N]; 8]; 3];
    const TWELFTH: Real = 1.0 / 12.0;
    for (i, ne) in NODE_EDGES.iter().enumerate() {
        let (bx, by, bz) = (
            voluder_edges(&ey, &ez, ne),
            voluder_edges(&ez, &ex, ne),
            voluder_edges(&ex, &ey, ne),
        );
        for l in 0..N {
            b[0][i][l] = bx[l] * TWELFTH;
            b[1][i][l] = by[l] * TWELFTH;
            b[2][i][l] = bz[l] * TWELFTH;
        }
    }
    b
}

/// Volume from coordinate-major positions and B.
#[inline(always)]
pub fn volume_coords<const N: usize>(c: &Coords<N>, b: &Coords<N>) -> Lanes<N> {
    let mut v = [0.0; N];
    for k in 0..3 {
        for i in 0..8 {
            for l in 0..N {
                v[l] += c[k][i][l] * b[k][i][l];
            }
        }
    }
    for v in &mut v {
        *v /= 3.0;
    }
    v
}

/// Velocity gradient from coordinate-major velocities.
#[inline(always)]
pub fn velocity_gradient_coords<const N: usize>(
    v: &Coords<N>,
    b: &Coords<N>,
    volume: &Lanes<N>,
) -> [[Lanes<N>; 3]; 3] {
    let mut inv = [0.0; N];
    for l in 0..N {
        inv[l] = 1.0 / volume[l];
    }
    let mut g = [[[0.0; N]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = [0.0; N];
            for n in 0..8 {
                for l in 0..N {
                    s[l] += v[i][n][l] * b[j][n][l];
                }
            }
            for l in 0..N {
                g[i][j][l] = s[l] * inv[l];
            }
        }
    }
    g
}

/// Internal forces of a tensor `rows[k][j]` (a stress, or the stress with the hourglass
/// forces' linear part, not symmetric), coordinate-major: $f_{kI} = -\sigma_{kj} b_{jI}$.
#[inline(always)]
pub fn tensor_forces_coords<const N: usize>(rows: &[[Lanes<N>; 3]; 3], b: &Coords<N>) -> Coords<N> {
    let mut f = [[[0.0; N]; 8]; 3];
    for k in 0..3 {
        for i in 0..8 {
            for l in 0..N {
                f[k][i][l] = -(rows[k][0][l] * b[0][i][l]
                    + rows[k][1][l] * b[1][i][l]
                    + rows[k][2][l] * b[2][i][l]);
            }
        }
    }
    f
}

/// [`characteristic_length`] from coordinate-major positions.
#[inline(always)]
pub fn characteristic_length_coords<const N: usize>(c: &Coords<N>, volume: &Lanes<N>) -> Lanes<N> {
    use crate::mesh::ice::HEX_FACES;
    let mut a2max: Lanes<N> = [0.0; N];
    for f in &HEX_FACES {
        for l in 0..N {
            let d1 = [
                c[0][f[2]][l] - c[0][f[0]][l],
                c[1][f[2]][l] - c[1][f[0]][l],
                c[2][f[2]][l] - c[2][f[0]][l],
            ];
            let d2 = [
                c[0][f[3]][l] - c[0][f[1]][l],
                c[1][f[3]][l] - c[1][f[1]][l],
                c[2][f[3]][l] - c[2][f[1]][l],
            ];
            let cr = crate::math::cross(d1, d2);
            a2max[l] = a2max[l].max(0.25 * crate::math::dot(cr, cr));
        }
    }
    let mut len = [0.0; N];
    for l in 0..N {
        len[l] = volume[l] / a2max[l].sqrt();
    }
    len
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

    pub fn unit_cube() -> [Vec3; 8] {
        HEX_CORNERS.map(|c| [c[0] as Real, c[1] as Real, c[2] as Real])
    }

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
        // Lane 1 holds the distorted hex, lanes 0, 2 and 3 others: each lane is its own.
        let others = [
            unit_cube(),
            unit_cube().map(|p| [2.0 * p[0], p[1], 0.5 * p[2]]),
        ];
        let hex = |l: usize| match l {
            1 => x,
            0 => others[0],
            _ => others[1],
        };
        let c: Coords<4> = to_coords(|l, i| hex(l)[i]);
        let bc = b_coords(&c);
        let vc = volume_coords(&c, &bc);
        let lc = characteristic_length_coords(&c, &vc);
        let s = [1.0, 2.0, 3.0, 0.5, -0.4, 0.3];
        let rows = [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]];
        let fc = tensor_forces_coords(&rows.map(|r| r.map(|v| [v; 4])), &bc);
        for l in 0..4 {
            let xl = hex(l);
            let b = b_vectors(&xl);
            for i in 0..8 {
                for k in 0..3 {
                    assert!((b[i][k] - bc[k][i][l]).abs() < 1e-15);
                }
            }
            let v1 = volume_from_b(&xl, &b);
            assert!((vc[l] - v1).abs() < 1e-15);
            assert!((lc[l] - characteristic_length(&xl, v1)).abs() < 1e-15);
            let mut f = [[0.0; 3]; 8];
            stress_forces(&s, &b, &mut f);
            for i in 0..8 {
                for k in 0..3 {
                    assert!((f[i][k] - fc[k][i][l]).abs() < 1e-14);
                }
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
