//! Post-processing: field frames written during a run ([`frames`]), and `icemill post`
//! over a run directory: statistics over the analysis window, zero-phase filtered loads,
//! one peak per blade pass, the comparison with a measured series, plots and `report.md`.
//!
//! `icemill post DIR` reads `DIR/scene.yaml`, `loads.csv`, `energy.csv`, `run.json` and
//! `mesh.json`, and writes (each atomically) into `DIR/post/`:
//! - `stats.csv`: mean, standard deviation, max and min over the window of Fx..Mz and the
//!   resultants F and M, global frame, for every blade and the total, raw and filtered
//!   (a filtered resultant is the length of the filtered components);
//! - `loads_filtered.csv`: loads.csv's columns, low-passed;
//! - `peaks.csv`: one peak per blade pass of each blade's filtered F and M;
//! - `pass_peaks.csv`: every blade pass with the peaks of its loads (F filtered and raw,
//!   M about the centre and the spindle point, the spindle torque), [`pass_peaks`];
//! - `passes.csv` (a window of two or more whole blade passes): each pass's blade in the
//!   ice and its mean and standard deviation of every DOF over the pass
//!   ([`blade_passes`]);
//! - `comparison.csv` (with `--measured`): measured peaks against simulated ones;
//! - `plots/*.png`, `plots/*.svg`: the key blade's loads per DOF (raw and filtered), every
//!   blade's filtered loads per DOF, the energy ledger, and the comparison;
//! - `post.json`: all of the above as numbers;
//!
//! and `DIR/report.md`, which embeds the plots.

pub mod columns;
pub mod compare;
mod energy;
pub mod lsdyna;
pub mod pass_peaks;
mod pipeline;
pub mod plot;
pub mod reach;
mod report_md;
pub mod signal;
mod tables;
pub mod view;
pub mod water;
mod window;

pub use pipeline::*;
pub use tables::*;
pub use window::*;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::io::{self, OutputError};
use crate::scene::{Scene, SceneError};
use energy::energy_chart;
use plot::{Chart, Curve, PALETTE};
use report_md::report_md;
use signal::{FilterError, Peak, Stats};

/// The friction part of a blade's force (its magnitude), as named in `loads.csv` (after
/// `bladeK_`); the rest of the force is the ice's crushing pressure.
pub const FRICTION: &str = columns::FRICTION.name;
/// The column suffix of the ice nodes in contact with a blade (`blade0_contact_nodes`).
pub const CONTACT_NODES: &str = columns::CONTACT_NODES.name;
pub use columns::{DOFS, SPINDLE_DOFS};

/// What `icemill post` does.
#[derive(Debug, Clone)]
pub struct PostOptions {
    /// Analysis window (s); default: the scene's `post.window_s`.
    pub window: Option<[f64; 2]>,
    /// Low-pass cutoff (Hz) and order of the zero-phase Butterworth filter.
    pub cutoff_hz: f64,
    pub order: usize,
    /// Blade whose loads are reported first (the one with the load cell); `None`: the blade
    /// that carries the most load over the window ([`busiest_blade`]).
    pub key_blade: Option<u32>,
    /// A measured series to compare with.
    pub measured: Option<PathBuf>,
    /// What the measured and the simulated series go through before their peaks are found.
    pub compare: compare::Compare,
    /// The point the measured moment is taken about; `None`: the spindle point where the
    /// run wrote its moment about it, else the centre.
    pub moment_point: Option<MomentPoint>,
    /// Add the water's load to the loads of a run solved without `hydrodynamic_load`
    /// before anything is computed from them ([`water::add_water`]).
    pub hydrodynamic: bool,
}

/// The point a blade's moment is taken about (SPEC section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MomentPoint {
    /// The propeller centre (`bladeK_Mx_Nm`, ..., `bladeK_M_Nm`).
    Centre,
    /// The blade's spindle point, where a hub-mounted blade dynamometer measures
    /// (`bladeK_spindle_Mx_Nm`, ..., `bladeK_spindle_M_Nm`).
    Spindle,
}

