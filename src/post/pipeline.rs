//! `icemill post`: a run directory's loads through statistics, peaks per pass, the
//! comparison with a measured series and the plots into `post/` and `report.md`.

use super::*;

/// Post-process run directory `dir`.
pub fn post(dir: &Path, opts: &PostOptions) -> Result<PostSummary, PostError> {
    let scene = Scene::load(&dir.join("scene.yaml"), &[])?;
    // The run's own summaries, where written (a killed run has no run.json yet), must be
    // whole: a report is not made from a damaged one.
    for name in ["run.json", "mesh.json"] {
        let p = dir.join(name);
        if let Ok(bytes) = std::fs::read(&p)
            && let Err(e) = serde_json::from_slice::<serde_json::Value>(&bytes)
        {
            return Err(PostError::Table {
                path: p.display().to_string(),
                message: format!("not the JSON a run writes ({e}); run the scene again"),
            });
        }
    }
    let loads_path = dir.join("loads.csv");
    if !loads_path.exists() {
        if scene.effects.propeller_contact {
            return Err(PostError::Table {
                path: loads_path.display().to_string(),
                message: "missing: the scene names `propeller_contact`, so its run writes the \
                          blade loads there from its first output row; the run directory is \
                          not a whole run"
                    .into(),
            });
        }
        if dir.join("energy.csv").exists() {
            return post_without_loads(dir, &scene, opts);
        }
    }
    let mut loads = Table::read_run_series(&loads_path)?;
    let hydrodynamic = if opts.hydrodynamic {
        Some(super::water::add_water(
            &mut loads,
            &scene,
            &dir.join("scene.yaml"),
        )?)
    } else {
        crate::solve::hydrodynamic::OpenWater::of_scene(&scene)
    };
    let shown = loads_path.display().to_string();
    let table_err = |message: String| PostError::Table {
        path: shown.clone(),
        message,
    };
    let blades = scene.propeller.blades;
    if let Some(k) = opts.key_blade.filter(|&k| k >= blades) {
        return Err(PostError::Option(format!(
            "--key-blade {k}: the propeller has blades 0 to {}",
            blades - 1
        )));
    }
    let t = loads
        .col("time_s")
        .ok_or_else(|| table_err("no `time_s` column".into()))?
        .to_vec();
    if t.len() < 2 {
        return Err(table_err(format!(
            "{} rows: at least two are needed",
            t.len()
        )));
    }
    let fs = sample_rate(&t);
    let window = opts.window.unwrap_or(scene.post.window);
    // Within a row of the loads' span: a window past them would report loads the run
    // never wrote (and one to infinity would walk passes without end).
    let row = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(window[0] < window[1])
        || !(window[0] >= t[0] - row)
        || !(window[1] <= t[t.len() - 1] + row)
    {
        return Err(PostError::Option(format!(
            "window [{}, {}] s: must be increasing and lie within the run's loads, {} to {} s (give one with --window START,END)",
            window[0],
            window[1],
            t[0],
            t[t.len() - 1]
        )));
    }
    let in_window: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= window[0] && t[i] <= window[1])
        .collect();
    if in_window.is_empty() {
        return Err(PostError::Option(format!(
            "window [{}, {}] s holds no output row",
            window[0], window[1]
        )));
    }
    // Filter every column over the whole run (the window cuts the result, so its ends
    // carry no filter transient).
    let filtered = filter_loads(&loads, fs, opts.cutoff_hz, opts.order).map_err(|source| {
        PostError::Filter {
            path: shown.clone(),
            source,
        }
    })?;
    let l = Loads {
        loads,
        filtered,
        tw: in_window.iter().map(|&i| t[i]).collect(),
        t,
        in_window,
        window,
        shown,
    };
    let stats = statistics(&l, blades)?;
    let key = match opts.key_blade {
        Some(k) => k,
        None => busiest_blade(&stats, blades),
    };
    let resultants = |dof: &str| -> Result<Vec<&[f64]>, PostError> {
        (0..blades)
            .map(|b| Ok(&l.loads.cols[l.column(&format!("blade{b}_{dof}"))?][..]))
            .collect()
    };
    let key_mean = |dof: &str| {
        stats
            .iter()
            .find(|r| r.group == format!("blade{key}") && r.dof == dof)
            .map_or(f64::NAN, |r| r.raw.mean)
    };
    let previous_window = previous_window(
        &l.t,
        window,
        &resultants("F_N")?,
        &resultants("M_Nm")?,
        (key_mean("F_N"), key_mean("M_Nm")),
    );
    let passes = {
        let cols: Vec<Vec<&[f64]>> = (0..blades)
            .map(|b| {
                DOFS.iter()
                    .map(|dof| Ok(&l.loads.cols[l.column(&format!("blade{b}_{dof}"))?][..]))
                    .collect::<Result<_, PostError>>()
            })
            .collect::<Result<_, _>>()?;
        blade_passes(&l.t, window, blades, scene.motion.rotation_rps, &cols)
    };
    let min_gap = 0.25 / scene.motion.rotation_rps;
    let peaks = peaks(&l, blades, min_gap)?;
    let pass_peaks = passes_peaks(&l, &peaks, blades)?;
    let pass_spread = pass_peaks::spread(&pass_peaks, key, blades);
    let cutoff_sensitivity = {
        let whole: Vec<[f64; 2]> = pass_peaks
            .iter()
            .filter(|p| p.blade == key && !p.cut)
            .map(|p| [p.start, p.end])
            .collect();
        pass_peaks::cutoff_sensitivity(&l.loads, key, fs, opts.order, &whole)
    };
    let Measured {
        comparison,
        peak_means,
        compared_series,
        moment_point,
    } = measured(&l, opts, key, scene.motion.advance_mps, min_gap)?;
    let out = dir.join("post");
    let plots_dir = out.join("plots");
    io::create_dir(&plots_dir)?;
    let plots = plots(dir, &plots_dir, &l, opts, key, blades, &compared_series)?;
    let geom = Geometry::of_scene(&scene);
    let contact = geom
        .as_ref()
        .and_then(|g| contact_patch(&stats, key, g.hex, scene.effects.fracture));
    let summary = PostSummary {
        scene: scene.name.clone(),
        hydrodynamic,
        hydrodynamic_added: opts.hydrodynamic,
        window_s: window,
        cutoff_hz: opts.cutoff_hz,
        order: opts.order,
        key_blade: key,
        key_blade_chosen: opts.key_blade.is_none(),
        samples: l.in_window.len(),
        stats,
        peaks,
        pass_peaks,
        pass_spread,
        cutoff_sensitivity,
        comparison,
        peak_means,
        compare: opts.compare,
        moment_point,
        previous_window,
        passes,
        removal: geom.as_ref().and_then(|g| removal(dir, &scene, window, g)),
        contact,
        plots,
    };
    write_tables(&out, &l.loads, &l.filtered, &summary)?;
    let report = report_md(dir, &scene, &summary)?;
    io::write_atomic(&dir.join("report.md"), |w| w.write_all(report.as_bytes()))?;
    Ok(summary)
}

