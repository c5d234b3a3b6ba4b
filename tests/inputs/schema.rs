//! The scene file's JSON Schema (`icemill schema`, committed as assets/scene.schema.json):
//! it is what the binary prints, every scene the project ships validates against it, and
//! it agrees with the scene's own validation on what a field may hold.

use std::path::{Path, PathBuf};

use crate::common::{icemill, text};
use icemill::scene::Scene;

fn schema() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string("assets/scene.schema.json").unwrap()).unwrap()
}

fn as_json(yaml: &str) -> serde_json::Value {
    yaml_serde::from_str(yaml).unwrap()
}

/// Every scene the project ships: the example scenes and the validation cases'.
fn shipped_scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["assets/scenes", "validation"] {
        let mut stack = vec![PathBuf::from(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "yaml") {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_committed_schema_is_the_one_the_binary_prints() {
    let o = icemill(&["schema"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout),
        std::fs::read_to_string("assets/scene.schema.json").unwrap(),
        "assets/scene.schema.json is stale: write it again with `icemill schema -o assets/scene.schema.json`"
    );
}

#[test]
fn every_shipped_scene_validates_against_the_schema() {
    let validator = jsonschema::validator_for(&schema()).unwrap();
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 5, "{scenes:?}");
    for p in &scenes {
        let doc = as_json(&std::fs::read_to_string(p).unwrap());
        let errors: Vec<String> = validator.iter_errors(&doc).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}", p.display());
    }
}

/// What the schema refuses the scene refuses: an unknown field, a word a field does not
/// take, a string where a number goes. And every word the schema offers, the scene takes.
#[test]
fn the_schema_and_the_scene_agree_on_what_a_field_may_hold() {
    let validator = jsonschema::validator_for(&schema()).unwrap();
    let base = std::fs::read_to_string("assets/scenes/quick.yaml").unwrap();
    let load = |overrides: &[String]| Scene::from_str(&base, Path::new("quick.yaml"), overrides);
    let with = |path: &str, value: serde_json::Value| {
        let mut doc = as_json(&base);
        let mut at = &mut doc;
        let keys: Vec<&str> = path.split('.').collect();
        for k in &keys[..keys.len() - 1] {
            at = at.get_mut(*k).unwrap();
        }
        at[keys[keys.len() - 1]] = value;
        doc
    };
    for (path, bad) in [
        ("propeller.hand", serde_json::json!("both")),
        ("numerics.element", serde_json::json!("tet")),
        ("numerics.cohesive", serde_json::json!("always")),
        ("numerics.hourglass", serde_json::json!("none")),
        ("effects", serde_json::json!(["crushing", "melting"])),
        ("motion.rotation_rps", serde_json::json!("fast")),
        ("ice.colour", serde_json::json!("white")),
    ] {
        assert!(
            !validator.is_valid(&with(path, bad.clone())),
            "schema took {path} = {bad}"
        );
        let set = format!("{path}={bad}");
        assert!(
            load(std::slice::from_ref(&set)).is_err(),
            "scene took {set}"
        );
    }
    // Every word of every enumerated field loads.
    let defs = &schema()["$defs"];
    for (def, path) in [
        ("HandName", "propeller.hand"),
        ("ElementName", "numerics.element"),
        ("CohesiveName", "numerics.cohesive"),
        ("HourglassName", "numerics.hourglass"),
    ] {
        for word in defs[def]["enum"].as_array().unwrap() {
            let word = word.as_str().unwrap();
            load(&[format!("{path}={word}")]).unwrap_or_else(|e| panic!("{path} = {word}: {e}"));
        }
    }
    let effects: Vec<&str> = defs["EffectName"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(effects, icemill::scene::Effects::NAMES);
    let units: Vec<&str> = defs["StlUnit"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(units, ["mm", "m"]);
}

/// Set `path` (dotted) in a scene document, making the sections on the way.
fn set(doc: &mut serde_json::Value, path: &str, value: serde_json::Value) {
    let keys: Vec<&str> = path.split('.').collect();
    let mut at = doc;
    for k in &keys[..keys.len() - 1] {
        if !at.get(*k).is_some_and(|v| v.is_object()) {
            at[*k] = serde_json::json!({});
        }
        at = at.get_mut(*k).unwrap();
    }
    at[keys[keys.len() - 1]] = value;
}

/// Remove `path` (dotted) from a scene document.
fn remove(doc: &mut serde_json::Value, path: &str) {
    let keys: Vec<&str> = path.split('.').collect();
    let mut at = doc;
    for k in &keys[..keys.len() - 1] {
        at = at.get_mut(*k).unwrap();
    }
    at.as_object_mut().unwrap().remove(keys[keys.len() - 1]);
}

/// The schema refuses what `icemill check` refuses wherever JSON Schema can say it: every
/// required field left out, every bound the validation applies crossed, the mesh size's
/// words, fields that exclude each other, an effect named twice. And what the validation
/// takes (at each bound and between), the schema takes. Both run on the same documents.
#[test]
fn the_schema_refuses_what_check_refuses_on_the_same_scenes() {
    let validator = jsonschema::validator_for(&schema()).unwrap();
    let base = as_json(&std::fs::read_to_string("assets/scenes/quick.yaml").unwrap());
    let check = |doc: &serde_json::Value| {
        Scene::from_str(&doc.to_string(), Path::new("quick.yaml"), &[]).is_ok()
    };
    assert!(check(&base) && validator.is_valid(&base));
    let mut refused = vec![("the empty scene".to_string(), serde_json::json!({}))];
    let mut taken = Vec::new();
    let rules = icemill::scene::field_rules();
    let required: Vec<&str> = rules
        .iter()
        .filter(|r| r.rule == icemill::scene::Rule::Required)
        .map(|r| r.path.as_str())
        .collect();
    for path in [
        "mesh.size",
        "motion.rotation_rps",
        "motion.advance_mps",
        "ice.cutting_depth_mm",
        "time.end_s",
        "effects",
    ] {
        assert!(
            required.contains(&path),
            "{path} is not required: {required:?}"
        );
    }
    for path in &required {
        let mut doc = base.clone();
        remove(&mut doc, path);
        refused.push((format!("without {path}"), doc));
    }
    let mut bounded = 0;
    for r in &rules {
        let icemill::scene::Rule::Number {
            lo,
            hi,
            open_lo,
            open_hi,
        } = r.rule
        else {
            continue;
        };
        bounded += 1;
        let whole = integer_field(&r.path);
        let step = |v: f64| if whole { 1.0 } else { 1e-3 * (1.0 + v.abs()) };
        let with = |v: f64| {
            let mut doc = base.clone();
            let value = if whole {
                serde_json::json!(v as i64)
            } else {
                serde_json::json!(v)
            };
            set(&mut doc, &r.path, value);
            doc
        };
        if lo.is_finite() {
            let below = if open_lo { lo } else { lo - step(lo) };
            refused.push((format!("{} = {below}", r.path), with(below)));
            if !open_lo {
                taken.push((format!("{} = {lo}", r.path), with(lo)));
            }
        }
        if hi.is_finite() {
            let above = if open_hi { hi } else { hi + step(hi) };
            refused.push((format!("{} = {above}", r.path), with(above)));
            if !open_hi {
                taken.push((format!("{} = {hi}", r.path), with(hi)));
            }
            if lo.is_finite() {
                let mid = if whole {
                    ((lo + hi) / 2.0).round()
                } else {
                    0.5 * (lo + hi)
                };
                taken.push((format!("{} = {mid}", r.path), with(mid)));
            }
        }
    }
    assert!(bounded >= 40, "only {bounded} bounded fields");
    for (name, value) in [
        ("S9", serde_json::json!("S9")),
        ("s4", serde_json::json!("s4")),
        ("d/0", serde_json::json!("d/0")),
        ("d/-40", serde_json::json!("d/-40")),
        ("d/", serde_json::json!("d/")),
        ("55", serde_json::json!("55")),
        ("0 mm", serde_json::json!(0)),
        ("-3 mm", serde_json::json!(-3.0)),
    ] {
        let mut doc = base.clone();
        set(&mut doc, "mesh.size", value);
        refused.push((format!("mesh.size = {name}"), doc));
    }
    for value in ["S1", "S4", "d/40", " d/ 70.5 ", "D/55"] {
        let mut doc = base.clone();
        set(&mut doc, "mesh.size", value.into());
        taken.push((format!("mesh.size = {value:?}"), doc));
    }
    let mut doc = base.clone();
    set(&mut doc, "mesh.size", 8.5.into());
    taken.push(("mesh.size = 8.5 mm".into(), doc));
    let mut doc = base.clone();
    set(&mut doc, "propeller.stl.path", "blade.stl".into());
    refused.push(("generator and stl".into(), doc));
    let mut doc = base.clone();
    set(&mut doc, "time.mass_scaling_dt_s", 1e-7.into());
    set(&mut doc, "time.mass_scaling_ratio", 1.0.into());
    refused.push(("two mass-scaling targets".into(), doc));
    let mut doc = base.clone();
    set(
        &mut doc,
        "effects",
        serde_json::json!(["crushing", "crushing"]),
    );
    refused.push(("an effect named twice".into(), doc));
    for w in [
        serde_json::json!([0.0]),
        serde_json::json!([0.0, 0.01, 0.02]),
        serde_json::json!([-0.01, 0.01]),
    ] {
        let mut doc = base.clone();
        set(&mut doc, "post.window_s", w.clone());
        refused.push((format!("post.window_s = {w}"), doc));
    }

    for (name, doc) in &refused {
        assert!(!check(doc), "the scene takes {name}");
        assert!(
            !validator.is_valid(doc),
            "the schema takes {name}, which the scene refuses"
        );
    }
    // What the scene takes the schema takes; a value at a bound may break a relation
    // between fields (failure strain above crushed strain), which only `check` can see.
    let mut checked = 0;
    for (name, doc) in &taken {
        if check(doc) {
            checked += 1;
            let errors: Vec<String> = validator.iter_errors(doc).map(|e| e.to_string()).collect();
            assert!(
                errors.is_empty(),
                "the scene takes {name}, the schema does not: {errors:?}"
            );
        }
    }
    assert!(
        checked * 4 >= taken.len() * 3,
        "the scene took only {checked} of {} values inside the bounds",
        taken.len()
    );
}

/// Whether the field at `path` is an integer in the schema.
fn integer_field(path: &str) -> bool {
    let root = schema();
    let mut node = &root;
    for key in path.split('.') {
        loop {
            if let Some(r) = node.get("$ref").and_then(|r| r.as_str()) {
                node = root.pointer(r.trim_start_matches('#')).unwrap();
            } else if let Some(any) = node.get("anyOf").and_then(|a| a.as_array()) {
                node = any.iter().find(|b| b["type"] != "null").unwrap();
            } else {
                break;
            }
        }
        node = &node["properties"][key];
    }
    node["type"] == "integer"
}
