//! Property tests of the readers a resume and a post trust: a checkpoint with any byte
//! flipped or cut short is refused (by its checksum, its magic or its length), never read
//! and never a panic; a run's CSV cut or edited at random is read whole or refused with a
//! message naming the file, never a panic.

use crate::common::*;
use proptest::prelude::*;

use icemill::solve::checkpoint::{Schedule, read, write};

/// A small milling-free model with fracture, some steps in, and its checkpoint's bytes.
fn checkpoint_bytes() -> (Vec<u8>, impl Fn() -> icemill::solve::Model) {
    let mesh = block([3, 2, 2], 0.01, true);
    let new = move || model(&mesh, &["crushing", "erosion", "fracture"]);
    let mut a = new();
    let corners = a.conn()[1];
    a.set_velocity(&corners, [3.0, -1.0, 0.5]);
    for _ in 0..30 {
        a.step().unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.bin");
    let schedule = Schedule {
        next_output: 1,
        next_field: 1,
        next_checkpoint: 1,
    };
    write(&path, &mut a, &schedule, 7).unwrap();
    (std::fs::read(&path).unwrap(), new)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// One to four bytes flipped anywhere, or the file cut anywhere: refused.
    #[test]
    fn a_damaged_checkpoint_is_refused(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 0..4),
        cut in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        prop_assume!(!flips.is_empty() || cut.is_some());
        let (mut bytes, new) = checkpoint_bytes();
        for (at, x) in &flips {
            let i = at.index(bytes.len());
            bytes[i] ^= x;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("checkpoint.bin");
        std::fs::write(&path, &bytes).unwrap();
        let mut b = new();
        prop_assert!(read(&path, &mut b, &[7]).is_err());
    }
}

/// A loads.csv of a real run, written once for the CSV properties.
fn loads_text() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let o = icemill(&[
            "solve",
            "assets/scenes/quick.yaml",
            "-o",
            dir.path().to_str().unwrap(),
            "--quiet",
            "--set",
            "time.end_s=3.0e-3",
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        std::fs::read_to_string(dir.path().join("loads.csv")).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Cut at any byte, a span of lines removed, or a byte replaced by one of the
    /// characters a damaged CSV holds: read whole (then every column is as long as the
    /// time and the time increases without a gap), or refused naming the file.
    #[test]
    fn a_damaged_run_csv_is_read_whole_or_refused_by_name(
        cut in proptest::option::of(any::<prop::sample::Index>()),
        drop_lines in proptest::option::of((any::<prop::sample::Index>(), 1usize..20)),
        edit in proptest::option::of((any::<prop::sample::Index>(), prop::sample::select(vec![b',', b'\n', b'x', b'-', b'.', b'9', b'e', b' ', 0u8]))),
    ) {
        let mut bytes = loads_text().as_bytes().to_vec();
        if let Some((at, n)) = drop_lines {
            let text = String::from_utf8(bytes).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            let from = 1 + at.index(lines.len() - 1);
            let kept: String = lines
                .iter()
                .enumerate()
                .filter(|(i, _)| !(from..from + n).contains(i))
                .map(|(_, l)| format!("{l}\n"))
                .collect();
            bytes = kept.into_bytes();
        }
        if let Some((at, b)) = edit {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("loads.csv");
        std::fs::write(&path, &bytes).unwrap();
        match icemill::post::Table::read_run_series(&path) {
            Ok(t) => {
                prop_assert!(bytes.ends_with(b"\n"), "a row cut short was read");
                let time = t.col("time_s").unwrap();
                prop_assert!(t.cols.iter().all(|c| c.len() == time.len()));
                prop_assert!(time.windows(2).all(|w| w[1] > w[0]));
            }
            Err(e) => {
                let m = e.to_string();
                prop_assert!(m.contains("loads.csv"), "{}", m);
            }
        }
    }
}
