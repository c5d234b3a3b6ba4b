//! A measured series against the simulated one, like with like (`icemill post --measured`).
//!
//! - **The same treatment.** With `--compare filtered` (the default) both series go
//!   through the same zero-phase Butterworth ([`signal::lowpass`], the cutoff and order of
//!   the post), each at its own sample rate and column by column: a resultant is low-passed
//!   as the series it is, since a measured file gives the resultant, not its components.
//!   With `--compare raw` neither is filtered.
//! - **The same sign.** A signed load (a moment component that is mostly negative) is
//!   compared by the sign that the measured series carries: the sign of its value of
//!   largest magnitude over the window. Both series are multiplied by that sign before
//!   their passes are found, so a negative moment's peaks are its most negative values, on
//!   both.
//! - **The same rule for a peak.** A pass is a run of samples above [`PASS_FRACTION`] of
//!   the series' own largest value over the window, runs closer than a quarter turn being
//!   one pass ([`signal::passes`]); its peak is its largest sample.
//! - **Pass for pass.** The k-th measured pass is paired with the (k + j)-th simulated
//!   one, for the shift j that pairs the most passes, and of those the least mean time
//!   apart: a record whose clock starts at another moment (half a pass late) is still
//!   compared pass for pass, not with whichever simulated peak lies nearest.

use std::path::Path;

use super::signal::{self, Peak};
use super::{Compared, PASS_FRACTION, PeakMeans, PostError};

/// What both series go through before their peaks are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Compare {
    /// Both low-passed with the post's filter.
    #[default]
    Filtered,
    /// Neither filtered.
    Raw,
}

impl Compare {
    pub fn name(self) -> &'static str {
        match self {
            Compare::Filtered => "filtered",
            Compare::Raw => "raw",
        }
    }
}

/// The filter of the post: cutoff (Hz) and order.
#[derive(Debug, Clone, Copy)]
pub struct Filter {
    pub cutoff_hz: f64,
    pub order: usize,
}

/// One series: its times and values over the whole record.
pub struct Series<'a> {
    pub t: &'a [f64],
    pub y: &'a [f64],
}

/// What one column's comparison found: the pairs, the means over the pairs, and the two
/// series as compared (over the window), with their peaks, for the plot.
pub struct Outcome {
    pub pairs: Vec<Compared>,
    pub means: Option<PeakMeans>,
    pub measured: (Vec<f64>, Vec<f64>),
    pub simulated: (Vec<f64>, Vec<f64>),
    pub measured_peaks: Vec<Peak>,
    pub simulated_peaks: Vec<Peak>,
}

/// Compare column `column` of the simulated loads with a measured series over `window`,
/// as the module says. `path` names the measured file in errors; `min_gap` is the least
/// time between two passes (s).
#[allow(clippy::too_many_arguments)]
pub fn compare(
    column: &str,
    path: &Path,
    simulated: Series,
    measured: Series,
    window: [f64; 2],
    mode: Compare,
    filter: Filter,
    min_gap: f64,
) -> Result<Outcome, PostError> {
    let shown = path.display().to_string();
    let treated = |s: &Series, whose: &str| -> Result<Vec<f64>, PostError> {
        match mode {
            Compare::Raw => Ok(s.y.to_vec()),
            Compare::Filtered => {
                let fs = even_rate(s.t).map_err(|message| PostError::Table {
                    path: shown.clone(),
                    message: format!(
                        "the {whose} series of `{column}`: {message}; the filter needs evenly spaced samples: resample it, or compare unfiltered (`--compare raw`)"
                    ),
                })?;
                signal::lowpass(s.y, fs, filter.cutoff_hz, filter.order).map_err(|source| {
                    PostError::Filter {
                        path: format!("{shown} (the {whose} series of `{column}`)"),
                        source,
                    }
                })
            }
        }
    };
    let inside = measured
        .t
        .iter()
        .filter(|&&t| t >= window[0] && t <= window[1])
        .count();
    if inside < 2 {
        return Err(PostError::Table {
            path: shown,
            message: format!(
                "{} of its samples fall in the analysis window [{}, {}] s (its time runs from {} to {} s): at least two are needed; compare over a window it covers (`--window`), or give the series of this one",
                inside,
                window[0],
                window[1],
                measured.t[0],
                measured.t[measured.t.len() - 1]
            ),
        });
    }
    let sim_y = treated(&simulated, "simulated")?;
    let meas_y = treated(&measured, "measured")?;
    let cut = |t: &[f64], y: &[f64]| -> (Vec<f64>, Vec<f64>) {
        (0..t.len())
            .filter(|&i| t[i] >= window[0] && t[i] <= window[1])
            .map(|i| (t[i], y[i]))
            .unzip()
    };
    let (mt, my) = cut(measured.t, &meas_y);
    let (st, sy) = cut(simulated.t, &sim_y);
    let sign = sign_of(&my);
    let signed_passes = |t: &[f64], y: &[f64]| -> Vec<Peak> {
        let flipped: Vec<f64> = y.iter().map(|v| sign * v).collect();
        signal::passes(t, &flipped, PASS_FRACTION, min_gap)
            .into_iter()
            .map(|p| Peak {
                value: sign * p.value,
                ..p
            })
            .collect()
    };
    let mp = signed_passes(&mt, &my);
    let sp = signed_passes(&st, &sy);
    let shift = best_shift(&mp, &sp);
    let mut pairs = Vec::with_capacity(mp.len());
    let (mut sum_m, mut sum_s, mut n) = (0.0, 0.0, 0usize);
    for (i, p) in mp.iter().enumerate() {
        let s = shift
            .and_then(|j| usize::try_from(i as i64 + j).ok())
            .and_then(|k| sp.get(k));
        if let Some(s) = s {
            sum_m += p.value;
            sum_s += s.value;
            n += 1;
        }
        pairs.push(Compared {
            column: column.to_string(),
            measured_time: p.time,
            measured: p.value,
            simulated_time: s.map(|s| s.time),
            simulated: s.map(|s| s.value),
            relative_error: s.map(|s| (s.value - p.value) / p.value),
            measured_over_simulated: s.map(|s| p.value / s.value),
        });
    }
    let means = (n > 0).then(|| {
        let (a, b) = (sum_m / n as f64, sum_s / n as f64);
        PeakMeans {
            column: column.to_string(),
            compared: mode,
            sign,
            pairs: n,
            measured: a,
            simulated: b,
            relative_error: (b - a) / a,
            measured_over_simulated: a / b,
        }
    });
    Ok(Outcome {
        pairs,
        means,
        measured: (mt, my),
        simulated: (st, sy),
        measured_peaks: mp,
        simulated_peaks: sp,
    })
}

