//! `report.md`: the run in one page (scene, mesh and cost, statistics, peaks, energy
//! balance, the plots embedded), written by `icemill post`.

use std::fmt::Write as _;
use std::path::Path;

use super::*;

/// `report.md`: scene, mesh and cost, statistics, peaks, energy balance, plots; one
/// function per section.
pub(super) fn report_md(dir: &Path, scene: &Scene, s: &PostSummary) -> Result<String, PostError> {
    let mut r = String::new();
    run_header(&mut r, dir, scene, s);
    if !s.stats.is_empty() {
        loads_section(&mut r, scene, s);
        window_notes(&mut r, scene, s);
        blades_and_peaks(&mut r, scene, s);
        spread_sections(&mut r, s);
        comparison_section(&mut r, s);
    }
    // Straight after the header when there are no loads, after a section's table else.
    plots_section(&mut r, s, if s.stats.is_empty() { "" } else { "\n" });
    Ok(r)
}

/// The plots, embedded, the heading after `lead`.
fn plots_section(r: &mut String, s: &PostSummary, lead: &str) {
    let _ = writeln!(r, "{lead}## Plots\n");
    for p in &s.plots {
        let _ = writeln!(r, "![{p}](post/plots/{p}.png)\n");
    }
}

/// The scene, the mesh, the run's cost, its energy at the end, its balance and its warnings.
fn run_header(r: &mut String, dir: &Path, scene: &Scene, s: &PostSummary) {
    let json = |name: &str| -> Option<serde_json::Value> {
        serde_json::from_slice(&std::fs::read(dir.join(name)).ok()?).ok()
    };
    let run = json("run.json");
    let mesh = json("mesh.json");
    let _ = writeln!(r, "# icemill report: {}\n", scene.name);
    let _ = writeln!(
        r,
        "Effects: {}. Propeller: {} blades, D = {:.0} mm, {} rps, advance {} m/s; cutting depth {:.1} mm.\n",
        scene.effects.names().join(", "),
        scene.propeller.blades,
        scene.propeller.diameter * 1e3,
        scene.motion.rotation_rps,
        scene.motion.advance_mps,
        scene.ice.cutting_depth * 1e3
    );
    if let Some(w) = &s.hydrodynamic {
        let how = if s.hydrodynamic_added {
            "added by `icemill post --hydrodynamic` to a run solved without it"
        } else {
            "`hydrodynamic_load`"
        };
        let _ = writeln!(
            r,
            "The blades' loads include the water's ({how}): the B-series' open-water thrust {:.2} N and torque {:.3} N m at J = {:.3} (K_T {:.4}, K_Q {:.5}, water {} kg/m3), shared by the {} blades, each share at {:.1} mm on the blade's spindle axis; the ice's blockage of the flow is left out.\n",
            w.thrust_n,
            w.torque_nm,
            w.advance_ratio,
            w.kt,
            w.kq,
            w.water_density_kgpm3,
            w.blades,
            w.radius_m * 1e3
        );
    }
    if let Some(m) = &mesh {
        let i = &m["ice"];
        let _ = writeln!(
            r,
            "Mesh ({}): {} hexes ({} x {} x {}), {} nodes, {} cohesive elements.\n",
            m["mesh_size"].as_str().unwrap_or("?"),
            i["hexes"],
            i["elements_per_axis"][0],
            i["elements_per_axis"][1],
            i["elements_per_axis"][2],
            i["nodes"],
            i["cohesive_elements"]
        );
    }
    if let Some(j) = &run {
        let f = |k: &str| j[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            r,
            "Cost: {} steps to t = {:.4} s in {:.1} s wall ({:.0} ns per hex-step; propeller contact {:.0}%, ice-ice contact {:.0}% of it); {} field frames (each {:.1} ms of the time loop, {:.0} ms of the writer thread meanwhile).\n",
            j["steps"],
            f("end_time_s"),
            f("wall_s"),
            f("grind_ns_per_hex"),
            100.0 * f("contact_share"),
            100.0 * f("ice_contact_share"),
            j["frames"],
            f("frame_ms"),
            f("frame_writer_ms")
        );
        let l = &j["final_ledger"];
        let g = |k: &str| l[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            r,
            "Energy at the end: external work {} J; kinetic {}, plastic {}, fracture {}, friction {}, hourglass {}, eroded {} J. Eroded hexes {}, deleted cohesive elements {}.\n",
            num(g("external_work")),
            num(g("kinetic")),
            num(g("plastic")),
            num(g("fracture")),
            num(g("friction")),
            num(g("hourglass")),
            num(g("eroded")),
            j["eroded_hexes"],
            j["deleted_cohesive"]
        );
        if let Some((end, worst, at)) = balance(dir) {
            let _ = writeln!(
                r,
                "Energy balance error (what the ledger accounts for against the work supplied): {:+.3}% at the end; the largest, {:+.3}%, at t = {} s.\n",
                100.0 * end,
                100.0 * worst,
                num(at)
            );
        }
        if let Some(w) = j["warnings"].as_array().filter(|w| !w.is_empty()) {
            let _ = writeln!(r, "Warnings of the run:\n");
            for x in w {
                let _ = writeln!(r, "- {}", x.as_str().unwrap_or(""));
            }
            let _ = writeln!(r);
        }
    }
}

