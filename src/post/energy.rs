//! The energy ledger's plots: every term over time with their sum and what was supplied,
//! and the balance error, from a run's `energy.csv`.

use std::path::Path;

use super::*;

/// What the ledger holds or has dissipated: the terms its plot draws, summed against
/// what was supplied (`external_work_J`, `initial_J`, `mass_scaling_J`,
/// `contact_stiffening_J`), as named in
/// `energy.csv` (`solve::energy::LEDGER_COLUMNS`).
fn ledger_terms() -> impl Iterator<Item = &'static str> {
    crate::solve::energy::LEDGER_COLUMNS[crate::solve::energy::TERMS]
        .iter()
        .map(|c| c.name)
}

/// The energy ledger over time, `plots_dir/energy.{png,svg}` (every term, their sum and
/// what was supplied), and its balance error, `balance.{png,svg}`; none if energy.csv has
/// no time column.
pub(super) fn energy_chart(dir: &Path, plots_dir: &Path) -> Result<Vec<String>, PostError> {
    let energy = Table::read_run_series(&dir.join("energy.csv"))?;
    let Some(et) = energy.col("time_s") else {
        return Ok(Vec::new());
    };
    let mut stems = vec!["energy".to_string()];
    let terms: Vec<&str> = ledger_terms().collect();
    // Everything the system holds or has dissipated, against what was supplied: the two
    // sides of the balance.
    let mut accounted = vec![0.0; et.len()];
    for &n in &terms {
        if let Some(y) = energy.col(n) {
            for (a, v) in accounted.iter_mut().zip(y) {
                *a += v;
            }
        }
    }
    let mut supplied: Option<Vec<f64>> =
        match (energy.col("external_work_J"), energy.col("initial_J")) {
            (Some(w), Some(i)) => Some(w.iter().zip(i).map(|(a, b)| a + b).collect()),
            (Some(w), None) => Some(w.to_vec()),
            _ => None,
        };
    // Mass scaling's kinetic energy and the contact penalty's stiffening (`energy.csv` of
    // runs since their columns were added).
    for name in ["mass_scaling_J", "contact_stiffening_J"] {
        if let (Some(s), Some(ms)) = (supplied.as_mut(), energy.col(name)) {
            for (a, b) in s.iter_mut().zip(ms) {
                *a += b;
            }
        }
    }
    let mut curves: Vec<Curve> = terms
        .iter()
        .enumerate()
        .filter_map(|(i, n)| {
            energy.col(n).map(|y| {
                let width = if i < PALETTE.len() { 2 } else { 1 };
                curve(
                    n.trim_end_matches("_J"),
                    et,
                    y,
                    PALETTE[i % PALETTE.len()],
                    width,
                )
            })
        })
        .collect();
    curves.push(curve(
        "accounted (sum)",
        et,
        &accounted,
        crate::post::plot::SUM_COLOURS[0],
        3,
    ));
    if let Some(s) = &supplied {
        curves.push(curve(
            "supplied (work + initial)",
            et,
            s,
            crate::post::plot::SUM_COLOURS[1],
            1,
        ));
    }
    Chart {
        title: "energy ledger".into(),
        x_label: plot::TIME_AXIS.into(),
        y_label: "energy [J]".into(),
        curves,
    }
    .write(&plots_dir.join("energy"))?;
    if let Some(b) = energy.col("balance_error") {
        let pct: Vec<f64> = b.iter().map(|v| 100.0 * v).collect();
        Chart {
            title: "energy balance error (accounted - supplied) / max".into(),
            x_label: plot::TIME_AXIS.into(),
            y_label: "balance error [%]".into(),
            curves: vec![curve("balance error", et, &pct, PALETTE[3], 2)],
        }
        .write(&plots_dir.join("balance"))?;
        stems.push("balance".into());
    }
    Ok(stems)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every curve of the ledger's plot has a colour of its own: the eleven terms, their
    /// sum and what was supplied, read back from the SVG's polylines.
    #[test]
    fn every_ledger_curve_has_its_own_colour() {
        let dir = tempfile::tempdir().unwrap();
        let mut names: Vec<&str> = ledger_terms().collect();
        names.extend(["external_work_J", "initial_J"]);
        let mut csv = format!("time_s,{}\n", names.join(","));
        for i in 0..100 {
            let t = i as f64 * 1e-3;
            let row: Vec<String> = (0..names.len())
                .map(|k| format!("{}", (k + 1) as f64 * t * (1.0 + 0.1 * (t * 50.0).sin())))
                .collect();
            csv.push_str(&format!("{t},{}\n", row.join(",")));
        }
        std::fs::write(dir.path().join("energy.csv"), csv).unwrap();
        let plots = dir.path().join("plots");
        std::fs::create_dir(&plots).unwrap();
        energy_chart(dir.path(), &plots).unwrap();
        let svg = std::fs::read_to_string(plots.join("energy.svg")).unwrap();
        let mut colours = Vec::new();
        for poly in svg.split("<polyline").skip(1) {
            let element = &poly[..poly.find("/>").unwrap()];
            let points = element.split("points=\"").nth(1).unwrap_or("");
            if points.split_whitespace().count() < 50 {
                continue; // axes, ticks and legend swatches
            }
            let stroke = element.split("stroke=\"").nth(1).unwrap();
            colours.push(stroke[..7].to_string());
        }
        assert_eq!(colours.len(), 13, "{colours:?}");
        let mut distinct = colours.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), colours.len(), "{colours:?}");
    }
}
