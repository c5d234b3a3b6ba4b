//! `run.json`: what a finished run reports, gathered from the model and the loop's clock.

use serde::Serialize;

use super::clock::peak_rss_mb;
use super::frames::Frames;
use crate::scene::Scene;
use crate::solve::calibrate::Calibration;
use crate::solve::energy::Ledger;
use crate::solve::model::Model;

/// What a finished run reports (also written as `run.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub scene: String,
    pub effects: Vec<&'static str>,
    /// With `hydrodynamic_load`: the open-water operating point whose share each blade's
    /// loads carry (`solve::hydrodynamic`), else null.
    pub hydrodynamic: Option<crate::solve::hydrodynamic::OpenWater>,
    pub hexes: usize,
    pub cohesive_elements: usize,
    pub nodes: usize,
    pub steps: u64,
    pub end_time_s: f64,
    pub wall_s: f64,
    /// Wall time per hex per step, whole step and by stage (ns).
    pub grind_ns_per_hex: f64,
    pub bulk_ns_per_hex: f64,
    pub cohesive_ns_per_element: f64,
    pub nodes_ns_per_node: f64,
    /// Share of the wall time spent in propeller contact.
    pub contact_share: f64,
    /// Ice-ice contact: share of the wall time, evaluations, rebuilds of the pair list, and
    /// the pairs and active contacts at the end.
    pub ice_contact_share: f64,
    pub ice_contact_calls: u64,
    pub ice_contact_rebuilds: u64,
    pub ice_contact_pairs: u64,
    pub ice_contact_active: u64,
    /// Thin ice (`model::thin`): share of the wall time, patches estimated, and the steps
    /// whose step a thin hex set.
    pub thin_share: f64,
    pub thin_patches: u64,
    pub thin_steps: u64,
    pub eroded_hexes: u64,
    /// Eroded at the failure strain, for inversion, for a collapsed time step.
    pub eroded_by_cause: [u64; 3],
    pub deleted_cohesive: u64,
    /// Mass scaling (`solve::model::mass_scaling`): the added mass still in live hexes, as
    /// a share of the ice's mass at the start, the most one hex took, the live hexes that
    /// carry some, and the target step (null without).
    pub added_mass_kg: f64,
    pub added_mass_share: f64,
    pub max_added_mass_kg: f64,
    pub scaled_hexes: u64,
    pub mass_scaling_target_s: Option<f64>,
    /// The hex that set the last time step.
    pub dt_element: usize,
    /// Field frames in the series; the mean time the time loop spent on one (gathering
    /// its grids) and the writer thread (compressing and writing them, meanwhile).
    pub frames: usize,
    pub frame_ms: f64,
    pub frame_writer_ms: f64,
    /// Peak resident memory of the process (MB, Linux VmHWM; 0 where unknown).
    pub peak_rss_mb: f64,
    /// The element kernels' instruction set: "avx2" or "baseline" (see `solve::simd`).
    pub kernels: String,
    /// This machine: its CPU and the reference step's cost, timed as the run began (see
    /// [`crate::solve::calibrate`]); the whole step's cost as a multiple of it.
    pub machine: Calibration,
    pub grind_over_calibration: f64,
    /// Wall time per simulated ms: over the run, over its part before 5 ms (the blade's
    /// entry) and after (milling), where the run covers them.
    pub wall_s_per_simulated_ms: f64,
    pub wall_s_per_ms_before_5ms: Option<f64>,
    pub wall_s_per_ms_after_5ms: Option<f64>,
    pub final_ledger: Ledger,
    pub warnings: Vec<String>,
    pub resumed_from_step: Option<u64>,
    pub resumed_from_time_s: Option<f64>,
    /// The wall time of the whole run as if it had never stopped: this process's
    /// `wall_s` plus the rows of `timing.csv` kept from before the checkpoint it resumed
    /// from (the work redone after the checkpoint is not counted twice).
    pub wall_s_whole_run: f64,
    /// Sleeping ice (`numerics.sleep`): hexes asleep at the end, the most hexes awake at
    /// once (this process's part of the run), and the checks made.
    pub sleeping_hexes_at_end: u64,
    pub most_awake_hexes: Option<u64>,
    pub sleep_rebuilds: u64,
}

/// The wall clock of a run, for [`RunSummary::of`].
pub(super) struct Timing {
    /// This process's wall time, and the model's time when it began.
    pub wall_s: f64,
    pub start_time: f64,
    /// The model's time and the wall time where the run passed [`super::SPLIT_TIME`].
    pub at_5ms: Option<(f64, f64)>,
    /// The wall time of the part of the run before the checkpoint it resumed from.
    pub wall_before: f64,
    pub machine: Calibration,
}

