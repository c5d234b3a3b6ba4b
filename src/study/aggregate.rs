//! A study's table, report and plots from its rows: the plan (the reference and the
//! checks every row takes), `study.csv`, `study.md`, and the mesh study's or the sweep's plots.

use super::*;

/// Aggregate the finished cases of the study in `dir`: study.csv, plots, study.md.
pub fn aggregate(dir: &Path, study: &Study) -> Result<(Vec<Row>, Vec<String>), PostError> {
    let (rows, missing) = collect_rows(dir, study)?;
    if rows.is_empty() {
        return Err(PostError::Option(format!(
            "{}: no case has finished yet ({} missing)",
            dir.display(),
            missing.len()
        )));
    }
    let plan = Plan::new(study, rows);
    write_table(dir, &plan)?;
    let plots = dir.join("plots");
    io::create_dir(&plots)?;
    let mut md = markdown(dir, study, &plan, &missing)?;
    let names = if plan.mesh {
        mesh_plots(dir, study, &plan, &plots)?
    } else {
        sweep_plots(dir, study, &plan, &plots)?
    };
    let _ = writeln!(md, "## Plots\n");
    for n in &names {
        let _ = writeln!(md, "![{n}](plots/{n}.png)\n");
    }
    io::write_atomic(&dir.join("study.md"), |w| w.write_all(md.as_bytes()))?;
    Ok((plan.rows, missing))
}

/// What a study's table and report are made of: the finished cases' rows, the one the
/// others are compared with (the finest mesh, or a sweep's base case), and the checks that
/// every row can take (its columns are in the table only then).
pub(super) struct Plan {
    rows: Vec<Row>,
    reference: usize,
    mesh: bool,
    steady_check: bool,
    removal_check: bool,
    contact_check: bool,
    pass_check: bool,
    header: Vec<String>,
}

/// The difference of v from r as a fraction of r (NaN when r is 0).
pub(super) fn rel(v: f64, r: f64) -> f64 {
    if r != 0.0 { v / r - 1.0 } else { f64::NAN }
}

impl Plan {
    fn new(study: &Study, rows: Vec<Row>) -> Plan {
        let mesh = study.kind == "mesh";
        // Reference: the finest mesh, or the base case of a sweep.
        let reference = if mesh {
            rows.iter()
                .enumerate()
                .min_by(|a, b| a.1.element_size_mm.total_cmp(&b.1.element_size_mm))
                .map_or(0, |(i, _)| i)
        } else {
            base_index(study, &rows)
        };
        let mut header: Vec<String> = vec!["case".into()];
        header.extend(study.swept.iter().map(|(p, _)| p.clone()));
        header.extend(
            [
                "element_size_mm",
                "hexes",
                "cohesive",
                "steps",
                "wall_s",
                "predicted_s",
                "peak_rss_mb",
                "grind_ns_per_hex_step",
            ]
            .map(String::from),
        );
        let ref_label = if mesh { "vs_finest" } else { "pct_of_base" };
        for (d, _, _) in &rows[0].loads {
            header.extend([
                format!("{d}_mean"),
                format!("{d}_std"),
                format!("{d}_mean_{ref_label}"),
                format!("{d}_std_{ref_label}"),
            ]);
        }
        // The steady-milling check, where every case's post made it.
        let steady_check = rows.iter().all(|r| r.previous.is_some());
        if steady_check {
            header.extend(["previous_window_F_pct", "previous_window_M_pct"].map(String::from));
        }
        let removal_check = rows.iter().all(|r| r.removal.is_some());
        if removal_check {
            header.extend(["eroded_share", "reach_share"].map(String::from));
        }
        let contact_check = rows.iter().all(|r| r.contact.is_some());
        if contact_check {
            header.extend(["contact_area_m2", "contact_pressure_pa"].map(String::from));
        }
        // Pass by pass, where every case's window holds two whole passes or more.
        let pass_check = rows.iter().all(|r| r.passes.is_some());
        if pass_check {
            header.push("passes".into());
            for (d, _, _) in &rows[0].loads {
                for stat in ["mean", "std"] {
                    header.extend([
                        format!("{d}_pass_{stat}"),
                        format!("{d}_pass_{stat}_se"),
                        format!("{d}_pass_{stat}_{ref_label}"),
                        format!("{d}_pass_{stat}_{ref_label}_se"),
                    ]);
                }
            }
        }
        Plan {
            rows,
            reference,
            mesh,
            steady_check,
            removal_check,
            contact_check,
            pass_check,
            header,
        }
    }
}

