//! The tables `icemill post` reads and writes: the loads filtered, the busiest blade, a
//! measured series, `post/stats.csv`, `peaks.csv`, `pass_peaks.csv` and `loads_filtered.csv`.

use super::*;

/// The sample rate (Hz) of evenly spaced times `t` (at least two).
pub(super) fn sample_rate(t: &[f64]) -> f64 {
    1.0 / ((t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
}

/// Every column of `loads` (sampled at `fs`) low-passed at `cutoff_hz` with a zero-phase
/// Butterworth of `order`, `time_s` kept as it is; a resultant (`..._F_N`, `..._M_Nm`)
/// is the length of its filtered components: the low-pass of the length itself rings
/// below zero where a load sets in (a blade's entry), and a resultant is never negative.
/// `post/loads_filtered.csv` is this table.
pub fn filter_loads(
    loads: &Table,
    fs: f64,
    cutoff_hz: f64,
    order: usize,
) -> Result<Vec<Vec<f64>>, FilterError> {
    let mut filtered = Vec::with_capacity(loads.cols.len());
    for (k, col) in loads.cols.iter().enumerate() {
        if loads.names[k] == "time_s" {
            filtered.push(col.clone());
        } else {
            filtered.push(signal::lowpass(col, fs, cutoff_hz, order)?);
        }
    }
    for k in 0..loads.names.len() {
        let name = &loads.names[k];
        for (r, parts) in [
            ("F_N", ["Fx_N", "Fy_N", "Fz_N"]),
            ("M_Nm", ["Mx_Nm", "My_Nm", "Mz_Nm"]),
        ] {
            let Some(prefix) = name.strip_suffix(r) else {
                continue;
            };
            let at = |c: &str| {
                loads
                    .names
                    .iter()
                    .position(|n| *n == format!("{prefix}{c}"))
            };
            if let [Some(a), Some(b), Some(c)] = parts.map(at) {
                let len: Vec<f64> = (0..filtered[k].len())
                    .map(|i| {
                        let (x, y, z) = (filtered[a][i], filtered[b][i], filtered[c][i]);
                        (x * x + y * y + z * z).sqrt()
                    })
                    .collect();
                filtered[k] = len;
            }
        }
    }
    Ok(filtered)
}

/// A case's filtered loads: its `post/loads_filtered.csv`, or where that is not kept (the
/// committed studies of `validation/` keep only `loads.csv`), [`filter_loads`] of its
/// `loads.csv` at the cutoff and order of its `post/post.json`: the same table.
pub fn filtered_table(case: &Path) -> Result<Table, PostError> {
    let kept = case.join("post/loads_filtered.csv");
    if kept.is_file() {
        return Table::read(&kept);
    }
    let path = case.join("loads.csv");
    let loads = Table::read(&path)?;
    let post = case.join("post/post.json");
    let bad = |message: String| PostError::Table {
        path: post.display().to_string(),
        message,
    };
    let summary: serde_json::Value = serde_json::from_slice(
        &std::fs::read(&post).map_err(|e| bad(format!("cannot read: {e}")))?,
    )
    .map_err(|e| bad(format!("not the JSON `icemill post` writes ({e})")))?;
    let (Some(cutoff), Some(order)) = (summary["cutoff_hz"].as_f64(), summary["order"].as_u64())
    else {
        return Err(bad("no `cutoff_hz` and `order`: post the case again".into()));
    };
    let t = loads.col("time_s").unwrap_or(&[]);
    if t.len() < 2 {
        return Err(PostError::Table {
            path: path.display().to_string(),
            message: format!("{} rows: at least two are needed", t.len()),
        });
    }
    let fs = sample_rate(t);
    let cols =
        filter_loads(&loads, fs, cutoff, order as usize).map_err(|source| PostError::Filter {
            path: path.display().to_string(),
            source,
        })?;
    Ok(Table {
        path,
        names: loads.names.clone(),
        cols,
    })
}

/// The blade that carries the most load over the window: the largest mean resultant force
/// (raw), the lowest id among equals (so blade 0 when no blade touched the ice). With the
/// window around one blade's pass, as a model test's load-cell blade is chosen, that is
/// the blade in the ice; which label it has depends only on where the blades start.
pub fn busiest_blade(stats: &[StatRow], blades: u32) -> u32 {
    let mean_f = |b: u32| {
        stats
            .iter()
            .find(|r| r.group == format!("blade{b}") && r.dof == "F_N")
            .map_or(0.0, |r| r.raw.mean)
    };
    let means: Vec<f64> = (0..blades).map(mean_f).collect();
    busiest(&means) as u32
}

/// The index of the largest of the blades' mean forces `means`, the lowest among equals
/// (0 when none is larger than the first, as with no load at all).
pub(super) fn busiest(means: &[f64]) -> usize {
    (0..means.len()).fold(0, |best, b| if means[b] > means[best] { b } else { best })
}

/// A run without propeller contact has no loads: its report is the run and the ledger.
pub(super) fn post_without_loads(
    dir: &Path,
    scene: &Scene,
    opts: &PostOptions,
) -> Result<PostSummary, PostError> {
    let plots_dir = dir.join("post").join("plots");
    io::create_dir(&plots_dir)?;
    let plots = energy_chart(dir, &plots_dir)?;
    if opts.hydrodynamic {
        return Err(PostError::Option(
            "--hydrodynamic: the run has no loads to add the water's to (its scene has no propeller contact)".into(),
        ));
    }
    let summary = PostSummary {
        scene: scene.name.clone(),
        hydrodynamic: None,
        hydrodynamic_added: false,
        window_s: opts.window.unwrap_or(scene.post.window),
        cutoff_hz: opts.cutoff_hz,
        order: opts.order,
        key_blade: opts.key_blade.unwrap_or(0),
        key_blade_chosen: opts.key_blade.is_none(),
        samples: 0,
        stats: Vec::new(),
        peaks: Vec::new(),
        pass_peaks: Vec::new(),
        pass_spread: Vec::new(),
        cutoff_sensitivity: Vec::new(),
        comparison: Vec::new(),
        peak_means: Vec::new(),
        compare: opts.compare,
        moment_point: opts.moment_point.unwrap_or(MomentPoint::Centre),
        previous_window: None,
        passes: None,
        // Without contact the blades pass through the ice: nothing they reach is removed.
        removal: None,
        contact: None,
        plots,
    };
    let json = serde_json::to_vec_pretty(&summary).expect("summary serialises");
    io::write_atomic(&dir.join("post").join("post.json"), |w| w.write_all(&json))?;
    let mut report = report_md(dir, scene, &summary)?;
    report.push_str("\nNo loads: the scene has no propeller contact (`loads.csv` is absent).\n");
    io::write_atomic(&dir.join("report.md"), |w| w.write_all(report.as_bytes()))?;
    Ok(summary)
}

/// A pass is where a blade's filtered resultant exceeds this fraction of its largest.
pub const PASS_FRACTION: f64 = 0.1;

pub(super) fn curve<'a>(
    label: &str,
    x: &'a [f64],
    y: &'a [f64],
    color: plotters::style::RGBColor,
    width: u32,
) -> Curve<'a> {
    Curve {
        label: label.to_string(),
        x,
        y,
        color,
        width,
    }
}