impl RunSummary {
    /// The summary of a finished run: the model's counts and counters, the frames' cost,
    /// the wall clock, the last ledger and the warnings said.
    pub(super) fn of(
        scene: &Scene,
        model: &Model,
        frames: &Frames,
        timing: Timing,
        final_ledger: Ledger,
        warnings: Vec<String>,
        resumed_from: Option<(u64, f64)>,
    ) -> RunSummary {
        let Timing {
            wall_s,
            start_time,
            at_5ms,
            wall_before,
            machine,
        } = timing;
        let c = &model.counters;
        let steps = c.steps.max(1) as f64;
        let ne = model.hex_count() as f64;
        let nc = model.cohesive.as_ref().map_or(0, |c| c.state.len()) as f64;
        let per_frame = |d: std::time::Duration| {
            if frames.written > 0 {
                d.as_secs_f64() * 1e3 / frames.written as f64
            } else {
                0.0
            }
        };
        RunSummary {
            scene: scene.name.clone(),
            effects: scene.effects.names(),
            hydrodynamic: crate::solve::hydrodynamic::OpenWater::of_scene(scene),
            hexes: model.hex_count(),
            cohesive_elements: nc as usize,
            nodes: model.node_count(),
            steps: model.clock.step,
            end_time_s: model.clock.time,
            wall_s,
            grind_ns_per_hex: wall_s * 1e9 / (steps * ne),
            bulk_ns_per_hex: c.bulk.as_secs_f64() * 1e9 / (steps * ne),
            cohesive_ns_per_element: if nc > 0.0 {
                c.cohesive.as_secs_f64() * 1e9 / (steps * nc)
            } else {
                0.0
            },
            nodes_ns_per_node: c.nodes.as_secs_f64() * 1e9 / (steps * model.node_count() as f64),
            contact_share: c.contact.as_secs_f64() / wall_s.max(1e-12),
            ice_contact_share: c.ice_contact.as_secs_f64() / wall_s.max(1e-12),
            ice_contact_calls: c.ice_contact_calls,
            ice_contact_rebuilds: c.ice_contact_rebuilds,
            ice_contact_pairs: c.ice_contact_pairs,
            ice_contact_active: c.ice_contact_active,
            thin_share: c.thin.as_secs_f64() / wall_s.max(1e-12),
            thin_patches: c.thin_patches,
            thin_steps: c.thin_steps,
            eroded_hexes: c.eroded_hexes,
            eroded_by_cause: [c.eroded_failed, c.eroded_inverted, c.eroded_dt],
            deleted_cohesive: c.deleted_cohesive,
            added_mass_kg: model.scaling.added_mass,
            added_mass_share: model.scaling.added_mass / model.ice_mass().max(f64::MIN_POSITIVE),
            max_added_mass_kg: model.scaling.max_added_mass,
            scaled_hexes: model.scaling.scaled_hexes,
            mass_scaling_target_s: model.mass_scaling_target(),
            dt_element: model.clock.dt_element,
            frames: frames.count(),
            frame_ms: per_frame(frames.time),
            peak_rss_mb: peak_rss_mb().unwrap_or(0.0),
            kernels: crate::solve::simd::name().to_string(),
            grind_over_calibration: wall_s * 1e9 / (steps * ne) / machine.ns_per_hex_step,
            machine,
            wall_s_per_simulated_ms: wall_s / ((model.clock.time - start_time) * 1e3).max(1e-12),
            wall_s_per_ms_before_5ms: at_5ms.map(|(t5, w5)| w5 / ((t5 - start_time) * 1e3)),
            wall_s_per_ms_after_5ms: at_5ms
                .filter(|&(t5, _)| model.clock.time > t5 + 1e-4)
                .map(|(t5, w5)| (wall_s - w5) / ((model.clock.time - t5) * 1e3)),
            frame_writer_ms: per_frame(*frames.writer_time.lock().expect("writer time")),
            final_ledger,
            warnings,
            resumed_from_step: resumed_from.map(|r| r.0),
            resumed_from_time_s: resumed_from.map(|r| r.1),
            wall_s_whole_run: wall_before + wall_s,
            sleeping_hexes_at_end: model.sleeping_hexes() as u64,
            most_awake_hexes: model
                .sleep
                .as_ref()
                .filter(|s| s.min_sleeping != usize::MAX)
                .map(|s| (model.hex_count() - s.min_sleeping) as u64),
            sleep_rebuilds: model.sleep.as_ref().map_or(0, |s| s.rebuilds),
        }
    }

    /// The run log's last line.
    pub(super) fn done_line(&self) -> String {
        format!(
            "done: {} steps to t = {:.6e} s in {:.2} s ({:.0} ns per hex-step, propeller contact {:.0}% and ice-ice contact {:.0}% of it); energy balance {:.3}%",
            self.steps,
            self.end_time_s,
            self.wall_s,
            self.grind_ns_per_hex,
            100.0 * self.contact_share,
            100.0 * self.ice_contact_share,
            100.0 * self.final_ledger.balance_error()
        )
    }
}
