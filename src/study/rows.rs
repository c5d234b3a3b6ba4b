//! A study's rows: each finished case checked and read into one row, and the row the
//! others are compared with.

use super::*;

/// The fields a study reads of a finished case's `run.json`, `mesh.json` and
/// `post/post.json`, each of the kind a run writes; the first that is not, named.
pub fn check_case(
    run: &serde_json::Value,
    mesh: &serde_json::Value,
    post: &serde_json::Value,
) -> Result<(), String> {
    let whole = [
        ("run.json", run, "/hexes", "a count"),
        ("run.json", run, "/cohesive_elements", "a count"),
        ("run.json", run, "/steps", "a count"),
        ("run.json", run, "/wall_s", "a number"),
        ("run.json", run, "/final_ledger", "an object"),
        ("mesh.json", mesh, "/ice/element_size_m", "three numbers"),
        ("post/post.json", post, "/key_blade", "a count"),
        ("post/post.json", post, "/stats", "a list of statistics"),
    ];
    for (file, v, at, kind) in whole {
        let x = v.pointer(at);
        let ok = match kind {
            "a count" => x.is_some_and(serde_json::Value::is_u64),
            "a number" => x.is_some_and(serde_json::Value::is_number),
            "an object" => x.is_some_and(serde_json::Value::is_object),
            "three numbers" => x
                .and_then(serde_json::Value::as_array)
                .is_some_and(|a| a.len() == 3 && a.iter().all(serde_json::Value::is_number)),
            _ => x.and_then(serde_json::Value::as_array).is_some_and(|a| {
                !a.is_empty()
                    && a.iter().all(|s| {
                        s["group"].is_string()
                            && s["dof"].is_string()
                            && s["raw"]["mean"].is_number()
                            && s["filtered"]["mean"].is_number()
                    })
            }),
        };
        if !ok {
            return Err(format!(
                "its {file} has no `{}` of {kind}, as a finished run writes it",
                at.trim_start_matches('/').replace('/', ".")
            ));
        }
    }
    Ok(())
}