/// A run's loads for its post: the table, every column filtered over the whole run, the
/// times, the rows in the window and their times.
pub(super) struct Loads {
    loads: Table,
    filtered: Vec<Vec<f64>>,
    t: Vec<f64>,
    in_window: Vec<usize>,
    tw: Vec<f64>,
    window: [f64; 2],
    /// The table's path, for the errors that name it.
    shown: String,
}

impl Loads {
    /// A column's values over the window.
    fn pick(&self, c: &[f64]) -> Vec<f64> {
        self.in_window.iter().map(|&i| c[i]).collect()
    }

    /// The index of a column, or an error naming the table.
    fn column(&self, name: &str) -> Result<usize, PostError> {
        self.loads
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| PostError::Table {
                path: self.shown.clone(),
                message: format!("no `{name}` column"),
            })
    }
}

/// What `--measured` gives the summary and the plots.
pub(super) struct Measured {
    comparison: Vec<Compared>,
    peak_means: Vec<PeakMeans>,
    compared_series: Vec<(String, compare::Outcome)>,
    moment_point: MomentPoint,
}

/// The statistics over the window of every blade's and the total's six DOF and
/// resultants, raw and filtered; then the friction part, the nodes in contact and the
/// moments about the spindle point where the run wrote them.
pub(super) fn statistics(l: &Loads, blades: u32) -> Result<Vec<StatRow>, PostError> {
    let groups: Vec<String> = (0..blades)
        .map(|b| format!("blade{b}"))
        .chain(["total".to_string()])
        .collect();
    let mut stats = Vec::new();
    for g in &groups {
        // The six DOF and the resultants, then the friction part of the force where the
        // run wrote it (runs before it did not).
        let friction = format!("{g}_{FRICTION}");
        let nodes = format!("{g}_{CONTACT_NODES}");
        let spindle = SPINDLE_DOFS
            .iter()
            .filter_map(|dof| l.column(&format!("{g}_{dof}")).ok().map(|k| (*dof, Ok(k))));
        for (dof, k) in DOFS
            .iter()
            .map(|dof| (*dof, l.column(&format!("{g}_{dof}"))))
            .chain(l.column(&friction).ok().map(|k| (FRICTION, Ok(k))))
            .chain(l.column(&nodes).ok().map(|k| (CONTACT_NODES, Ok(k))))
            .chain(spindle)
        {
            let k = k?;
            stats.push(StatRow {
                group: g.clone(),
                dof: dof.to_string(),
                raw: signal::stats(&l.pick(&l.loads.cols[k])).expect("window is not empty"),
                filtered: signal::stats(&l.pick(&l.filtered[k])).expect("window is not empty"),
            });
        }
    }
    Ok(stats)
}

