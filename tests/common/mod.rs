//! Helpers shared by the solver's verification tests.
#![allow(dead_code)]

use icemill::mesh::ice::{Block, IceMesh, mesh_block};
use icemill::scene::{Effects, Materials};
use icemill::solve::model::Element;
use icemill::solve::{Model, SolverOptions};

/// SPEC's materials (the scene defaults).
pub fn materials() -> Materials {
    Materials::spec_defaults()
}

/// Time for a velocity step to travel from the node at `xa` to the node at `xb` along a
/// bar (first arrival of half the particle velocity `v_half`), as a wave speed.
pub fn front_speed(m: &mut Model, xa: f64, xb: f64, v_half: f64) -> f64 {
    let probe = |m: &Model, x: f64| -> usize {
        (0..m.node_count())
            .find(|&k| {
                (m.x0()[k][0] - x).abs() < 1e-12 && m.x0()[k][1] == 0.0 && m.x0()[k][2] == 0.0
            })
            .expect("a node at the probe")
    };
    let (pa, pb) = (probe(m, xa), probe(m, xb));
    let (mut ta, mut tb) = (None, None);
    while tb.is_none() && m.time() < 1.0 {
        m.step().unwrap();
        if ta.is_none() && m.v()[pa][0] >= v_half {
            ta = Some(m.time());
        }
        if tb.is_none() && m.v()[pb][0] >= v_half {
            tb = Some(m.time());
        }
    }
    (xb - xa) / (tb.expect("the front reached xb") - ta.expect("the front reached xa"))
}

/// The confined bar's wave speed: the end x = 0 of `m` (a bar of `n` hexes of size `h`
/// along x) driven at 0.1 m/s, every other node held laterally; the front's speed from a
/// quarter to three quarters of the length.
pub fn confined_bar_speed(m: &mut Model, n: usize, h: f64) -> f64 {
    let left = nodes_at(m, 0, 0.0);
    for k in 0..m.node_count() as u32 {
        if left.contains(&k) {
            m.prescribe_velocity(&[k], [0.1, 0.0, 0.0], [true; 3]);
        } else {
            m.prescribe_velocity(&[k], [0.0; 3], [false, true, true]);
        }
    }
    let x_at = |frac: f64| (frac * n as f64).round() * h;
    front_speed(m, x_at(0.25), x_at(0.75), 0.05)
}

pub fn effects(names: &[&str]) -> Effects {
    let mut e = Effects::default();
    for n in names {
        *e.flag_mut(n).expect("effect name") = true;
    }
    e
}

/// A block `n` elements of size `h` from the origin.
pub fn block(n: [usize; 3], h: f64, fracture: bool) -> IceMesh {
    mesh_block(
        Block {
            min: [0.0; 3],
            max: [n[0] as f64 * h, n[1] as f64 * h, n[2] as f64 * h],
        },
        h,
        fracture,
    )
}

/// A model with the one-point hex: the solver-machinery tests were written for it (the
/// fully integrated hex is chosen where a test says so, and scenes default to it).
pub fn model(mesh: &IceMesh, names: &[&str]) -> Model {
    model_with(mesh, names, Element::Reduced)
}

/// [`model`] with the given bulk element.
pub fn model_with(mesh: &IceMesh, names: &[&str], element: Element) -> Model {
    let opts = SolverOptions {
        element,
        ..SolverOptions::default()
    };
    Model::new(mesh, &materials(), effects(names), opts)
}

/// [`model`] with intrinsic fracture: a cohesive element in every internal face from the
/// start (the tests of that form and of the machinery around its elements).
pub fn intrinsic(mesh: &IceMesh, names: &[&str]) -> Model {
    let opts = SolverOptions {
        element: Element::Reduced,
        cohesive: icemill::solve::model::CohesiveForm::Intrinsic,
        ..SolverOptions::default()
    };
    Model::new(mesh, &materials(), effects(names), opts)
}

/// Both bulk elements, the default first.
pub const ELEMENTS: [Element; 2] = [Element::Full, Element::Reduced];

/// Nodes whose coordinate `axis` equals `value` (to 1e-12).
pub fn nodes_at(m: &Model, axis: usize, value: f64) -> Vec<u32> {
    (0..m.node_count() as u32)
        .filter(|&n| (m.x0()[n as usize][axis] - value).abs() < 1e-12)
        .collect()
}

/// `icemill solve` of the baseline scene into `dir`, quiet, with `--set` for each of
/// `sets`, then the arguments `extra`.
pub fn solve_baseline(
    dir: &std::path::Path,
    sets: &[&str],
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "solve",
        "assets/scenes/baseline.yaml",
        "-o",
        dir.to_str().unwrap(),
        "--quiet",
    ];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    args.extend_from_slice(extra);
    icemill(&args)
}

/// Run the real `icemill` binary from the crate root.
pub fn icemill(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run icemill")
}