/// Read every finished case; the others are listed as missing.
pub fn collect_rows(dir: &Path, study: &Study) -> Result<(Vec<Row>, Vec<String>), PostError> {
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for (i, c) in study.cases.iter().enumerate() {
        let cd = dir.join("cases").join(&c.name);
        if !finished(&cd) {
            missing.push(c.name.clone());
            continue;
        }
        let run = json(&cd.join("run.json"))?;
        let mesh = json(&cd.join("mesh.json"))?;
        let post = json(&cd.join("post/post.json"))?;
        // A case whose files are not what a finished run writes is not aggregated (zeros
        // and NaN in the table): it counts as missing, and says why.
        if let Err(why) = check_case(&run, &mesh, &post) {
            missing.push(format!("{} ({why})", c.name));
            continue;
        }
        let stats = post["stats"].as_array().cloned().unwrap_or_default();
        let key_blade = post["key_blade"].as_u64().unwrap_or(0) as u32;
        let key = format!("blade{key_blade}");
        let mut loads = Vec::new();
        let mut detail = Vec::new();
        for d in study
            .dofs
            .iter()
            .chain(["F_N".to_string(), "M_Nm".to_string()].iter())
        {
            if loads.iter().any(|(n, _, _): &(String, f64, f64)| n == d) {
                continue;
            }
            let s = stats
                .iter()
                .find(|s| s["group"] == key.as_str() && s["dof"] == d.as_str())
                .ok_or_else(|| PostError::Table {
                    path: cd.join("post/post.json").display().to_string(),
                    message: format!("no statistics of {key} {d}"),
                })?;
            let num = |part: &str, k: &str| s[part][k].as_f64().unwrap_or(f64::NAN);
            let peak = |part: &str| num(part, "max").abs().max(num(part, "min").abs());
            loads.push((d.clone(), num("raw", "mean"), num("raw", "std")));
            detail.push((
                d.clone(),
                [
                    num("raw", "mean"),
                    num("raw", "std"),
                    peak("raw"),
                    num("filtered", "mean"),
                    num("filtered", "std"),
                    peak("filtered"),
                ],
            ));
        }
        let ledger = &run["final_ledger"];
        let energies = ENERGIES
            .iter()
            .map(|(k, label)| (label.to_string(), ledger[k].as_f64().unwrap_or(f64::NAN)))
            .collect();
        let p = &post["previous_window"];
        let previous = match (p["f_ratio"].as_f64(), p["m_ratio"].as_f64()) {
            (Some(f), Some(m)) => Some([f, m]),
            _ => None,
        };
        let v = &post["removal"];
        let removal = match (v["eroded_share"].as_f64(), v["reach_share"].as_f64()) {
            (Some(e), Some(r)) => Some([e, r]),
            _ => None,
        };
        let v = &post["contact"];
        let contact = match (v["area_m2"].as_f64(), v["pressure_pa"].as_f64()) {
            (Some(a), Some(p)) => Some([a, p]),
            _ => None,
        };
        let passes = post["passes"]["passes"].as_array().and_then(|passes| {
            let at = |d: &str| crate::post::DOFS.iter().position(|x| *x == d);
            passes
                .iter()
                .map(|q| {
                    loads
                        .iter()
                        .map(|(d, _, _)| {
                            let k = at(d)?;
                            Some([q["mean"][k].as_f64()?, q["std"][k].as_f64()?])
                        })
                        .collect::<Option<Vec<_>>>()
                })
                .collect::<Option<Vec<_>>>()
        });
        let size = &mesh["ice"]["element_size_m"];
        let h = (0..3).filter_map(|k| size[k].as_f64()).fold(0.0, f64::max);
        rows.push(Row {
            key_blade,
            case: c.name.clone(),
            values: c.values.clone(),
            hexes: run["hexes"].as_u64().unwrap_or(0),
            cohesive: run["cohesive_elements"].as_u64().unwrap_or(0),
            element_size_mm: h * 1e3,
            steps: run["steps"].as_u64().unwrap_or(0),
            // The whole run's, through any resume.
            wall_s: run["wall_s_whole_run"]
                .as_f64()
                .or_else(|| run["wall_s"].as_f64())
                .unwrap_or(f64::NAN),
            resumed_at_s: run["resumed_from_time_s"].as_f64(),
            peak_rss_mb: run["peak_rss_mb"].as_f64().unwrap_or(f64::NAN),
            grind_ns: run["grind_ns_per_hex"].as_f64().unwrap_or(f64::NAN),
            predicted_s: study.predicted_s.get(i).copied().flatten(),
            loads,
            detail,
            energies,
            previous,
            removal,
            contact,
            passes,
        });
    }
    Ok((rows, missing))
}

/// The base case of a sweep: the one whose swept values are the scene's own (compared as
/// numbers when they are), else the first.
pub(super) fn base_index(study: &Study, rows: &[Row]) -> usize {
    let Ok(scene) = Scene::load(&study.scene, &study.fixed) else {
        return 0;
    };
    let yaml = scene.resolved_yaml();
    let Ok(doc) = yaml_serde::from_str::<yaml_serde::Value>(&yaml) else {
        return 0;
    };
    let own: Vec<Option<String>> = study
        .swept
        .iter()
        .map(|(path, _)| {
            let mut v = &doc;
            for k in path.split('.') {
                v = v.get(k)?;
            }
            yaml_serde::to_string(v).ok().map(|s| s.trim().to_string())
        })
        .collect();
    let same = |a: &str, b: &Option<String>| match b {
        None => false,
        Some(b) => match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(x), Ok(y)) => (x - y).abs() <= 1e-12 * x.abs().max(1e-300),
            _ => a == b,
        },
    };
    rows.iter()
        .position(|r| r.values.iter().zip(&own).all(|(a, b)| same(a, b)))
        .unwrap_or(0)
}
