//! STL in and out: a user's propeller surface replaces the generator; the generated
//! surface is written as binary STL.

use std::f64::consts::PI;
use std::path::Path;

use crate::math::{Real, Vec3, cross, norm, sub};
use crate::mesh::surface::TriSurface;

/// Why a user's STL was refused. How to fix: export a closed (watertight), consistently
/// oriented surface in the propeller frame (axis along x, back facing -x).
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    #[error("{file}: cannot read STL: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: the STL has no triangles")]
    Empty { file: String },
    #[error("{file}: vertex {index} is ({x}, {y}, {z}): every coordinate must be a finite number")]
    NonFinite {
        file: String,
        index: usize,
        x: f32,
        y: f32,
        z: f32,
    },
    #[error(
        "{file}: the surface is not closed: {open} open edges (first between ({a}) and ({b}) mm), {nonmanifold} edges shared by more than two triangles, {misoriented} edges whose triangles are wound the same way; contact and blade loads need a closed, consistently oriented surface"
    )]
    NotClosed {
        file: String,
        open: usize,
        nonmanifold: usize,
        misoriented: usize,
        a: String,
        b: String,
    },
    #[error(
        "{file}: `propeller.blades` = {given}, but the surface has {found} blades (separate in angle near the tips, 0.85 to 0.98 of its largest radius); give `blades: {found}`, or the STL of a {given}-bladed propeller"
    )]
    BladeCount {
        file: String,
        given: u32,
        found: u32,
    },
}

/// Read a user's STL (`unit_m` metres per file unit), check it is closed, orient it
/// outward, and tag each triangle with its blade by angular sector about the x axis.
/// Triangles whose centroid lies within `r_hub` of the axis are the hub (id = `blades`).
pub fn read_propeller_stl(
    path: &Path,
    unit_m: Real,
    blades: u32,
    r_hub: Real,
) -> Result<TriSurface, StlError> {
    let file = path.display().to_string();
    let mut f = std::fs::File::open(path).map_err(|source| StlError::Read {
        file: file.clone(),
        source,
    })?;
    let mesh = stl_io::read_stl(&mut f).map_err(|source| StlError::Read {
        file: file.clone(),
        source,
    })?;
    if mesh.faces.is_empty() {
        return Err(StlError::Empty { file });
    }
    if let Some((index, v)) = (mesh.vertices.iter().enumerate())
        .find(|(_, v)| !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()))
    {
        return Err(StlError::NonFinite {
            file,
            index,
            x: v[0],
            y: v[1],
            z: v[2],
        });
    }
    let mut s = TriSurface {
        vertices: mesh
            .vertices
            .iter()
            .map(|v| {
                [
                    v[0] as Real * unit_m,
                    v[1] as Real * unit_m,
                    v[2] as Real * unit_m,
                ]
            })
            .collect(),
        triangles: mesh
            .faces
            .iter()
            .map(|t| t.vertices.map(|v| v as u32))
            .collect(),
        part: Vec::new(),
    };
    let topo = s.topology();
    if !topo.is_closed_and_oriented() {
        let show = |v: u32| {
            let p = s.vertices[v as usize];
            format!("{:.3}, {:.3}, {:.3}", p[0] * 1e3, p[1] * 1e3, p[2] * 1e3)
        };
        let [a, b] = topo.first_open_edge.unwrap_or([0, 0]);
        return Err(StlError::NotClosed {
            file,
            open: topo.open_edges,
            nonmanifold: topo.nonmanifold_edges,
            misoriented: topo.misoriented_edges,
            a: show(a),
            b: show(b),
        });
    }
    let n = s.triangles.len();
    s.orient_outward(0..n);
    if let Some(found) = count_blades(&s).filter(|&f| f != blades) {
        return Err(StlError::BladeCount {
            file,
            given: blades,
            found,
        });
    }
    s.part = assign_blades(&s, blades, r_hub);
    Ok(s)
}

/// The blades of a surface, where they can be told apart: the azimuths about the x axis
/// of its vertices near the tips (0.85 to 0.98 of the largest radius), sorted, fall into
/// one cluster per blade, separated by gaps wider than [`BLADE_GAP`]. `None` when they
/// cannot be told apart (no gap: the tips overlap in angle; unequal gaps: they overlap in
/// part; or too few vertices there).
pub fn count_blades(s: &TriSurface) -> Option<u32> {
    let r_of = |v: &Vec3| v[1].hypot(v[2]);
    let r_max = s.vertices.iter().map(r_of).fold(0.0, Real::max);
    let mut th: Vec<Real> = s
        .vertices
        .iter()
        .filter(|v| (0.85 * r_max..=0.98 * r_max).contains(&r_of(v)))
        .map(|v| v[1].atan2(v[2]))
        .collect();
    if th.len() < 8 {
        return None;
    }
    th.sort_by(Real::total_cmp);
    let wrap = th[0] + 2.0 * PI - th[th.len() - 1];
    let big: Vec<Real> = th
        .windows(2)
        .map(|w| w[1] - w[0])
        .chain([wrap])
        .filter(|&g| g > BLADE_GAP)
        .collect();
    // The blades are copies of one another: the spaces between them are equal. Unequal
    // ones are tips that overlap in part, and then the count is not to be trusted.
    let (lo, hi) = big
        .iter()
        .fold((Real::INFINITY, 0.0), |(lo, hi): (Real, Real), &g| {
            (lo.min(g), hi.max(g))
        });
    (!big.is_empty() && hi < 1.5 * lo).then_some(big.len() as u32)
}

