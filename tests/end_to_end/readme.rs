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

/// Every `icemill` command in the README's shell blocks runs as written, on tiny sizes: a
/// command that takes a scene gets a coarse mesh, a short run and its whole window
/// appended as overrides (a mesh study's `--sizes` made coarse), each into a temporary
/// directory (a study with a window of one blade pass, `--window-advance` or
/// `--window-steady`, writes its cases, `--emit slurm`); a command that takes a run
/// directory (`view`, `post`) gets the one the last run made (a tiny run of the quick
/// scene if none has run yet). So the README cannot drift from the binary.
#[test]
fn every_icemill_command_in_the_readme_runs() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let mut commands = Vec::new();
    let mut in_sh = false;
    for line in readme.lines() {
        if line.starts_with("```") {
            in_sh = line == "```sh";
            continue;
        }
        if in_sh && line.starts_with("icemill ") {
            commands.push(line.to_string());
        }
    }
    assert!(commands.len() >= 6, "{commands:?}");
    let tmp = tempfile::tempdir().unwrap();
    let icemill = |args: &[String], c: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_icemill"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "`{c}` (as {args:?}): {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let tiny = |args: &mut Vec<String>, mesh_study: bool| {
        let mut set = vec!["time.field_interval_s=1.0e-3", "ice.length_y_mm=120"];
        // A window in revolutions sets the end and the window itself: a short one.
        if let Some(k) = args.iter().position(|a| a == "--window-revolutions") {
            args[k + 1] = "0,0.01".into();
        } else if args
            .iter()
            .any(|a| a == "--window-advance" || a == "--window-steady")
        {
            // One blade pass, 35 ms or more, per case: its cases are written (and their
            // windows checked against the scene), not run.
            args.extend(["--emit".into(), "slurm".into()]);
        } else {
            set.extend(["time.end_s=2.0e-3", "post.window_s=[0, 2.0e-3]"]);
        }
        if !mesh_study {
            set.push("mesh.size=d/25");
        }
        for t in set {
            args.push("--set".into());
            args.push(t.into());
        }
    };
    let mut last_run: Option<String> = None;
    for (i, c) in commands.iter().enumerate() {
        let mut args: Vec<String> = c.split_whitespace().skip(1).map(String::from).collect();
        let out = tmp.path().join(format!("c{i}")).display().to_string();
        match args[0].as_str() {
            "view" | "post" => {
                let dir = match &last_run {
                    Some(d) => d.clone(),
                    None => {
                        let mut run: Vec<String> = ["run", "assets/scenes/quick.yaml"]
                            .map(String::from)
                            .to_vec();
                        tiny(&mut run, false);
                        run.extend(["-o".into(), out.clone(), "--quiet".into()]);
                        icemill(&run, "(a run for the commands on a run directory)");
                        out.clone()
                    }
                };
                args[1] = dir;
            }
            _ => {
                let mesh_study = args.get(1).is_some_and(|a| a == "mesh");
                if let Some(k) = args.iter().position(|a| a == "--sizes") {
                    args[k + 1] = "16,12".into();
                }
                tiny(&mut args, mesh_study);
                if let Some(k) = args.iter().position(|a| a == "-o") {
                    args.drain(k..k + 2);
                }
                args.extend(["-o".into(), out.clone(), "--quiet".into()]);
                if matches!(args[0].as_str(), "run" | "solve") {
                    last_run = Some(out.clone());
                }
            }
        }
        icemill(&args, c);
    }
}
