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

pub mod compare;
mod energy;
pub mod lsdyna;
pub mod pass_peaks;
pub mod plot;
pub mod reach;
mod report;
pub mod signal;
pub mod view;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::io::{self, OutputError};
use crate::scene::{Scene, SceneError};
use energy::energy_chart;
use plot::{Chart, Curve, PALETTE};
use report::report_md;
use signal::{FilterError, Peak, Stats};

/// The friction part of a blade's force (its magnitude), as named in `loads.csv` (after
/// `bladeK_`); the rest of the force is the ice's crushing pressure.
pub const FRICTION: &str = "friction_F_N";
/// The column suffix of the ice nodes in contact with a blade (`blade0_contact_nodes`).
pub const CONTACT_NODES: &str = "contact_nodes";

/// The six DOF and the two resultants, as named in `loads.csv` (after `bladeK_`).
pub const DOFS: [&str; 8] = [
    "Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm", "F_N", "M_Nm",
];

/// A blade's moment about its spindle point, as named in `loads.csv` (after `bladeK_`),
/// where the run wrote it: components, their resultant, the spindle torque.
pub const SPINDLE_DOFS: [&str; 5] = [
    "spindle_Mx_Nm",
    "spindle_My_Nm",
    "spindle_Mz_Nm",
    "spindle_M_Nm",
    "spindle_torque_Nm",
];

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

/// The key blade's contact patch over the window ([`contact_patch`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ContactPatch {
    pub blade: u32,
    /// Mean number of ice nodes in contact with the blade.
    pub nodes_mean: f64,
    /// The ice surface one node stands for (m^2): a quarter of a hex face where every hex
    /// has its own nodes (fracture), a whole face where hexes share them.
    pub node_area_m2: f64,
    /// `nodes_mean * node_area_m2`: the nominal contact area.
    pub area_m2: f64,
    /// The blade's mean resultant force over the mean area (Pa): the nominal pressure of
    /// the ice's pressure-area relations.
    pub pressure_pa: f64,
}

/// [`ContactPatch`] of blade `blade` from its stats (`contact_nodes` and `F_N` over the
/// window) and the scene's hex dimensions `hex` (m); `own_nodes` where every hex has its
/// own nodes (fracture), so a node stands for a quarter of a face. `None` where the run
/// wrote no contact counts (runs before them) or the blade touched no ice.
pub fn contact_patch(
    stats: &[StatRow],
    blade: u32,
    hex: [f64; 3],
    own_nodes: bool,
) -> Option<ContactPatch> {
    let mean = |dof: &str| {
        stats
            .iter()
            .find(|r| r.group == format!("blade{blade}") && r.dof == dof)
            .map(|r| r.raw.mean)
    };
    let (nodes, force) = (mean(CONTACT_NODES)?, mean("F_N")?);
    if !(nodes > 0.0) {
        return None;
    }
    let face = (hex[0] * hex[1] * hex[2]).powf(2.0 / 3.0);
    let node_area = if own_nodes { 0.25 * face } else { face };
    let area = nodes * node_area;
    Some(ContactPatch {
        blade,
        nodes_mean: nodes,
        node_area_m2: node_area,
        area_m2: area,
        pressure_pa: force / area,
    })
}

/// A run's propeller and block, built again from its scene.
pub struct Geometry {
    pub propeller: crate::mesh::Propeller,
    pub block: crate::mesh::ice::Block,
    /// The block's hex dimensions (m).
    pub hex: [f64; 3],
}

impl Geometry {
    /// `None` where the propeller cannot be built (a user's STL no longer there).
    pub fn of_scene(scene: &Scene) -> Option<Self> {
        let propeller = crate::mesh::build_propeller(scene).ok()?;
        let block = crate::mesh::place_block(scene, &propeller);
        let hex = std::array::from_fn(|k| {
            let l = block.max[k] - block.min[k];
            l / crate::scene::divisions(l, scene.mesh.size) as f64
        });
        Some(Geometry {
            propeller,
            block,
            hex,
        })
    }
}

/// The ice removed over a window ([`removal`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Removal {
    pub window_s: [f64; 2],
    /// The volume the disc swept through the block (m^3): the block's section inside the
    /// tip circle times the advance while the disc's front is inside the block.
    pub swept_m3: f64,
    /// The volume of the hexes eroded (m^3).
    pub eroded_m3: f64,
    /// `eroded_m3 / swept_m3` (NaN where nothing was swept).
    pub eroded_share: f64,
    /// The share of the swept ice that some blade section passes through
    /// ([`reach::Reach::share`]); the rest stays between the bands the blades cut.
    pub reach_share: f64,
    /// The chip, V / (n Z), m.
    pub chip_m: f64,
}

