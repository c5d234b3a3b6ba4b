//! Studies: many runs of one scene, and what their loads and costs show together.
//!
//! - `icemill study mesh SCENE --sizes S4,S3,S2`: the scene at each mesh size, one after
//!   the other with every core (their wall times are the measurement); the table gives
//!   size, element counts, steps, wall time, peak memory, grind time and the key blade's
//!   resultant force and moment (mean, standard deviation) with their differences from the
//!   finest mesh, and the plots show the statistics against the size and the error against
//!   the wall time. Before running, it predicts each case's wall time (estimated steps x
//!   hexes x this machine's calibrated cost of a hex-step, `solve::calibrate`), and after,
//!   how far off it was.
//! - `icemill study sweep SCENE --set motion.rotation_rps=3,4,5,6,7 [--set ...]`: the grid
//!   of every combination of the listed values (a `--set` with one value, or a YAML list in
//!   brackets, applies to every case), run side by side as the cores allow; the table and
//!   plots give the mean and standard deviation of the chosen DOF (default Fx and My of the
//!   key blade) in units and in percent of the base case (the case with the scene's own
//!   values), and the key blade's force over the rotation angle for every case.
//! - `icemill study scatter SCENE --copies 6`: copies of the scene with the block moved by
//!   0, 1, 2, ... nm (`--shift-nm`), run as the sweep runs; `spread.csv` and the study's
//!   table give, for each load statistic of the key blade (raw and filtered mean, std and
//!   peak) and the final energies, the mean over the copies and their spread. The copies'
//!   differences are chance (milling is chaotic), the yardstick for any other study.
//! - `--emit slurm`: write the cases and a Slurm job-array script instead of running them;
//!   `icemill study collect DIR` aggregates whatever cases have finished, wherever they ran.
//!
//! Every case is an `icemill run` directory `DIR/cases/NAME`; a case is finished when its
//! `post/post.json` exists (written last), so a killed study reruns only the cases that
//! did not finish. `DIR/study.json` holds the study; the results are `DIR/study.csv`,
//! `DIR/plots/` and `DIR/study.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::{self, OutputError};
use crate::post::plot::{Chart, Curve, PALETTE};
use crate::post::{PostError, STEADY_TOLERANCE, num};
use crate::scene::Scene;

mod aggregate;
mod launch;
mod passes;
mod rows;

pub use aggregate::*;
pub use launch::*;
pub use passes::*;
pub use rows::*;

/// A study, as written to `study.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Study {
    /// `mesh` or `sweep`.
    pub kind: String,
    /// The scene file (absolute).
    pub scene: PathBuf,
    /// Overrides of every case.
    pub fixed: Vec<String>,
    /// The swept fields and their values, in grid order.
    pub swept: Vec<(String, Vec<String>)>,
    pub cases: Vec<Case>,
    /// DOF (as in loads.csv after `bladeK_`) aggregated.
    pub dofs: Vec<String>,
    /// The blade aggregated; `None`: each case's busiest blade over its window (the one in
    /// the ice, see `post::busiest_blade`).
    pub key_blade: Option<u32>,
    /// `icemill post` options passed to every case (`--cutoff`, `--order`).
    pub post_args: Vec<String>,
    /// Predicted wall time per case (mesh study), s.
    pub predicted_s: Vec<Option<f64>>,
    /// The analysis window in revolutions of the propeller (`--window-revolutions`): each
    /// case's window and end are these over its own rotation rate, so that every case is
    /// seen over the same blade angles (the same passes).
    #[serde(default)]
    pub window_revolutions: Option<[f64; 2]>,
    /// The analysis window as one blade pass at an advance (`--window-advance MM`): in
    /// each case the blade-pass period 1/(Z n) on the blade-phase grid of t = 0 (the
    /// blades stand as they do at t = 0, rotated by whole blade pitches) whose centre is
    /// nearest the time the propeller has advanced MM. So every case is seen over one
    /// pass, at the same blade angles, with the propeller at the same place in the ice
    /// within half a chip (V / (2 Z n)). SPEC's 0.15 to 0.2 s of the baseline is 87.5 mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_advance_mm: Option<f64>,
    /// The analysis window as a blade pass of steady milling (`--window-steady PASS`): in
    /// each case the PASS-th blade-pass period 1/(Z n) on the blade-phase grid of t = 0
    /// that starts at or after the time the disc is into the ice by the blades' depth in
    /// the cut radii (`mesh::full_engagement`, with the clearance). From then on every
    /// blade passes through the ice over all of its depth: the pass is not the entry's,
    /// whatever the advance, rotation or depth of the case. With PASS = 2 the pass before
    /// it is such a pass too.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_steady: Option<u32>,
    /// With a window at an advance or of steady milling: the window is this many blade
    /// passes from the rule's pass (`--passes N`; `None` is one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_passes: Option<u32>,
}