pub(super) fn dof_stem(dof: &str) -> &str {
    dof.split('_').next().unwrap_or(dof)
}

pub(super) fn dof_title(dof: &str) -> String {
    match dof {
        "F_N" => "resultant force".into(),
        "M_Nm" => "resultant moment".into(),
        d => dof_stem(d).to_string(),
    }
}

pub(super) fn dof_axis(dof: &str) -> String {
    plot::axis_label(dof)
}

/// A measured series: its first column is time (`time_s` or `time_ms`), the others are
/// loads named as in `loads.csv` (`blade0_F_N`), or without the blade for the key blade
/// (`F_N`), in N or kN, N m or kN m (`_kN`, `_Nm`, `_kNm`). Returns (loads.csv column,
/// times in s, values in SI) per column.
/// A key blade's moment (`M_Nm`, `My_Nm`, `rot_Mz_Nm`, ...) is taken about `point`: the
/// spindle point's columns (`spindle_M_Nm`, ...) for [`MomentPoint::Spindle`].
pub fn read_measured(
    path: &Path,
    loads: &Table,
    key_blade: u32,
    point: MomentPoint,
) -> Result<Vec<(String, Vec<f64>, Vec<f64>)>, PostError> {
    let m = Table::read(path)?;
    let err = |message: String| PostError::Table {
        path: path.display().to_string(),
        message,
    };
    let time_scale = match m.names[0].as_str() {
        "time_s" => 1.0,
        "time_ms" => 1e-3,
        other => {
            return Err(err(format!(
                "first column `{other}`: must be the time, `time_s` or `time_ms`"
            )));
        }
    };
    let t: Vec<f64> = m.cols[0].iter().map(|v| v * time_scale).collect();
    if m.rows() < 2 {
        return Err(err("at least two rows are needed".into()));
    }
    let mut out = Vec::new();
    for (k, name) in m.names.iter().enumerate().skip(1) {
        let (stem, scale) = if let Some(s) = name.strip_suffix("_kNm") {
            (format!("{s}_Nm"), 1e3)
        } else if let Some(s) = name.strip_suffix("_kN") {
            (format!("{s}_N"), 1e3)
        } else if name.ends_with("_Nm") || name.ends_with("_N") {
            (name.clone(), 1.0)
        } else {
            return Err(err(format!(
                "column `{name}`: the header must give its unit, as `_N`, `_kN`, `_Nm` or `_kNm`"
            )));
        };
        let about = match point {
            MomentPoint::Spindle if stem.ends_with("_Nm") && !stem.contains("spindle") => {
                format!("spindle_{stem}")
            }
            _ => stem.clone(),
        };
        let target = if loads.col(&stem).is_some() {
            stem
        } else if loads.col(&format!("blade{key_blade}_{about}")).is_some() {
            format!("blade{key_blade}_{about}")
        } else if about != stem && loads.col(&format!("blade{key_blade}_{stem}")).is_some() {
            return Err(err(format!(
                "column `{name}`: the run's loads.csv has no moment about the spindle point (`blade{key_blade}_{about}`): its propeller names no spindle axis (a user's STL), or an earlier icemill wrote it; compare about the centre (`--moment-point centre`)"
            )));
        } else {
            return Err(err(format!(
                "column `{name}`: no such load; use a loads.csv column name (e.g. `blade0_F_N`, `total_Fx_N`) or a DOF of the key blade (`Fx_N` .. `Mz_Nm`, `F_N`, `M_Nm`)"
            )));
        };
        out.push((
            target,
            t.clone(),
            m.cols[k].iter().map(|v| v * scale).collect(),
        ));
    }
    if out.is_empty() {
        return Err(err("no load column beside the time".into()));
    }
    Ok(out)
}

