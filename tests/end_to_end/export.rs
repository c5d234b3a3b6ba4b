//! `icemill export --format lsdyna`: the deck read back as LS-DYNA would read it (fixed
//! fields), against the mesh that `icemill mesh` writes for the same scene.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use crate::common::{icemill, text};

/// A keyword deck: each keyword (with its position) and its data lines, comments out.
fn keywords(deck: &str) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    for line in deck.lines() {
        if line.starts_with('$') {
            continue;
        }
        if let Some(k) = line.strip_prefix('*') {
            out.push((k.to_string(), Vec::new()));
        } else if let Some(last) = out.last_mut() {
            last.1.push(line.to_string());
        }
    }
    out
}

/// Fixed fields of `width` characters.
fn fields(line: &str, width: usize, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            line.get(i * width..((i + 1) * width).min(line.len()))
                .unwrap_or("")
                .trim()
                .to_string()
        })
        .collect()
}

fn blocks<'a>(k: &'a [(String, Vec<String>)], name: &str) -> Vec<&'a Vec<String>> {
    k.iter()
        .filter(|(n, _)| n == name)
        .map(|(_, l)| l)
        .collect()
}

fn export(dir: &Path, set: &[&str]) -> (String, serde_json::Value) {
    let mut args = vec!["export", "assets/scenes/baseline.yaml"];
    for s in set {
        args.extend(["--set", s]);
    }
    let deck_dir = dir.join("k");
    args.extend(["-o", deck_dir.to_str().unwrap()]);
    let o = icemill(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut margs = vec!["mesh", "assets/scenes/baseline.yaml", "-q"];
    for s in set {
        margs.extend(["--set", s]);
    }
    let mesh_dir = dir.join("m");
    margs.extend(["-o", mesh_dir.to_str().unwrap()]);
    let o = icemill(&margs);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let deck = std::fs::read_to_string(deck_dir.join("icemill.k")).unwrap();
    let mesh = serde_json::from_slice(&std::fs::read(mesh_dir.join("mesh.json")).unwrap()).unwrap();
    (deck, mesh)
}

/// The baseline at a coarse size: counts as in mesh.json, every hex of positive volume in
/// its node order, every cohesive element's 1-2-3 turning from its 1-4 face to its 5-8
/// face and joining coincident nodes, every card's ids defined.
#[test]
fn the_lsdyna_deck_holds_the_mesh_the_materials_and_the_motion_of_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let (deck, mesh) = export(dir.path(), &["mesh.size=14"]);
    let k = keywords(&deck);
    assert_eq!(k.first().map(|x| x.0.as_str()), Some("KEYWORD"));
    assert_eq!(k.last().map(|x| x.0.as_str()), Some("END"));
    let n = |v: &serde_json::Value| v.as_u64().unwrap() as usize;
    let hexes = n(&mesh["ice"]["hexes"]);
    let cohesive = n(&mesh["ice"]["cohesive_elements"]);
    let ice_nodes = n(&mesh["ice"]["nodes"]);
    let vertices = n(&mesh["propeller"]["vertices"]);
    let triangles = n(&mesh["propeller"]["triangles"]);
    let blades = n(&mesh["propeller"]["blades"]);

    // Nodes: I8, 3 E16, I8, I8.
    let node_lines = blocks(&k, "NODE");
    assert_eq!(node_lines.len(), 1);
    let mut x: BTreeMap<usize, [f64; 3]> = BTreeMap::new();
    for l in node_lines[0] {
        let id: usize = l[..8].trim().parse().unwrap();
        let p = [0, 1, 2].map(|i| l[8 + 16 * i..24 + 16 * i].trim().parse::<f64>().unwrap());
        assert!(x.insert(id, p).is_none(), "node {id} twice");
    }
    assert_eq!(x.len(), ice_nodes + vertices);
    assert_eq!(*x.keys().next().unwrap(), 1);
    assert_eq!(*x.keys().last().unwrap(), ice_nodes + vertices);

    // Solids: I8 eid, I8 pid, 8 I8 nodes.
    let solids = blocks(&k, "ELEMENT_SOLID");
    assert_eq!(solids.len(), 1);
    let mut by_part: BTreeMap<u32, usize> = BTreeMap::new();
    for l in solids[0] {
        let f: Vec<usize> = fields(l, 8, 10)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        *by_part.entry(f[1] as u32).or_default() += 1;
        let p: Vec<[f64; 3]> = f[2..].iter().map(|id| x[id]).collect();
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        if f[1] == 1 {
            // A hex: bottom face 1-2-3-4 turning towards the top face 5-8.
            let turn = cross(sub(p[1], p[0]), sub(p[3], p[0]));
            assert!(dot(turn, sub(p[4], p[0])) > 0.0, "hex {} inverted", f[0]);
        } else {
            // A cohesive element: zero thickness, nodes 1-4 on nodes 5-8.
            assert!((11..=13).contains(&f[1]), "part {}", f[1]);
            for i in 0..4 {
                assert_eq!(p[i], p[i + 4], "element {} pair {i} apart", f[0]);
                assert_ne!(f[2 + i], f[6 + i]);
            }
            // Its normal (1-2-3 turning) is along the axis of its part, and points from
            // the hex that holds nodes 1-4 to the one that holds 5-8: the node ids of a
            // hex's copies are in 8 consecutive ids, hexes numbered along x fastest.
            let turn = cross(sub(p[1], p[0]), sub(p[3], p[0]));
            let axis = f[1] - 11;
            assert!(turn[axis] > 0.0, "element {} normal {turn:?}", f[0]);
            assert!(
                (f[6] - 1) / 8 > (f[2] - 1) / 8,
                "element {} from a higher hex",
                f[0]
            );
        }
    }
    assert_eq!(by_part[&1], hexes);
    assert_eq!(
        by_part
            .iter()
            .filter(|(p, _)| **p != 1)
            .map(|(_, c)| c)
            .sum::<usize>(),
        cohesive
    );

    // Shells: the propeller's triangles, one part per blade and the hub.
    let shells = blocks(&k, "ELEMENT_SHELL");
    assert_eq!(shells[0].len(), triangles);
    let mut shell_parts: BTreeMap<u32, usize> = BTreeMap::new();
    for l in shells[0] {
        let f: Vec<usize> = fields(l, 8, 6).iter().map(|s| s.parse().unwrap()).collect();
        assert!(
            f[2..]
                .iter()
                .all(|id| *id > ice_nodes && x.contains_key(id))
        );
        *shell_parts.entry(f[1] as u32).or_default() += 1;
    }
    assert_eq!(shell_parts.len(), blades + 1);

    // Every part an element names is defined, with a section and a material defined.
    let mut parts = BTreeMap::new();
    for p in blocks(&k, "PART") {
        let f = fields(&p[1], 10, 3);
        parts.insert(f[0].parse::<u32>().unwrap(), (f[1].clone(), f[2].clone()));
    }
    for pid in by_part.keys().chain(shell_parts.keys()) {
        assert!(parts.contains_key(pid), "part {pid} undefined");
    }
    assert_eq!(blocks(&k, "SECTION_SOLID").len(), 2);
    assert_eq!(blocks(&k, "MAT_COHESIVE_MIXED_MODE").len(), 3);

    // SPEC's materials: the crushing law's curve and erosion strain, the cohesive law.
    let mat24 = blocks(&k, "MAT_PIECEWISE_LINEAR_PLASTICITY");
    let c1: Vec<f64> = fields(&mat24[0][0], 10, 7)
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(c1, vec![1.0, 910.0, 5e9, 0.3, 2e5, 0.0, 0.5]);
    let es: Vec<f64> = fields(&mat24[0][3], 10, 3)
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(es, vec![2e5, 1e4, 1e4]);
    let h: Vec<f64> = common::element_size_m(&mesh);
    for (axis, m) in blocks(&k, "MAT_COHESIVE_MIXED_MODE").iter().enumerate() {
        let f: Vec<f64> = fields(&m[0], 10, 8)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        // EN = 20 E / h to the fields' precision; GIC, GIIC.
        let en = 20.0 * 5e9 / h[axis];
        assert!((f[4] / en - 1.0).abs() < 1e-5, "EN {} against {en}", f[4]);
        assert_eq!(&f[6..8], &[30.0, 30.0]);
        // A mass per unit area (ROFLG 1) of 1e-3 rho h: zero-volume elements get one.
        assert_eq!(f[2], 1.0);
        assert!(
            (f[1] / (1e-3 * 910.0 * h[axis]) - 1.0).abs() < 1e-4,
            "RO {}",
            f[1]
        );
        let g: Vec<f64> = fields(&m[1], 10, 3)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(g, vec![1.0, 5e5, 1e5]);
    }

    // The motion: -0.5 m/s along x and -2 pi 5 rad/s about x (right hand).
    // One keyword per motion, one card each (a reader takes one card per keyword).
    let motion = blocks(&k, "BOUNDARY_PRESCRIBED_MOTION_RIGID");
    assert_eq!(motion.len(), 2);
    assert!(motion.iter().all(|m| m.len() == 1), "{motion:?}");
    let card = |m: &Vec<String>| -> Vec<f64> {
        fields(&m[0], 10, 5)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect()
    };
    assert_eq!(card(motion[0]), vec![21.0, 1.0, 0.0, 1.0, -0.5]);
    let rot = card(motion[1]);
    assert_eq!(&rot[..4], &[21.0, 5.0, 0.0, 1.0]);
    assert!((rot[4] / (-10.0 * std::f64::consts::PI) - 1.0).abs() < 1e-5);

    // The fixed nodes: those of mesh.json, all ice nodes on the two ends y = +-L/2.
    let fixed: Vec<usize> = blocks(&k, "SET_NODE_LIST")[0][1..]
        .iter()
        .flat_map(|l| l.split_whitespace().map(|s| s.parse::<usize>().unwrap()))
        .collect();
    assert_eq!(fixed.len(), n(&mesh["ice"]["fixed_nodes"]));
    assert!(fixed.iter().all(|id| (x[id][1].abs() - 0.15).abs() < 1e-9));

    // One contact per propeller part and the ice on itself, all five effects named.
    assert_eq!(
        blocks(&k, "CONTACT_ERODING_NODES_TO_SURFACE_ID").len(),
        blades + 1
    );
    assert_eq!(blocks(&k, "CONTACT_ERODING_SINGLE_SURFACE_ID").len(), 1);
    let t: f64 = fields(&blocks(&k, "CONTROL_TERMINATION")[0][0], 10, 1)[0]
        .parse()
        .unwrap();
    assert_eq!(t, 0.2);
    // With erosion: a hex whose step falls below a tenth of the first is eroded, as in
    // icemill (ERODE 1 acts only with DTMIN).
    assert_eq!(step_controls(&k), (0.1, 1, 0.0));
}

