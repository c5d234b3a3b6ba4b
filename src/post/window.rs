//! What a window of a run holds besides its statistics: the key blade's contact patch,
//! the ice removed and the blades' reach, the window before it (steady milling), and the
//! blade passes.

use super::*;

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
pub(super) const REACH_BANDS: usize = 64;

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
                signal::spread(&passes.iter().map(|p| p.mean[d]).collect::<Vec<_>>());
            let (std, std_scatter, _, _) =
                signal::spread(&passes.iter().map(|p| p.std[d]).collect::<Vec<_>>());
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
