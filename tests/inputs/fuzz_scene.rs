//! Property tests of scene input (issue 20): random values in every field of the baseline,
//! and random text as a whole scene. Whatever the input, `Scene::from_str` and the mesher
//! behind `icemill check` return (no panic, no hang: each case within a bound far above
//! its cost), and a refusal names what it refuses: a field in backticks, or the file and
//! line of a syntax error.

use std::path::Path;
use std::time::{Duration, Instant};

use icemill::mesh;
use icemill::scene::Scene;
use proptest::prelude::*;

const BASELINE: &str = include_str!("../../assets/scenes/baseline.yaml");
/// A hang detector, not a timing: a case costs milliseconds.
const BOUND: Duration = Duration::from_secs(20);

/// Every leaf field of the baseline, as a dotted path.
fn fields() -> Vec<String> {
    fn walk(v: &yaml_serde::Value, at: &str, out: &mut Vec<String>) {
        match v {
            yaml_serde::Value::Mapping(m) => {
                for (k, v) in m {
                    if let Some(k) = k.as_str() {
                        let p = if at.is_empty() {
                            k.to_string()
                        } else {
                            format!("{at}.{k}")
                        };
                        walk(v, &p, out);
                    }
                }
            }
            _ => out.push(at.to_string()),
        }
    }
    let v: yaml_serde::Value = yaml_serde::from_str(BASELINE).unwrap();
    let mut out = Vec::new();
    walk(&v, "", &mut out);
    out
}

/// A YAML value of any kind: numbers from the awkward ends of f64, integers, words,
/// lists, maps, null.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        prop_oneof![
            Just(".nan"),
            Just(".inf"),
            Just("-.inf"),
            Just("0"),
            Just("-0.0"),
            Just("1e308"),
            Just("1e-308"),
            Just("null"),
            Just("[]"),
            Just("{}"),
            Just("true"),
            Just("S0"),
            Just("d/0"),
            Just("d/-5"),
        ]
        .prop_map(String::from),
        any::<i64>().prop_map(|v| v.to_string()),
        (-1e4f64..1e4).prop_map(|v| v.to_string()),
        "[a-z_/.]{0,12}".prop_map(|s| format!("{s:?}")),
        prop::collection::vec(-1e3f64..1e3, 0..4).prop_map(|v| format!("{v:?}")),
    ]
}

fn names_what_it_refuses(msg: &str) -> bool {
    msg.contains('`') || msg.contains("YAML syntax") || msg.contains("fuzz.yaml")
}

/// Load and, if accepted, mesh (as `icemill check` does) on a coarse mesh unless the case
/// sets the size itself; returns the refusal, if any.
fn check(text: &str, sets: &[String]) -> Option<String> {
    let mut all = vec!["mesh.size=10".to_string()];
    all.extend_from_slice(sets);
    match Scene::from_str(text, Path::new("fuzz.yaml"), &all) {
        Err(e) => Some(e.to_string()),
        Ok(s) => mesh::build(&s).err().map(|e| e.to_string()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn any_value_in_any_field_is_accepted_or_refused_by_name(
        picks in prop::collection::vec((any::<prop::sample::Index>(), value()), 1..4)
    ) {
        let f = fields();
        let sets: Vec<String> = picks
            .iter()
            .map(|(i, v)| format!("{}={v}", f[i.index(f.len())]))
            .collect();
        let start = Instant::now();
        if let Some(msg) = check(BASELINE, &sets) {
            prop_assert!(names_what_it_refuses(&msg), "{sets:?}: {msg}");
        }
        prop_assert!(start.elapsed() < BOUND, "{sets:?}: {:?}", start.elapsed());
    }

    #[test]
    fn any_text_as_a_scene_is_refused_by_name(
        text in prop_oneof![
            "[ -~\n]{0,400}",
            "[\\[\\]{}:,\n -]{0,2000}",
        ]
    ) {
        let start = Instant::now();
        if let Some(msg) = check(&text, &[]) {
            prop_assert!(names_what_it_refuses(&msg), "{text:?}: {msg}");
        }
        prop_assert!(start.elapsed() < BOUND, "{:?}", start.elapsed());
    }

    #[test]
    fn the_baseline_with_a_line_cut_or_doubled_is_refused_by_name(
        line in any::<prop::sample::Index>(),
        double in any::<bool>(),
    ) {
        let lines: Vec<&str> = BASELINE.lines().collect();
        let k = line.index(lines.len());
        let mut edited: Vec<&str> = lines.clone();
        if double { edited.insert(k, lines[k]); } else { edited.remove(k); }
        let text = edited.join("\n");
        if let Some(msg) = check(&text, &[]) {
            prop_assert!(names_what_it_refuses(&msg), "line {k} ({double}): {msg}");
        }
    }
}
