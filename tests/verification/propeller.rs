//! The generated propeller, measured from its triangles (propeller.md's checks).

use std::path::Path;

use icemill::mesh::surface::{measure_propeller, rings};
use icemill::mesh::{self, stl};
use icemill::scene::Scene;

const BASELINE: &str = include_str!("../../assets/scenes/baseline.yaml");

fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_str(BASELINE, Path::new("assets/scenes/baseline.yaml"), &sets).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn validation_propeller_passes_the_geometric_checks() {
    let s = scene(&[]);
    let p = mesh::build_propeller(&s).unwrap();
    let c = &p.checks;
    let g = p.generator.as_ref().unwrap();
    // Maximum radius = D/2.
    assert!(
        rel(c.max_radius_m, 0.15) < 1e-9,
        "max radius {}",
        c.max_radius_m
    );
    // EAR from the generated chords.
    assert!(rel(c.ear_measured, 0.669) < 0.01, "EAR {}", c.ear_measured);
    // Pitch at 0.7R measured on the face against the distribution's P(0.7R).
    assert!(
        rel(c.pitch_07_m, g.pitch_07_m) < 0.01,
        "P07 {} vs {}",
        c.pitch_07_m,
        g.pitch_07_m
    );
    // The chord-weighted mean pitch is P/D: P(0.7R) (pitch factor 1 there) is near 0.76 D.
    assert!(rel(g.pitch_07_m, 0.76 * 0.3) < 0.05, "P07 {}", g.pitch_07_m);
    // Closed, outward, positive volume.
    assert_eq!(
        (c.open_edges, c.nonmanifold_edges, c.misoriented_edges),
        (0, 0, 0)
    );
    assert!(c.enclosed_volume_m3 > 0.0);
    // Projected area: within a few percent of the sections and of Taylor's estimate.
    assert!(
        rel(c.projected_area_ratio, g.projected_area_ratio_sections) < 0.03,
        "PAR {} vs sections {}",
        c.projected_area_ratio,
        g.projected_area_ratio_sections
    );
    assert!(
        rel(c.projected_area_ratio, g.projected_area_ratio_taylor) < 0.06,
        "PAR {} vs Taylor {}",
        c.projected_area_ratio,
        g.projected_area_ratio_taylor
    );
    // Z-fold symmetry.
    assert!(c.symmetry_error_m < 1e-9, "symmetry {}", c.symmetry_error_m);
    // Part ids: Z blades and a hub.
    assert_eq!(p.surface.part_count(), 5);
}

#[test]
fn every_blade_is_a_rotated_copy_vertex_by_vertex() {
    let s = scene(&[]);
    let p = mesh::build_propeller(&s).unwrap();
    let surf = &p.surface;
    // Rings of blade k, rotated by -2 pi k / Z about x, coincide with blade 0's, point set
    // against point set (nearest neighbour).
    let r0 = rings(surf, 0, 1e-9);
    for k in 1..4u32 {
        let rk = rings(surf, k, 1e-9);
        assert_eq!(r0.len(), rk.len());
        let a = 2.0 * std::f64::consts::PI * k as f64 / 4.0;
        for (ra, rb) in r0.iter().zip(&rk) {
            assert!((ra.radius - rb.radius).abs() < 1e-12);
            for &v in &rb.ids {
                let x = surf.vertices[v as usize];
                let best = [a, -a]
                    .iter()
                    .map(|&a| {
                        let (sn, cs) = f64::sin_cos(a);
                        let y = [x[0], cs * x[1] - sn * x[2], sn * x[1] + cs * x[2]];
                        ra.ids
                            .iter()
                            .map(|&u| {
                                let z = surf.vertices[u as usize];
                                ((z[0] - y[0]).powi(2)
                                    + (z[1] - y[1]).powi(2)
                                    + (z[2] - y[2]).powi(2))
                                .sqrt()
                            })
                            .fold(f64::MAX, f64::min)
                    })
                    .fold(f64::MAX, f64::min);
                assert!(best < 1e-12, "blade {k} vertex {v} off by {best}");
            }
        }
    }
}

