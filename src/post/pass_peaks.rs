//! The peaks of every blade pass, load by load (`post/pass_peaks.csv`), and how they
//! spread: over the key blade's passes, over every blade's, between the blades' means and
//! within each blade's passes.
//!
//! A pass is a run of a blade's filtered resultant force above a fraction of the largest
//! over the window (the passes of `peaks.csv`). In each pass, each load's peak is its
//! extreme there: the largest value for a resultant, the value of largest magnitude, with
//! its sign, for the spindle torque. The force's peak is given filtered and raw (the raw
//! series holds interval means, one a row: see `loads.csv`). A pass that the window cuts
//! is listed and marked, and left out of the spread.

use serde::Serialize;

use super::signal::Peak;

/// The loads whose peak is taken in each pass, after `bladeK_`: the resultant force, the
/// resultant moment about the centre, and where the run wrote them, the resultant moment
/// about the spindle point and the spindle torque.
pub const LOADS: [&str; 4] = ["F_N", "M_Nm", "spindle_M_Nm", "spindle_torque_Nm"];

/// One load's peak in one pass.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Extreme {
    pub time: f64,
    pub value: f64,
}

/// One blade pass.
#[derive(Debug, Clone, Serialize)]
pub struct PassPeaks {
    pub blade: u32,
    /// Its place among the blade's passes in the window, from 0.
    pub pass: usize,
    pub start: f64,
    pub end: f64,
    /// The window cuts it: its peaks are not the pass's.
    pub cut: bool,
    /// Per [`LOADS`], filtered (None for a load the run did not write).
    pub peaks: Vec<Option<Extreme>>,
    /// The force's largest raw value in the pass.
    pub raw_force: Extreme,
}

/// How one load's peaks spread over the passes the window does not cut.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    pub load: String,
    /// The key blade's passes: their count, mean and sample standard deviation.
    pub key_passes: usize,
    pub key_mean: f64,
    pub key_std: f64,
    /// Every blade's passes.
    pub passes: usize,
    pub mean: f64,
    pub std: f64,
    /// The sample standard deviation of the blades' own means (blades with a pass), and
    /// the pooled standard deviation of the passes about their blade's mean: of one size
    /// when the passes of different blades are samples of one population.
    pub between_blades_std: f64,
    pub within_blade_std: f64,
}

/// The key blade's mean peak over its uncut passes with the resultants made from their
/// components low-passed at `cutoff_hz` (None: raw), as `loads_filtered.csv` makes them.
#[derive(Debug, Clone, Serialize)]
pub struct CutoffPeaks {
    pub cutoff_hz: Option<f64>,
    pub passes: usize,
    pub force: f64,
    pub moment: f64,
    /// About the spindle point, where the run wrote it.
    pub spindle_moment: Option<f64>,
}

