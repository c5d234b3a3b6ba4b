//! The geometry of a node against a hex: through which free face it came, how deep it is
//! across a crack, where it lies on a (warped) face, and the bilinear weights of that
//! point, for the ice-ice contact's pairs.

use super::*;

/// Node n behind a free face of hex e: the outward normal, depth, face nodes and weights
/// of that face, its index, and whether it is the `previous` step's face. Behind face F
/// means: behind F's plane, in front of the opposite one and nearer F's, and over F, rim
/// included (to a thousandth of the face); a new contact must also be inside the hex,
/// behind all six face planes to rounding.
///
/// The face is the one the contact went through at the previous step while the node is
/// still behind it: a node that pushed in through one face near an edge lies on the
/// neighbouring face's plane, at no depth behind it, and judged afresh it would switch to
/// that face, losing its penalty (its energy) and the resistance it needs. A new contact
/// takes the face the node moved into the most over the step (positions x - v dt before
/// it): not the shallowest, which for a node that meets an edge is the neighbouring face
/// it slides along, at a depth of rounding error.
///
/// A contact in progress counts over the whole face, rim included (to a thousandth of
/// the face): pressed on a face that matches it node to node, a face spreads (Poisson) and
/// its rim nodes move a little past the other's rim.
#[allow(clippy::type_complexity)]
pub(super) fn through_free_face(
    m: &IceView,
    n: usize,
    conn: &[u32; 8],
    e: usize,
    previous: Option<usize>,
    dt: Real,
) -> Option<((Vec3, Real, [u32; 4], [Real; 4]), usize, bool)> {
    let p = m.x[n];
    let mut planes = [(0.0, [0.0; 3]); 6];
    let mut inside = true;
    for (fi, face) in HEX_FACES.iter().enumerate() {
        let (c, nrm, size) = face_plane(m, conn, face)?;
        let d = dot(sub(p, c), nrm);
        inside &= d <= INSIDE_TOLERANCE * size;
        planes[fi] = (d, nrm);
    }
    let rim = 1.0 + EDGE_TOLERANCE;
    let behind = |fi: usize| -> Option<(Vec3, Real, [u32; 4], [Real; 4])> {
        let (d, nrm) = planes[fi];
        // Faces 2a and 2a + 1 are opposite.
        let (d_opp, _) = planes[fi ^ 1];
        if d >= 0.0 || d_opp >= 0.0 || d < d_opp || !(m.free)(e, fi) {
            return None;
        }
        let face_nodes = HEX_FACES[fi].map(|c| conn[c]);
        let q = face_nodes.map(|i| m.x[i as usize]);
        let (normal, depth, w) = on_face(&q, p, nrm, d, rim)?;
        Some((normal, depth, face_nodes, w))
    };
    if let Some(f) = previous
        && f < 6
        && let Some(hit) = behind(f)
    {
        return Some((hit, f, true));
    }
    // A new contact begins inside the hex, to rounding: a node a hair in front of one
    // face and on the plane of the next (a corner meeting a face) has touched neither.
    if !inside {
        return None;
    }
    // How far the node moved into face fi's plane over the step (positions x - v dt).
    let approach = |fi: usize| -> Real {
        let back = |i: usize| {
            let (x, v) = (m.x[i], m.v[i]);
            [0, 1, 2].map(|k| x[k] - dt * v[k])
        };
        let q = HEX_FACES[fi].map(|c| back(conn[c] as usize));
        let c = [0, 1, 2].map(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]));
        let nrm = cross(sub(q[2], q[0]), sub(q[3], q[1]));
        let len = dot(nrm, nrm).sqrt();
        if len > 0.0 {
            dot(sub(back(n), c), nrm) / len - planes[fi].0
        } else {
            0.0
        }
    };
    let mut best: Option<((Vec3, Real, [u32; 4], [Real; 4]), usize, Real)> = None;
    for fi in 0..6 {
        let Some(hit) = behind(fi) else {
            continue;
        };
        let rank = -approach(fi);
        if best.as_ref().is_none_or(|b| rank < b.2) {
            best = Some((hit, fi, rank));
        }
    }
    best.map(|(hit, fi, _)| (hit, fi, false))
}

/// A node closing a crack: hex e is the one its own hex was bonded to across face f, now
/// free. The node is in contact when it is behind f's plane (by less than [`CRACK_DEPTH`]
/// of the face's size) and over the face, rim included: the crack faces
/// match node to node, so every node of one sits on the other's rim.
pub(super) fn across_crack(
    m: &IceView,
    p: Vec3,
    conn: &[u32; 8],
    e: usize,
    fi: usize,
) -> Option<(Vec3, Real, [u32; 4], [Real; 4])> {
    if !(m.free)(e, fi) {
        return None;
    }
    let face = &HEX_FACES[fi];
    let (c, nrm, size) = face_plane(m, conn, face)?;
    let d = dot(sub(p, c), nrm);
    let face_nodes = face.map(|c| conn[c]);
    let q = face_nodes.map(|i| m.x[i as usize]);
    if d >= 0.0 || -d > CRACK_DEPTH * size {
        return None;
    }
    let (n, depth, weights) = on_face(&q, p, nrm, d, 1.0 + EDGE_TOLERANCE)?;
    Some((n, depth, face_nodes, weights))
}

