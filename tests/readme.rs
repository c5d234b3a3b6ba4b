//! The README's scene reference stays in step with the scene structs: every field that a
//! resolved scene has (the raw structs serialised, every default filled in) is in the
//! table, and the table names no field that does not exist.

use std::collections::BTreeSet;

use icemill::scene::Scene;

/// The leaf paths of a YAML mapping (`a.b.c`); a sequence or a null is a leaf.
fn leaves(v: &yaml_serde::Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        yaml_serde::Value::Mapping(m) => {
            for (k, v) in m {
                let k = k.as_str().expect("string keys");
                let path = if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(v, &path, out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

/// The code spans of a piece of Markdown.
fn spans(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// The fields the README's scene table documents. A row's first cell lists paths: the
/// first is whole, the ones after it without a dot are its siblings (`a.b.c`, `d` names
/// `a.b.c` and `a.b.d`); a path ending in `.*` has the fields its meaning cell names as
/// `field` followed by their default.
fn documented(readme: &str) -> BTreeSet<String> {
    let section = readme
        .split("\n## The scene file")
        .nth(1)
        .expect("a scene file section")
        .split("\n## ")
        .next()
        .unwrap();
    let mut out = BTreeSet::new();
    for row in section.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = row.split(" | ").collect();
        let paths = spans(cells[0]);
        let first = paths[0];
        let parent = first.rsplit_once('.').map_or("", |(p, _)| p);
        for p in &paths {
            let full = if p.contains('.') || parent.is_empty() {
                p.to_string()
            } else {
                format!("{parent}.{p}")
            };
            if let Some(group) = full.strip_suffix(".*") {
                let meaning = cells.last().unwrap();
                for (i, name) in spans(meaning).into_iter().enumerate() {
                    // `field` value pairs: a field name is followed by a space and its default.
                    let after = meaning.split('`').nth(2 * i + 2).unwrap_or("");
                    if name.starts_with(|c: char| c.is_ascii_lowercase())
                        && name
                            .chars()
                            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                        && after.starts_with(' ')
                        && after[1..].starts_with(|c: char| c.is_ascii_digit())
                    {
                        out.insert(format!("{group}.{name}"));
                    }
                }
            } else {
                out.insert(full);
            }
        }
    }
    out
}

#[test]
fn the_scene_reference_names_every_field_and_no_other() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("assets/scenes/baseline.yaml"), &[]).unwrap();
    let yaml: yaml_serde::Value = yaml_serde::from_str(&scene.resolved_yaml()).unwrap();
    let mut fields = BTreeSet::new();
    leaves(&yaml, "", &mut fields);
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let table = documented(&readme);
    let missing: Vec<_> = fields.difference(&table).collect();
    let unknown: Vec<_> = table.difference(&fields).collect();
    assert!(
        missing.is_empty() && unknown.is_empty(),
        "README scene table: fields not documented {missing:?}; documented but not a field {unknown:?}"
    );
    // And the parser is not vacuous: the table has the scene's fields.
    assert!(table.len() > 50, "{} documented fields", table.len());
}