/// One case: its directory name under `cases/` and its values of the swept fields.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Case {
    pub name: String,
    pub values: Vec<String>,
    /// The period of one revolution in this case, s (with a window in revolutions).
    #[serde(default)]
    pub revolution_s: Option<f64>,
    /// The case's rotation rate, rps (with a window in revolutions): its window and end
    /// are A/n and B/n, one correctly rounded division each, so that SPEC's 0.75,1 at
    /// 5 rps is exactly the baseline's own [0.15, 0.2] and a run of the baseline is the
    /// study's base case (A times the period 1/n would be 0.15000000000000002).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_rps: Option<f64>,
    /// The case's window, s (with a window at an advance, `Study::window_advance_mm`, or
    /// of steady milling, `Study::window_steady`); the case runs to its end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_s: Option<[f64; 2]>,
}

/// How a study sets each case's end and analysis window from its motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WindowRule {
    /// `--window-revolutions START,END` (see `Study::window_revolutions`).
    Revolutions([f64; 2]),
    /// `--window-advance MM` (see `Study::window_advance_mm`), over this many passes
    /// from there (`--passes`, `Study::window_passes`).
    Advance(f64, u32),
    /// `--window-steady PASS` (see `Study::window_steady`), PASS from 1, over this many
    /// passes from it.
    Steady(u32, u32),
}

/// The blade pass nearest an advance (see `Study::window_advance_mm`): the window
/// [j, j + 1] / (Z n), j the whole number nearest t Z n - 1/2 (at least 0), t = mm / V.
/// Each end is one correctly rounded division, so the baseline's (Z = 4, n = 5, V = 0.5,
/// 87.5 mm) is exactly [0.15, 0.2].
pub fn pass_window(advance_mm: f64, blades: u32, rotation_rps: f64, advance_mps: f64) -> [f64; 2] {
    let zn = crate::post::blade_pass_rate(blades, rotation_rps);
    let t = advance_mm / 1000.0 / advance_mps;
    let j = (t * zn - 0.5).round().max(0.0);
    [j / zn, (j + 1.0) / zn]
}

/// `window`, one blade pass of the grid of [`pass_window`] and [`steady_window`], made
/// `passes` passes long: [j, j + passes] / (Z n), each end one correctly rounded division
/// (so one pass is `window` itself).
pub fn passes_long(window: [f64; 2], passes: u32, blades: u32, rotation_rps: f64) -> [f64; 2] {
    let zn = crate::post::blade_pass_rate(blades, rotation_rps);
    let j = (window[0] * zn).round();
    [j / zn, (j + f64::from(passes)) / zn]
}

/// The `pass`-th blade pass of steady milling (see `Study::window_steady`), from 1: the
/// window [j, j + 1] / (Z n), j = i + pass - 1, i the smallest whole number with
/// i / (Z n) >= `engaged_s` (the time of full engagement), at least 0. As
/// [`pass_window`], each end is one correctly rounded division: at 5 rps and four blades
/// the passes start exactly at 0.1, 0.15, 0.2 ...
pub fn steady_window(engaged_s: f64, pass: u32, blades: u32, rotation_rps: f64) -> [f64; 2] {
    let zn = crate::post::blade_pass_rate(blades, rotation_rps);
    // The pass that starts at engagement to rounding is that pass, not the next.
    let first = (engaged_s * zn * (1.0 - 1e-12)).ceil().max(0.0);
    let j = first + f64::from(pass.max(1) - 1);
    [j / zn, (j + 1.0) / zn]
}

/// Whether an override's value is a comma list of values to sweep (not a bracketed YAML
/// list or map, which is one value).
pub fn is_swept(value: &str) -> bool {
    let v = value.trim();
    v.contains(',') && !v.starts_with('[') && !v.starts_with('{')
}

