//! Signal processing of load histories: statistics over a window, a zero-phase Butterworth
//! low-pass, and one peak per blade pass.

/// Mean, standard deviation (population: over n, as numpy's default), max and min.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stats {
    pub mean: f64,
    pub std: f64,
    pub max: f64,
    pub min: f64,
    pub samples: usize,
}

/// Mean, sample standard deviation, min and max of `v`.
pub fn spread(v: &[f64]) -> (f64, f64, f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), lo, hi)
}

/// Statistics of `y`; None when it is empty.
pub fn stats(y: &[f64]) -> Option<Stats> {
    if y.is_empty() {
        return None;
    }
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    Some(Stats {
        mean,
        std: var.sqrt(),
        max: y.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        min: y.iter().copied().fold(f64::INFINITY, f64::min),
        samples: y.len(),
    })
}

/// Why a signal cannot be filtered as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterError {
    #[error(
        "cutoff {cutoff} Hz must be positive and below the Nyquist frequency {nyquist} Hz (half the sampling rate of the output interval)"
    )]
    Cutoff { cutoff: f64, nyquist: f64 },
    #[error("filter order {0} must be 1 to 8")]
    Order(usize),
    #[error(
        "{samples} samples are too few for an order-{order} filter: it needs more than {needed} (3 x order of padding at each end)"
    )]
    TooShort {
        samples: usize,
        order: usize,
        needed: usize,
    },
}

/// Zero-phase low-pass: a Butterworth filter of `order` with its -3 dB point at `cutoff`
/// (Hz) run forward and backward (MATLAB's `filtfilt`, with odd extension of 3 x order
/// samples at each end), on samples `y` taken at `fs` (Hz). The forward-backward pass
/// squares the magnitude response (-6 dB at the cutoff) and cancels the phase, so peaks
/// stay at their times.
pub fn lowpass(y: &[f64], fs: f64, cutoff: f64, order: usize) -> Result<Vec<f64>, FilterError> {
    let nyquist = 0.5 * fs;
    if !(cutoff > 0.0 && cutoff < nyquist) {
        return Err(FilterError::Cutoff { cutoff, nyquist });
    }
    if !(1..=8).contains(&order) {
        return Err(FilterError::Order(order));
    }
    let needed = 3 * order;
    if y.len() <= needed {
        return Err(FilterError::TooShort {
            samples: y.len(),
            order,
            needed,
        });
    }
    let filter = butterworth::Filter::new(order, fs, butterworth::Cutoff::LowPass(cutoff))
        .map_err(|_| FilterError::Cutoff { cutoff, nyquist })?;
    filter
        .bidirectional(&y.to_vec())
        .map_err(|_| FilterError::TooShort {
            samples: y.len(),
            order,
            needed,
        })
}

/// One blade pass: where the signal rose above the threshold and fell below it again, and
/// its largest value there.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Peak {
    pub time: f64,
    pub value: f64,
    pub start: f64,
    pub end: f64,
}

/// One peak per pass of a blade through the ice in the non-negative signal `y` (a
/// resultant) at times `t`: a pass is a run of samples above `fraction` of the signal's
/// largest value, runs closer than `min_gap` (s) being one pass (a blade leaves and
/// re-enters the ice within a pass as chips break off); its peak is its largest sample.
pub fn passes(t: &[f64], y: &[f64], fraction: f64, min_gap: f64) -> Vec<Peak> {
    let top = y.iter().copied().fold(0.0, f64::max);
    passes_above(t, y, fraction * top, min_gap)
}

