//! Where a run starts: afresh, its files written with their headers, or from the run
//! directory's checkpoint, its series cut back to the checkpoint's time after every check
//! that the checkpoint and the series belong to this run.

use std::path::Path;

use super::files::{Paths, column_sum, last_row_time, truncate_rows, write_mesh_json};
use super::{RunError, TIMING_COLUMNS, fingerprint, loads_header};
use crate::io;
use crate::mesh::MeshSet;
use crate::scene::Scene;
use crate::solve::checkpoint::{self, Schedule};
use crate::solve::energy::Ledger;
use crate::solve::model::{Health, Model};

/// Where the time loop starts.
pub(super) struct Start {
    pub schedule: Schedule,
    /// The step and time of the checkpoint resumed from.
    pub resumed_from: Option<(u64, f64)>,
    /// The wall time of the rows of `timing.csv` kept from before the checkpoint.
    pub wall_before: f64,
    /// With a resume to another end: the earlier end, s.
    pub earlier_end: Option<f64>,
}

impl Start {
    /// A fresh run: `scene.yaml`, `mesh.json` and every series with its header alone.
    pub fn fresh(
        scene: &Scene,
        set: &MeshSet,
        dir: &Path,
        paths: &Paths,
        model: &Model,
    ) -> Result<Start, RunError> {
        let scene_yaml = scene.resolved_yaml();
        io::write_atomic(&paths.scene, |w| w.write_all(scene_yaml.as_bytes()))?;
        write_mesh_json(set, scene, dir)?;
        io::write_atomic(&paths.energy, |w| {
            writeln!(w, "{},{}", Ledger::csv_header(), Health::csv_header())
        })?;
        io::write_atomic(&paths.timing, |w| {
            writeln!(w, "{}", io::header(&TIMING_COLUMNS))
        })?;
        if model.contacts.propeller.is_some() {
            let header = loads_header(scene.propeller.blades, fresh_layout(model));
            io::write_atomic(&paths.loads, |w| writeln!(w, "{header}"))?;
        }
        io::write_atomic(&paths.log, |_| Ok(()))?;
        Ok(Start {
            schedule: Schedule {
                next_output: 0,
                next_field: 0,
                next_checkpoint: 1,
            },
            resumed_from: None,
            wall_before: 0.0,
            earlier_end: None,
        })
    }
}

/// The optional groups of a fresh run's `loads.csv`: the spindle point's where the
/// model's propeller names its spindle axes, and the sides' always.
pub(super) fn fresh_layout(model: &Model) -> crate::post::columns::Layout {
    crate::post::columns::Layout {
        spindle: model
            .contacts
            .propeller
            .as_ref()
            .is_some_and(|p| p.spindle.is_some()),
        sides: true,
    }
}

/// Resume the run in `dir` from its checkpoint into `model`: refused, with nothing
/// changed, when there is no checkpoint, when it is past this run's end or of another
/// scene, or when a series' rows end before it; else `scene.yaml` takes this scene (a
/// resume to another end or window says so) and each series is cut back to the
/// checkpoint's time.
pub(super) fn resume(
    scene: &Scene,
    dir: &Path,
    paths: &Paths,
    model: &mut Model,
    print: u64,
) -> Result<Start, RunError> {
    let refuse = |message: String| RunError::Resume {
        dir: dir.display().to_string(),
        message,
    };
    if !paths.checkpoint.exists() {
        return Err(refuse(format!(
            "no checkpoint yet: the run stopped before its first (at t = {} s, \
             `time.checkpoint_interval_s`); start it again with \
             `icemill solve {} -o {}`",
            scene.time.checkpoint_interval,
            paths.scene.display(),
            dir.display()
        )));
    }
    // The scene the checkpoint was written with, as the run directory holds it.
    let earlier = std::fs::read_to_string(&paths.scene).ok();
    let earlier_scene = earlier
        .as_deref()
        .and_then(|y| Scene::from_str(y, &paths.scene, &[]).ok());
    let mut accept = vec![print];
    // A checkpoint of an icemill that fingerprinted the whole scene (end and analysis
    // too: checkpoints before 2026-12-19) is taken when the run directory's scene has
    // the same physics as this one.
    if let (Some(y), Some(e)) = (&earlier, &earlier_scene)
        && e.physics_yaml() == scene.physics_yaml()
    {
        accept.push(fingerprint(y, model));
    }
    let schedule = checkpoint::read(&paths.checkpoint, model, &accept)?;
    let end_moved = earlier_scene
        .as_ref()
        .is_some_and(|e| e.time.end != scene.time.end);
    let earlier_end = if end_moved {
        earlier_scene.as_ref().map(|e| e.time.end)
    } else {
        None
    };
    if end_moved && model.clock.time >= scene.time.end {
        return Err(refuse(format!(
            "its last checkpoint is at t = {:.6e} s, past the new `time.end_s` = {} s: \
             give a later end, or start afresh",
            model.clock.time, scene.time.end
        )));
    }
    // The checkpoint lies within this run, and the outputs reach it: checked before
    // anything is changed.
    if model.clock.time > scene.time.end + model.clock.dt.max(model.clock.dt_prev) {
        return Err(refuse(format!(
            "its checkpoint is at t = {:.6e} s, past this run's `time.end_s` = {} s: it is another, longer run's; give that end, or start afresh",
            model.clock.time, scene.time.end
        )));
    }
    let mut series = vec![&paths.energy, &paths.timing];
    if model.contacts.propeller.is_some() {
        series.push(&paths.loads);
    }
    for p in series {
        let last = last_row_time(p).map_err(|e| refuse(format!("{}: {e}", p.display())))?;
        if last < model.clock.time - 1.5 * scene.time.output_interval - model.clock.dt_prev {
            return Err(refuse(format!(
                "{}: its rows end at t = {last:.6e} s, before the checkpoint's t = {:.6e} s: the rows between are lost, and a resume would leave a gap; start afresh",
                p.display(),
                model.clock.time
            )));
        }
    }
    let scene_yaml = scene.resolved_yaml();
    if earlier.as_deref() != Some(scene_yaml.as_str()) {
        // Resumed to another end or analysis window: the directory's scene says so.
        io::write_atomic(&paths.scene, |w| w.write_all(scene_yaml.as_bytes()))?;
    }
    let resumed_from = Some((model.clock.step, model.clock.time));
    for p in [&paths.energy, &paths.loads, &paths.timing] {
        if p.exists() {
            // Rows printed with 10 digits: rows before the checkpoint started a step
            // earlier, so half a step separates them from the checkpoint's time.
            let header = (p == &paths.energy)
                .then(|| format!("{},{}", Ledger::csv_header(), Health::csv_header()));
            truncate_rows(
                p,
                model.clock.time - 0.5 * model.clock.dt_prev,
                header.as_deref(),
            )
            .map_err(|e| refuse(format!("{}: {e}", p.display())))?;
        }
    }
    let wall_before = column_sum(&paths.timing, 1)
        .map_err(|e| refuse(format!("{}: {e}", paths.timing.display())))?;
    Ok(Start {
        schedule,
        resumed_from,
        wall_before,
        earlier_end,
    })
}
