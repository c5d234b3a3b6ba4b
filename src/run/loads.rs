//! `loads.csv`: its columns and its rows, the one table that the writer here and the
//! readers in `post` share by name.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use crate::scene::Scene;
use crate::solve::model::Model;

/// Header of `loads.csv`: per blade, 6 DOF in the global frame and in the frame turning
/// with that blade; then the sums over the blades and the resultants; the friction part
/// and the nodes in contact; and, with `spindle` (a propeller that names its spindle
/// axes), each blade's moment about its spindle point ([`SPINDLE_COLUMNS`]).
pub fn loads_header(blades: u32, spindle: bool) -> String {
    let dof = ["Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm"];
    let mut h = vec!["time_s".to_string()];
    for k in 0..blades {
        for d in dof {
            h.push(format!("blade{k}_{d}"));
        }
        for d in dof {
            h.push(format!("blade{k}_rot_{d}"));
        }
        h.push(format!("blade{k}_F_N"));
        h.push(format!("blade{k}_M_Nm"));
    }
    for d in dof {
        h.push(format!("total_{d}"));
    }
    h.push("total_F_N".into());
    h.push("total_M_Nm".into());
    // The friction part of each blade's force (its magnitude), then of the total.
    for k in 0..blades {
        h.push(format!("blade{k}_friction_F_N"));
    }
    h.push("total_friction_F_N".into());
    // The ice nodes in contact with each blade, then with all of them.
    for k in 0..blades {
        h.push(format!("blade{k}_contact_nodes"));
    }
    h.push("total_contact_nodes".into());
    if spindle {
        for k in 0..blades {
            for d in SPINDLE_COLUMNS {
                h.push(format!("blade{k}_{d}"));
            }
        }
    }
    h.join(",")
}

/// A blade's moment about its spindle point (SPEC section 6), after `blade{k}_`: in the
/// global frame, in the blade's turning frame, its resultant, and the spindle torque, its
/// component about the outward spindle axis (right-handed about the axis from the hub
/// toward the tip). The moment about the propeller centre keeps its names (`Mx_Nm`, ...).
pub const SPINDLE_COLUMNS: [&str; 8] = [
    "spindle_Mx_Nm",
    "spindle_My_Nm",
    "spindle_Mz_Nm",
    "spindle_rot_Mx_Nm",
    "spindle_rot_My_Nm",
    "spindle_rot_Mz_Nm",
    "spindle_M_Nm",
    "spindle_torque_Nm",
];

/// One `loads.csv` row at time t: the mean load over the steps since the last row (their
/// impulse over their time), not the load of the last step alone. A contact force changes
/// from step to step as nodes touch and let go, far faster than rows are written; a row
/// that took one step's value would alias that into the band the filter keeps. The blade
/// frames are taken at the middle of the row's interval.
/// With `spindle`, each blade's moment about its spindle point too ([`loads_header`]).
pub fn loads_row(m: &mut Model, scene: &Scene, t: f64, spindle: bool) -> Option<String> {
    let (prop, state) = (
        m.contacts.propeller.as_ref()?,
        m.contacts.propeller_state.as_mut()?,
    );
    let (loads, mid) = match state.take_mean_loads() {
        Some((mean, span)) => (mean, t - 0.5 * span),
        None => (crate::solve::contact::blade_loads(prop, &state.hits, t), t),
    };
    let mut row = vec![format!("{t:.9e}")];
    let mut total = [0.0; crate::solve::contact::LOAD_FIELDS];
    let norm = |a: &[f64]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    for k in 0..prop.blades {
        let l = loads[k as usize];
        let g: [f64; 6] = l[..6].try_into().expect("six DOF");
        let r = crate::solve::contact::to_blade_frame(prop, &g, k, mid, scene.propeller.hand);
        for v in g.iter().chain(r.iter()) {
            row.push(format!("{v:.6e}"));
        }
        row.push(format!("{:.6e}", norm(&g[0..3])));
        row.push(format!("{:.6e}", norm(&g[3..6])));
        for d in 0..total.len() {
            total[d] += l[d];
        }
    }
    for v in &total[..6] {
        row.push(format!("{v:.6e}"));
    }
    row.push(format!("{:.6e}", norm(&total[0..3])));
    row.push(format!("{:.6e}", norm(&total[3..6])));
    for k in 0..prop.blades as usize {
        row.push(format!("{:.6e}", norm(&loads[k][6..9])));
    }
    row.push(format!("{:.6e}", norm(&total[6..9])));
    let nodes = crate::solve::contact::CONTACT_NODES;
    for l in &loads[..prop.blades as usize] {
        row.push(format!("{:.6e}", l[nodes]));
    }
    row.push(format!("{:.6e}", total[nodes]));
    if spindle {
        let at = crate::solve::contact::SPINDLE_M;
        for k in 0..prop.blades {
            let l = &loads[k as usize];
            let g = [l[0], l[1], l[2], l[at], l[at + 1], l[at + 2]];
            let r = crate::solve::contact::to_blade_frame(prop, &g, k, mid, scene.propeller.hand);
            let axis = prop.spindle_axis(k, mid).unwrap_or_default();
            for v in g[3..].iter().chain(&r[3..]) {
                row.push(format!("{v:.6e}"));
            }
            row.push(format!("{:.6e}", norm(&g[3..6])));
            row.push(format!(
                "{:.6e}",
                crate::math::dot(axis, [g[3], g[4], g[5]])
            ));
        }
    }
    Some(row.join(","))
}

/// Whether the header of the loads.csv at `path` has the spindle point's columns.
pub(super) fn has_spindle_columns(path: &Path) -> bool {
    let first = File::open(path)
        .ok()
        .and_then(|f| BufReader::new(f).lines().next()?.ok());
    first.is_some_and(|h| {
        h.split(',')
            .any(|c| c == format!("blade0_{}", SPINDLE_COLUMNS[0]))
    })
}
