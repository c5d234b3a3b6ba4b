//! A checkpoint holds the whole state: a model written and read back goes on with the
//! same bits, field by field.

use crate::common::*;

/// `a` written to a checkpoint and read back into the fresh model `b`.
fn through_a_checkpoint(
    a: &icemill::solve::Model,
    mut b: icemill::solve::Model,
) -> icemill::solve::Model {
    use icemill::solve::checkpoint::{Schedule, read, write};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.bin");
    let schedule = Schedule {
        next_output: 0,
        next_field: 0,
        next_checkpoint: 0,
    };
    write(&path, &mut a.clone(), &schedule, 0).unwrap();
    read(&path, &mut b, &[0]).unwrap();
    b
}

/// The fully integrated hex's Gauss points survive a checkpoint: a resumed run goes on
/// with the same bits.
#[test]
fn gauss_points_survive_a_checkpoint() {
    let mesh = block([2, 1, 1], 0.01, false);
    let opts = icemill::solve::SolverOptions {
        element: icemill::solve::model::Element::Full,
        ..Default::default()
    };
    let new = || icemill::solve::Model::new(&mesh, &materials(), effects(&["crushing"]), opts);
    let mut a = new();
    let corners = a.conn()[1];
    a.set_velocity(&corners, [2.0, -1.0, 0.5]);
    for _ in 0..50 {
        a.step().unwrap();
    }
    assert!(
        a.gauss().iter().flatten().any(|g| g.eps_p > 0.0),
        "the case must yield"
    );
    let mut b = through_a_checkpoint(&a, new());
    assert_eq!(a.gauss(), b.gauss());
    for _ in 0..50 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert_eq!(a.v(), b.v());
    assert_eq!(a.gauss(), b.gauss());
}