/// The sample rate (Hz) of times `t`, if they are evenly spaced: every step within 10% of
/// the mean step (a run writes its row at the first step past each output time, so its
/// rows jitter by up to a step).
pub fn even_rate(t: &[f64]) -> Result<f64, String> {
    if t.len() < 2 {
        return Err(format!("{} samples", t.len()));
    }
    let mean = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let (lo, hi) = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold((f64::MAX, f64::MIN), |(lo, hi), d| (lo.min(d), hi.max(d)));
    if !(mean > 0.0) || hi - mean > 0.1 * mean || mean - lo > 0.1 * mean {
        return Err(format!(
            "its time steps run from {lo:e} to {hi:e} s (mean {mean:e} s), not evenly"
        ));
    }
    Ok(1.0 / mean)
}

/// The sign that a series carries: that of its value of largest magnitude (+1 for none).
pub fn sign_of(y: &[f64]) -> f64 {
    let big = y
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |b, v| if v.abs() > b.abs() { v } else { b });
    if big < 0.0 { -1.0 } else { 1.0 }
}

/// The shift j pairing measured pass k with simulated pass k + j that pairs the most
/// passes, and of those the least mean time apart; None when either has no pass.
pub fn best_shift(measured: &[Peak], simulated: &[Peak]) -> Option<i64> {
    let (m, s) = (measured.len() as i64, simulated.len() as i64);
    if m == 0 || s == 0 {
        return None;
    }
    let score = |j: i64| {
        let ks: Vec<(usize, usize)> = (0..m)
            .filter(|&k| (0..s).contains(&(k + j)))
            .map(|k| (k as usize, (k + j) as usize))
            .collect();
        let gap = ks
            .iter()
            .map(|&(a, b)| (simulated[b].time - measured[a].time).abs())
            .sum::<f64>()
            / ks.len() as f64;
        (ks.len(), gap)
    };
    (1 - m..s)
        .map(|j| (j, score(j)))
        .max_by(|a, b| a.1.0.cmp(&b.1.0).then(b.1.1.total_cmp(&a.1.1)))
        .map(|(j, _)| j)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peaks(times: &[f64]) -> Vec<Peak> {
        times
            .iter()
            .map(|&t| Peak {
                time: t,
                value: 1.0,
                start: t,
                end: t,
            })
            .collect()
    }

    /// Passes are paired in order: a record half a pass late pairs with the passes it
    /// follows, not alternately with the nearest; one that starts a pass later (its first
    /// pass missing) shifts by one.
    #[test]
    fn passes_are_paired_in_order_whatever_the_record_clock() {
        let sim = peaks(&[0.15, 0.35, 0.55, 0.75]);
        assert_eq!(best_shift(&peaks(&[0.25, 0.45, 0.65, 0.85]), &sim), Some(0));
        assert_eq!(best_shift(&peaks(&[0.16, 0.34, 0.56]), &sim), Some(0));
        assert_eq!(best_shift(&peaks(&[0.36, 0.54, 0.76]), &sim), Some(1));
        assert_eq!(
            best_shift(&peaks(&[0.14, 0.36, 0.54, 0.76]), &sim[1..]),
            Some(-1)
        );
        assert_eq!(best_shift(&[], &sim), None);
    }

    #[test]
    fn the_sign_is_that_of_the_largest_magnitude() {
        assert_eq!(sign_of(&[0.2, -0.1, -0.9, 0.5]), -1.0);
        assert_eq!(sign_of(&[0.2, -0.1, 0.9, -0.5]), 1.0);
        assert_eq!(sign_of(&[0.0, f64::NAN]), 1.0);
    }

    #[test]
    fn only_even_samples_are_filtered() {
        assert!((even_rate(&[0.0, 0.1, 0.2, 0.3]).unwrap() - 10.0).abs() < 1e-9);
        let e = even_rate(&[0.0, 0.1, 0.22, 0.3]).unwrap_err();
        assert!(e.contains("not evenly"), "{e}");
    }
}