impl Study {
    /// The study of `scene` over the grid of `sets`: an override whose value is a comma
    /// list (not a bracketed YAML list) is swept, any other is fixed. Every case's scene
    /// is validated here, before anything runs.
    pub fn new(
        kind: &str,
        scene: &Path,
        sets: &[String],
        dofs: Vec<String>,
        key_blade: Option<u32>,
        post_args: Vec<String>,
        window: Option<WindowRule>,
    ) -> Result<Study, PostError> {
        let (window_revolutions, window_advance_mm) = match window {
            None | Some(WindowRule::Steady(..)) => (None, None),
            Some(WindowRule::Revolutions(r)) => (Some(r), None),
            Some(WindowRule::Advance(mm, _)) => (None, Some(mm)),
        };
        let window_steady = match window {
            Some(WindowRule::Steady(0, _)) => {
                return Err(PostError::Option(
                    "--window-steady 0: give the blade pass of steady milling to analyse, from 1 (the first)".into(),
                ));
            }
            Some(WindowRule::Steady(pass, _)) => Some(pass),
            _ => None,
        };
        let window_passes = match window {
            Some(WindowRule::Advance(_, 0) | WindowRule::Steady(_, 0)) => {
                return Err(PostError::Option(
                    "--passes 0: give the number of blade passes the window holds, 1 or more"
                        .into(),
                ));
            }
            Some(WindowRule::Advance(_, n) | WindowRule::Steady(_, n)) if n > 1 => Some(n),
            _ => None,
        };
        let mut fixed = Vec::new();
        let mut swept: Vec<(String, Vec<String>)> = Vec::new();
        for s in sets {
            let Some((path, value)) = s.split_once('=') else {
                return Err(PostError::Option(format!(
                    "--set {s}: expected PATH=VALUE or PATH=V1,V2,..."
                )));
            };
            let v = value.trim();
            if is_swept(v) {
                let values: Vec<String> = v.split(',').map(|x| x.trim().to_string()).collect();
                if values.iter().any(String::is_empty) {
                    return Err(PostError::Option(format!("--set {s}: an empty value")));
                }
                swept.push((path.trim().to_string(), values));
            } else {
                fixed.push(s.clone());
            }
        }
        if swept.is_empty() {
            return Err(PostError::Option(
                "nothing to sweep: give a field with several values, e.g. --set motion.rotation_rps=3,4,5".into(),
            ));
        }
        let mut cases = vec![Case {
            name: String::new(),
            values: Vec::new(),
            revolution_s: None,
            rotation_rps: None,
            window_s: None,
        }];
        for (path, values) in &swept {
            let short = path.rsplit('.').next().unwrap_or(path);
            cases = cases
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        let part = format!("{short}={v}").replace(['/', ' '], "_");
                        c.name = if c.name.is_empty() {
                            part
                        } else {
                            format!("{}_{part}", c.name)
                        };
                        c.values.push(v.clone());
                        c
                    })
                })
                .collect();
        }
        let scene = std::fs::canonicalize(scene).map_err(|source| PostError::Read {
            path: scene.display().to_string(),
            source,
        })?;
        if let Some(mm) = window_advance_mm
            && !(mm.is_finite() && mm >= 0.0)
        {
            return Err(PostError::Option(format!(
                "--window-advance {mm}: give the propeller's advance in mm, 0 or more"
            )));
        }
        let rule = if window_revolutions.is_some() {
            Some("--window-revolutions")
        } else if window_advance_mm.is_some() {
            Some("--window-advance")
        } else if window_steady.is_some() {
            Some("--window-steady")
        } else {
            None
        };
        if let Some([a, b]) = window_revolutions
            && !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b)
        {
            return Err(PostError::Option(format!(
                "--window-revolutions {a},{b}: give START,END with 0 <= START < END (revolutions of the propeller)"
            )));
        }
        if let Some(rule) = rule {
            let named = |p: &str| {
                fixed
                    .iter()
                    .any(|f| f.split('=').next().map(str::trim) == Some(p))
                    || swept.iter().any(|(q, _)| q == p)
            };
            for p in ["time.end_s", "post.window_s"] {
                if named(p) {
                    return Err(PostError::Option(format!(
                        "{rule} sets each case's `time.end_s` and `post.window_s` from its motion; do not also --set `{p}`"
                    )));
                }
            }
        }
        let mut study = Study {
            kind: kind.into(),
            predicted_s: vec![None; cases.len()],
            scene,
            fixed,
            swept,
            cases,
            dofs,
            key_blade,
            post_args,
            window_revolutions,
            window_advance_mm,
            window_steady,
            window_passes,
        };
        for i in 0..study.cases.len() {
            let s = Scene::load(&study.scene, &study.overrides(&study.cases[i]))?;
            let c = &mut study.cases[i];
            if window_revolutions.is_some() {
                c.revolution_s = Some(1.0 / s.motion.rotation_rps);
                c.rotation_rps = Some(s.motion.rotation_rps);
            }
            if let Some(mm) = window_advance_mm {
                let m = &s.motion;
                if !(m.advance_mps > 0.0 && m.rotation_rps > 0.0) {
                    return Err(PostError::Option(format!(
                        "--window-advance: case {} has motion.advance_mps = {} and motion.rotation_rps = {}; the rule needs both above 0",
                        c.name, m.advance_mps, m.rotation_rps
                    )));
                }
                c.window_s = Some(passes_long(
                    pass_window(mm, s.propeller.blades, m.rotation_rps, m.advance_mps),
                    window_passes.unwrap_or(1),
                    s.propeller.blades,
                    m.rotation_rps,
                ));
            }
            if let Some(pass) = window_steady {
                let prop = crate::mesh::build_propeller(&s)?;
                let engaged = crate::mesh::full_engagement(&s, &prop);
                let m = &s.motion;
                let Some((_, t)) = engaged.filter(|_| m.rotation_rps > 0.0) else {
                    return Err(PostError::Option(format!(
                        "--window-steady: case {} has motion.advance_mps = {} and motion.rotation_rps = {}{}; the rule needs both above 0 and blades that reach the ice",
                        c.name,
                        m.advance_mps,
                        m.rotation_rps,
                        if engaged.is_none() && m.advance_mps > 0.0 {
                            format!(
                                ", and no blade reaches radii above R - h = {} mm",
                                num((prop.radius - s.ice.cutting_depth) * 1e3)
                            )
                        } else {
                            String::new()
                        }
                    )));
                };
                c.window_s = Some(passes_long(
                    steady_window(t, pass, s.propeller.blades, m.rotation_rps),
                    window_passes.unwrap_or(1),
                    s.propeller.blades,
                    m.rotation_rps,
                ));
            }
            if rule.is_some() {
                Scene::load(&study.scene, &study.overrides(&study.cases[i]))?;
            }
        }
        Ok(study)
    }

    /// The overrides of case `c`: the fixed ones, then its swept values, then (with a
    /// window in revolutions) its end and window in s.
    pub fn overrides(&self, c: &Case) -> Vec<String> {
        let mut o = self.fixed.clone();
        for ((path, _), v) in self.swept.iter().zip(&c.values) {
            o.push(format!("{path}={v}"));
        }
        if let Some([start, end]) = c.window_s {
            o.push(format!("time.end_s={end:?}"));
            o.push(format!("post.window_s=[{start:?}, {end:?}]"));
        } else if let Some([a, b]) = self.window_revolutions {
            // A study written before `rotation_rps` was kept has only the period.
            let at = |r: f64| match (c.rotation_rps, c.revolution_s) {
                (Some(n), _) => Some(r / n),
                (None, Some(period)) => Some(r * period),
                (None, None) => None,
            };
            if let (Some(end), Some(start)) = (at(b), at(a)) {
                o.push(format!("time.end_s={end:?}"));
                o.push(format!("post.window_s=[{start:?}, {end:?}]"));
            }
        }
        o
    }

    /// The `icemill` arguments that run case `c` into `dir` (its case directory).
    pub fn run_args(&self, c: &Case, dir: &Path, threads: Option<usize>) -> Vec<String> {
        let mut a = vec![
            "run".to_string(),
            self.scene.display().to_string(),
            "-o".into(),
            dir.display().to_string(),
            "--quiet".into(),
            // A case killed part-way (or requeued) continues from its last checkpoint.
            "--resume".into(),
        ];
        if let Some(k) = self.key_blade {
            a.push("--key-blade".into());
            a.push(k.to_string());
        }
        if let Some(t) = threads {
            a.push("--threads".into());
            a.push(t.to_string());
        }
        a.extend(self.post_args.iter().cloned());
        for o in self.overrides(c) {
            a.push("--set".into());
            a.push(o);
        }
        a
    }

    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        io::create_dir(dir)?;
        let json = serde_json::to_vec_pretty(self).expect("a study serialises");
        io::write_atomic(&dir.join("study.json"), |w| w.write_all(&json))
    }

    /// How the tables and plots name the blade aggregated.
    pub fn key_label(&self) -> String {
        match self.key_blade {
            Some(k) => format!("blade {k}"),
            None => "the key blade (each case's busiest over its window)".into(),
        }
    }

    /// The study of directory `dir`. Its scene is the study's own copy beside
    /// `study.json`, where the study wrote it: a study directory moved or copied (into a
    /// repository, to another machine) reads its own copy, not the path it was made at.
    pub fn read(dir: &Path) -> Result<Study, PostError> {
        let mut st: Study = read_json(&dir.join("study.json"))?;
        let own = dir.join("scene.yaml");
        if own.is_file() {
            st.scene = own;
        }
        Ok(st)
    }
}