/// Radial bands [`removal`] measures the blades' reach over.
const REACH_BANDS: usize = 64;

/// [`Removal`] of the run in `dir` (scene `scene`) over `window`, from its `energy.csv`
/// (`live_hexes`, the last row at or before each end) and the scene's propeller and block
/// built again. `None` where either is missing.
pub fn removal(
    dir: &Path,
    scene: &Scene,
    window: [f64; 2],
    geometry: &Geometry,
) -> Option<Removal> {
    let energy = Table::read(&dir.join("energy.csv")).ok()?;
    let (t, live) = (energy.col("time_s")?, energy.col("live_hexes")?);
    let at = |x: f64| {
        let i = t.iter().rposition(|&ti| ti <= x + 1e-12)?;
        Some(live[i])
    };
    let (a, b) = (
        at(window[0]).or_else(|| live.first().copied())?,
        at(window[1])?,
    );
    let (prop, block) = (&geometry.propeller, &geometry.block);
    let hex: f64 = geometry.hex.iter().product();
    let thickness = block.max[0] - block.min[0];
    let m = &scene.motion;
    let reach = reach::reach(
        &prop.surface,
        scene.propeller.blades,
        prop.radius,
        reach::Turning {
            sense: scene.propeller.hand.sense(),
            rotation_rps: m.rotation_rps,
            advance_mps: m.advance_mps,
        },
        block,
        REACH_BANDS,
    )?;
    let depth = |x: f64| (m.advance_mps * x - scene.ice.clearance).clamp(0.0, thickness);
    let swept = reach.swept_area_m2 * (depth(window[1]) - depth(window[0]));
    let eroded = (a - b) * hex;
    Some(Removal {
        window_s: window,
        swept_m3: swept,
        eroded_m3: eroded,
        eroded_share: if swept > 0.0 {
            eroded / swept
        } else {
            f64::NAN
        },
        reach_share: reach.share,
        chip_m: reach.chip_m,
    })
}

/// How far apart (relative) the window's and the window before's means may be for the
/// report to call the window steady milling. On the model test's sheet at d/40 two
/// consecutive passes differ by up to 10% from the mesh alone (where each cuts against the
/// element boundaries; `validation/README.md`); the first pass against the second, by 7x;
/// the block's passes against its back face, by 2x.
pub const STEADY_TOLERANCE: f64 = 0.15;

/// The window of the same length just before the analysis window: its busiest blade's mean
/// resultant force and moment (raw), and their ratios to the key blade's over the window.
/// In steady milling a window of whole blade passes repeats the one before it, with another
/// blade in the ice, so both ratios are near 1; far from 1, one of the two windows holds a
/// transient: the blades' entry into the ice, or the propeller leaving it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PreviousWindow {
    pub window_s: [f64; 2],
    pub blade: u32,
    pub f_mean: f64,
    pub m_mean: f64,
    /// `f_mean` over the key blade's mean resultant force over the window.
    pub f_ratio: f64,
    /// `m_mean` over the key blade's mean resultant moment over the window.
    pub m_ratio: f64,
}

/// [`PreviousWindow`] from the loads' times `t`, each blade's resultant force `f[b]` and
/// moment `m[b]`, and the key blade's means over `window`: `None` when the loads do not
/// reach back a whole window before it, or it holds fewer than two rows. The busiest blade
/// is the one with the largest mean force, the lowest id among equals (as
/// [`busiest_blade`]). Rows are taken as the window takes them: `start <= t <= end`.
pub fn previous_window(
    t: &[f64],
    window: [f64; 2],
    f: &[&[f64]],
    m: &[&[f64]],
    key_means: (f64, f64),
) -> Option<PreviousWindow> {
    let len = window[1] - window[0];
    let w = [window[0] - len, window[0]];
    // A start a rounding below the first row is the first row.
    if t.is_empty() || w[0] < t[0] - 1e-9 * len {
        return None;
    }
    let rows: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= w[0] && t[i] <= w[1])
        .collect();
    if rows.len() < 2 {
        return None;
    }
    let mean = |c: &[f64]| rows.iter().map(|&i| c[i]).sum::<f64>() / rows.len() as f64;
    let fm: Vec<f64> = f.iter().map(|c| mean(c)).collect();
    let blade = busiest(&fm);
    let (f_mean, m_mean) = (fm[blade], mean(m[blade]));
    let ratio = |a: f64, b: f64| if b != 0.0 { a / b } else { f64::NAN };
    Some(PreviousWindow {
        window_s: w,
        blade: blade as u32,
        f_mean,
        m_mean,
        f_ratio: ratio(f_mean, key_means.0),
        m_ratio: ratio(m_mean, key_means.1),
    })
}

