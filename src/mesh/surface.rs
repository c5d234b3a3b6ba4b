//! A triangle surface with a part id per triangle (blade k = k, hub = Z), and the
//! measurements that check it: topology, orientation, volume, radius, chords, pitch,
//! projected area, symmetry. Everything here is measured from the triangles.

use std::collections::HashMap;

use crate::math::{Real, Vec3, cross, dot, norm, sub};

#[derive(Debug, Clone, Default)]
pub struct TriSurface {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Part id per triangle: blade index 0..Z-1, or Z for the hub.
    pub part: Vec<u32>,
}

/// Topology of a surface, counted from its edges.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    /// Undirected edges used by exactly one triangle.
    pub open_edges: usize,
    /// Undirected edges used by three or more triangles.
    pub nonmanifold_edges: usize,
    /// Directed edges used twice (two neighbours wound the same way).
    pub misoriented_edges: usize,
    /// One open edge, for error messages.
    pub first_open_edge: Option<[u32; 2]>,
}

impl Topology {
    pub fn is_closed_and_oriented(&self) -> bool {
        self.open_edges == 0 && self.nonmanifold_edges == 0 && self.misoriented_edges == 0
    }
}

impl TriSurface {
    pub fn append(&mut self, other: &TriSurface) {
        let off = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        self.part.extend_from_slice(&other.part);
    }

    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Area vector (normal times area) of triangle `t`.
    pub fn area_vector(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.triangle(t);
        let n = cross(sub(b, a), sub(c, a));
        [0.5 * n[0], 0.5 * n[1], 0.5 * n[2]]
    }

    pub fn topology(&self) -> Topology {
        let mut directed: HashMap<(u32, u32), u32> =
            HashMap::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        let mut undirected: HashMap<(u32, u32), u32> = HashMap::with_capacity(directed.len());
        let mut misoriented = 0;
        for (&(a, b), &n) in &directed {
            if n > 1 {
                misoriented += 1;
            }
            *undirected.entry((a.min(b), a.max(b))).or_default() += n;
        }
        let mut open = 0;
        let mut nonmanifold = 0;
        let mut first = None;
        for (&(a, b), &n) in &undirected {
            match n {
                1 => {
                    open += 1;
                    first = first.or(Some([a, b]));
                }
                2 => {}
                _ => nonmanifold += 1,
            }
        }
        Topology {
            open_edges: open,
            nonmanifold_edges: nonmanifold,
            misoriented_edges: misoriented,
            first_open_edge: first,
        }
    }

    /// Enclosed volume by the divergence theorem (positive for outward normals).
    pub fn signed_volume(&self) -> Real {
        self.signed_volume_of(|_| true)
    }