/// [`passes`] with the threshold given: the runs of samples above `threshold` (none when
/// it is not positive).
pub fn passes_above(t: &[f64], y: &[f64], threshold: f64, min_gap: f64) -> Vec<Peak> {
    if !(threshold > 0.0) {
        return Vec::new();
    }
    let mut out: Vec<Peak> = Vec::new();
    let mut i = 0;
    while i < y.len() {
        // A NaN counts as below: it is neither above nor below, and would stop the scan.
        if y[i].is_nan() || y[i] <= threshold {
            i += 1;
            continue;
        }
        let start = i;
        let mut best = i;
        while i < y.len() && y[i] > threshold {
            if y[i] > y[best] {
                best = i;
            }
            i += 1;
        }
        let end = i - 1;
        let run = Peak {
            time: t[best],
            value: y[best],
            start: t[start],
            end: t[end],
        };
        match out.last_mut() {
            Some(last) if run.start - last.end < min_gap => {
                if run.value > last.value {
                    last.time = run.time;
                    last.value = run.value;
                }
                last.end = run.end;
            }
            _ => out.push(run),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sine(f: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    }

    /// Largest amplitude over the middle half (away from the ends' transients).
    fn amplitude(y: &[f64]) -> f64 {
        let n = y.len();
        y[n / 4..3 * n / 4].iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    #[test]
    fn the_filter_passes_10_hz_attenuates_2_khz_as_designed_and_shifts_nothing() {
        let (fs, fc, order) = (20_000.0, 200.0, 4);
        let n = 20_000;
        let low = sine(10.0, fs, n);
        let out = lowpass(&low, fs, fc, order).unwrap();
        // |H|^2 of order 4 at 10 Hz: 1 / (1 + (10/200)^8): 1 to 1e-10.
        assert!((amplitude(&out) - 1.0).abs() < 0.01, "{}", amplitude(&out));
        // Zero phase: the filtered sine matches the input sample for sample.
        let worst = (n / 4..3 * n / 4)
            .map(|i| (out[i] - low[i]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "phase or gain error {worst}");
        // 2 kHz: the forward-backward gain is 1 / (1 + (f/fc)^(2 order)) (bilinear
        // transform: frequencies prewarped by tan(pi f / fs)).
        let high = sine(2000.0, fs, n);
        let a = amplitude(&lowpass(&high, fs, fc, order).unwrap());
        let w = |f: f64| (PI * f / fs).tan();
        let designed = 1.0 / (1.0 + (w(2000.0) / w(fc)).powi(2 * order as i32));
        assert!(
            (a - designed).abs() < 0.05 * designed,
            "2 kHz gain {a:e}, designed {designed:e}"
        );
        assert!(a < 1e-7);
    }

    #[test]
    fn bad_filters_are_refused() {
        let y = vec![0.0; 100];
        assert!(matches!(
            lowpass(&y, 1000.0, 600.0, 4),
            Err(FilterError::Cutoff { .. })
        ));
        assert!(matches!(
            lowpass(&y, 1000.0, 100.0, 0),
            Err(FilterError::Order(0))
        ));
        assert!(matches!(
            lowpass(&y[..10], 1000.0, 100.0, 4),
            Err(FilterError::TooShort { .. })
        ));
    }

    #[test]
    fn one_peak_per_pass_with_its_time_and_value() {
        // Five passes of a half-sine 40 ms long every 200 ms (5 rps), heights 1..5 kN, each
        // with a dip to zero in its middle (a chip breaking off) that must not split it.
        let fs = 10_000.0;
        let t: Vec<f64> = (0..10_000).map(|i| i as f64 / fs).collect();
        let starts = [0.05, 0.25, 0.45, 0.65, 0.85];
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                for (k, &s) in starts.iter().enumerate() {
                    let u = (ti - s) / 0.04;
                    if (0.0..1.0).contains(&u) && !(0.40..0.42).contains(&u) {
                        return 1000.0 * (k + 1) as f64 * (PI * u).sin();
                    }
                }
                0.0
            })
            .collect();
        let p = passes(&t, &y, 0.05, 0.05);
        assert_eq!(p.len(), 5, "{p:?}");
        for (k, pk) in p.iter().enumerate() {
            let expect_t = starts[k] + 0.02;
            assert!(
                (pk.time - expect_t).abs() < 1.5e-4,
                "pass {k} at {}",
                pk.time
            );
            let expect = 1000.0 * (k + 1) as f64;
            assert!(
                (pk.value - expect).abs() < 1e-3 * expect,
                "pass {k}: {}",
                pk.value
            );
        }
        // The smallest pass is under 5% of the largest at 0.25: it is not a pass then.
        assert_eq!(passes(&t, &y, 0.25, 0.05).len(), 4);
    }

    #[test]
    fn statistics_match_their_definitions() {
        let y = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        let s = stats(&y).unwrap();
        assert_eq!(
            (s.mean, s.std, s.max, s.min, s.samples),
            (5.0, 2.0, 9.0, 2.0, 8)
        );
        assert!(stats(&[]).is_none());
    }
}
