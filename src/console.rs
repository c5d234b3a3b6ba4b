//! The lines each command prints: a run's end, a post summary, a mesh summary and the
//! cost table of the four mesh sizes. The command line prints them; a script can call the
//! same functions.

use std::path::Path;

use crate::error::Error;
use crate::mesh::{self, MeshSet};
use crate::post::{PostSummary, num};
use crate::run::{MeshJson, RunSummary};
use crate::scene::Scene;
use crate::solve::calibrate;

/// `solve` and `run`: the line that ends a run.
pub fn solve_line(summary: &RunSummary, dir: &Path) -> String {
    format!(
        "{}: {} steps to t = {:.6} s in {:.2} s, {:.0} ns per hex-step, energy balance {:.3}%; results in {}",
        summary.scene,
        summary.steps,
        summary.end_time_s,
        summary.wall_s,
        summary.grind_ns_per_hex,
        100.0 * summary.final_ledger.balance_error(),
        dir.display()
    )
}

/// `post` and `run`: the key blade's statistics, the measured comparison, the report.
pub fn post_lines(dir: &Path, s: &PostSummary) -> Vec<String> {
    let mut out = Vec::new();
    let key = format!("blade{}", s.key_blade);
    for dof in ["F_N", "M_Nm"] {
        if let Some(r) = s.stats.iter().find(|r| r.group == key && r.dof == dof) {
            out.push(format!(
                "{key} {dof} over [{}, {}] s: mean {}, std {}, max {}",
                s.window_s[0],
                s.window_s[1],
                num(r.raw.mean),
                num(r.raw.std),
                num(r.raw.max)
            ));
        }
    }
    for m in &s.peak_means {
        out.push(format!(
            "{}: mean peak measured {}, simulated {} ({:+.1}%)",
            m.column,
            num(m.measured),
            num(m.simulated),
            100.0 * m.relative_error
        ));
    }
    out.push(format!(
        "{} plots; report in {}",
        s.plots.len(),
        dir.join("report.md").display()
    ));
    out
}

/// `check` and `mesh`: the scene's effects, the propeller's measured geometry, the ice
/// mesh and the cost estimate.
pub fn mesh_lines(s: &Scene, m: &MeshSet) -> Vec<String> {
    let mut out = Vec::new();
    let json = MeshJson::new(m, s);
    let sum = &json.mesh;
    let i = &sum.ice;
    let p = &sum.propeller;
    out.push(format!(
        "scene {}: effects [{}]",
        s.name,
        sum.effects.join(", ")
    ));
    out.extend(s.materials.ice.crushed_layer_note());
    out.push(format!(
        "propeller: {} ({} blades, D = {:.1} mm), {} triangles; measured EAR {:.4}, P(0.7R) {:.2} mm, PAR {:.3}, max radius {:.2} mm",
        p.source,
        p.blades,
        p.diameter_m * 1e3,
        p.triangles,
        p.checks.ear_measured,
        p.checks.pitch_07_m * 1e3,
        p.checks.projected_area_ratio,
        p.checks.max_radius_m * 1e3
    ));
    out.push(format!(
        "ice: {} x {} x {} hexes of {:.3} x {:.3} x {:.3} mm ({} requested), {} nodes, {} cohesive, mass {:.3} kg",
        i.elements_per_axis[0],
        i.elements_per_axis[1],
        i.elements_per_axis[2],
        i.element_size_m[0] * 1e3,
        i.element_size_m[1] * 1e3,
        i.element_size_m[2] * 1e3,
        sum.mesh_size,
        i.nodes,
        i.cohesive_elements,
        i.mass_kg
    ));
    let e = &json.estimate;
    out.push(format!(
        "estimate: dt {:.3e} s (bulk {:.3e}{}){}, {} steps to {} s, {:.3e} element updates, ~{:.0} MB",
        e.dt_s,
        e.dt_bulk_s,
        e.dt_cohesive_s
            .map(|d| format!(", cohesive {d:.3e}"))
            .unwrap_or_default(),
        e.dt_milling_s
            .map(|d| format!(", milling {d:.3e}"))
            .unwrap_or_default(),
        e.steps,
        s.time.end,
        e.element_updates,
        e.memory_mb
    ));
    out
}

/// `mesh --sizes`: the cost estimate of the scene at S1 to S4 side by side, with the wall
/// time predicted from this machine's calibration.
pub fn size_table(scene: &Path, set: &[String]) -> Result<Vec<String>, Error> {
    let mut out = Vec::new();
    let cal = calibrate::calibrate();
    let threads = rayon::current_num_threads();
    out.push(format!(
        "machine: {}; calibration {:.1} ns per hex-step; predicted wall times for {threads} threads",
        cal.cpu,
        cal.ns_per_hex_step
    ));
    out.push(format!(
        "{:<5} {:>8} {:>18} {:>9} {:>9} {:>10} {:>10} {:>11} {:>10} {:>13} {:>8} {:>11}",
        "size",
        "s [mm]",
        "hexes (nx ny nz)",
        "nodes",
        "cohesive",
        "dt [s]",
        "dt mill",
        "dt bulk",
        "steps",
        "elem-updates",
        "MB",
        "wall [h]"
    ));
    let mut notes = Vec::new();
    for label in ["S1", "S2", "S3", "S4"] {
        let mut set = set.to_vec();
        set.push(format!("mesh.size={label}"));
        let s = Scene::load(scene, &set)?;
        let prop = mesh::build_propeller(&s)?;
        let block = mesh::place_block(&s, &prop);
        let ice = mesh::ice::mesh_block(block, s.mesh.size, s.effects.fracture);
        let set = mesh::MeshSet {
            propeller: prop,
            ice,
        };
        let p =
            calibrate::predict_run(&cal, &s, &set, threads).map_err(|e| Error::Run(e.into()))?;
        let (e, wall, ice) = (p.estimate, p.wall_s, &set.ice);
        // Sleeping ice: only the awake hexes are stepped.
        if let Some(share) = p.awake_share {
            notes.push(format!(
                "note: {label} with sleeping ice: {:.1}% of the hexes awake on average (elem-updates scaled to them, the wall charged {:.1}x the calibration per awake hex-step; the memory is the whole sheet's)",
                100.0 * share,
                calibrate::RATIO_SLEEPING_AWAKE
            ));
        }
        let [nx, ny, nz] = ice.dims;
        out.push(format!(
            "{:<5} {:>8.3} {:>18} {:>9} {:>9} {:>10.3e} {:>10} {:>11.3e} {:>10} {:>13.3e} {:>8.0} {:>11.2}",
            label,
            s.mesh.size * 1e3,
            format!("{} ({nx} {ny} {nz})", ice.hex_count()),
            ice.node_count(),
            ice.cohesive_count(),
            e.dt_s,
            e.dt_milling_s
                .map_or_else(|| "-".to_string(), |d| format!("{d:.3e}")),
            e.dt_bulk_s,
            e.steps,
            e.element_updates,
            e.memory_mb,
            wall / 3600.0
        ));
    }
    out.extend(notes);
    Ok(out)
}