/// The peaks of each blade's F, M (and M about the spindle point), one per pass: a pass is
/// a blade's load above a fraction of the largest on any blade, so a blade that never
/// reached the ice has none (the filter's ringing of another's is not one).
pub(super) fn peaks(l: &Loads, blades: u32, min_gap: f64) -> Result<Vec<PeakSet>, PostError> {
    let mut peaks = Vec::new();
    let spindle = l.loads.col("blade0_spindle_M_Nm").is_some();
    let dofs: &[&str] = if spindle {
        &["F_N", "M_Nm", "spindle_M_Nm"]
    } else {
        &["F_N", "M_Nm"]
    };
    let mut top = [0.0_f64; 3];
    for (d, dof) in dofs.iter().enumerate() {
        for b in 0..blades {
            let k = l.column(&format!("blade{b}_{dof}"))?;
            top[d] = l
                .pick(&l.filtered[k])
                .iter()
                .copied()
                .fold(top[d], f64::max);
        }
    }
    for b in 0..blades {
        for (d, dof) in dofs.iter().enumerate() {
            let name = format!("blade{b}_{dof}");
            let k = l.column(&name)?;
            let found = signal::passes_above(
                &l.tw,
                &l.pick(&l.filtered[k]),
                PASS_FRACTION * top[d],
                min_gap,
            );
            peaks.push(PeakSet {
                cut_at_start: found.first().is_some_and(|p| p.start <= l.tw[0]),
                cut_at_end: found.last().is_some_and(|p| p.end >= l.tw[l.tw.len() - 1]),
                peaks: found,
                column: name,
            });
        }
    }
    Ok(peaks)
}

/// Each uncut pass's peaks of every load (`post/pass_peaks.csv`), the passes found on
/// the blades' filtered forces.
pub(super) fn passes_peaks(
    l: &Loads,
    peaks: &[PeakSet],
    blades: u32,
) -> Result<Vec<pass_peaks::PassPeaks>, PostError> {
    let force = |b: u32| {
        let name = format!("blade{b}_F_N");
        peaks
            .iter()
            .find(|p| p.column == name)
            .expect("a force per blade")
    };
    let passes: Vec<Vec<signal::Peak>> = (0..blades).map(|b| force(b).peaks.clone()).collect();
    let cut: Vec<(bool, bool)> = (0..blades)
        .map(|b| (force(b).cut_at_start, force(b).cut_at_end))
        .collect();
    let series: Vec<Vec<Option<Vec<f64>>>> = (0..blades)
        .map(|b| {
            pass_peaks::LOADS
                .iter()
                .map(|name| {
                    l.column(&format!("blade{b}_{name}"))
                        .ok()
                        .map(|k| l.pick(&l.filtered[k]))
                })
                .collect()
        })
        .collect();
    let raw: Vec<Vec<f64>> = (0..blades)
        .map(|b| Ok(l.pick(&l.loads.cols[l.column(&format!("blade{b}_F_N"))?])))
        .collect::<Result<_, PostError>>()?;
    Ok(pass_peaks::of_passes(&l.tw, &passes, &cut, &series, &raw))
}