impl PostOptions {
    /// What can be checked before a run that this post will follow: the cutoff against
    /// the Nyquist frequency of the scene's output interval, the key blade against its
    /// blades, a window against its time. So `icemill run` refuses these before solving.
    pub fn check_before(&self, scene: &Scene) -> Result<(), PostError> {
        let nyquist = 0.5 / scene.time.output_interval;
        if !(self.cutoff_hz > 0.0 && self.cutoff_hz < nyquist) {
            return Err(PostError::Option(format!(
                "--cutoff {}: must be positive and below {nyquist} Hz, the Nyquist frequency of `time.output_interval_s` = {} s",
                self.cutoff_hz, scene.time.output_interval
            )));
        }
        if let Some(k) = self.key_blade.filter(|&k| k >= scene.propeller.blades) {
            return Err(PostError::Option(format!(
                "--key-blade {k}: the propeller has blades 0 to {}",
                scene.propeller.blades - 1
            )));
        }
        if let Some(w) = self.window
            && !(w[0] >= 0.0 && w[1] > w[0] && w[1] <= scene.time.end + scene.time.output_interval)
        {
            return Err(PostError::Option(format!(
                "--window {},{}: must be increasing and lie within the run, 0 to `time.end_s` = {} s",
                w[0], w[1], scene.time.end
            )));
        }
        Ok(())
    }
}

impl Default for PostOptions {
    fn default() -> Self {
        PostOptions {
            window: None,
            cutoff_hz: 200.0,
            order: 4,
            key_blade: None,
            measured: None,
            compare: compare::Compare::default(),
            moment_point: None,
            hydrodynamic: false,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PostError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Table { path: String, message: String },
    #[error("{path}: cannot filter the loads: {source}")]
    Filter {
        path: String,
        #[source]
        source: FilterError,
    },
    #[error("{0}")]
    Option(String),
}

/// A CSV file of numbers with a header row.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    pub names: Vec<String>,
    pub cols: Vec<Vec<f64>>,
}

impl Table {
    /// Read a CSV of finite numbers whose time column (`time_s` or `time_ms`), if any,
    /// increases; every error names the file, the line, the column and the value.
    pub fn read(path: &Path) -> Result<Table, PostError> {
        let shown = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| PostError::Read {
            path: shown.clone(),
            source,
        })?;
        let table_err = |message: String| PostError::Table {
            path: shown.clone(),
            message,
        };
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(file);
        let names: Vec<String> = r
            .headers()
            .map_err(|e| table_err(format!("header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        if names.is_empty() || names.iter().any(String::is_empty) {
            return Err(table_err("the header must name every column".into()));
        }
        let mut cols = vec![Vec::new(); names.len()];
        for (i, rec) in r.records().enumerate() {
            let line = i + 2;
            let rec = rec.map_err(|e| table_err(format!("line {line}: {e}")))?;
            for (k, field) in rec.iter().enumerate() {
                let v: f64 = field.parse().map_err(|_| {
                    table_err(format!(
                        "line {line}, column `{}`: `{field}` is not a number",
                        names[k]
                    ))
                })?;
                if !v.is_finite() {
                    return Err(table_err(format!(
                        "line {line}, column `{}`: `{field}` is not a finite number",
                        names[k]
                    )));
                }
                let time = names[k] == "time_s" || names[k] == "time_ms";
                if let Some(&prev) = cols[k].last().filter(|_| time)
                    && v <= prev
                {
                    return Err(table_err(format!(
                        "line {line}, column `{}`: {field} does not come after the \
                         previous row's {prev}: times must increase",
                        names[k]
                    )));
                }
                cols[k].push(v);
            }
        }
        Ok(Table {
            path: path.to_path_buf(),
            names,
            cols,
        })
    }

    /// [`Table::read`] of a series a run wrote (`loads.csv`, `energy.csv`): it has rows,
    /// and no row is missing: no time step between rows exceeds twice their median (rows
    /// come at each output interval, or each step where the step is longer), so a gap
    /// names the file and the rows around it.
    pub fn read_run_series(path: &Path) -> Result<Table, PostError> {
        let t = Table::read(path)?;
        let err = |message: String| PostError::Table {
            path: path.display().to_string(),
            message,
        };
        // A run ends every row with a line end: a file that does not end with one was cut
        // in its last row, whose last number may still parse (1.2 for 1.234).
        let ends_whole = {
            use std::io::{Read, Seek, SeekFrom};
            let mut f = std::fs::File::open(path).map_err(|source| PostError::Read {
                path: path.display().to_string(),
                source,
            })?;
            let mut last = [0u8; 1];
            f.seek(SeekFrom::End(-1))
                .and_then(|_| f.read_exact(&mut last))
                .is_ok_and(|_| last[0] == b'\n')
        };
        if !ends_whole {
            return Err(err(
                "its last row is cut short (the file does not end with a line end): the run that wrote it was stopped mid-row; resume it, or run the scene again"
                    .into(),
            ));
        }
        let Some(time) = t.col("time_s") else {
            return Err(err("no `time_s` column".into()));
        };
        if time.is_empty() {
            return Err(err(
                "no rows below its header: the run wrote none (it stopped before its first output)"
                    .into(),
            ));
        }
        let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
        if steps.len() >= 2 {
            steps.sort_by(f64::total_cmp);
            let median = steps[steps.len() / 2];
            if let Some(i) = (1..time.len()).find(|&i| time[i] - time[i - 1] > 2.0 * median) {
                return Err(err(format!(
                    "rows missing between line {} (t = {} s) and line {} (t = {} s): {} s apart, against {} s between its rows; the file is not whole: run the scene again, or resume it from a checkpoint before the gap",
                    i + 1,
                    time[i - 1],
                    i + 2,
                    time[i],
                    time[i] - time[i - 1],
                    median
                )));
            }
        }
        Ok(t)
    }

    /// The index in `cols` of the column `name`.
    pub fn col_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.cols[k].as_slice())
    }