/// CONTROL_TERMINATION's DTMIN, CONTROL_TIMESTEP's ERODE and DT2MS.
fn step_controls(k: &[(String, Vec<String>)]) -> (f64, i64, f64) {
    let term = fields(&blocks(k, "CONTROL_TERMINATION")[0][0], 10, 3);
    let step = fields(&blocks(k, "CONTROL_TIMESTEP")[0][0], 10, 7);
    (
        term[2].parse().unwrap(),
        step[6].parse().unwrap(),
        step[4].parse().unwrap(),
    )
}

/// Mass scaling: icemill's target is the step taken, LS-DYNA's floor TSSFAC |DT2MS|, so
/// DT2MS = -target / TSSFAC; the ratio's target is its multiple of the intact step.
#[test]
fn the_deck_scales_mass_to_the_step_icemill_takes() {
    let dir = tempfile::tempdir().unwrap();
    let (deck, _) = export(
        dir.path(),
        &[
            "mesh.size=14",
            "time.mass_scaling_dt_s=2e-7",
            "time.dt_safety=0.8",
        ],
    );
    let (_, _, dt2ms) = step_controls(&keywords(&deck));
    assert!((dt2ms / (-2e-7 / 0.8) - 1.0).abs() < 1e-4, "DT2MS {dt2ms}");
    let dir = tempfile::tempdir().unwrap();
    let (deck, _) = export(dir.path(), &["mesh.size=14", "time.mass_scaling_ratio=1.5"]);
    let (_, _, ratio) = step_controls(&keywords(&deck));
    let dir = tempfile::tempdir().unwrap();
    let (deck, _) = export(dir.path(), &["mesh.size=14", "time.mass_scaling_ratio=3"]);
    let (_, _, triple) = step_controls(&keywords(&deck));
    assert!(
        ratio < 0.0 && (triple / ratio - 2.0).abs() < 2e-3,
        "{ratio} {triple}"
    );
    // The intact step of a 14 mm ice hex, 0.9 of its 2/omega: c = sqrt(E (1-nu) /
    // (rho (1+nu)(1-2nu))), 2/omega = h / c for a cube (one point, bulk alone).
    let c = (5e9 * 0.7 / (910.0 * 1.3 * 0.4_f64)).sqrt();
    let intact = 0.9 * 0.014 / c;
    assert!(
        (ratio / (-1.5 * intact / 0.9) - 1.0).abs() < 0.25,
        "DT2MS {ratio} against {}",
        -1.5 * intact / 0.9
    );
}