/// One whole blade pass inside the analysis window ([`blade_passes`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BladePass {
    pub window_s: [f64; 2],
    /// The blade in the ice over the pass: the largest mean resultant force, the lowest id
    /// among equals (as [`busiest_blade`]).
    pub blade: u32,
    /// That blade's raw mean and standard deviation over the pass of each of [`DOFS`], in
    /// their order.
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// One DOF over the window's blade passes ([`Passes`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PassDof {
    pub dof: String,
    /// The mean over the passes of each pass's mean, and its sample standard deviation
    /// across the passes (the pass-to-pass scatter).
    pub mean: f64,
    pub mean_scatter: f64,
    /// The same of each pass's standard deviation.
    pub std: f64,
    pub std_scatter: f64,
}

/// The window's whole blade passes, each seen on the blade in the ice over it, where the
/// window holds two or more ([`blade_passes`]).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Passes {
    /// The blade-pass period 1/(Z n), s.
    pub period_s: f64,
    pub passes: Vec<BladePass>,
    /// Per DOF of [`DOFS`], in their order.
    pub dofs: Vec<PassDof>,
}

impl Passes {
    /// The standard error of a mean over the passes with this scatter: scatter / sqrt(P).
    pub fn standard_error(&self, scatter: f64) -> f64 {
        scatter / (self.passes.len() as f64).sqrt()
    }
}

/// Blade passes per second, Z n: the one place the grid of passes comes from.
pub fn blade_pass_rate(blades: u32, rotation_rps: f64) -> f64 {
    f64::from(blades) * rotation_rps
}