/// Whether the case directory holds a finished run (its post summary is written last).
pub fn finished(case_dir: &Path) -> bool {
    case_dir.join("post/post.json").is_file()
}

/// One finished case, read back.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub case: String,
    pub values: Vec<String>,
    pub hexes: u64,
    pub cohesive: u64,
    pub element_size_mm: f64,
    pub steps: u64,
    pub wall_s: f64,
    pub peak_rss_mb: f64,
    pub grind_ns: f64,
    pub predicted_s: Option<f64>,
    /// The simulated time (s) the case was last resumed from, if it was.
    pub resumed_at_s: Option<f64>,
    /// The blade aggregated (the case's post's key blade).
    pub key_blade: u32,
    /// (DOF, mean, std) of the key blade over the case's window.
    pub loads: Vec<(String, f64, f64)>,
    /// The same DOFs in more detail: raw mean, std and peak (largest magnitude), then the
    /// same of the filtered signal.
    pub detail: Vec<(String, [f64; 6])>,
    /// The final ledger's propeller work, plastic, fracture and friction energy, J.
    pub energies: Vec<(String, f64)>,
    /// The window before the case's (the same length): its busiest blade's mean resultant
    /// force and moment over the key blade's in the window (`post.json` →
    /// `previous_window`); near 1 in steady milling. `None` where the loads do not reach
    /// back that far, or the case's post is older than the check.
    pub previous: Option<[f64; 2]>,
    /// The ice eroded over the window over the ice the disc swept, and the share of the
    /// swept ice the blades' sections reach (`post.json` → `removal`). `None` where the
    /// case's post is older than the measure.
    pub removal: Option<[f64; 2]>,
    /// The key blade's contact patch over the window: its nominal area (m^2) and mean
    /// pressure (Pa) (`post.json` → `contact`). `None` where the run did not count its
    /// contact nodes.
    pub contact: Option<[f64; 2]>,
    /// The window pass by pass (`post.json` → `passes`, `post::blade_passes`), where it
    /// holds two whole blade passes or more: per pass, in time order, per DOF of `loads`
    /// (in its order), the pass's mean and std on the blade in the ice.
    pub passes: Option<Vec<Vec<[f64; 2]>>>,
}