#[test]
fn blade_back_faces_the_ice_and_right_hand_turns_clockwise_seen_from_behind() {
    let s = scene(&[]);
    let p = mesh::build_propeller(&s).unwrap();
    let surf = &p.surface;
    // The back (normals toward -x) is the side that meets the ice at -x.
    let normals = mesh::surface::vertex_normals(surf);
    let ring = rings(surf, 0, 1e-9)
        .into_iter()
        .min_by(|a, b| {
            (a.radius - 0.105)
                .abs()
                .total_cmp(&(b.radius - 0.105).abs())
        })
        .unwrap();
    // Mean x of the back points (normals toward -x) is below that of the face points.
    let (mut xb, mut nb, mut xf, mut nf) = (0.0, 0, 0.0, 0);
    for &v in &ring.ids {
        if normals[v as usize][0] < 0.0 {
            xb += surf.vertices[v as usize][0];
            nb += 1;
        } else {
            xf += surf.vertices[v as usize][0];
            nf += 1;
        }
    }
    assert!(xb / (nb as f64) < xf / (nf as f64));
    // A right-handed propeller turns with omega = -2 pi n e_x (clockwise seen from
    // behind), v = omega x r = (0, w z, -w y). The leading edge, the face point furthest
    // forward (-x) on the helix, must lie ahead of the trailing edge along v.
    let face: Vec<[f64; 3]> = ring
        .ids
        .iter()
        .filter(|&&v| normals[v as usize][0] > 0.0)
        .map(|&v| surf.vertices[v as usize])
        .collect();
    let fwd = face
        .iter()
        .copied()
        .min_by(|a, b| a[0].total_cmp(&b[0]))
        .unwrap();
    let aft = face
        .iter()
        .copied()
        .max_by(|a, b| a[0].total_cmp(&b[0]))
        .unwrap();
    let w = 1.0;
    let vel = |p: [f64; 3]| [0.0, w * p[2], -w * p[1]];
    let d = [fwd[0] - aft[0], fwd[1] - aft[1], fwd[2] - aft[2]];
    let v = vel(aft);
    assert!(
        d[1] * v[1] + d[2] * v[2] > 0.0,
        "leading edge does not lead"
    );
}

#[test]
fn hub_ratio_thickness_and_left_hand_are_parameters() {
    let s = scene(&[
        "propeller.hub_ratio=0.2",
        "propeller.hand=left",
        "propeller.generator.ear=0.55",
        "propeller.generator.pitch_ratio=1.0",
    ]);
    let p = mesh::build_propeller(&s).unwrap();
    let c = &p.checks;
    assert!(rel(c.ear_measured, 0.55) < 0.01, "EAR {}", c.ear_measured);
    assert_eq!((c.open_edges, c.misoriented_edges), (0, 0));
    assert!(c.enclosed_volume_m3 > 0.0);
    assert!(rel(c.pitch_07_m, p.generator.as_ref().unwrap().pitch_07_m) < 0.01);
    // Left hand mirrors y: blade 0's centroid lies at -y of the right-handed one's.
    let r = mesh::build_propeller(&scene(&[
        "propeller.hub_ratio=0.2",
        "propeller.generator.ear=0.55",
        "propeller.generator.pitch_ratio=1.0",
    ]))
    .unwrap();
    let (cl, _) = p.surface.part_centroid(0);
    let (cr, _) = r.surface.part_centroid(0);
    assert!((cl[1] + cr[1]).abs() < 1e-12 && (cl[0] - cr[0]).abs() < 1e-12);
    // Thicker blades enclose more volume (blade 0's shell alone).
    let blade_volume = |sets: &[&str]| {
        let p = mesh::build_propeller(&scene(sets)).unwrap().surface;
        p.signed_volume_of(|t| p.part[t] == 0)
    };
    let (v15, v20) = (
        blade_volume(&[]),
        blade_volume(&["propeller.generator.thickness_scale=2.0"]),
    );
    assert!(v20 > 1.25 * v15 && v20 < 1.4 * v15, "{v15} {v20}");
}