/// What `--measured` compares: the moment point (by default the spindle point where the
/// run wrote it; the centre for an LS-DYNA rcforc, whose moments are about the origin),
/// and each measured column against the run's, like with like.
pub(super) fn measured(
    l: &Loads,
    opts: &PostOptions,
    key: u32,
    advance_mps: f64,
    min_gap: f64,
) -> Result<Measured, PostError> {
    let (mut comparison, mut peak_means, mut compared_series) =
        (Vec::new(), Vec::new(), Vec::new());
    // An LS-DYNA rcforc gives its moments about the origin, taken here about the centre.
    let rcforc = match &opts.measured {
        Some(path) => lsdyna::read_rcforc_if(path)?,
        None => None,
    };
    if rcforc.is_some() && opts.moment_point == Some(MomentPoint::Spindle) {
        return Err(PostError::Option(format!(
            "--measured {}: an LS-DYNA rcforc's moments are compared about the propeller centre; leave out --moment-point spindle",
            opts.measured
                .as_ref()
                .expect("an rcforc is measured")
                .display()
        )));
    }
    let moment_point = opts.moment_point.unwrap_or(
        if rcforc.is_none() && l.loads.col(&format!("blade{key}_spindle_M_Nm")).is_some() {
            MomentPoint::Spindle
        } else {
            MomentPoint::Centre
        },
    );
    if let Some(path) = &opts.measured {
        let m = match &rcforc {
            Some(rc) => lsdyna::rcforc_loads(path, rc, key, advance_mps)?,
            None => read_measured(path, &l.loads, key, moment_point)?,
        };
        for (name, mt, my) in &m {
            let k = l.column(name)?;
            let found = compare::compare(
                name,
                path,
                compare::Series {
                    t: &l.t,
                    y: &l.loads.cols[k],
                },
                compare::Series { t: mt, y: my },
                l.window,
                opts.compare,
                compare::Filter {
                    cutoff_hz: opts.cutoff_hz,
                    order: opts.order,
                },
                min_gap,
            )?;
            comparison.extend(found.pairs.iter().cloned());
            peak_means.extend(found.means.clone());
            compared_series.push((name.clone(), found));
        }
    }

    Ok(Measured {
        comparison,
        peak_means,
        compared_series,
        moment_point,
    })
}

/// The key blade's six DOF raw and filtered, every blade's filtered, the ledger, and each
/// comparison with its peaks.
pub(super) fn plots(
    dir: &Path,
    plots_dir: &Path,
    l: &Loads,
    opts: &PostOptions,
    key: u32,
    blades: u32,
    compared_series: &[(String, compare::Outcome)],
) -> Result<Vec<String>, PostError> {
    let mut plots = Vec::new();
    for dof in DOFS {
        let k = l.column(&format!("blade{key}_{dof}"))?;
        let (raw, fil) = (l.pick(&l.loads.cols[k]), l.pick(&l.filtered[k]));
        let stem = format!("blade{key}_{}", dof_stem(dof));
        Chart {
            title: format!("blade {key} (key blade): {}", dof_title(dof)),
            x_label: plot::TIME_AXIS.into(),
            y_label: dof_axis(dof),
            curves: vec![
                curve("raw", &l.tw, &raw, PALETTE[7], 1),
                curve(
                    &format!("filtered ({} Hz, order {})", opts.cutoff_hz, opts.order),
                    &l.tw,
                    &fil,
                    PALETTE[0],
                    2,
                ),
            ],
        }
        .write(&plots_dir.join(&stem))?;
        plots.push(stem);
        let series: Vec<(String, Vec<f64>)> = (0..blades)
            .map(|b| -> Result<_, PostError> {
                Ok((
                    format!("blade {b}"),
                    l.pick(&l.filtered[l.column(&format!("blade{b}_{dof}"))?]),
                ))
            })
            .collect::<Result<_, _>>()?;
        let stem = format!("blades_{}", dof_stem(dof));
        Chart {
            title: format!("all blades, filtered: {}", dof_title(dof)),
            x_label: plot::TIME_AXIS.into(),
            y_label: dof_axis(dof),
            curves: series
                .iter()
                .enumerate()
                .map(|(b, (label, y))| curve(label, &l.tw, y, PALETTE[b % PALETTE.len()], 2))
                .collect(),
        }
        .write(&plots_dir.join(&stem))?;
        plots.push(stem);
    }
    plots.extend(energy_chart(dir, &plots_dir)?);
    for (name, c) in compared_series {
        let stem = format!("comparison_{name}");
        let treated = match opts.compare {
            compare::Compare::Filtered => {
                format!(
                    "both filtered ({} Hz, order {})",
                    opts.cutoff_hz, opts.order
                )
            }
            compare::Compare::Raw => "both raw".to_string(),
        };
        let at = |p: &[signal::Peak]| -> (Vec<f64>, Vec<f64>) {
            p.iter().map(|p| (p.time, p.value)).unzip()
        };
        let (mpt, mpy) = at(&c.measured_peaks);
        let (spt, spy) = at(&c.simulated_peaks);
        Chart {
            title: format!("{name}: measured and simulated, {treated}"),
            x_label: plot::TIME_AXIS.into(),
            y_label: plot::axis_label(name),
            curves: vec![
                curve("measured", &c.measured.0, &c.measured.1, PALETTE[3], 2),
                curve("simulated", &c.simulated.0, &c.simulated.1, PALETTE[0], 2),
                curve("measured peaks", &mpt, &mpy, PALETTE[3], 1),
                curve("simulated peaks", &spt, &spy, PALETTE[0], 1),
            ],
        }
        .write(&plots_dir.join(&stem))?;
        plots.push(stem);
    }

    Ok(plots)
}