/// Start the real `icemill` binary from the crate root, its output captured.
pub fn spawn_icemill(args: &[&str]) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start icemill")
}

/// Wait until `csv` has `rows` data rows (the run is under way and has its signal
/// handlers), or panic with the child's output if it ends first.
pub fn wait_for_rows(child: &mut std::process::Child, csv: &std::path::Path, rows: usize) {
    loop {
        let n = std::fs::read_to_string(csv).map_or(0, |t| t.lines().count().saturating_sub(1));
        if n >= rows {
            return;
        }
        if let Some(st) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            panic!("{st} before {} had {rows} rows: {err}", csv.display());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Send `signal` to a child process.
pub fn signal(child: &std::process::Child, signal: i32) {
    // SAFETY: kill(2) on our own child's pid, which it keeps until waited on.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Read a `.vtu` written by icemill (inline data) with vtkio.
pub fn read_grid(path: &std::path::Path) -> vtkio::model::UnstructuredGridPiece {
    use vtkio::model::{DataSet, Piece, Vtk};
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    match vtk.data {
        DataSet::UnstructuredGrid { mut pieces, .. } => match pieces.remove(0) {
            Piece::Inline(p) => *p,
            _ => panic!("not inline"),
        },
        _ => panic!("not an unstructured grid"),
    }
}

fn array<'a>(attrs: &'a [vtkio::model::Attribute], name: &str) -> &'a vtkio::model::IOBuffer {
    for a in attrs {
        if let vtkio::model::Attribute::DataArray(d) = a
            && d.name == name
        {
            return &d.data;
        }
    }
    panic!("no array {name}");
}

/// An i32 cell array of a grid.
pub fn cell_i32(piece: &vtkio::model::UnstructuredGridPiece, name: &str) -> Vec<i32> {
    match array(&piece.data.cell, name) {
        vtkio::model::IOBuffer::I32(v) => v.clone(),
        _ => panic!("cell array {name} is not i32"),
    }
}

/// An f64 cell or point array of a grid.
pub fn cell_f64(piece: &vtkio::model::UnstructuredGridPiece, name: &str) -> Vec<f64> {
    match array(&piece.data.cell, name) {
        vtkio::model::IOBuffer::F64(v) => v.clone(),
        _ => panic!("cell array {name} is not f64"),
    }
}

pub fn point_f64(piece: &vtkio::model::UnstructuredGridPiece, name: &str) -> Vec<f64> {
    match array(&piece.data.point, name) {
        vtkio::model::IOBuffer::F64(v) => v.clone(),
        _ => panic!("point array {name} is not f64"),
    }
}

/// The baseline on a d/40 mesh and a 120 mm block for 2.8 ms, every effect: the first
/// blade enters the ice at about 2.3 ms and mills it by the end.
pub fn early_milling() -> icemill::scene::Scene {
    let sets: Vec<String> = [
        "mesh.size=d/40",
        "ice.length_y_mm=120",
        "time.end_s=0.0028",
        "post.window_s=[0, 0.0028]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    icemill::scene::Scene::load(&root.join("assets/scenes/baseline.yaml"), &sets).unwrap()
}

/// `icemill mesh`'s step estimate for hexes of edge `h` with fracture in `form` (SPEC's
/// materials, the default bulk viscosity, safety 0.9, no milling).
pub fn cube_estimate(
    h: f64,
    form: icemill::scene::CohesiveForm,
) -> icemill::solve::estimate::Estimate {
    let mats = materials();
    icemill::solve::estimate::estimate(
        [h; 3],
        &mats.ice,
        Some((&mats.cohesive, form)),
        icemill::solve::model::BV_Q2,
        0.9,
        1.0,
        (0, 0, 0),
        None,
    )
}

/// `mesh.json` → `ice.element_size_m`: the hex's edges along x, y and z (m).
pub fn element_size_m(mesh: &serde_json::Value) -> Vec<f64> {
    mesh["ice"]["element_size_m"]
        .as_array()
        .expect("mesh.json has ice.element_size_m")
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// A closed, outward box [min, max] as a triangle surface: a hex's corners and faces.
pub fn box_surface(min: [f64; 3], max: [f64; 3]) -> icemill::mesh::surface::TriSurface {
    use icemill::mesh::ice::{HEX_CORNERS, HEX_FACES};
    let vertices: Vec<[f64; 3]> = HEX_CORNERS
        .iter()
        .map(|o| std::array::from_fn(|a| if o[a] == 0 { min[a] } else { max[a] }))
        .collect();
    let quads = HEX_FACES.map(|f| f.map(|c| c as u32));
    let mut triangles = Vec::new();
    for q in quads {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    }
    let mut s = icemill::mesh::surface::TriSurface {
        vertices,
        part: vec![0; triangles.len()],
        triangles,
    };
    let n = s.triangles.len();
    s.orient_outward(0..n);
    assert!(s.topology().is_closed_and_oriented());
    s
}