    pub fn signed_volume_of(&self, keep: impl Fn(usize) -> bool) -> Real {
        (0..self.triangles.len())
            .filter(|&t| keep(t))
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    pub fn area(&self) -> Real {
        (0..self.triangles.len())
            .map(|t| norm(self.area_vector(t)))
            .sum()
    }

    /// Largest distance of a vertex from the x axis.
    pub fn max_radius(&self) -> Real {
        self.vertices
            .iter()
            .map(|v| v[1].hypot(v[2]))
            .fold(0.0, Real::max)
    }

    /// Flip the winding of triangles `range` when the shell they form has negative volume.
    pub fn orient_outward(&mut self, range: std::ops::Range<usize>) {
        let v = self.signed_volume_of(|t| range.contains(&t));
        if v < 0.0 {
            for t in &mut self.triangles[range] {
                t.swap(1, 2);
            }
        }
    }

    /// Area-weighted centroid of the triangles of part `p`, and their area.
    pub fn part_centroid(&self, p: u32) -> (Vec3, Real) {
        let mut c = [0.0; 3];
        let mut area = 0.0;
        for t in 0..self.triangles.len() {
            if self.part[t] != p {
                continue;
            }
            let a = norm(self.area_vector(t));
            let [x, y, z] = self.triangle(t);
            for k in 0..3 {
                c[k] += a * (x[k] + y[k] + z[k]) / 3.0;
            }
            area += a;
        }
        ([c[0] / area, c[1] / area, c[2] / area], area)
    }

    /// Number of parts (largest id + 1).
    pub fn part_count(&self) -> u32 {
        self.part.iter().copied().max().map_or(0, |m| m + 1)
    }
}

/// One radial ring of blade vertices, unrolled onto the plane (s = r theta, x).
#[derive(Debug, Clone)]
pub struct Ring {
    pub radius: Real,
    /// (s, x) per vertex, with s measured from the ring's mean angle.
    pub unrolled: Vec<[Real; 2]>,
    /// Vertex ids, in the same order.
    pub ids: Vec<u32>,
}

/// Group the vertices used by part `p` into rings of equal radius (the generator puts each
/// section on a cylinder, so its vertices share a radius to rounding).
pub fn rings(surface: &TriSurface, p: u32, tol: Real) -> Vec<Ring> {
    let mut used = vec![false; surface.vertices.len()];
    for (t, tri) in surface.triangles.iter().enumerate() {
        if surface.part[t] == p {
            for &v in tri {
                used[v as usize] = true;
            }
        }
    }
    let mut ids: Vec<u32> = (0..surface.vertices.len() as u32)
        .filter(|&v| used[v as usize])
        .collect();
    let radius = |v: u32| {
        let x = surface.vertices[v as usize];
        x[1].hypot(x[2])
    };
    ids.sort_by(|&a, &b| radius(a).total_cmp(&radius(b)));
    let mut out: Vec<Ring> = Vec::new();
    let mut group: Vec<u32> = Vec::new();
    let mut flush = |group: &mut Vec<u32>| {
        if group.len() >= 3 {
            let r = group.iter().map(|&v| radius(v)).sum::<Real>() / group.len() as Real;
            let (sy, sz) = group.iter().fold((0.0, 0.0), |(a, b), &v| {
                let x = surface.vertices[v as usize];
                (a + x[1] / radius(v), b + x[2] / radius(v))
            });
            let mean = sy.atan2(sz);
            let unrolled = group
                .iter()
                .map(|&v| {
                    let x = surface.vertices[v as usize];
                    let mut th = x[1].atan2(x[2]) - mean;
                    th = (th + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                        - std::f64::consts::PI;
                    [r * th, x[0]]
                })
                .collect();
            out.push(Ring {
                radius: r,
                unrolled,
                ids: group.clone(),
            });
        }
        group.clear();
    };
    for &v in &ids {
        if let Some(&last) = group.last()
            && radius(v) - radius(last) > tol
        {
            flush(&mut group);
        }
        group.push(v);
    }
    flush(&mut group);
    out
}

/// Expanded chord of a ring: the largest distance between two of its unrolled points.
pub fn ring_chord(ring: &Ring) -> Real {
    let mut best: Real = 0.0;
    for (i, a) in ring.unrolled.iter().enumerate() {
        for b in &ring.unrolled[i + 1..] {
            best = best.max((a[0] - b[0]).hypot(a[1] - b[1]));
        }
    }
    best
}

/// Per-vertex area-weighted normals.
pub fn vertex_normals(surface: &TriSurface) -> Vec<Vec3> {
    let mut n = vec![[0.0; 3]; surface.vertices.len()];
    for (t, tri) in surface.triangles.iter().enumerate() {
        let a = surface.area_vector(t);
        for &v in tri {
            for k in 0..3 {
                n[v as usize][k] += a[k];
            }
        }
    }
    n
}

/// Measured geometry of a propeller surface (see `propeller.md`'s checks).
#[derive(Debug, Clone, serde::Serialize)]
pub struct PropellerChecks {
    /// Largest vertex radius, m.
    pub max_radius_m: Real,
    /// Z * integral(c dr, r_h..R) / (pi R^2) from the chords of the generated rings.
    pub ear_measured: Real,
    /// Pitch at 0.7R from a straight-line fit of the face points of that ring, m.
    pub pitch_07_m: Real,
    /// Blades' shadow on the disc plane over pi R^2, hub excluded.
    pub projected_area_ratio: Real,
    pub enclosed_volume_m3: Real,
    pub area_m2: Real,
    pub open_edges: usize,
    pub nonmanifold_edges: usize,
    pub misoriented_edges: usize,
    /// Largest distance between blade k's centroid rotated back by 2 pi k / Z and blade 0's, m.
    pub symmetry_error_m: Real,
}

/// Measure a propeller surface with `blades` blades, hub radius `r_hub` and axis x.
pub fn measure_propeller(s: &TriSurface, blades: u32, r_hub: Real) -> PropellerChecks {
    let r_tip = s.max_radius();
    // Rings are millimetres apart; 1e-5 R absorbs the f32 rounding of an STL round trip.
    let tol = 1e-5 * r_tip;
    let blade0 = rings(s, 0, tol);
    let keep: Vec<&Ring> = blade0.iter().filter(|r| r.radius >= r_hub - tol).collect();
    let mut integral = 0.0;
    for w in keep.windows(2) {
        integral += 0.5 * (ring_chord(w[0]) + ring_chord(w[1])) * (w[1].radius - w[0].radius);
    }
    let ear = blades as Real * integral / (std::f64::consts::PI * r_tip * r_tip);

    // Pitch at 0.7 R: face vertices are those whose normal points aft (+x).
    let normals = vertex_normals(s);
    let pitch = blade0
        .iter()
        .min_by(|a, b| {
            (a.radius - 0.7 * r_tip)
                .abs()
                .total_cmp(&(b.radius - 0.7 * r_tip).abs())
        })
        .map(|ring| {
            let chord_s: Vec<Real> = ring.unrolled.iter().map(|p| p[0]).collect();
            let (lo, hi) = chord_s
                .iter()
                .fold((Real::MAX, Real::MIN), |(l, h), &v| (l.min(v), h.max(v)));
            let margin = 0.15 * (hi - lo);
            let pts: Vec<[Real; 2]> = ring
                .ids
                .iter()
                .zip(&ring.unrolled)
                .filter(|(id, p)| {
                    normals[**id as usize][0] > 0.0 && p[0] > lo + margin && p[0] < hi - margin
                })
                .map(|(_, p)| *p)
                .collect();
            let n = pts.len() as Real;
            let (ms, mx) = pts
                .iter()
                .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
            let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
                (a + (p[0] - ms).powi(2), b + (p[0] - ms) * (p[1] - mx))
            });
            2.0 * std::f64::consts::PI * ring.radius * (sxy / sxx).abs()
        })
        .unwrap_or(Real::NAN);