/// The whole blade passes in `window`: the periods [j, j + 1] / (Z n) on the blade-phase
/// grid of t = 0 (as the studies' pass windows, `study::steady_window`) that lie inside
/// it, each seen on the blade with the largest mean resultant force over it. `cols[b][d]`
/// is blade b's column of `DOFS[d]`. A pass counts where the loads cover it, to within a
/// row, with two rows or more (rows are taken as the window takes them: `start <= t <=
/// end`); `None` where fewer than two passes count.
///
/// A window of several passes sees each blade out of the ice most of the time, so one
/// blade's statistics over it (the key blade's in `stats`) mix its pass with the others':
/// on a sheet the blades pass through the ice one at a time. Pass by pass, each on the
/// blade in the ice, the means and standard deviations are those of one pass, as the
/// window of one pass gives, and their scatter across the passes is the uncertainty of
/// one pass's figure (milling is chaotic: no two passes are alike).
pub fn blade_passes(
    t: &[f64],
    window: [f64; 2],
    blades: u32,
    rotation_rps: f64,
    cols: &[Vec<&[f64]>],
) -> Option<Passes> {
    let zn = blade_pass_rate(blades, rotation_rps);
    if zn.is_nan() || zn <= 0.0 || t.is_empty() {
        return None;
    }
    // A window end a rounding off a pass boundary is on it.
    // The loads cover a pass to within a row (the last row is the end of the run's last
    // whole output interval): no pass outside them is looked at.
    let spacing = (t[t.len() - 1] - t[0]) / (t.len().max(2) - 1) as f64;
    let (start, end) = (
        window[0].max(t[0] - spacing),
        window[1].min(t[t.len() - 1] + spacing),
    );
    if !(start < end) {
        return None;
    }
    let first = (start * zn - 1e-9).ceil().max(0.0) as u64;
    let last = (end * zn + 1e-9).floor() as u64;
    if last < first + 2 {
        return None;
    }
    let f = DOFS.iter().position(|d| *d == "F_N").expect("F_N is a DOF");
    let mut passes = Vec::new();
    for j in first..last {
        let w = [j as f64 / zn, (j + 1) as f64 / zn];
        if w[0] < t[0] - spacing || w[1] > t[t.len() - 1] + spacing {
            continue;
        }
        let rows: Vec<usize> = (0..t.len())
            .filter(|&i| t[i] >= w[0] && t[i] <= w[1])
            .collect();
        if rows.len() < 2 {
            continue;
        }
        let of = |c: &[f64]| {
            let v: Vec<f64> = rows.iter().map(|&i| c[i]).collect();
            signal::stats(&v).expect("two rows or more")
        };
        let fm: Vec<f64> = cols.iter().map(|c| of(c[f]).mean).collect();
        let blade = busiest(&fm);
        let s: Vec<Stats> = cols[blade].iter().map(|c| of(c)).collect();
        passes.push(BladePass {
            window_s: w,
            blade: blade as u32,
            mean: s.iter().map(|s| s.mean).collect(),
            std: s.iter().map(|s| s.std).collect(),
        });
    }
    if passes.len() < 2 {
        return None;
    }
    let dofs = DOFS
        .iter()
        .enumerate()
        .map(|(d, dof)| {
            let (mean, mean_scatter, _, _) =
                study::spread(&passes.iter().map(|p| p.mean[d]).collect::<Vec<_>>());
            let (std, std_scatter, _, _) =
                study::spread(&passes.iter().map(|p| p.std[d]).collect::<Vec<_>>());
            PassDof {
                dof: dof.to_string(),
                mean,
                mean_scatter,
                std,
                std_scatter,
            }
        })
        .collect();
    Some(Passes {
        period_s: 1.0 / zn,
        passes,
        dofs,
    })
}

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
    let loads = Table::read_run_series(&loads_path)?;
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
    let pick = |c: &[f64]| -> Vec<f64> { in_window.iter().map(|&i| c[i]).collect() };
    let column = |name: &str| -> Result<usize, PostError> {
        loads
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| table_err(format!("no `{name}` column")))
    };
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
            .filter_map(|dof| column(&format!("{g}_{dof}")).ok().map(|k| (*dof, Ok(k))));
        for (dof, k) in DOFS
            .iter()
            .map(|dof| (*dof, column(&format!("{g}_{dof}"))))
            .chain(column(&friction).ok().map(|k| (FRICTION, Ok(k))))
            .chain(column(&nodes).ok().map(|k| (CONTACT_NODES, Ok(k))))
            .chain(spindle)
        {
            let k = k?;
            stats.push(StatRow {
                group: g.clone(),
                dof: dof.to_string(),
                raw: signal::stats(&pick(&loads.cols[k])).expect("window is not empty"),
                filtered: signal::stats(&pick(&filtered[k])).expect("window is not empty"),
            });
        }
    }
    let tw = pick(&t);
    let key = match opts.key_blade {
        Some(k) => k,
        None => busiest_blade(&stats, blades),
    };
    let resultants = |dof: &str| -> Result<Vec<&[f64]>, PostError> {
        (0..blades)
            .map(|b| Ok(&loads.cols[column(&format!("blade{b}_{dof}"))?][..]))
            .collect()
    };
    let key_mean = |dof: &str| {
        stats
            .iter()
            .find(|r| r.group == format!("blade{key}") && r.dof == dof)
            .map_or(f64::NAN, |r| r.raw.mean)
    };
    let previous_window = previous_window(
        &t,
        window,
        &resultants("F_N")?,
        &resultants("M_Nm")?,
        (key_mean("F_N"), key_mean("M_Nm")),
    );
    let passes = {
        let cols: Vec<Vec<&[f64]>> = (0..blades)
            .map(|b| {
                DOFS.iter()
                    .map(|dof| Ok(&loads.cols[column(&format!("blade{b}_{dof}"))?][..]))
                    .collect::<Result<_, PostError>>()
            })
            .collect::<Result<_, _>>()?;
        blade_passes(&t, window, blades, scene.motion.rotation_rps, &cols)
    };
    let min_gap = 0.25 / scene.motion.rotation_rps;
    let mut peaks = Vec::new();
    // A pass is a blade's load above a fraction of the largest on any blade: a blade that
    // never reached the ice has none (the filter's ringing of another's is not one).
    let spindle = loads.col("blade0_spindle_M_Nm").is_some();
    let dofs: &[&str] = if spindle {
        &["F_N", "M_Nm", "spindle_M_Nm"]
    } else {
        &["F_N", "M_Nm"]
    };
    let mut top = [0.0_f64; 3];
    for (d, dof) in dofs.iter().enumerate() {
        for b in 0..blades {
            let k = column(&format!("blade{b}_{dof}"))?;
            top[d] = pick(&filtered[k]).iter().copied().fold(top[d], f64::max);
        }
    }
    for b in 0..blades {
        for (d, dof) in dofs.iter().enumerate() {
            let name = format!("blade{b}_{dof}");
            let k = column(&name)?;
            let found =
                signal::passes_above(&tw, &pick(&filtered[k]), PASS_FRACTION * top[d], min_gap);
            peaks.push(PeakSet {
                cut_at_start: found.first().is_some_and(|p| p.start <= tw[0]),
                cut_at_end: found.last().is_some_and(|p| p.end >= tw[tw.len() - 1]),
                peaks: found,
                column: name,
            });
        }
    }
    let pass_peaks = {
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
                    .map(|l| {
                        column(&format!("blade{b}_{l}"))
                            .ok()
                            .map(|k| pick(&filtered[k]))
                    })
                    .collect()
            })
            .collect();
        let raw: Vec<Vec<f64>> = (0..blades)
            .map(|b| Ok(pick(&loads.cols[column(&format!("blade{b}_F_N"))?])))
            .collect::<Result<_, PostError>>()?;
        pass_peaks::of_passes(&tw, &passes, &cut, &series, &raw)
    };
    let pass_spread = pass_peaks::spread(&pass_peaks, key, blades);
    let cutoff_sensitivity = {
        let whole: Vec<[f64; 2]> = pass_peaks
            .iter()
            .filter(|p| p.blade == key && !p.cut)
            .map(|p| [p.start, p.end])
            .collect();
        pass_peaks::cutoff_sensitivity(&loads, key, fs, opts.order, &whole)
    };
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
        if rcforc.is_none() && loads.col(&format!("blade{key}_spindle_M_Nm")).is_some() {
            MomentPoint::Spindle
        } else {
            MomentPoint::Centre
        },
    );
    if let Some(path) = &opts.measured {
        let m = match &rcforc {
            Some(rc) => lsdyna::rcforc_loads(path, rc, key, scene.motion.advance_mps)?,
            None => read_measured(path, &loads, key, moment_point)?,
        };
        for (name, mt, my) in &m {
            let k = column(name)?;
            let found = compare::compare(
                name,
                path,
                compare::Series {
                    t: &t,
                    y: &loads.cols[k],
                },
                compare::Series { t: mt, y: my },
                window,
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

    let out = dir.join("post");
    let plots_dir = out.join("plots");
    io::create_dir(&plots_dir)?;
    let mut plots = Vec::new();
    for dof in DOFS {
        let k = column(&format!("blade{key}_{dof}"))?;
        let (raw, fil) = (pick(&loads.cols[k]), pick(&filtered[k]));
        let stem = format!("blade{key}_{}", dof_stem(dof));
        Chart {
            title: format!("blade {key} (key blade): {}", dof_title(dof)),
            x_label: plot::TIME_AXIS.into(),
            y_label: dof_axis(dof),
            curves: vec![
                curve("raw", &tw, &raw, PALETTE[7], 1),
                curve(
                    &format!("filtered ({} Hz, order {})", opts.cutoff_hz, opts.order),
                    &tw,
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
                    pick(&filtered[column(&format!("blade{b}_{dof}"))?]),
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
                .map(|(b, (label, y))| curve(label, &tw, y, PALETTE[b % PALETTE.len()], 2))
                .collect(),
        }
        .write(&plots_dir.join(&stem))?;
        plots.push(stem);
    }
    plots.extend(energy_chart(dir, &plots_dir)?);
    for (name, c) in &compared_series {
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

    let geom = Geometry::of_scene(&scene);
    let contact = geom
        .as_ref()
        .and_then(|g| contact_patch(&stats, key, g.hex, scene.effects.fracture));
    let summary = PostSummary {
        scene: scene.name.clone(),
        window_s: window,
        cutoff_hz: opts.cutoff_hz,
        order: opts.order,
        key_blade: key,
        key_blade_chosen: opts.key_blade.is_none(),
        samples: in_window.len(),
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
    write_tables(&out, &loads, &filtered, &summary)?;
    let report = report_md(dir, &scene, &summary)?;
    io::write_atomic(&dir.join("report.md"), |w| w.write_all(report.as_bytes()))?;
    Ok(summary)
}

/// The sample rate (Hz) of evenly spaced times `t` (at least two).
fn sample_rate(t: &[f64]) -> f64 {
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
fn busiest(means: &[f64]) -> usize {
    (0..means.len()).fold(0, |best, b| if means[b] > means[best] { b } else { best })
}

/// A run without propeller contact has no loads: its report is the run and the ledger.
fn post_without_loads(
    dir: &Path,
    scene: &Scene,
    opts: &PostOptions,
) -> Result<PostSummary, PostError> {
    let plots_dir = dir.join("post").join("plots");
    io::create_dir(&plots_dir)?;
    let plots = energy_chart(dir, &plots_dir)?;
    let summary = PostSummary {
        scene: scene.name.clone(),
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

fn curve<'a>(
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

fn dof_stem(dof: &str) -> &str {
    dof.split('_').next().unwrap_or(dof)
}

fn dof_title(dof: &str) -> String {
    match dof {
        "F_N" => "resultant force".into(),
        "M_Nm" => "resultant moment".into(),
        d => dof_stem(d).to_string(),
    }
}

fn dof_axis(dof: &str) -> String {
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

fn write_tables(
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

pub mod study;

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
