//! Pass by pass: the statistics over each case's passes with their standard errors, the
//! passes paired with the reference's, a scatter study's spread, and the curves of the plots.

use super::*;

/// A scatter study's spread: for each statistic of the key blade and each energy, the mean
/// over the copies, their standard deviation (absolute and of the mean), min and max, as
/// `spread.csv` and the markdown table returned.
/// Student's t for a two-sided 95% interval with `dof` degrees of freedom (the table to
/// 10, then 1.96 + 2.5 / dof, within 0.01 of it); NaN for none.
pub fn student_t95(dof: usize) -> f64 {
    const T: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    match dof {
        0 => f64::NAN,
        1..=10 => T[dof - 1],
        _ => 1.96 + 2.5 / dof as f64,
    }
}

/// The table header's columns of the DOFs of [`Row::loads`]: `D mean | D std` each.
pub(super) fn mean_std_columns(loads: &[(String, f64, f64)]) -> String {
    loads
        .iter()
        .map(|(d, _, _)| format!("{d} mean | {d} std"))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Mean and standard error (sample std / sqrt(n)) of `v`; the error is NaN for one value.
pub(super) fn mean_se(v: &[f64]) -> [f64; 2] {
    let (mean, sd, _, _) = spread(v);
    let se = if v.len() > 1 {
        sd / (v.len() as f64).sqrt()
    } else {
        f64::NAN
    };
    [mean, se]
}

/// Over a case's passes ([`Row::passes`]), per DOF: [mean, standard error] of the passes'
/// means, then of their stds.
pub(super) fn over_passes(passes: &[Vec<[f64; 2]>]) -> Vec<[[f64; 2]; 2]> {
    let dofs = passes.first().map_or(0, Vec::len);
    (0..dofs)
        .map(|d| [0, 1].map(|s| mean_se(&passes.iter().map(|q| q[d][s]).collect::<Vec<_>>())))
        .collect()
}

/// A case's passes against the reference's, pass for pass (the k-th of each window with
/// the k-th: in a mesh study the same pass of the same blade through the same ice), per
/// DOF: [mean, standard error] of the relative difference (a mesh study, v / r - 1) or
/// the percentage (a sweep, 100 v / r) of the passes' means, then of their stds. The
/// passes' common variation (a pass that is weaker at every size) cancels in each
/// difference; what is left is the mesh's and chance's.
pub(super) fn paired(
    passes: &[Vec<[f64; 2]>],
    reference: &[Vec<[f64; 2]>],
    mesh: bool,
) -> Vec<[[f64; 2]; 2]> {
    let dofs = passes.first().map_or(0, Vec::len);
    (0..dofs)
        .map(|d| {
            [0, 1].map(|s| {
                let v: Vec<f64> = passes
                    .iter()
                    .zip(reference)
                    .map(|(q, r)| {
                        let ratio = q[d][s] / r[d][s];
                        if mesh { ratio - 1.0 } else { 100.0 * ratio }
                    })
                    .collect();
                if v.is_empty() {
                    [f64::NAN; 2]
                } else {
                    mean_se(&v)
                }
            })
        })
        .collect()
}

/// The study's table pass by pass ([`Row::passes`]): each case's mean over its passes of
/// each DOF's mean and std with their standard errors, and its difference from the
/// reference case (a mesh study's finest, a sweep's base) pass for pass ([`paired`]).
pub(super) fn pass_table(rows: &[Row], reference: usize, mesh: bool) -> String {
    let mut md = String::new();
    let counts: Vec<String> = rows
        .iter()
        .map(|r| r.passes.as_ref().map_or(0, Vec::len).to_string())
        .collect();
    let _ = writeln!(
        md,
        "\nPass by pass: each case's window holds {} whole blade passes, each seen on the blade in the ice over it (`post/passes.csv`; over a window of several passes one blade's statistics, the table's above, mix its pass with the passes it is out of the ice). Each figure is the mean over the passes of the pass's mean or std, +- its standard error (the passes' scatter / sqrt(passes)). In brackets, {}, pass for pass (the k-th pass of each window against the k-th of the reference's), the mean over the passes +- its standard error: a pass that is weaker at every size cancels in each difference. In bold, the differences these passes resolve at 95%: larger than Student's t for passes - 1 degrees of freedom times their error ({}); a difference not in bold may be chance.\n",
        counts.join(", "),
        if mesh {
            format!(
                "the difference from the finest mesh ({})",
                rows[reference].case
            )
        } else {
            format!("the case in % of the base case ({})", rows[reference].case)
        },
        {
            let mut n: Vec<usize> = rows
                .iter()
                .filter_map(|r| r.passes.as_ref().map(Vec::len))
                .collect();
            n.sort_unstable();
            n.dedup();
            n.iter()
                .map(|&p| {
                    format!(
                        "t = {} for {p} passes",
                        num(student_t95(p.saturating_sub(1)))
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    let Some(base) = &rows[reference].passes else {
        return md;
    };
    let _ = writeln!(
        md,
        "| case | passes | {} |",
        mean_std_columns(&rows[0].loads)
    );
    let _ = writeln!(md, "|---|---:|{}", "---:|---:|".repeat(rows[0].loads.len()));
    let pm = |v: f64| {
        if v.is_nan() {
            "–".to_string()
        } else {
            num(v)
        }
    };
    for r in rows {
        let Some(passes) = &r.passes else {
            continue;
        };
        let (own, against) = (over_passes(passes), paired(passes, base, mesh));
        let t = student_t95(passes.len().min(base.len()).saturating_sub(1));
        let cells: Vec<String> = own
            .iter()
            .zip(&against)
            .map(|(o, a)| {
                [0, 1]
                    .map(|s| {
                        let [v, se] = o[s];
                        let [d, dse] = a[s];
                        let (d, dse) = if mesh {
                            (100.0 * d, 100.0 * dse)
                        } else {
                            (d, dse)
                        };
                        // Resolved: away from none (mesh) or from 100% (sweep).
                        let off = if mesh { d } else { d - 100.0 };
                        let bold = if off.abs() > t * dse { "**" } else { "" };
                        let dse = if dse.is_nan() {
                            "–".to_string()
                        } else if mesh {
                            format!("{dse:.1}")
                        } else {
                            format!("{dse:.0}")
                        };
                        if mesh {
                            format!("{} +- {} ({bold}{d:+.1} +- {dse}%{bold})", num(v), pm(se))
                        } else {
                            format!("{} +- {} ({bold}{d:.0} +- {dse}%{bold})", num(v), pm(se))
                        }
                    })
                    .join(" | ")
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            r.case,
            passes.len(),
            cells.join(" | ")
        );
    }
    md
}

pub(super) fn scatter_section(
    dir: &Path,
    study: &Study,
    rows: &[Row],
) -> Result<String, PostError> {
    let mut lines: Vec<(String, String, Vec<f64>)> = Vec::new();
    for (k, (d, _)) in rows[0].detail.iter().enumerate() {
        for (j, what) in DETAIL.iter().enumerate() {
            let v = rows.iter().map(|r| r.detail[k].1[j]).collect();
            lines.push((d.clone(), what.to_string(), v));
        }
    }
    for (k, (name, _)) in rows[0].energies.iter().enumerate() {
        let v = rows.iter().map(|r| r.energies[k].1).collect();
        lines.push(("energy_J".into(), name.clone(), v));
    }
    let mut csv: Vec<[String; 8]> = Vec::new();
    let mut md = format!(
        "## Spread over the {} copies\n\nThe copies differ only in where the block starts, by {} \
         (`ice.clearance_mm` {}): what differs between them is chance, and a difference \
         between two studies' cases smaller than the spread here is not a difference. Loads: \
         {}; the peak is the largest magnitude in the window.\n\n\
         | quantity | statistic | mean | sd | sd/mean | min | max |\n|---|---|---:|---:|---:|---:|---:|\n",
        rows.len(),
        study
            .swept
            .first()
            .and_then(|(_, v)| {
                let a: f64 = v.first()?.parse().ok()?;
                let b: f64 = v.get(1)?.parse().ok()?;
                Some(format!("{:.3} nm", (b - a) * 1e6))
            })
            .unwrap_or_else(|| "a shift".into()),
        study
            .swept
            .first()
            .map_or(String::new(), |(_, v)| v.join(", ")),
        study.key_label()
    );
    for (q, what, v) in &lines {
        let (mean, sd, lo, hi) = spread(v);
        let pct = if mean != 0.0 {
            100.0 * sd / mean.abs()
        } else {
            f64::NAN
        };
        csv.push([
            q.clone(),
            what.clone(),
            v.len().to_string(),
            format!("{mean:.6e}"),
            format!("{sd:.6e}"),
            format!("{pct:.4}"),
            format!("{lo:.6e}"),
            format!("{hi:.6e}"),
        ]);
        // Enough digits to tell 0.01% from 0.4%.
        let shown = if pct >= 1.0 {
            format!("{pct:.1}%")
        } else {
            format!("{pct:.2e}%")
        };
        let _ = writeln!(
            md,
            "| {q} | {what} | {mean:.4e} | {sd:.3e} | {shown} | {lo:.4e} | {hi:.4e} |"
        );
    }
    md.push('\n');
    io::write_csv(
        &dir.join("spread.csv"),
        &[
            "quantity",
            "statistic",
            "copies",
            "mean",
            "sd",
            "sd_pct_of_mean",
            "min",
            "max",
        ],
        |c| csv.iter().try_for_each(|row| c.write_record(row)),
    )?;
    Ok(md)
}

pub(super) fn curve<'a>(label: &str, x: &'a [f64], y: &'a [f64], k: usize) -> Curve<'a> {
    Curve {
        label: label.to_string(),
        x,
        y,
        color: PALETTE[k % PALETTE.len()],
        width: 2,
    }
}
