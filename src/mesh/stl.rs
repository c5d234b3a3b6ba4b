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
    let mut s = TriSurface {
        vertices: mesh
            .vertices
            .iter()
            .map(|v| [v[0] as Real * unit_m, v[1] as Real * unit_m, v[2] as Real * unit_m])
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
    s.part = assign_blades(&s, blades, r_hub);
    Ok(s)
}

/// Blade id per triangle by angular sector. The sectors are centred on the blades: the
/// centre of blade 0 is found as the area-weighted circular mean of Z*theta over the
/// triangles beyond the hub, so the sector boundaries fall between blades whatever the
/// STL's angular origin.
pub fn assign_blades(s: &TriSurface, blades: u32, r_hub: Real) -> Vec<u32> {
    let z = blades as Real;
    let centroid = |t: usize| {
        let [a, b, c] = s.triangle(t);
        [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0]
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
pub fn write_stl(mut w: &mut dyn std::io::Write, s: &TriSurface, unit_m: Real) -> std::io::Result<()> {
    let to = |v: Vec3| stl_io::Vector::new([(v[0] / unit_m) as f32, (v[1] / unit_m) as f32, (v[2] / unit_m) as f32]);
    let tris: Vec<stl_io::Triangle> = (0..s.triangles.len())
        .map(|t| {
            let n = s.area_vector(t);
            let l = norm(n).max(Real::MIN_POSITIVE);
            let [a, b, c] = s.triangle(t);
            stl_io::Triangle {
                normal: stl_io::Vector::new([(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]),
                vertices: [to(a), to(b), to(c)],
            }
        })
        .collect();
    stl_io::write_stl(&mut w, tris.iter())
}