/// What the scene does not name is not in the deck: no cohesive parts without fracture
/// (the hexes share nodes), no plasticity without crushing, no contact without it.
#[test]
fn the_deck_leaves_out_what_the_scene_does_not_name() {
    let dir = tempfile::tempdir().unwrap();
    let (deck, mesh) = export(dir.path(), &["mesh.size=14", "effects=[propeller_contact]"]);
    let k = keywords(&deck);
    let hexes = mesh["ice"]["hexes"].as_u64().unwrap() as usize;
    assert_eq!(blocks(&k, "ELEMENT_SOLID")[0].len(), hexes);
    assert!(blocks(&k, "MAT_COHESIVE_MIXED_MODE").is_empty());
    assert!(blocks(&k, "MAT_PIECEWISE_LINEAR_PLASTICITY").is_empty());
    assert_eq!(blocks(&k, "MAT_ELASTIC").len(), 1);
    assert!(blocks(&k, "CONTACT_ERODING_SINGLE_SURFACE_ID").is_empty());
    // No erosion: no ERODE; the run stops at a thousandth of the first step, as icemill.
    assert_eq!(step_controls(&k), (1e-3, 0, 0.0));
    // Shared nodes: fewer ice nodes than 8 per hex.
    let dims: Vec<usize> = mesh["ice"]["elements_per_axis"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let vertices = mesh["propeller"]["vertices"].as_u64().unwrap() as usize;
    assert_eq!(
        blocks(&k, "NODE")[0].len(),
        (dims[0] + 1) * (dims[1] + 1) * (dims[2] + 1) + vertices
    );
    // No friction: the contacts' FS and FD are zero.
    for c in blocks(&k, "CONTACT_ERODING_NODES_TO_SURFACE_ID") {
        let f: Vec<f64> = fields(&c[2], 10, 2)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(f, vec![0.0, 0.0]);
    }
}