/// `study.csv`: one row per finished case.
pub(super) fn write_table(dir: &Path, plan: &Plan) -> Result<(), PostError> {
    let Plan {
        rows,
        reference,
        mesh,
        steady_check,
        removal_check,
        contact_check,
        pass_check,
        ..
    } = plan;
    let (reference, mesh) = (*reference, *mesh);
    let (steady_check, removal_check, contact_check, pass_check) =
        (*steady_check, *removal_check, *contact_check, *pass_check);
    let header: Vec<&str> = plan.header.iter().map(String::as_str).collect();
    io::write_csv(&dir.join("study.csv"), &header, |c| {
        for r in rows {
            let mut row = vec![r.case.clone()];
            row.extend(r.values.iter().cloned());
            row.extend([
                format!("{:.4}", r.element_size_mm),
                r.hexes.to_string(),
                r.cohesive.to_string(),
                r.steps.to_string(),
                format!("{:.3}", r.wall_s),
                r.predicted_s.map_or(String::new(), |p| format!("{p:.3}")),
                format!("{:.1}", r.peak_rss_mb),
                format!("{:.1}", r.grind_ns),
            ]);
            for (k, (_, m, s)) in r.loads.iter().enumerate() {
                let (_, rm, rs) = rows[reference].loads[k];
                let (a, b) = if mesh {
                    (rel(*m, rm), rel(*s, rs))
                } else {
                    (100.0 * m / rm, 100.0 * s / rs)
                };
                row.extend([
                    format!("{m:.6e}"),
                    format!("{s:.6e}"),
                    format!("{a:.6}"),
                    format!("{b:.6}"),
                ]);
            }
            if let (true, Some([f, m])) = (steady_check, r.previous) {
                row.extend([format!("{:.4}", 100.0 * f), format!("{:.4}", 100.0 * m)]);
            }
            if let (true, Some([e, a])) = (removal_check, r.removal) {
                row.extend([format!("{e:.6}"), format!("{a:.6}")]);
            }
            if let (true, Some([a, p])) = (contact_check, r.contact) {
                row.extend([format!("{a:.6e}"), format!("{p:.6e}")]);
            }
            if let (true, Some(passes)) = (pass_check, &r.passes) {
                row.push(passes.len().to_string());
                let base = rows[reference].passes.as_deref().unwrap_or_default();
                let (own, against) = (over_passes(passes), paired(passes, base, mesh));
                for (o, a) in own.iter().zip(&against) {
                    for s in 0..2 {
                        row.extend(
                            [o[s][0], o[s][1], a[s][0], a[s][1]].map(|v| format!("{v:.6e}")),
                        );
                    }
                }
            }
            c.write_record(&row)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// `study.md` up to its plots: what was run and over which window, the table, and the
/// notes of each check.
pub(super) fn markdown(
    dir: &Path,
    study: &Study,
    plan: &Plan,
    missing: &[String],
) -> Result<String, PostError> {
    let (rows, reference, mesh, pass_check) =
        (&plan.rows, plan.reference, plan.mesh, plan.pass_check);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# icemill {} study: {}\n",
        study.kind,
        study.scene.display()
    );
    let passes = study.window_passes.unwrap_or(1);
    let _ = writeln!(
        md,
        "{} of {} cases finished{}. Loads: {} over each case's window{}. Table: `study.csv`.\n",
        rows.len(),
        study.cases.len(),
        if missing.is_empty() {
            String::new()
        } else {
            format!(" (missing: {})", missing.join(", "))
        },
        study.key_label(),
        match (study.window_revolutions, study.window_advance_mm) {
            (Some([a, b]), _) => format!(
                ": revolutions {} to {} of the propeller, {a}/n to {b}/n s at n rps, so every case is seen over the same blade angles",
                num(a),
                num(b)
            ),
            (None, Some(mm)) => format!(
                ": {}, 1/(Z n) s at the blades' phase of t = 0, the one centred nearest the time the propeller has advanced {} mm (so every case is seen over one pass, at the same blade angles, with the propeller at the same place in the ice within half a chip, V/(2 Z n)){}",
                if passes > 1 {
                    "from the blade pass"
                } else {
                    "one blade pass"
                },
                num(mm),
                if passes > 1 {
                    format!(", and the {} passes after it", passes - 1)
                } else {
                    String::new()
                }
            ),
            (None, None) if study.window_steady.is_some() => format!(
                ": blade {} of steady milling, 1/(Z n) s each at the blades' phase of t = 0, counted from the first to start once the disc is into the ice by the blades' depth in the cut radii (with the clearance), so no case is seen over its entry",
                {
                    let first = study.window_steady.unwrap_or(1);
                    if passes > 1 {
                        format!("passes {first} to {}", first + passes - 1)
                    } else {
                        format!("pass {first}")
                    }
                }
            ),
            (None, None) => String::new(),
        }
    );
    let _ = writeln!(
        md,
        "| case | h [mm] | hexes | steps | wall [s] | predicted [s] | peak MB | ns/hex-step | {} |",
        mean_std_columns(&rows[0].loads)
    );
    let _ = writeln!(
        md,
        "|---|---:|---:|---:|---:|---:|---:|---:|{}",
        "---:|---:|".repeat(rows[0].loads.len())
    );
    for r in rows {
        let loads: Vec<String> = r
            .loads
            .iter()
            .enumerate()
            .map(|(k, (_, m, s))| {
                let (_, rm, rs) = rows[reference].loads[k];
                if mesh {
                    format!(
                        "{} ({:+.1}%) | {} ({:+.1}%)",
                        num(*m),
                        100.0 * rel(*m, rm),
                        num(*s),
                        100.0 * rel(*s, rs)
                    )
                } else {
                    format!(
                        "{} ({:.0}%) | {} ({:.0}%)",
                        num(*m),
                        100.0 * m / rm,
                        num(*s),
                        100.0 * s / rs
                    )
                }
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {:.2} | {} | {} | {:.1} | {} | {:.0} | {:.0} | {} |",
            r.case,
            r.element_size_mm,
            r.hexes,
            r.steps,
            r.wall_s,
            r.predicted_s.map_or("–".into(), |p| format!("{p:.1}")),
            r.peak_rss_mb,
            r.grind_ns,
            loads.join(" | ")
        );
    }
    let resumed: Vec<String> = rows
        .iter()
        .filter_map(|r| {
            r.resumed_at_s
                .map(|t| format!("{} (at t = {t:.4} s)", r.case))
        })
        .collect();
    if !resumed.is_empty() {
        let _ = writeln!(
            md,
            "\nResumed from a checkpoint: {}. Their wall times are the whole run's: the \
             time before the checkpoint plus the time after it.",
            resumed.join(", ")
        );
    }
    if pass_check {
        let _ = write!(md, "{}", pass_table(rows, reference, mesh));
    }
    md.push_str(&check_notes(study, plan));
    let _ = writeln!(
        md,
        "\nPercentages: {}.\n",
        if mesh {
            format!("difference from the finest mesh ({})", rows[reference].case)
        } else {
            format!("of the base case ({})", rows[reference].case)
        }
    );
    if study.kind == "scatter" {
        md.push_str(&scatter_section(dir, study, rows)?);
    }
    Ok(md)
}

/// The notes of the checks every case took: steady milling (the window before each
/// case's), the key blade's contact and the ice removed.
pub(super) fn check_notes(study: &Study, plan: &Plan) -> String {
    let (rows, steady_check, contact_check, removal_check) = (
        &plan.rows,
        plan.steady_check,
        plan.contact_check,
        plan.removal_check,
    );
    let mut md = String::new();
    if steady_check {
        let of = |r: &Row| {
            let [f, m] = r.previous.expect("checked");
            let apart = (f - 1.0).abs().max((m - 1.0).abs());
            (
                format!("{} {:.0}% / {:.0}%", r.case, 100.0 * f, 100.0 * m),
                apart.is_nan() || apart > STEADY_TOLERANCE,
            )
        };
        let all: Vec<(String, bool)> = rows.iter().map(of).collect();
        let unsteady: Vec<&str> = rows
            .iter()
            .zip(&all)
            .filter(|(_, (_, u))| *u)
            .map(|(r, _)| r.case.as_str())
            .collect();
        let _ = writeln!(
            md,
            "\nSteady milling, the window before each case's (the same length): its busiest blade's mean F / M, % of the key blade's over the window: {}. {}",
            all.iter()
                .map(|(s, _)| s.as_str())
                .collect::<Vec<_>>()
                .join("; "),
            if unsteady.is_empty() {
                format!(
                    "Every case within {:.0}%: each window repeats the one before, as steady milling does.",
                    100.0 * STEADY_TOLERANCE
                )
            } else {
                format!(
                    "**Not steady (more than {:.0}% apart): {}**: a transient (the blades' entry, or the propeller leaving the ice) is in the window or the one before, so these cases compare the transient, not the swept field.{}",
                    100.0 * STEADY_TOLERANCE,
                    unsteady.join(", "),
                    if study.window_steady == Some(1) {
                        " Each window here is the first pass after full engagement, so the pass before it may begin in the entry by construction: there the flag says that the pass before is the entry's, not the window; `--window-steady 2` sets the check between two passes of steady milling."
                    } else {
                        ""
                    }
                )
            }
        );
    }
    if contact_check {
        let all: Vec<String> = rows
            .iter()
            .map(|r| {
                let [a, p] = r.contact.expect("checked");
                format!("{} {} cm^2, {} kPa", r.case, num(a * 1e4), num(p * 1e-3))
            })
            .collect();
        let _ = writeln!(
            md,
            "\nThe key blade's contact over the window: its nominal area (its mean ice nodes in contact, a quarter hex face each with fracture) and mean pressure (its mean force over that area): {}.",
            all.join("; ")
        );
    }
    if removal_check {
        let all: Vec<String> = rows
            .iter()
            .map(|r| {
                let [e, a] = r.removal.expect("checked");
                format!("{} {:.2} / {:.2}", r.case, e, a)
            })
            .collect();
        let _ = writeln!(
            md,
            "\nIce removed over the window, of the ice the disc swept: eroded / reached by the blades' sections (the rest lies between the bands the blades cut, a chip apart): {}.",
            all.join("; ")
        );
    }
    md
}

/// A mesh study's plots: each load's mean and std against the element size, the error of
/// the mean against wall time, and the key blade's force over each case's window.
pub(super) fn mesh_plots(
    dir: &Path,
    study: &Study,
    plan: &Plan,
    plots: &Path,
) -> Result<Vec<String>, PostError> {
    let (rows, reference) = (&plan.rows, plan.reference);
    let mut names = Vec::new();
    let x: Vec<f64> = rows.iter().map(|r| r.element_size_mm).collect();
    for (k, (d, _, _)) in rows[0].loads.iter().enumerate() {
        let means: Vec<f64> = rows.iter().map(|r| r.loads[k].1).collect();
        let stds: Vec<f64> = rows.iter().map(|r| r.loads[k].2).collect();
        let stem = format!("mesh_{d}");
        Chart {
            title: format!("{} {d} against the element size", study.key_label()),
            x_label: "element size [mm]".into(),
            y_label: crate::post::plot::axis_label(d),
            curves: vec![
                curve("mean", &x, &means, 0),
                curve("standard deviation", &x, &stds, 1),
            ],
        }
        .write(&plots.join(&stem))?;
        names.push(stem);
    }
    let wall: Vec<f64> = rows.iter().map(|r| r.wall_s).collect();
    let errs: Vec<Vec<f64>> = (0..rows[0].loads.len())
        .map(|k| {
            rows.iter()
                .map(|r| 100.0 * rel(r.loads[k].1, rows[reference].loads[k].1).abs())
                .collect()
        })
        .collect();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| wall[a].total_cmp(&wall[b]));
    let wall_sorted: Vec<f64> = order.iter().map(|&i| wall[i]).collect();
    let errs_sorted: Vec<Vec<f64>> = errs
        .iter()
        .map(|e| order.iter().map(|&i| e[i]).collect())
        .collect();
    let curves = rows[0]
        .loads
        .iter()
        .enumerate()
        .map(|(k, (d, _, _))| curve(&format!("{d} mean"), &wall_sorted, &errs_sorted[k], k))
        .collect();
    Chart {
        title: "error of the mean load against the finest mesh, against wall time".into(),
        x_label: "wall time [s]".into(),
        y_label: "|difference from the finest| [%]".into(),
        curves,
    }
    .write(&plots.join("mesh_error_vs_time"))?;
    names.push("mesh_error_vs_time".into());
    // The key blade's force over each case's window, raw (thin) and filtered (thick),
    // every size overlaid in its own colour.
    let mut series = Vec::new();
    for r in rows {
        let cd = dir.join("cases").join(&r.case);
        let [w0, w1] = Scene::load(&cd.join("scene.yaml"), &[])?.post.window;
        let name = format!("blade{}_F_N", r.key_blade);
        let mut pair = Vec::new();
        for t in [
            crate::post::Table::read(&cd.join("loads.csv"))?,
            crate::post::filtered_table(&cd)?,
        ] {
            if let (Some(tt), Some(f)) = (t.col("time_s"), t.col(&name)) {
                let (x, y): (Vec<f64>, Vec<f64>) = tt
                    .iter()
                    .zip(f)
                    .filter(|(t, _)| (w0..=w1).contains(*t))
                    .map(|(&t, &f)| (t, f))
                    .unzip();
                pair.push((x, y));
            }
        }
        series.push((r.case.clone(), pair));
    }
    let mut curves = Vec::new();
    for (j, (case, pair)) in series.iter().enumerate() {
        for ((x, y), (what, width)) in pair.iter().zip([("raw", 1), ("filtered", 3)]) {
            curves.push(Curve {
                width,
                ..curve(&format!("{case} {what}"), x, y, j)
            });
        }
    }
    Chart {
        title: format!(
            "{} resultant force over the window, raw and filtered",
            study.key_label()
        ),
        x_label: crate::post::plot::TIME_AXIS.into(),
        y_label: "F [N]".into(),
        curves,
    }
    .write(&plots.join("mesh_force_over_time"))?;
    names.push("mesh_force_over_time".into());
    Ok(names)
}

/// A sweep's plots: each load's mean and std, % of the base case, against the first swept
/// field (one curve per combination of the others), and the key blade's force over the
/// rotation angle.
pub(super) fn sweep_plots(
    dir: &Path,
    study: &Study,
    plan: &Plan,
    plots: &Path,
) -> Result<Vec<String>, PostError> {
    let (rows, reference) = (&plan.rows, plan.reference);
    let mut names = Vec::new();
    // Percent of the base case against the first swept field, one curve per
    // combination of the others.
    let first = &study.swept[0];
    let x_of = |r: &Row| r.values[0].parse::<f64>().unwrap_or(f64::NAN);
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let rest = study.swept[1..]
            .iter()
            .zip(&r.values[1..])
            .map(|((p, _), v)| format!("{}={v}", p.rsplit('.').next().unwrap_or(p)))
            .collect::<Vec<_>>()
            .join(", ");
        match groups.iter_mut().find(|g| g.0 == rest) {
            Some(g) => g.1.push(i),
            None => groups.push((rest, vec![i])),
        }
    }
    for (k, (d, _, _)) in rows[0].loads.iter().enumerate() {
        for (what, pick) in [("mean", 1usize), ("std", 2)] {
            let series: Vec<(String, Vec<f64>, Vec<f64>)> = groups
                .iter()
                .map(|(label, idx)| {
                    let x: Vec<f64> = idx.iter().map(|&i| x_of(&rows[i])).collect();
                    let y: Vec<f64> = idx
                        .iter()
                        .map(|&i| {
                            let (v, r) = if pick == 1 {
                                (rows[i].loads[k].1, rows[reference].loads[k].1)
                            } else {
                                (rows[i].loads[k].2, rows[reference].loads[k].2)
                            };
                            100.0 * v / r
                        })
                        .collect();
                    (label.clone(), x, y)
                })
                .collect();
            let stem = format!("sweep_{d}_{what}");
            Chart {
                title: format!("{} {d} {what}, % of the base case", study.key_label()),
                x_label: first.0.clone(),
                y_label: format!("{what} [% of base]"),
                curves: series
                    .iter()
                    .enumerate()
                    .map(|(j, (label, x, y))| {
                        let l = if label.is_empty() {
                            what.to_string()
                        } else {
                            label.clone()
                        };
                        curve(&l, x, y, j)
                    })
                    .collect(),
            }
            .write(&plots.join(&stem))?;
            names.push(stem);
        }
    }
    // The key blade's filtered force over the rotation angle, every case overlaid.
    let mut series = Vec::new();
    for r in rows {
        let cd = dir.join("cases").join(&r.case);
        let scene = Scene::load(&cd.join("scene.yaml"), &[])?;
        let t = crate::post::filtered_table(&cd)?;
        let name = format!("blade{}_F_N", r.key_blade);
        if let (Some(tt), Some(f)) = (t.col("time_s"), t.col(&name)) {
            let deg: Vec<f64> = tt
                .iter()
                .map(|v| 360.0 * scene.motion.rotation_rps * v)
                .collect();
            series.push((r.case.clone(), deg, f.to_vec()));
        }
    }
    Chart {
        title: format!(
            "{} resultant force (filtered) over the rotation angle",
            study.key_label()
        ),
        x_label: "rotation angle [deg]".into(),
        y_label: "F [N]".into(),
        curves: series
            .iter()
            .enumerate()
            .map(|(j, (l, x, y))| curve(l, x, y, j))
            .collect(),
    }
    .write(&plots.join("sweep_force_over_angle"))?;
    names.push("sweep_force_over_angle".into());
    Ok(names)
}