/// The key blade's mean peak over the passes `whole` (start and end times), raw and with
/// its loads low-passed at 50 to 1000 Hz (those below the Nyquist frequency of `fs`, with
/// `order`): the resultants made from their filtered components by [`filter_loads`], as
/// `loads_filtered.csv` makes them.
///
/// [`filter_loads`]: super::filter_loads
pub fn cutoff_sensitivity(
    loads: &super::Table,
    key: u32,
    fs: f64,
    order: usize,
    whole: &[[f64; 2]],
) -> Vec<CutoffPeaks> {
    let Some(t) = loads.col("time_s") else {
        return Vec::new();
    };
    if whole.is_empty() {
        return Vec::new();
    }
    // The key blade's resultants and their components: the table the filter sees.
    let stems = ["F", "M", "spindle_M"];
    let unit = |stem: &str| if stem == "F" { "N" } else { "Nm" };
    let mut names = vec!["time_s".to_string()];
    for stem in stems {
        for c in ["x", "y", "z", ""] {
            names.push(format!("blade{key}_{stem}{c}_{}", unit(stem)));
        }
    }
    let names: Vec<String> = names
        .into_iter()
        .filter(|n| loads.col(n).is_some())
        .collect();
    let sub = super::Table {
        path: loads.path.clone(),
        cols: names
            .iter()
            .map(|n| loads.col(n).expect("kept").to_vec())
            .collect(),
        names,
    };
    let mean_peak = |table: &[Vec<f64>], stem: &str| -> Option<f64> {
        let k = sub
            .names
            .iter()
            .position(|n| *n == format!("blade{key}_{stem}_{}", unit(stem)))?;
        let peaks: Vec<f64> = whole
            .iter()
            .map(|w| {
                (0..t.len())
                    .filter(|&i| t[i] >= w[0] && t[i] <= w[1])
                    .map(|i| table[k][i])
                    .fold(f64::MIN, f64::max)
            })
            .collect();
        Some(peaks.iter().sum::<f64>() / peaks.len() as f64)
    };
    let mut rows = Vec::new();
    for cutoff in [
        None,
        Some(50.0),
        Some(100.0),
        Some(200.0),
        Some(400.0),
        Some(1000.0),
    ] {
        let table = match cutoff {
            None => sub.cols.clone(),
            Some(f) if f < 0.5 * fs => match super::filter_loads(&sub, fs, f, order) {
                Ok(t) => t,
                Err(_) => continue,
            },
            Some(_) => continue,
        };
        rows.push(CutoffPeaks {
            cutoff_hz: cutoff,
            passes: whole.len(),
            force: mean_peak(&table, "F").unwrap_or(f64::NAN),
            moment: mean_peak(&table, "M").unwrap_or(f64::NAN),
            spindle_moment: mean_peak(&table, "spindle_M"),
        });
    }
    rows
}

/// Each load's extreme over samples `i0..=i1` of `y`: the largest for a resultant, the
/// largest magnitude (signed) for another.
fn extreme(t: &[f64], y: &[f64], i0: usize, i1: usize, signed: bool) -> Extreme {
    let mut best = i0;
    for i in i0..=i1 {
        let better = if signed {
            y[i].abs() > y[best].abs()
        } else {
            y[i] > y[best]
        };
        if better {
            best = i;
        }
    }
    Extreme {
        time: t[best],
        value: y[best],
    }
}

/// The passes of every blade: `passes[b]` blade b's passes of the filtered force found
/// over the window's times `t`, `filtered[b][l]` and `raw_force[b]` its loads over the
/// same samples (None where not written), `cut` whether the first and last pass of each
/// blade run past the window.
pub fn of_passes(
    t: &[f64],
    passes: &[Vec<Peak>],
    cut: &[(bool, bool)],
    filtered: &[Vec<Option<Vec<f64>>>],
    raw_force: &[Vec<f64>],
) -> Vec<PassPeaks> {
    let at = |time: f64| t.partition_point(|&x| x < time).min(t.len() - 1);
    let mut out = Vec::new();
    for (b, blade) in passes.iter().enumerate() {
        for (k, p) in blade.iter().enumerate() {
            let (i0, i1) = (at(p.start), at(p.end));
            let peaks = LOADS
                .iter()
                .enumerate()
                .map(|(l, name)| {
                    filtered[b][l]
                        .as_ref()
                        .map(|y| extreme(t, y, i0, i1, *name == "spindle_torque_Nm"))
                })
                .collect();
            out.push(PassPeaks {
                blade: b as u32,
                pass: k,
                start: p.start,
                end: p.end,
                cut: (k == 0 && cut[b].0) || (k + 1 == blade.len() && cut[b].1),
                peaks,
                raw_force: extreme(t, &raw_force[b], i0, i1, false),
            });
        }
    }
    out
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, if v.len() > 1 { var.sqrt() } else { f64::NAN })
}