/// The least angle between two blades' tips (10 degrees): wider than the vertex spacing
/// along any blade section, narrower than the space between the tips of a propeller of up
/// to seven blades.
pub const BLADE_GAP: Real = 10.0 * PI / 180.0;

/// Blade id per triangle.
///
/// When the surface is made of separate shells (a hub and one shell per blade, as the
/// generator writes it), each shell is one part: a shell whose area-weighted centroid lies
/// within the hub radius is the hub, the others are numbered by the angular sector of
/// their centroid. A fused surface (blades and hub in one shell) is split per triangle by
/// angular sector, see [`assign_by_sector`]; near the root, where wide sections overlap in
/// angle, that split is only approximate, but the ice meets the blades far outboard.
pub fn assign_blades(s: &TriSurface, blades: u32, r_hub: Real) -> Vec<u32> {
    let comp = components(s);
    let ncomp = comp.iter().copied().max().map_or(0, |m| m + 1) as usize;
    let mut cen = vec![[0.0; 3]; ncomp];
    let mut area = vec![0.0; ncomp];
    for t in 0..s.triangles.len() {
        let [a, b, c] = s.triangle(t);
        let w = norm(cross(sub(b, a), sub(c, a)));
        let k = comp[t] as usize;
        for d in 0..3 {
            cen[k][d] += w * (a[d] + b[d] + c[d]) / 3.0;
        }
        area[k] += w;
    }
    let sectors = assign_by_sector(s, blades, r_hub);
    let mut part_of = vec![blades; ncomp];
    let mut seen = vec![false; blades as usize];
    for k in 0..ncomp {
        let c = [
            cen[k][0] / area[k],
            cen[k][1] / area[k],
            cen[k][2] / area[k],
        ];
        if c[1].hypot(c[2]) <= r_hub {
            continue;
        }
        // The sector most of the shell's triangles fall in.
        let mut votes = vec![0usize; blades as usize + 1];
        for t in 0..s.triangles.len() {
            if comp[t] as usize == k {
                votes[sectors[t] as usize] += 1;
            }
        }
        let best = (0..blades as usize).max_by_key(|&a| votes[a]).unwrap_or(0);
        if seen[best] {
            return sectors; // two shells in one sector: not one shell per blade
        }
        seen[best] = true;
        part_of[k] = best as u32;
    }
    if seen.iter().all(|&s| s) {
        comp.iter().map(|&k| part_of[k as usize]).collect()
    } else {
        sectors
    }
}

/// Connected components of triangles sharing vertices.
fn components(s: &TriSurface) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..s.vertices.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for t in &s.triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut label = vec![u32::MAX; s.vertices.len()];
    let mut next = 0;
    s.triangles
        .iter()
        .map(|t| {
            let r = find(&mut parent, t[0]) as usize;
            if label[r] == u32::MAX {
                label[r] = next;
                next += 1;
            }
            label[r]
        })
        .collect()
}

/// Blade id per triangle by angular sector. The sectors are centred on the blades: the
/// centre of blade 0 is found as the area-weighted circular mean of Z*theta over the
/// triangles beyond the hub, so the sector boundaries fall between blades whatever the
/// STL's angular origin.
pub fn assign_by_sector(s: &TriSurface, blades: u32, r_hub: Real) -> Vec<u32> {
    let z = blades as Real;
    let centroid = |t: usize| {
        let [a, b, c] = s.triangle(t);
        [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ]
    };
    let (mut sx, mut sy) = (0.0, 0.0);
    for t in 0..s.triangles.len() {
        let c = centroid(t);
        if c[1].hypot(c[2]) <= r_hub {
            continue;
        }
        let [a, b, cc] = s.triangle(t);
        let area = norm(cross(sub(b, a), sub(cc, a)));
        let th = c[1].atan2(c[2]);
        sx += area * (z * th).cos();
        sy += area * (z * th).sin();
    }
    let centre = sy.atan2(sx) / z;
    let sector = 2.0 * PI / z;
    (0..s.triangles.len())
        .map(|t| {
            let c = centroid(t);
            if c[1].hypot(c[2]) <= r_hub {
                return blades;
            }
            let th = c[1].atan2(c[2]) - centre + 0.5 * sector;
            (th.rem_euclid(2.0 * PI) / sector).floor().min(z - 1.0) as u32
        })
        .collect()
}

/// Binary STL of a surface, coordinates in `unit_m` metres per unit.
pub fn write_stl(
    mut w: &mut dyn std::io::Write,
    s: &TriSurface,
    unit_m: Real,
) -> std::io::Result<()> {
    let to = |v: Vec3| {
        stl_io::Vector::new([
            (v[0] / unit_m) as f32,
            (v[1] / unit_m) as f32,
            (v[2] / unit_m) as f32,
        ])
    };
    let tris: Vec<stl_io::Triangle> = (0..s.triangles.len())
        .map(|t| {
            let n = s.area_vector(t);
            let l = norm(n).max(Real::MIN_POSITIVE);
            let [a, b, c] = s.triangle(t);
            stl_io::Triangle {
                normal: stl_io::Vector::new([
                    (n[0] / l) as f32,
                    (n[1] / l) as f32,
                    (n[2] / l) as f32,
                ]),
                vertices: [to(a), to(b), to(c)],
            }
        })
        .collect();
    stl_io::write_stl(&mut w, tris.iter())
}