/// Fields are read by name: a checkpoint whose field is renamed (its checksum made good
/// again) is refused with the name of the field it lacks, and one whose field has
/// another size than the model's with that field's name and both sizes: not resumed.
#[test]
fn a_checkpoint_that_lacks_a_field_or_has_one_of_another_size_is_refused_by_its_name() {
    use icemill::solve::checkpoint::{Schedule, fingerprint, read, write};
    let mesh = block([2, 1, 1], 0.01, false);
    let new = || model(&mesh, &["crushing"]);
    let mut a = new();
    a.step().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.bin");
    write(&path, &mut a, &Schedule::default(), 5).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // `name` (u16 length, then its bytes) changed into `other`, the checksum made good.
    let edit = |name: &str, change: &dyn Fn(&mut Vec<u8>, usize)| {
        let mut key = (name.len() as u16).to_le_bytes().to_vec();
        key.extend_from_slice(name.as_bytes());
        let at = bytes.windows(key.len()).position(|w| w == key).expect(name);
        let mut b = bytes[..bytes.len() - 8].to_vec();
        change(&mut b, at + key.len());
        let sum = fingerprint(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        std::fs::write(&path, &b).unwrap();
        read(&path, &mut new(), &[5]).unwrap_err().to_string()
    };
    let renamed = edit("clock.dt_prev", &|b, end| b[end - 1] = b'x');
    assert!(renamed.contains("field clock.dt_prev missing"), "{renamed}");
    // hexes.eps_p: one hex less (its last number dropped).
    let shorter = edit("hexes.eps_p", &|b, end| {
        let count = u64::from_le_bytes(b[end..end + 8].try_into().unwrap());
        b[end..end + 8].copy_from_slice(&(count - 1).to_le_bytes());
        b.drain(end + 16 + 8 * (count as usize - 1)..end + 16 + 8 * count as usize);
    });
    assert!(
        shorter.contains("field hexes.eps_p: 1 entries, this model has 2"),
        "{shorter}"
    );
}

/// The stiffness form carries its hourglass forces from step to step: a checkpoint must
/// hold them, so that a resumed run swings on with the same bits.
#[test]
fn stiffness_hourglass_forces_survive_a_checkpoint() {
    use icemill::solve::hourglass::HourglassForm;
    let mesh = block([2, 1, 1], 0.01, false);
    let opts = icemill::solve::SolverOptions {
        element: icemill::solve::model::Element::Reduced,
        hourglass: HourglassForm::Stiffness,
        ..Default::default()
    };
    let new = || icemill::solve::Model::new(&mesh, &materials(), effects(&[]), opts);
    let mut a = new();
    let gamma0 = [1.0, 1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0];
    let corners = a.conn()[0];
    for i in 0..8 {
        a.v_mut()[corners[i] as usize] = [0.01 * gamma0[i], 0.0, 0.0];
    }
    for _ in 0..50 {
        a.step().unwrap();
    }
    let forces = |m: &icemill::solve::Model| m.hex().iter().map(|h| h.hg_force).collect::<Vec<_>>();
    assert!(forces(&a).iter().flatten().flatten().any(|q| q.abs() > 0.0));
    let mut b = through_a_checkpoint(&a, new());
    assert_eq!(forces(&a), forces(&b));
    for _ in 0..50 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert_eq!(a.v(), b.v());
    assert_eq!(forces(&a), forces(&b));
    assert_eq!(a.hex()[0].hourglass, b.hex()[0].hourglass);
}

/// Every field of the model survives a checkpoint: milling with every effect (the blade in
/// the ice, cohesive damage, ice-ice contact searched), written and read into a fresh model
/// of the same scene, is the same model field by field (its Debug form, which prints every
/// field, private ones too, with each float to the bit), timers and call counts aside; and
/// the two go on stepping to the same bits.
#[test]
fn every_field_of_a_milling_model_survives_a_checkpoint() {
    every_field_survives(false, false);
}

/// The same with mass scaling on: the hexes' mass terms and the books survive (the tied
/// groups' masses of extrinsic fracture: `tests/verification/mass_scaling.rs` resumes the quick scene).
#[test]
fn every_field_of_a_mass_scaled_milling_model_survives_a_checkpoint() {
    every_field_survives(true, false);
}

/// The same with sleeping ice and contact points on the free ice faces: the sleeping
/// hexes and their books, the points' candidates, flags and offsets survive.
#[test]
fn every_field_of_a_milling_model_with_sleep_and_face_points_survives_a_checkpoint() {
    every_field_survives(false, true);
}

fn every_field_survives(scaled: bool, sleep_and_points: bool) {
    // Intrinsic fracture: its cohesive elements are damaged this early in the milling
    // (extrinsic faces are not; `tests/verification/cohesive/extrinsic.rs` resumes after activations).
    let mut scene = early_milling();
    scene.numerics.cohesive = icemill::scene::CohesiveForm::Intrinsic;
    if scaled {
        // Intrinsic springs hold the step 5x below the hexes': a target above theirs.
        scene.time.mass_scaling_ratio = Some(0.3);
        scene.time.mass_scaling_max_share = 10.0;
    }
    if sleep_and_points {
        scene.numerics.sleep = Some(icemill::scene::SleepSpec { look_ahead: 0.01 });
        scene.contact.ice_face_points = 2;
        // Till the blade is through the first faces (buried points with offsets).
        scene.time.end = 0.004;
    }
    let set = icemill::mesh::build(&scene).unwrap();
    let new = || icemill::run::build_model(&scene, &set).unwrap();
    let mut a = new();
    while a.time() < scene.time.end {
        a.step().unwrap();
    }
    let contact = a.contact().unwrap();
    assert!(
        contact.hits.iter().any(|h| h.active),
        "the blade in the ice"
    );
    let coh = a.cohesive().unwrap();
    assert!(coh.state.iter().any(|c| c.damage.iter().any(|&d| d > 0.0)));
    assert!(a.ice_contact().unwrap().rebuilds > 0);
    assert_eq!(scaled, a.scaled_hexes() > 0, "mass added");
    if sleep_and_points {
        assert!(a.sleeping_hexes() > 0, "ice asleep");
        assert!(
            a.counters().face_points_active > 0,
            "face points in contact"
        );
    }
    // What is not state: the stage timers and kernel call counts (the checkpointed
    // counters, erosion and deletions, are compared).
    let state = |m: &icemill::solve::Model| {
        let mut m = m.clone();
        let c = *m.counters();
        *m.counters_mut() = Default::default();
        m.counters_mut().eroded_hexes = c.eroded_hexes;
        m.counters_mut().eroded_failed = c.eroded_failed;
        m.counters_mut().eroded_inverted = c.eroded_inverted;
        m.counters_mut().eroded_dt = c.eroded_dt;
        m.counters_mut().deleted_cohesive = c.deleted_cohesive;
        let mut text = format!("{m:?}");
        // Work arrays that each step overwrites before it reads them.
        for field in WORK_ARRAYS {
            text = drop_field(&text, field);
        }
        if sleep_and_points {
            for (open, field) in SLEEP_AND_POINTS_WORK {
                text = drop_field_of(&text, open, field);
            }
        }
        text
    };
    let mut b = through_a_checkpoint(&a, new());
    let (sa, sb) = (state(&a), state(&b));
    if sa != sb {
        let at = sa
            .bytes()
            .zip(sb.bytes())
            .position(|(x, y)| x != y)
            .unwrap_or(0);
        let from = at.saturating_sub(200);
        panic!(
            "the model differs after the checkpoint at byte {at}:\n  written: ...{}\n  read:    ...{}",
            &sa[from..(at + 100).min(sa.len())],
            &sb[from..(at + 100).min(sb.len())]
        );
    }
    for _ in 0..200 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(state(&a) == state(&b), "the runs part after the checkpoint");
}

/// The model's arrays that each step overwrites before reading them: the nodal forces, the
/// shared-node corner forces, the reductions' scratch, both contacts' per-pair results of
/// their last evaluation and the scratch of their list rebuilds (with sleeping ice, what held
/// ice can reach). They are not state (and if
/// one were read before it is written, the two runs of the test above would part).
const WORK_ARRAYS: [&str; 19] = [
    "f",
    "corner_f",
    "scratch",
    "chunk_sums",
    "hits",
    "near",
    "spare_nodes",
    "spare_tangential",
    "spare_penalty",
    "free_mask",
    "node_free",
    "cells",
    "load",
    "boxes",
    "spare_pairs",
    "hex_held",
    "hex_touching",
    "node_touching",
    "spare_hits",
];

/// The work arrays of sleeping ice and the face points, by their struct: the swept
/// cylinders of a rebuild; the points' positions, velocities and held flags, filled for
/// the candidates each step (for every free face at a rebuild) before they are read, and
/// named as the nodes' are (their forces `f` go with [`WORK_ARRAYS`]).
const SLEEP_AND_POINTS_WORK: [(&str, &str); 5] = [
    ("Sleep {", "cylinders"),
    // The face points' penalty of the step before: their hits' stiffening is not booked
    // (only the propeller contact's nodes' is), so nothing reads it.
    ("FacePoints {", "penalty"),
    ("FacePoints {", "x"),
    ("FacePoints {", "v"),
    ("FacePoints {", "held"),
];

/// `text` (a Debug form) without the field `name: [...]` of the struct that opens at
/// the first `open` (its first such field after it).
fn drop_field_of(text: &str, open: &str, name: &str) -> String {
    let from = text.find(open).expect("the struct in the Debug form");
    let key = format!(", {name}: [");
    let start = from + text[from..].find(&key).expect("the field in the struct");
    let mut text = text.to_string();
    let end = balanced_end(&text, start + key.len() - 1);
    text.replace_range(start..end, "");
    text
}

/// The index past the bracket that closes the one at `open`.
fn balanced_end(text: &str, open: usize) -> usize {
    let mut depth = 0;
    for (i, c) in text[open..].char_indices() {
        match c {
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth == 0 {
                    return open + i + 1;
                }
            }
            _ => {}
        }
    }
    text.len()
}