/// The contact of node p with the bilinear face q that it is behind (`d` below its
/// plane of normal `nrm`): the closest point x = sum w_i q_i within `rim` (natural
/// coordinates), the surface's outward normal n there and the depth g = (x - p) . n.
/// Measuring g on the bilinear surface that the weights w_i spread the reaction over
/// keeps the penalty work-consistent: the force's power is k g dg/dt, even on a warped
/// face (a gap taken from the face's mean plane pumps energy in through the warp).
pub(super) fn on_face(
    q: &[Vec3; 4],
    p: Vec3,
    nrm: Vec3,
    d: Real,
    rim: Real,
) -> Option<(Vec3, Real, [Real; 4])> {
    let (w, xi, eta) = bilinear_weights(q, [0, 1, 2].map(|k| p[k] - d * nrm[k]));
    if xi.abs() > rim || eta.abs() > rim {
        return None;
    }
    let (xi, eta) = (xi.clamp(-1.0, 1.0), eta.clamp(-1.0, 1.0));
    let (sx, se) = ([-1.0, 1.0, 1.0, -1.0], [-1.0, -1.0, 1.0, 1.0]);
    let (mut x, mut dxi, mut deta) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for i in 0..4 {
        for k in 0..3 {
            x[k] += w[i] * q[i][k];
            dxi[k] += 0.25 * sx[i] * (1.0 + se[i] * eta) * q[i][k];
            deta[k] += 0.25 * se[i] * (1.0 + sx[i] * xi) * q[i][k];
        }
    }
    let n = cross(dxi, deta);
    let len = dot(n, n).sqrt();
    if len <= 0.0 {
        return None;
    }
    let n = n.map(|c| c / len);
    let depth = dot(sub(x, p), n);
    (depth > 0.0).then_some((n, depth, w))
}

/// Centroid, unit outward normal and size (square root of the diagonals' cross product,
/// about the edge length) of a hex face; None if degenerate.
pub(super) fn face_plane(
    m: &IceView,
    conn: &[u32; 8],
    face: &[usize; 4],
) -> Option<(Vec3, Vec3, Real)> {
    let q = face.map(|c| m.x[conn[c] as usize]);
    let c = [0, 1, 2].map(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]));
    let nrm = cross(sub(q[2], q[0]), sub(q[3], q[1]));
    let len = dot(nrm, nrm).sqrt();
    (len > 0.0).then(|| (c, nrm.map(|v| v / len), (0.5 * len).sqrt()))
}

/// Bilinear shape-function weights of the point of quad `q` (corners in cyclic order)
/// nearest to `p` (Gauss-Newton, weights clamped to the face), and its natural
/// coordinates, unclamped so that a point beyond the rim shows it.
pub(super) fn bilinear_weights(q: &[Vec3; 4], p: Vec3) -> ([Real; 4], Real, Real) {
    let (mut xi, mut eta) = (0.0 as Real, 0.0 as Real);
    let shape = |xi: Real, eta: Real| {
        [
            0.25 * (1.0 - xi) * (1.0 - eta),
            0.25 * (1.0 + xi) * (1.0 - eta),
            0.25 * (1.0 + xi) * (1.0 + eta),
            0.25 * (1.0 - xi) * (1.0 + eta),
        ]
    };
    for _ in 0..4 {
        let w = shape(xi, eta);
        let mut x = [0.0; 3];
        let mut dxi = [0.0; 3];
        let mut deta = [0.0; 3];
        let sx = [-1.0, 1.0, 1.0, -1.0];
        let se = [-1.0, -1.0, 1.0, 1.0];
        for i in 0..4 {
            for k in 0..3 {
                x[k] += w[i] * q[i][k];
                dxi[k] += 0.25 * sx[i] * (1.0 + se[i] * eta) * q[i][k];
                deta[k] += 0.25 * se[i] * (1.0 + sx[i] * xi) * q[i][k];
            }
        }
        let r = sub(p, x);
        let (a, b, c) = (dot(dxi, dxi), dot(dxi, deta), dot(deta, deta));
        let det = a * c - b * b;
        if det <= 0.0 {
            break;
        }
        let (g1, g2) = (dot(dxi, r), dot(deta, r));
        xi = (xi + (c * g1 - b * g2) / det).clamp(-2.0, 2.0);
        eta = (eta + (a * g2 - b * g1) / det).clamp(-2.0, 2.0);
    }
    (shape(xi.clamp(-1.0, 1.0), eta.clamp(-1.0, 1.0)), xi, eta)
}