/// The loads over the window: the key blade's statistics (and all blades' together when another carried load).
fn loads_section(r: &mut String, scene: &Scene, s: &PostSummary) {
    let _ = writeln!(
        r,
        "## Loads over t = {} to {} s ({} samples; filtered: zero-phase Butterworth, {} Hz, order {})\n",
        s.window_s[0], s.window_s[1], s.samples, s.cutoff_hz, s.order
    );
    let key = format!("blade{}", s.key_blade);
    // The sum of all blades is news only when another blade than the key one carried load.
    let loaded = (0..scene.propeller.blades)
        .filter(|b| {
            s.stats
                .iter()
                .any(|x| x.group == format!("blade{b}") && x.dof == "F_N" && x.raw.max > 0.0)
        })
        .count();
    let groups: &[&str] = if loaded > 1 {
        &[key.as_str(), "total"]
    } else {
        &[key.as_str()]
    };
    for &group in groups {
        let _ = writeln!(
            r,
            "### {}\n",
            if group == "total" {
                "All blades together".to_string()
            } else {
                format!(
                    "Key blade ({group}{})",
                    if s.key_blade_chosen {
                        ": the blade that carries the most load over the window"
                    } else {
                        ""
                    }
                )
            }
        );
        let _ = writeln!(
            r,
            "| DOF | mean | std | max | min | filtered mean | filtered std | filtered max |"
        );
        let _ = writeln!(r, "|---|---:|---:|---:|---:|---:|---:|---:|");
        for row in s.stats.iter().filter(|x| x.group == group) {
            let _ = writeln!(
                r,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                row.dof,
                num(row.raw.mean),
                num(row.raw.std),
                num(row.raw.max),
                num(row.raw.min),
                num(row.filtered.mean),
                num(row.filtered.std),
                num(row.filtered.max)
            );
        }
        let _ = writeln!(r);
    }
    if loaded <= 1 {
        let _ = writeln!(
            r,
            "{}: the sum of all blades is the key blade's loads.\n",
            if loaded == 0 {
                "No blade carried load over the window"
            } else {
                "Only the key blade carried load over the window"
            }
        );
    }
}