#[test]
fn user_stl_round_trips_with_blade_ids_by_sector() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(&[]);
    let p = mesh::build_propeller(&s).unwrap();
    let path = dir.path().join("prop.stl");
    let mut f = std::fs::File::create(&path).unwrap();
    stl::write_stl(&mut f, &p.surface, 1e-3).unwrap();
    drop(f);
    let back = stl::read_propeller_stl(&path, 1e-3, 4, p.hub_radius).unwrap();
    assert_eq!(back.triangles.len(), p.surface.triangles.len());
    assert!(back.topology().is_closed_and_oriented());
    // Each blade gets one sector: the same area per blade id, equal to the generated blades'
    // area beyond the hub.
    let checks = measure_propeller(&back, 4, p.hub_radius);
    assert!(
        rel(checks.ear_measured, 0.669) < 0.02,
        "EAR from STL {}",
        checks.ear_measured
    );
    let areas: Vec<f64> = (0..4).map(|k| back.part_centroid(k).1).collect();
    for a in &areas {
        assert!(rel(*a, areas[0]) < 1e-3, "{areas:?}");
    }
    // The scene path: propeller.stl replaces the generator.
    let text = std::fs::read_to_string("assets/scenes/baseline.yaml").unwrap();
    let start = text.find("  generator:\n").unwrap();
    let end = text.find("\nice:").unwrap();
    let text = format!(
        "{}  stl: {{path: prop.stl, unit: mm}}\n{}",
        &text[..start],
        &text[end..]
    );
    let scene_path = dir.path().join("user.yaml");
    std::fs::write(&scene_path, &text).unwrap();
    let s = Scene::load(&scene_path, &[]).unwrap();
    let set = mesh::build(&s).unwrap();
    assert_eq!(set.propeller.source, path.display().to_string());
}

/// `p` written as an STL in mm at `path` and read back as a 4-bladed propeller: the error.
fn refusal(path: &std::path::Path, p: &icemill::mesh::surface::TriSurface) -> String {
    let mut f = std::fs::File::create(path).unwrap();
    stl::write_stl(&mut f, p, 1e-3).unwrap();
    drop(f);
    stl::read_propeller_stl(path, 1e-3, 4, 0.045)
        .unwrap_err()
        .to_string()
}

#[test]
fn open_stl_is_refused_with_its_open_edges() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(&[]);
    let mut p = mesh::build_propeller(&s).unwrap().surface;
    p.triangles.truncate(p.triangles.len() - 5);
    p.part.truncate(p.triangles.len());
    let e = refusal(&dir.path().join("open.stl"), &p);
    assert!(
        e.contains("open.stl") && e.contains("not closed") && e.contains("open edges"),
        "{e}"
    );
}

/// The blades are counted on the surface: the generated 3-, 4- and 5-bladed propellers
/// show their own count, and read as another count they are refused, naming the file,
/// `propeller.blades` and both numbers (a 3-blade STL used to pass as 4 blades).
#[test]
fn an_stl_with_another_blade_count_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for z in [3u32, 4, 5] {
        let s = scene(&[&format!("propeller.blades={z}")]);
        let p = mesh::build_propeller(&s).unwrap();
        assert_eq!(stl::count_blades(&p.surface), Some(z));
        let path = dir.path().join(format!("z{z}.stl"));
        let mut f = std::fs::File::create(&path).unwrap();
        stl::write_stl(&mut f, &p.surface, 1e-3).unwrap();
        drop(f);
        assert!(stl::read_propeller_stl(&path, 1e-3, z, p.hub_radius).is_ok());
        if z != 4 {
            let e = refusal(&path, &p.surface);
            assert!(
                e.contains(&format!("z{z}.stl"))
                    && e.contains("`propeller.blades` = 4")
                    && e.contains(&format!("the surface has {z} blades")),
                "{e}"
            );
        }
    }
    // Wide, skewed blades whose tips may overlap in angle: the count is theirs or none
    // (accepted unchecked), never another number.
    for z in 2..=12u32 {
        for (ear, skew) in [(0.669, 0.0), (1.2, 0.0), (1.2, 40.0), (1.5, 30.0)] {
            let s = scene(&[
                &format!("propeller.blades={z}"),
                &format!("propeller.generator.ear={ear}"),
                &format!("propeller.generator.skew_deg={skew}"),
            ]);
            let p = mesh::build_propeller(&s).unwrap();
            let n = stl::count_blades(&p.surface);
            assert!(
                n.is_none() || n == Some(z),
                "{z} blades, EAR {ear}, skew {skew}: {n:?}"
            );
        }
    }
}

#[test]
fn an_stl_with_a_non_finite_vertex_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(&[]);
    for bad in [f64::NAN, f64::INFINITY] {
        let mut p = mesh::build_propeller(&s).unwrap().surface;
        p.vertices[7][1] = bad;
        let e = refusal(&dir.path().join("nan.stl"), &p);
        assert!(e.contains("nan.stl") && e.contains("finite number"), "{e}");
    }
}