pub(super) fn write_tables(
    out: &Path,
    loads: &Table,
    filtered: &[Vec<f64>],
    s: &PostSummary,
) -> Result<(), PostError> {
    let e = |v: f64| format!("{v:.6e}");
    io::write_csv(
        &out.join("stats.csv"),
        &[
            "group",
            "dof",
            "mean",
            "std",
            "max",
            "min",
            "filtered_mean",
            "filtered_std",
            "filtered_max",
            "filtered_min",
            "samples",
        ],
        |c| {
            for r in &s.stats {
                let (a, b) = (&r.raw, &r.filtered);
                let mut row = vec![r.group.clone(), r.dof.clone()];
                row.extend([a.mean, a.std, a.max, a.min, b.mean, b.std, b.max, b.min].map(e));
                row.push(a.samples.to_string());
                c.write_record(&row)?;
            }
            Ok(())
        },
    )?;
    let names: Vec<&str> = loads.names.iter().map(String::as_str).collect();
    io::write_csv(&out.join("loads_filtered.csv"), &names, |c| {
        for i in 0..loads.rows() {
            c.write_record(filtered.iter().map(|col| e(col[i])))?;
        }
        Ok(())
    })?;
    io::write_csv(
        &out.join("peaks.csv"),
        &["column", "pass", "time_s", "value", "start_s", "end_s"],
        |c| {
            for set in &s.peaks {
                for (i, p) in set.peaks.iter().enumerate() {
                    let mut row = vec![set.column.clone(), i.to_string()];
                    row.extend([p.time, p.value, p.start, p.end].map(e));
                    c.write_record(&row)?;
                }
            }
            Ok(())
        },
    )?;
    if !s.comparison.is_empty() {
        let opt = |v: Option<f64>| v.map_or(String::new(), e);
        io::write_csv(
            &out.join("comparison.csv"),
            &[
                "column",
                "measured_time_s",
                "measured",
                "simulated_time_s",
                "simulated",
                "relative_error",
                "measured_over_simulated",
            ],
            |c| {
                for m in &s.comparison {
                    c.write_record([
                        m.column.clone(),
                        e(m.measured_time),
                        e(m.measured),
                        opt(m.simulated_time),
                        opt(m.simulated),
                        opt(m.relative_error),
                        opt(m.measured_over_simulated),
                    ])?;
                }
                Ok(())
            },
        )?;
    }
    if !s.pass_peaks.is_empty() {
        let mut header: Vec<String> = ["blade", "pass", "start_s", "end_s", "cut"]
            .map(String::from)
            .to_vec();
        for l in pass_peaks::LOADS {
            header.extend([format!("{l}_time_s"), l.to_string()]);
        }
        header.extend(["F_raw_time_s".into(), "F_raw_N".into()]);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        io::write_csv(&out.join("pass_peaks.csv"), &header, |c| {
            for p in &s.pass_peaks {
                let mut row = vec![
                    p.blade.to_string(),
                    p.pass.to_string(),
                    e(p.start),
                    e(p.end),
                    p.cut.to_string(),
                ];
                for x in &p.peaks {
                    match x {
                        Some(x) => row.extend([e(x.time), e(x.value)]),
                        None => row.extend([String::new(), String::new()]),
                    }
                }
                row.extend([e(p.raw_force.time), e(p.raw_force.value)]);
                c.write_record(&row)?;
            }
            Ok(())
        })?;
    }
    let passes_csv = out.join("passes.csv");
    if let Some(p) = &s.passes {
        let mut header = vec![
            "pass".to_string(),
            "start_s".into(),
            "end_s".into(),
            "blade".into(),
        ];
        for dof in DOFS {
            header.extend([format!("{dof}_mean"), format!("{dof}_std")]);
        }
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        io::write_csv(&passes_csv, &header, |c| {
            for (i, pass) in p.passes.iter().enumerate() {
                let mut row = vec![
                    i.to_string(),
                    e(pass.window_s[0]),
                    e(pass.window_s[1]),
                    pass.blade.to_string(),
                ];
                for (m, sd) in pass.mean.iter().zip(&pass.std) {
                    row.extend([e(*m), e(*sd)]);
                }
                c.write_record(&row)?;
            }
            Ok(())
        })?;
    } else if passes_csv.exists() {
        // An earlier post's, over another window: not this window's passes.
        std::fs::remove_file(&passes_csv).map_err(|source| OutputError::Io {
            path: passes_csv.clone(),
            source,
        })?;
    }
    let json = serde_json::to_vec_pretty(s).expect("summary serialises");
    io::write_atomic(&out.join("post.json"), |w| w.write_all(&json))?;
    Ok(())
}