/// What the window holds: the window before it (steady milling), its passes, the key blade's contact and the ice removed.
fn window_notes(r: &mut String, scene: &Scene, s: &PostSummary) {
    if let Some(p) = &s.previous_window {
        let apart = (p.f_ratio - 1.0).abs().max((p.m_ratio - 1.0).abs());
        let _ = writeln!(
            r,
            "The window before, t = {} to {} s (the same length): its busiest blade, blade {}, carried a mean force of {} N and moment of {} N m, {:.0}% and {:.0}% of the key blade's over the window. {}\n",
            num(p.window_s[0]),
            num(p.window_s[1]),
            p.blade,
            num(p.f_mean),
            num(p.m_mean),
            100.0 * p.f_ratio,
            100.0 * p.m_ratio,
            if apart.is_nan() {
                "No blade carried load in one of the two windows.".to_string()
            } else if apart > STEADY_TOLERANCE {
                format!(
                    "They differ by more than {:.0}%: one of the two windows holds a transient (the blades' entry into the ice, or the propeller leaving it), so this window's loads are not those of steady milling.",
                    100.0 * STEADY_TOLERANCE
                )
            } else {
                format!(
                    "They agree within {:.0}%, as two windows of whole blade passes in steady milling do.",
                    100.0 * STEADY_TOLERANCE
                )
            }
        );
    }
    if let Some(p) = &s.passes {
        let d = |name: &str| DOFS.iter().position(|d| *d == name).expect("a DOF");
        let (f, m) = (d("F_N"), d("M_Nm"));
        let _ = writeln!(
            r,
            "The window holds {} whole blade passes of 1/(Z n) = {} s (on the blade-phase grid of t = 0), each seen on the blade in the ice over it (`post/passes.csv`):\n",
            p.passes.len(),
            num(p.period_s)
        );
        let _ = writeln!(
            r,
            "| pass | t [s] | blade | F mean [N] | F std [N] | M mean [N m] | M std [N m] |"
        );
        let _ = writeln!(r, "|---:|---|---:|---:|---:|---:|---:|");
        for (i, q) in p.passes.iter().enumerate() {
            let _ = writeln!(
                r,
                "| {i} | {} to {} | {} | {} | {} | {} | {} |",
                num(q.window_s[0]),
                num(q.window_s[1]),
                q.blade,
                num(q.mean[f]),
                num(q.std[f]),
                num(q.mean[m]),
                num(q.std[m])
            );
        }
        let pct = |v: f64, of: f64| 100.0 * v / of.abs();
        let line = |k: usize, unit: &str| {
            let q = &p.dofs[k];
            format!(
                "{} mean {} {unit} (scatter {:.1}%, standard error {:.1}%), std {} {unit} (scatter {:.1}%, standard error {:.1}%)",
                q.dof,
                num(q.mean),
                pct(q.mean_scatter, q.mean),
                pct(p.standard_error(q.mean_scatter), q.mean),
                num(q.std),
                pct(q.std_scatter, q.std),
                pct(p.standard_error(q.std_scatter), q.std)
            )
        };
        let _ = writeln!(
            r,
            "\nOver the passes: {}; {}. The scatter is the passes' sample standard deviation, the uncertainty of one pass's figure; the standard error, scatter / sqrt({}), that of the mean over these passes. A difference between two runs smaller than their standard errors combined is not resolved by these passes.\n",
            line(f, "N"),
            line(m, "N m"),
            p.passes.len()
        );
    }
    if let Some(c) = &s.contact {
        let _ = writeln!(
            r,
            "Blade {}'s contact over the window: on average {} ice nodes, a nominal area of {} cm^2 ({} of a hex face each), at a mean pressure of {} kPa (its mean force over that area; SPEC's crushing strength is {} kPa).\n",
            c.blade,
            num(c.nodes_mean),
            num(c.area_m2 * 1e4),
            if scene.effects.fracture {
                "a quarter"
            } else {
                "the whole"
            },
            num(c.pressure_pa * 1e-3),
            num(scene.materials.ice.yield_stress * 1e-3)
        );
    }
    if let Some(v) = s.removal.as_ref().filter(|v| !(v.swept_m3 > 0.0)) {
        let _ = writeln!(
            r,
            "Ice removed over the window: the disc swept none of the block ({}); {} cm^3 of hexes were eroded.\n",
            if scene.motion.advance_mps > 0.0 {
                format!(
                    "it is in the block from t = {} s to t = {} s",
                    num(scene.ice.clearance / scene.motion.advance_mps),
                    num((scene.ice.clearance + scene.ice.thickness_x) / scene.motion.advance_mps)
                )
            } else {
                "the propeller does not advance".to_string()
            },
            num(v.eroded_m3 * 1e6)
        );
    } else if let Some(v) = &s.removal {
        let _ = writeln!(
            r,
            "Ice removed over the window: the disc swept {} cm^3 of the block (its section inside the tip circle times the advance); {} cm^3 of hexes were eroded, {:.0}% of it. The blades' sections pass through {:.0}% of the swept ice: each cuts a band as wide as its extent across the ice's helical path, the next band a chip of V/(nZ) = {} mm further on, and the ice between two bands is touched by no blade (it leaves only by fracture). The eroded share is larger by a crushed fringe along the bands, which narrows as the mesh is refined.\n",
            num(v.swept_m3 * 1e6),
            num(v.eroded_m3 * 1e6),
            100.0 * v.eroded_share,
            100.0 * v.reach_share,
            num(v.chip_m * 1e3)
        );
    }
    let _ = writeln!(
        r,
        "The zero-phase filter runs forwards and backwards, so it smears a sudden change both ways in time: a filtered load starts to rise before the contact that causes it, by up to about half a period of the cutoff (1/(2 x {} Hz) = {} ms). Read times from the raw signal.\n",
        s.cutoff_hz,
        num(0.5e3 / s.cutoff_hz)
    );
}