    fn rows(&self) -> usize {
        self.cols.first().map_or(0, Vec::len)
    }
}

/// Statistics of one signal over the window.
#[derive(Debug, Clone, Serialize)]
pub struct StatRow {
    /// `blade0`..`bladeN`, or `total`.
    pub group: String,
    pub dof: String,
    pub raw: Stats,
    pub filtered: Stats,
}

/// A number as an engineer writes it in a report: four significant digits, in plain
/// decimals from 0.001 to 99,999 (`8.275`, `-0.4103`, `1234`), else in scientific
/// notation (`2.159e-5`); zero as `0`.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..99_995.0).contains(&a) {
        let exp = a.log10().floor() as i32;
        let digits = (3 - exp).max(0) as usize;
        let s = format!("{x:.digits$}");
        // 9.9996 rounds up to 10.000: a decade higher, one decimal fewer.
        let up = s
            .parse::<f64>()
            .is_ok_and(|v| v.abs() >= 10f64.powi(exp + 1));
        if up && digits > 0 {
            return format!("{x:.prec$}", prec = digits - 1);
        }
        s
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod num_tests {
    use super::num;

    #[test]
    fn four_significant_digits_in_plain_decimals_or_scientific() {
        for (x, want) in [
            (8.2754, "8.275"),
            (-0.41033, "-0.4103"),
            (1234.56, "1235"),
            (9.99996, "10.00"),
            (0.0099999, "0.01000"),
            (0.0012345, "0.001234"),
            (2.159e-5, "2.159e-5"),
            (123456.0, "1.235e5"),
            (99999.0, "1.000e5"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(num(x), want, "{x}");
        }
    }
}

/// The peaks of one signal.
#[derive(Debug, Clone, Serialize)]
pub struct PeakSet {
    pub column: String,
    pub peaks: Vec<Peak>,
    /// The first pass began before the window, or the last one runs past its end: its
    /// peak is the largest value seen, not the pass's.
    pub cut_at_start: bool,
    pub cut_at_end: bool,
}

/// One measured pass's peak against the simulated pass it is paired with ([`compare`]).
#[derive(Debug, Clone, Serialize)]
pub struct Compared {
    pub column: String,
    pub measured_time: f64,
    pub measured: f64,
    pub simulated_time: Option<f64>,
    pub simulated: Option<f64>,
    /// (simulated - measured) / measured.
    pub relative_error: Option<f64>,
    /// measured / simulated.
    pub measured_over_simulated: Option<f64>,
}

/// Means of the paired measured and simulated peaks of one column.
#[derive(Debug, Clone, Serialize)]
pub struct PeakMeans {
    pub column: String,
    /// What both series went through.
    pub compared: compare::Compare,
    /// The sign the measured series carries, by which both were compared.
    pub sign: f64,
    /// The passes paired.
    pub pairs: usize,
    pub measured: f64,
    pub simulated: f64,
    /// (simulated - measured) / measured.
    pub relative_error: f64,
    /// measured / simulated.
    pub measured_over_simulated: f64,
}

/// Everything `icemill post` found (also `post/post.json`).
#[derive(Debug, Clone, Serialize)]
pub struct PostSummary {
    pub scene: String,
    /// The water's load the blades' loads carry (`hydrodynamic_load`, or added by
    /// `--hydrodynamic` where `hydrodynamic_added`), else null.
    pub hydrodynamic: Option<crate::solve::hydrodynamic::OpenWater>,
    pub hydrodynamic_added: bool,
    pub window_s: [f64; 2],
    pub cutoff_hz: f64,
    pub order: usize,
    pub key_blade: u32,
    /// Whether the key blade was chosen as the busiest over the window (no `--key-blade`).
    pub key_blade_chosen: bool,
    pub samples: usize,
    pub stats: Vec<StatRow>,
    pub peaks: Vec<PeakSet>,
    /// Every blade pass's peaks, load by load, and their spread ([`pass_peaks`]).
    pub pass_peaks: Vec<pass_peaks::PassPeaks>,
    pub pass_spread: Vec<pass_peaks::Spread>,
    /// The key blade's mean peak per uncut pass, raw and at several cutoffs: how much of
    /// a peak the filter takes, as a sensitivity (the passes are the post's own).
    pub cutoff_sensitivity: Vec<pass_peaks::CutoffPeaks>,
    pub comparison: Vec<Compared>,
    pub peak_means: Vec<PeakMeans>,
    /// What the measured and simulated series went through before their peaks were found.
    pub compare: compare::Compare,
    /// The point the key blade's measured moment was compared about.
    pub moment_point: MomentPoint,
    /// The window of the same length just before this one, where the loads reach back that
    /// far: whether the window is in steady milling ([`previous_window`]).
    pub previous_window: Option<PreviousWindow>,
    /// The window's whole blade passes, each on the blade in the ice, where it holds two
    /// or more ([`blade_passes`]); also `passes.csv`.
    pub passes: Option<Passes>,
    /// The ice eroded over the window against the ice the disc swept, and the share of it
    /// the blades' sections reach ([`removal`]); `None` without an `energy.csv` or where
    /// the scene's propeller cannot be built again.
    pub removal: Option<Removal>,
    /// The key blade's contact patch: its mean number of ice nodes in contact, the area
    /// they stand for and the mean pressure on it; `None` for runs that did not count them.
    pub contact: Option<ContactPatch>,
    pub plots: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(means: &[f64]) -> Vec<StatRow> {
        means
            .iter()
            .enumerate()
            .flat_map(|(b, &m)| {
                let s = signal::stats(&[m, m]).unwrap();
                ["F_N", "M_Nm"].map(|dof| StatRow {
                    group: format!("blade{b}"),
                    dof: dof.into(),
                    raw: s,
                    filtered: s,
                })
            })
            .collect()
    }

    fn table(text: &str) -> Result<Table, PostError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("loads.csv");
        std::fs::write(&path, text).unwrap();
        Table::read(&path)
    }

    /// Four blades in the ice in turn, pass k of length `pass` on blade k mod 4, a half sine
    /// of amplitude `amp(k)` (force; the moment is a tenth of it).
    fn passes(amp: impl Fn(usize) -> f64, pass: f64, n: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
        let rows = 2001;
        let t: Vec<f64> = (0..rows)
            .map(|i| i as f64 * n as f64 * pass / (rows - 1) as f64)
            .collect();
        let mut f = vec![vec![0.0; rows]; 4];
        for (i, &ti) in t.iter().enumerate() {
            let k = ((ti / pass) as usize).min(n - 1);
            let phase = (ti - k as f64 * pass) / pass;
            f[k % 4][i] = amp(k) * (std::f64::consts::PI * phase).sin();
        }
        (t, f)
    }

    fn previous_of(amp: impl Fn(usize) -> f64, window: [f64; 2]) -> Option<PreviousWindow> {
        let (t, f) = passes(amp, 0.05, 8);
        let m: Vec<Vec<f64>> = f
            .iter()
            .map(|c| c.iter().map(|v| 0.1 * v).collect())
            .collect();
        let keep = |w: [f64; 2], c: &[f64]| {
            let r: Vec<f64> = (0..t.len())
                .filter(|&i| t[i] >= w[0] && t[i] <= w[1])
                .map(|i| c[i])
                .collect();
            r.iter().sum::<f64>() / r.len() as f64
        };
        let key = (0..4)
            .max_by(|&a, &b| keep(window, &f[a]).total_cmp(&keep(window, &f[b])))
            .unwrap();
        let fs: Vec<&[f64]> = f.iter().map(Vec::as_slice).collect();
        let ms: Vec<&[f64]> = m.iter().map(Vec::as_slice).collect();
        previous_window(
            &t,
            window,
            &fs,
            &ms,
            (keep(window, &f[key]), keep(window, &m[key])),
        )
    }

    #[test]
    fn the_window_before_repeats_in_steady_milling_and_not_in_a_transient() {
        // Steady: every pass alike, so pass 3 (blade 3) repeats pass 2 (blade 2).
        let p = previous_of(|_| 100.0, [0.15, 0.2]).unwrap();
        assert_eq!(p.blade, 2);
        assert!((p.window_s[0] - 0.1).abs() < 1e-12 && (p.window_s[1] - 0.15).abs() < 1e-12);
        assert!((p.f_ratio - 1.0).abs() < 1e-3, "{p:?}");
        assert!((p.m_ratio - 1.0).abs() < 1e-3, "{p:?}");
        // Half a sine's mean over its pass is 2/pi of its amplitude (less its sampled ends).
        assert!(
            (p.f_mean / (200.0 / std::f64::consts::PI) - 1.0).abs() < 1e-2,
            "{p:?}"
        );
        // Each pass 30% weaker than the one before (a propeller leaving the ice): the pass
        // before is 1/0.7 of the window's, beyond the report's tolerance.
        let p = previous_of(|k| 100.0 * 0.7f64.powi(k as i32), [0.15, 0.2]).unwrap();
        assert!((p.f_ratio - 1.0 / 0.7).abs() < 1e-2, "{p:?}");
        assert!(p.f_ratio - 1.0 > STEADY_TOLERANCE);
        // Two passes at once: the window before is two passes long too.
        let p = previous_of(|k| 100.0 * 0.7f64.powi(k as i32), [0.2, 0.3]).unwrap();
        assert_eq!(p.blade, 2);
        assert!((p.window_s[0] - 0.1).abs() < 1e-12);
        // The loads start at t = 0: no whole window before one starting at 0.03 s.
        assert_eq!(previous_of(|_| 100.0, [0.03, 0.08]), None);
        assert!(previous_of(|_| 100.0, [0.05, 0.1]).is_some());
    }

    /// [`blade_passes`] of the four-blade passes of [`passes`] (0.05 s each: Z = 4 at
    /// 5 rps), the force in `F_N`, a tenth of it in `M_Nm`, the other DOFs zero.
    fn passes_of(amp: impl Fn(usize) -> f64, window: [f64; 2], rps: f64) -> Option<Passes> {
        let (t, f) = passes(amp, 0.05, 8);
        let m: Vec<Vec<f64>> = f
            .iter()
            .map(|c| c.iter().map(|v| 0.1 * v).collect())
            .collect();
        let zero = vec![0.0; t.len()];
        let cols: Vec<Vec<&[f64]>> = (0..4)
            .map(|b| {
                DOFS.iter()
                    .map(|d| match *d {
                        "F_N" => &f[b][..],
                        "M_Nm" => &m[b][..],
                        _ => &zero[..],
                    })
                    .collect()
            })
            .collect();
        blade_passes(&t, window, 4, rps, &cols)
    }

    #[test]
    fn each_pass_of_a_window_is_seen_on_the_blade_in_the_ice() {
        let f = DOFS.iter().position(|d| *d == "F_N").unwrap();
        let m = DOFS.iter().position(|d| *d == "M_Nm").unwrap();
        let amp = |k: usize| 100.0 + 10.0 * k as f64;
        let p = passes_of(amp, [0.1, 0.25], 5.0).unwrap();
        // Three whole passes, 2 to 4, on blades 2, 3 and 0 in turn.
        assert_eq!(p.passes.len(), 3);
        assert_eq!(
            p.passes.iter().map(|q| q.blade).collect::<Vec<_>>(),
            [2, 3, 0]
        );
        assert!((p.period_s - 0.05).abs() < 1e-15);
        let two_over_pi = 2.0 / std::f64::consts::PI;
        for (q, k) in p.passes.iter().zip(2..) {
            assert!((q.window_s[0] - 0.05 * k as f64).abs() < 1e-12, "{q:?}");
            // Half a sine's mean over its pass is 2/pi of its amplitude, its (population)
            // std sqrt(1/2 - 4/pi^2) of it; the moment a tenth of both.
            assert!(
                (q.mean[f] / (two_over_pi * amp(k)) - 1.0).abs() < 1e-2,
                "{q:?}"
            );
            let sd = (0.5 - two_over_pi * two_over_pi).sqrt();
            assert!((q.std[f] / (sd * amp(k)) - 1.0).abs() < 2e-2, "{q:?}");
            assert!((q.mean[m] / q.mean[f] - 0.1).abs() < 1e-12);
        }
        // Over the passes: the mean of 2/pi x (120, 130, 140) and their sample scatter,
        // 2/pi x 10; the standard error that over sqrt(3).
        let d = &p.dofs[f];
        assert!((d.mean / (two_over_pi * 130.0) - 1.0).abs() < 1e-2, "{d:?}");
        assert!(
            (d.mean_scatter / (two_over_pi * 10.0) - 1.0).abs() < 3e-2,
            "{d:?}"
        );
        let se = p.standard_error(d.mean_scatter);
        assert!((se * 3f64.sqrt() - d.mean_scatter).abs() < 1e-12);
        // Identical passes scatter by the sampling only.
        let same = passes_of(|_| 100.0, [0.1, 0.25], 5.0).unwrap();
        assert!(same.dofs[f].mean_scatter < 1e-2 * same.dofs[f].mean);
        // A window that ends inside a pass holds the passes before it only; one pass, or
        // a propeller that does not turn, gives none.
        assert_eq!(passes_of(amp, [0.1, 0.24], 5.0).unwrap().passes.len(), 2);
        assert_eq!(passes_of(amp, [0.1, 0.19], 5.0), None);
        assert_eq!(passes_of(amp, [0.1, 0.25], 0.0), None);
        // The loads end at 0.4 s: passes past them do not count.
        assert_eq!(passes_of(amp, [0.3, 0.5], 5.0).unwrap().passes.len(), 2);
        assert_eq!(passes_of(amp, [0.35, 0.5], 5.0), None);
    }

    #[test]
    fn a_table_refuses_non_finite_cells_and_time_going_back() {
        let ok = table("time_s,blade0_F_N\n0.0,1.5\n0.1,2.5\n").unwrap();
        assert_eq!(ok.col("blade0_F_N").unwrap(), &[1.5, 2.5]);
        for (text, says) in [
            (
                "time_s,F\n0.0,1\n0.1,NaN\n",
                "line 3, column `F`: `NaN` is not a finite",
            ),
            (
                "time_s,F\n0.0,inf\n",
                "line 2, column `F`: `inf` is not a finite",
            ),
            (
                "time_s,F\n0.0,1\n0.2,1\n0.1,1\n",
                "line 4, column `time_s`: 0.1",
            ),
            ("time_ms,F\n1,1\n1,1\n", "times must increase"),
        ] {
            let e = table(text).unwrap_err().to_string();
            assert!(e.contains(says) && e.contains("loads.csv"), "{e}");
        }
    }

    #[test]
    fn peaks_are_found_past_a_nan() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let y = [0.0, 5.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 7.0, 0.0, 0.0];
        let p = signal::passes(&t, &y, 0.1, 2.0);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].value, p[1].value), (5.0, 7.0));
    }

    #[test]
    fn the_key_blade_is_the_one_in_the_ice() {
        // The baseline over 0.15-0.2 s at d/40: blade 3 is in the ice, 2 leaving it.
        assert_eq!(busiest_blade(&rows(&[0.0, 0.0, 0.41, 61.1]), 4), 3);
        assert_eq!(busiest_blade(&rows(&[15.0, 1.0, 0.0, 0.0]), 4), 0);
        // No load at all (a window between passes): blade 0, not an arbitrary one.
        assert_eq!(busiest_blade(&rows(&[0.0; 4]), 4), 0);
        // Equal loads go to the lowest id.
        assert_eq!(busiest_blade(&rows(&[0.0, 5.0, 5.0, 1.0]), 4), 1);
    }
}