/// The spread of each load's peaks over the uncut passes ([`Spread`]), the force raw as
/// `F_raw_N`. Loads with no uncut pass are left out.
pub fn spread(passes: &[PassPeaks], key: u32, blades: u32) -> Vec<Spread> {
    let whole: Vec<&PassPeaks> = passes.iter().filter(|p| !p.cut).collect();
    let mut out = Vec::new();
    let names = LOADS
        .iter()
        .map(|s| s.to_string())
        .chain(["F_raw_N".into()]);
    for (l, name) in names.enumerate() {
        let value = |p: &PassPeaks| -> Option<f64> {
            if l == LOADS.len() {
                Some(p.raw_force.value)
            } else {
                p.peaks[l].map(|e| e.value)
            }
        };
        let all: Vec<f64> = whole.iter().filter_map(|p| value(p)).collect();
        if all.is_empty() {
            continue;
        }
        let of_blade = |b: u32| -> Vec<f64> {
            whole
                .iter()
                .filter(|p| p.blade == b)
                .filter_map(|p| value(p))
                .collect()
        };
        let key_values = of_blade(key);
        let (key_mean, key_std) = if key_values.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            mean_std(&key_values)
        };
        let (mean, std) = mean_std(&all);
        let groups: Vec<Vec<f64>> = (0..blades)
            .map(of_blade)
            .filter(|g| !g.is_empty())
            .collect();
        let means: Vec<f64> = groups.iter().map(|g| mean_std(g).0).collect();
        let between = if means.len() > 1 {
            mean_std(&means).1
        } else {
            f64::NAN
        };
        let (ss, dof) = groups.iter().fold((0.0, 0usize), |(ss, dof), g| {
            let m = mean_std(g).0;
            (
                ss + g.iter().map(|x| (x - m) * (x - m)).sum::<f64>(),
                dof + g.len() - 1,
            )
        });
        out.push(Spread {
            load: name,
            key_passes: key_values.len(),
            key_mean,
            key_std,
            passes: all.len(),
            mean,
            std,
            between_blades_std: between,
            within_blade_std: if dof > 0 {
                (ss / dof as f64).sqrt()
            } else {
                f64::NAN
            },
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pass(blade: u32, f: f64, cut: bool) -> PassPeaks {
        PassPeaks {
            blade,
            pass: 0,
            start: 0.0,
            end: 0.0,
            cut,
            peaks: vec![
                Some(Extreme {
                    time: 0.0,
                    value: f,
                }),
                None,
                None,
                None,
            ],
            raw_force: Extreme {
                time: 0.0,
                value: 2.0 * f,
            },
        }
    }

    /// Blade 0's passes 1, 3 and blade 1's 5, 7 (a cut pass of 100 left out): between the
    /// blades' means (2 and 6) the standard deviation is 2.83, within them 1.41.
    #[test]
    fn spread_splits_between_blades_and_within_a_blade() {
        let p = [
            pass(0, 1.0, false),
            pass(0, 3.0, false),
            pass(1, 5.0, false),
            pass(1, 7.0, false),
            pass(1, 100.0, true),
        ];
        let s = spread(&p, 1, 2);
        assert_eq!(s.len(), 2, "the force, and its raw peaks");
        let f = &s[0];
        assert_eq!((f.key_passes, f.passes), (2, 4));
        assert!((f.key_mean - 6.0).abs() < 1e-12 && (f.mean - 4.0).abs() < 1e-12);
        assert!((f.between_blades_std - 8f64.sqrt()).abs() < 1e-12);
        assert!((f.within_blade_std - 2f64.sqrt()).abs() < 1e-12);
        assert!((s[1].mean - 8.0).abs() < 1e-12);
    }

    #[test]
    fn a_torque_peak_keeps_its_sign() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [0.1, -0.5, 0.3, 0.2];
        let e = extreme(&t, &y, 0, 3, true);
        assert_eq!((e.time, e.value), (1.0, -0.5));
        assert_eq!(extreme(&t, &y, 0, 3, false).value, 0.3);
    }
}