/// Every blade's resultants, and the peaks, one per blade pass.
fn blades_and_peaks(r: &mut String, scene: &Scene, s: &PostSummary) {
    let _ = writeln!(r, "### Every blade: resultants (mean / std, raw)\n");
    let _ = writeln!(
        r,
        "| blade | F mean [N] | F std [N] | M mean [N m] | M std [N m] |"
    );
    let _ = writeln!(r, "|---|---:|---:|---:|---:|");
    for b in 0..scene.propeller.blades {
        let g = format!("blade{b}");
        let find = |d: &str| s.stats.iter().find(|x| x.group == g && x.dof == d);
        if let (Some(f), Some(m)) = (find("F_N"), find("M_Nm")) {
            let _ = writeln!(
                r,
                "| {b} | {} | {} | {} | {} |",
                num(f.raw.mean),
                num(f.raw.std),
                num(m.raw.mean),
                num(m.raw.std)
            );
        }
    }
    let _ = writeln!(r, "\n## Peaks: one per blade pass (filtered resultants)\n");
    let _ = writeln!(r, "| column | passes | peak times [s] | peak values |");
    let _ = writeln!(r, "|---|---:|---|---|");
    let mut cut = Vec::new();
    for p in &s.peaks {
        let times: Vec<String> = p.peaks.iter().map(|x| format!("{:.4}", x.time)).collect();
        let values: Vec<String> = p.peaks.iter().map(|x| num(x.value)).collect();
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} |",
            p.column,
            p.peaks.len(),
            times.join(", "),
            values.join(", ")
        );
        if p.cut_at_start {
            cut.push(format!("{}'s first pass began before the window", p.column));
        }
        if p.cut_at_end {
            cut.push(format!(
                "{}'s last pass runs past the window's end",
                p.column
            ));
        }
    }
    if !cut.is_empty() {
        let _ = writeln!(
            r,
            "\n**Cut off by the window:** {}. The peak of such a pass is the largest value inside the window, not necessarily the pass's own: widen the window to see the whole pass.",
            cut.join("; ")
        );
    }
}