/// The statistics a scatter study gives the spread of, in [`Row::detail`]'s order.
pub const DETAIL: [&str; 6] = [
    "mean",
    "std",
    "peak",
    "filtered mean",
    "filtered std",
    "filtered peak",
];

/// The energies of [`Row::energies`]: the ledger's names and the table's.
const ENERGIES: [(&str, &str); 4] = [
    ("external_work", "propeller work"),
    ("plastic", "plastic"),
    ("fracture", "fracture"),
    ("friction", "friction"),
];

/// The clearances of a scatter study's copies: `c0_mm` and `copies - 1` more, each
/// `shift_nm` further, written to the nanometre's thousandth.
pub fn scatter_clearances(c0_mm: f64, copies: usize, shift_nm: f64) -> Vec<String> {
    (0..copies)
        .map(|k| {
            let v = format!("{:.9}", c0_mm + k as f64 * shift_nm * 1e-6);
            v.trim_end_matches('0').trim_end_matches('.').to_string()
        })
        .collect()
}

pub use crate::post::signal::spread;

fn json(path: &Path) -> Result<serde_json::Value, PostError> {
    read_json(path)
}

/// A JSON file, its errors naming it.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, PostError> {
    let bytes = std::fs::read(path).map_err(|source| PostError::Read {
        path: path.display().to_string(),
        source,
    })?;
    serde_json::from_slice(&bytes).map_err(|e| PostError::Table {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: &str, passes: Option<Vec<Vec<[f64; 2]>>>) -> Row {
        Row {
            case: case.into(),
            values: vec![],
            hexes: 0,
            cohesive: 0,
            element_size_mm: 0.0,
            steps: 0,
            wall_s: 0.0,
            peak_rss_mb: 0.0,
            grind_ns: 0.0,
            predicted_s: None,
            resumed_at_s: None,
            key_blade: 0,
            loads: vec![("F_N".into(), 0.0, 0.0)],
            detail: vec![],
            energies: vec![],
            previous: None,
            removal: None,
            contact: None,
            passes,
        }
    }

    #[test]
    fn a_difference_pass_by_pass_cancels_what_every_size_shares() {
        // Two passes, the first weaker at both sizes (90 and 110 N at the finest); the
        // coarser 10% and 12% above pass for pass. The finest's passes scatter by
        // 14.1 N (sd of 90, 110), a standard error of 10 N; the difference, by 1.4%.
        let fine = vec![vec![[90.0, 30.0]], vec![[110.0, 40.0]]];
        let coarse = vec![vec![[99.0, 30.0]], vec![[123.2, 44.0]]];
        let rows = [row("fine", Some(fine)), row("coarse", Some(coarse))];
        let md = pass_table(&rows, 0, true);
        assert!(
            md.contains(
                "| fine | 2 | 100.0 +- 10.00 (+0.0 +- 0.0%) | 35.00 +- 5.000 (+0.0 +- 0.0%) |"
            ),
            "{md}"
        );
        // Means: 111.1 +- 12.1; +11.0 +- 1.0% (sd of 10, 12 is 1.41, over sqrt 2).
        // Stds: 37 +- 7; +5.0 +- 5.0% (0 and 10%).
        assert!(
            md.contains(
                "| coarse | 2 | 111.1 +- 12.10 (+11.0 +- 1.0%) | 37.00 +- 7.000 (+5.0 +- 5.0%) |"
            ),
            "{md}"
        );
        // With two passes t = 12.7: 11.0 is 11 errors, not resolved.
        assert!(md.contains("(t = 12.71 for 2 passes)"), "{md}");
        // Three passes 10%, 12%, 11% above: 11.0 +- 0.58%, 19 errors against t = 4.30;
        // the stds 0%, 10%, 0%: 3.3 +- 3.3%, not resolved.
        let fine3 = vec![vec![[90.0, 30.0]], vec![[110.0, 40.0]], vec![[100.0, 35.0]]];
        let coarse3 = vec![vec![[99.0, 30.0]], vec![[123.2, 44.0]], vec![[111.0, 35.0]]];
        let rows3 = [row("fine", Some(fine3)), row("coarse", Some(coarse3))];
        let md3 = pass_table(&rows3, 0, true);
        assert!(
            md3.contains("(**+11.0 +- 0.6%**) | 36.33 +- 4.096 (+3.3 +- 3.3%)"),
            "{md3}"
        );
        assert!(md3.contains("(t = 4.303 for 3 passes)"), "{md3}");
        // A sweep gives % of the base case.
        let md = pass_table(&rows, 0, false);
        assert!(md.contains("111.1 +- 12.10 (111 +- 1%)"), "{md}");
        assert!(pass_table(&rows3, 0, false).contains("(**111 +- 1%**)"));
        // One pass has no scatter to give.
        let one = [
            row("fine", Some(vec![vec![[90.0, 30.0]]])),
            row("coarse", Some(vec![vec![[99.0, 30.0]]])),
        ];
        let md = pass_table(&one, 0, true);
        assert!(
            md.contains("| coarse | 1 | 99.00 +- – (+10.0 +- –%) |"),
            "{md}"
        );
    }
}
