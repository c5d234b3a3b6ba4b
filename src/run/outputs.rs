//! The series a run appends to as it goes (`energy.csv`, `timing.csv`, `loads.csv`,
//! `run.log`), flushed row by row, and the progress bar with the notes said above it.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::RunError;
use super::clock::{Clock, progress};
use super::files::Paths;
use super::loads::{file_layout, loads_row};
use super::resume::fresh_layout;
use crate::io::OutputError;
use crate::post::columns::Layout;
use crate::scene::Scene;
use crate::solve::energy::Ledger;
use crate::solve::model::{Element, Model};

/// A series open for appending, with its path for the errors that name it.
struct Series {
    path: PathBuf,
    file: File,
}

impl Series {
    fn open(path: &Path) -> Result<Series, RunError> {
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|source| io_error(path, source))?;
        Ok(Series {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Append one line and flush it: a killed run leaves whole rows.
    fn row(&mut self, line: std::fmt::Arguments) -> Result<(), RunError> {
        writeln!(self.file, "{line}")
            .and_then(|_| self.file.flush())
            .map_err(|source| io_error(&self.path, source))
    }
}

fn io_error(path: &Path, source: std::io::Error) -> RunError {
    RunError::Output(OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The run's open series and its terminal.
pub(super) struct Outputs {
    energy: Series,
    timing: Series,
    loads: Option<Series>,
    log: Series,
    /// The optional groups of `loads.csv`'s columns.
    groups: Layout,
    quiet: bool,
    pub bar: indicatif::ProgressBar,
}

impl Outputs {
    /// Open the series that a fresh run has just written or a resume has cut back. A run
    /// resumed from an earlier icemill's loads.csv, without the spindle point's or the
    /// sides' columns, goes on without them: its rows keep one layout.
    pub fn open(
        paths: &Paths,
        scene: &Scene,
        model: &Model,
        resume: bool,
        quiet: bool,
    ) -> Result<Outputs, RunError> {
        // A resumed run keeps its file's groups (an earlier icemill's may lack some).
        let fresh = fresh_layout(model);
        let groups = if resume {
            fresh.within(file_layout(&paths.loads))
        } else {
            fresh
        };
        Ok(Outputs {
            energy: Series::open(&paths.energy)?,
            timing: Series::open(&paths.timing)?,
            loads: match model.contacts.propeller {
                Some(_) => Some(Series::open(&paths.loads)?),
                None => None,
            },
            log: Series::open(&paths.log)?,
            groups,
            quiet,
            bar: progress(quiet, scene.time.end),
        })
    }

    /// A note for the terminal (above the bar; not with `--quiet`) and the log.
    pub fn say(&mut self, text: &str) -> Result<(), RunError> {
        if !self.quiet {
            self.bar.suspend(|| eprintln!("{text}"));
        }
        self.log(text)
    }

    /// A note for the log alone.
    pub fn log(&mut self, text: &str) -> Result<(), RunError> {
        writeln!(self.log.file, "{text}").map_err(|source| io_error(&self.log.path, source))
    }

    /// What the run says as it begins: the scene and its model, or where it resumed (and
    /// to which end, when that moved: `resumed` holds the earlier end); then the mass
    /// scaling, on a resume too (a resumed run may take another).
    pub fn say_start(
        &mut self,
        scene: &Scene,
        model: &Model,
        resumed: Option<Option<f64>>,
    ) -> Result<(), RunError> {
        match resumed {
            Some(earlier_end) => self.say(&format!(
                "resumed at step {} (t = {:.6e} s){}",
                model.clock.step,
                model.clock.time,
                earlier_end.map_or(String::new(), |e| format!(
                    ", to time.end_s = {} s (was {e} s)",
                    scene.time.end
                ))
            ))?,
            None => {
                self.say(&format!(
                    "scene {}: {} hexes ({}), {} cohesive, {} nodes; dt {:.3e} s (hex {}); effects [{}]",
                    scene.name,
                    model.hex_count(),
                    match model.options.element {
                        Element::Full => "fully integrated",
                        Element::Reduced => "one-point, hourglass control",
                    },
                    model.cohesive.as_ref().map_or(0, |c| c.state.len()),
                    model.node_count(),
                    model.clock.dt,
                    model.clock.dt_element,
                    scene.effects.names().join(", ")
                ))?;
                if let Some(line) = scene.materials.ice.crushed_layer_note() {
                    self.say(&line)?;
                }
            }
        }
        if let Some(target) = model.mass_scaling_target() {
            self.say(&format!(
                "mass scaling: every hex whose step falls below {target:.3e} s takes the mass that brings it up to it (at most {:.1}% of the ice's {:.4e} kg; the added mass over time in energy.csv)",
                100.0 * scene.time.mass_scaling_max_share,
                model.ice_mass()
            ))?;
        }
        Ok(())
    }

    /// One row of each series at the ledger's time.
    pub fn rows(
        &mut self,
        model: &mut Model,
        scene: &Scene,
        l: &Ledger,
        clock: &mut Clock,
    ) -> Result<(), RunError> {
        let health = model.health();
        self.energy
            .row(format_args!("{},{}", l.csv_row(), health.csv_row()))?;
        self.timing
            .row(format_args!("{}", clock.row(l.time, &model.counters)))?;
        if let (Some(f), Some(row)) = (
            self.loads.as_mut(),
            loads_row(model, scene, l.time, self.groups),
        ) {
            f.row(format_args!("{row}"))?;
        }
        Ok(())
    }

    /// The bar's position and message: the step, its size and the ice awake.
    pub fn progress(&self, model: &Model) {
        self.bar.set_position((model.clock.time * 1e6) as u64);
        let awake = match &model.sleep {
            Some(_) => format!(
                " awake {} of {} hexes",
                model.hex_count() - model.sleeping_hexes(),
                model.hex_count()
            ),
            None => String::new(),
        };
        self.bar.set_message(format!(
            "step {} dt {:.2e}{awake}",
            model.clock.step, model.clock.dt
        ));
    }
}