    // Shadow on the disc plane: a thin blade covers each shadow point twice (face, back).
    let mut shadow = 0.0;
    for t in 0..s.triangles.len() {
        if s.part[t] >= blades {
            continue;
        }
        if s.triangle(t).iter().any(|v| v[1].hypot(v[2]) < r_hub - tol) {
            continue;
        }
        shadow += 0.5 * s.area_vector(t)[0].abs();
    }
    let par = shadow / (std::f64::consts::PI * r_tip * r_tip);

    let (c0, _) = s.part_centroid(0);
    let mut sym: Real = 0.0;
    for k in 1..blades {
        let (ck, _) = s.part_centroid(k);
        // Undo the rotation of blade k about x; its sign depends on the hand, so try both.
        let a = 2.0 * std::f64::consts::PI * k as Real / blades as Real;
        let err = [a, -a]
            .iter()
            .map(|&a| {
                let (sn, cs) = a.sin_cos();
                let back = [ck[0], cs * ck[1] - sn * ck[2], sn * ck[1] + cs * ck[2]];
                norm(sub(back, c0))
            })
            .fold(Real::MAX, Real::min);
        sym = sym.max(err);
    }
    let topo = s.topology();
    PropellerChecks {
        max_radius_m: r_tip,
        ear_measured: ear,
        pitch_07_m: pitch,
        projected_area_ratio: par,
        enclosed_volume_m3: s.signed_volume(),
        area_m2: s.area(),
        open_edges: topo.open_edges,
        nonmanifold_edges: topo.nonmanifold_edges,
        misoriented_edges: topo.misoriented_edges,
        symmetry_error_m: sym,
    }
}