/// The peaks per pass with their spread, and the key blade's peak at other cutoffs.
fn spread_sections(r: &mut String, s: &PostSummary) {
    if !s.pass_spread.is_empty() {
        let _ = writeln!(
            r,
            "\n## Peaks per pass and their spread (`post/pass_peaks.csv`)\n\nEach pass's peak of each load (filtered; the force raw too), over the passes the window does not cut: the key blade's, every blade's, and the spread between the blades' means against the spread within a blade's passes (of one size when passes of different blades are fair samples of one another). Moments: `M_Nm` about the propeller centre, `spindle_M_Nm` about the blade's spindle point; the spindle torque by its sign.\n"
        );
        let _ = writeln!(
            r,
            "| load | key blade: passes | mean | std | all blades: passes | mean | std | between blades std | within a blade std |"
        );
        let _ = writeln!(r, "|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        // A spread of one sample is not defined.
        let num = |x: f64| {
            if x.is_nan() {
                "–".to_string()
            } else {
                num(x)
            }
        };
        for p in &s.pass_spread {
            let _ = writeln!(
                r,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                p.load,
                p.key_passes,
                num(p.key_mean),
                num(p.key_std),
                p.passes,
                num(p.mean),
                num(p.std),
                num(p.between_blades_std),
                num(p.within_blade_std)
            );
        }
    }
    if !s.cutoff_sensitivity.is_empty() {
        let _ = writeln!(
            r,
            "\nThe key blade's mean peak over its {} uncut passes, raw (the rows' interval means) and low-passed at other cutoffs (order {}, the resultant from its filtered components): how much of a peak the filter takes, a sensitivity, not a choice.\n",
            s.cutoff_sensitivity[0].passes, s.order
        );
        let _ = writeln!(
            r,
            "| cutoff | F peak [N] | M peak, centre [N m] | M peak, spindle point [N m] |"
        );
        let _ = writeln!(r, "|---|---:|---:|---:|");
        for c in &s.cutoff_sensitivity {
            let _ = writeln!(
                r,
                "| {} | {} | {} | {} |",
                c.cutoff_hz
                    .map_or("raw".to_string(), |f| format!("{} Hz", num(f))),
                num(c.force),
                num(c.moment),
                c.spindle_moment.map_or("–".into(), num)
            );
        }
    }
}

/// The comparison with a measured series, like with like.
fn comparison_section(r: &mut String, s: &PostSummary) {
    if !s.comparison.is_empty() {
        let _ = writeln!(r, "\n## Against the measured series\n");
        let treated = match s.compare {
            crate::post::compare::Compare::Filtered => format!(
                "both series low-passed alike ({} Hz, order {}, zero phase), column by column",
                num(s.cutoff_hz),
                s.order
            ),
            crate::post::compare::Compare::Raw => "neither series filtered".to_string(),
        };
        let point = match s.moment_point {
            crate::post::MomentPoint::Spindle => {
                "the blade's spindle point (`spindle_` columns), where a hub-mounted blade dynamometer measures"
            }
            crate::post::MomentPoint::Centre => "the propeller centre",
        };
        let _ = writeln!(
            r,
            "Compared like with like: {treated} (`--compare`); a pass's peak is its largest value by the sign the measured series carries, on both; passes paired in order, measured pass k with simulated pass k + j for the shift j that pairs the most. The key blade's moments are about {point} (`--moment-point`; by default the spindle point where the run wrote it).\n"
        );
        let _ = writeln!(
            r,
            "| column | measured t [s] | measured | simulated t [s] | simulated | rel. error | measured / simulated |"
        );
        let _ = writeln!(r, "|---|---:|---:|---:|---:|---:|---:|");
        for c in &s.comparison {
            let o = |v: Option<f64>| v.map_or("–".into(), num);
            let _ = writeln!(
                r,
                "| {} | {:.4} | {} | {} | {} | {} | {} |",
                c.column,
                c.measured_time,
                num(c.measured),
                c.simulated_time.map_or("–".into(), |t| format!("{t:.4}")),
                o(c.simulated),
                c.relative_error
                    .map_or("–".into(), |e| format!("{:+.1}%", 100.0 * e)),
                c.measured_over_simulated
                    .map_or("–".into(), |e| format!("{e:.3}"))
            );
        }
        for m in &s.peak_means {
            let _ = writeln!(
                r,
                "\nMean of the {} paired peaks of {} (sign {:+}): measured {}, simulated {} ({:+.1}%; measured / simulated {:.3}).",
                m.pairs,
                m.column,
                m.sign,
                num(m.measured),
                num(m.simulated),
                100.0 * m.relative_error,
                m.measured_over_simulated
            );
        }
    }
}

/// The ledger's balance error from `energy.csv`: at the end, and the largest in magnitude
/// with its time; `None` without the file or the column.
fn balance(dir: &Path) -> Option<(f64, f64, f64)> {
    let e = Table::read(&dir.join("energy.csv")).ok()?;
    let b = e.col("balance_error")?;
    let t = e.col("time_s")?;
    let end = *b.last()?;
    let k = (0..b.len()).max_by(|&i, &j| b[i].abs().total_cmp(&b[j].abs()))?;
    Some((end, b[k], t[k]))
}