/// `text` (a Debug form) without every field `name: [...]` (brackets balanced).
fn drop_field(text: &str, name: &str) -> String {
    let key = format!(", {name}: [");
    assert!(
        text.contains(&key),
        "no field {name} in the model's Debug form"
    );
    let mut text = text.to_string();
    while let Some(start) = text.find(&key) {
        let end = balanced_end(&text, start + key.len() - 1);
        text.replace_range(start..end, "");
    }
    text
}

/// A checkpoint that an earlier icemill wrote is read by this one, and the run goes on
/// to 8 ms as this build's own run straight there does: every load column the older run
/// wrote holds the same bits. Its loads.csv keeps the columns it had (without the group
/// that came later, `lacks`, if one did), so the file stays one table.
fn resumes_as_this_build_runs(fixture: &str, magic: &[u8], lacks: Option<&str>) {
    let tmp = tempfile::tempdir().unwrap();
    let old = tmp.path().join("old");
    std::fs::create_dir(&old).unwrap();
    for e in std::fs::read_dir(fixture).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, old.join(p.file_name().unwrap())).unwrap();
    }
    let head = std::fs::read(old.join("checkpoint.bin")).unwrap();
    assert!(head.starts_with(magic));
    let scene = old.join("scene.yaml");
    let o = icemill(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "time.end_s=8e-3",
        "-q",
        "-o",
        old.to_str().unwrap(),
        "--resume",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let straight = tmp.path().join("straight");
    let o = icemill(&[
        "solve",
        scene.to_str().unwrap(),
        "--set",
        "time.end_s=8e-3",
        "-q",
        "-o",
        straight.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let read = |p: &std::path::Path| -> (Vec<String>, Vec<Vec<String>>) {
        let s = std::fs::read_to_string(p).unwrap();
        let mut lines = s.lines();
        let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        (head, rows)
    };
    let (oh, or) = read(&old.join("loads.csv"));
    let (sh, sr) = read(&straight.join("loads.csv"));
    if let Some(lacks) = lacks {
        assert!(!oh.iter().any(|c| c.contains(lacks)), "{oh:?}");
        assert!(sh.iter().any(|c| c.contains(lacks)));
    } else {
        assert_eq!(oh, sh);
    }
    assert!(or.iter().all(|r| r.len() == oh.len()), "one table");
    assert_eq!(or.len(), sr.len());
    assert!(or.len() >= 79, "{} rows", or.len());
    for (a, b) in or.iter().zip(&sr) {
        for (k, name) in oh.iter().enumerate() {
            let j = sh.iter().position(|n| n == name).unwrap();
            assert_eq!(a[k], b[j], "{name} at t = {}", a[0]);
        }
    }
}

/// Format 14, by the build of commit `eea3665`: the quick scene at 20 mm to 6 ms
/// (`tests/fixtures/checkpoint-format-14/`, without its frames), before the spindle
/// point's columns.
#[test]
fn a_checkpoint_an_earlier_build_wrote_resumes_as_this_build_runs() {
    resumes_as_this_build_runs(
        "tests/fixtures/checkpoint-format-14",
        b"ICEMILL-CKPT-14\n",
        Some("spindle"),
    );
}

/// Format 17, by the build of commit `6ba62cd`: the same scene and times
/// (`tests/fixtures/checkpoint-format-17/`), before the contact by side: the part loads'
/// impulse since the last row is widened, and the resumed rows are the straight run's.
#[test]
fn a_format_17_checkpoint_resumes_as_this_build_runs() {
    resumes_as_this_build_runs(
        "tests/fixtures/checkpoint-format-17",
        b"ICEMILL-CKPT-17\n",
        Some("back_contact_nodes"),
    );
}

/// Format 18, by the build of commit `ae316ba`: the same scene and times
/// (`tests/fixtures/checkpoint-format-18/`), before the cohesive pairs' release, the
/// contacts' penalties of the last step and the energy their stiffening supplied, which
/// are read as zero: the ledger alone takes them from the resume on, and every load
/// column is the straight run's to the bit.
#[test]
fn a_format_18_checkpoint_resumes_as_this_build_runs() {
    resumes_as_this_build_runs(
        "tests/fixtures/checkpoint-format-18",
        b"ICEMILL-CKPT-18\n",
        None,
    );
}
