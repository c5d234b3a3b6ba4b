//! `loads.csv`: its columns and its rows, the one table that the writer here and the
//! readers in `post` share by name.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use crate::post::columns::{self, Layout, PartLoads};
use crate::scene::Scene;
use crate::solve::contact;
use crate::solve::hydrodynamic::OpenWater;
use crate::solve::model::Model;

/// Header of `loads.csv` (its columns: `post::columns`): per blade, 6 DOF in the global
/// frame and in the frame turning with that blade; then the sums over the blades and the
/// resultants; the friction part and the nodes in contact; with `groups.spindle` (a
/// propeller that names its spindle axes), each blade's moment about its spindle point;
/// with `groups.sides`, each blade's contact on its back, face and edges.
pub fn loads_header(blades: u32, groups: Layout) -> String {
    let mut h = vec!["time_s".to_string()];
    h.extend(columns::layout(blades, groups).map(|(part, c)| columns::name(part, &c)));
    h.join(",")
}

/// One `loads.csv` row at time t: the mean load over the steps since the last row (their
/// impulse over their time), not the load of the last step alone. A contact force changes
/// from step to step as nodes touch and let go, far faster than rows are written; a row
/// that took one step's value would alias that into the band the filter keeps. The blade
/// frames are taken at the middle of the row's interval.
/// The groups of `groups` too ([`loads_header`]).
pub fn loads_row(m: &mut Model, scene: &Scene, t: f64, groups: Layout) -> Option<String> {
    use crate::solve::contact::{CONTACT_NODES, LOAD_FIELDS, SIDE_F, SIDE_NODES, SPINDLE_M};
    let (prop, state) = (
        m.contacts.propeller.as_ref()?,
        m.contacts.propeller_state.as_mut()?,
    );
    let (loads, mid) = match state.take_mean_loads() {
        Some((mean, span)) => (mean, t - 0.5 * span),
        None => (contact::blade_loads(prop, &state.hits, t), t),
    };
    let hand = scene.propeller.hand;
    let water = OpenWater::of_scene(scene);
    let mut total = [0.0; LOAD_FIELDS];
    let mut parts = Vec::with_capacity(prop.blades as usize);
    for k in 0..prop.blades {
        let mut l = loads[k as usize];
        let mut global: [f64; 6] = l[..6].try_into().expect("six DOF");
        let mut about_spindle = [l[SPINDLE_M], l[SPINDLE_M + 1], l[SPINDLE_M + 2]];
        if let Some(w) = &water {
            columns::add_share(w.blade_load(prop, k, mid), &mut global, &mut about_spindle);
            l[..6].copy_from_slice(&global);
        }
        let mut part = PartLoads::of_blade(
            prop,
            k,
            mid,
            hand,
            global,
            groups.spindle.then_some(about_spindle),
        );
        part.friction = [l[6], l[7], l[8]];
        part.contact_nodes = l[CONTACT_NODES];
        part.side_nodes = std::array::from_fn(|i| l[SIDE_NODES + i]);
        part.side_force = std::array::from_fn(|i| std::array::from_fn(|d| l[SIDE_F + 3 * i + d]));
        parts.push(part);
        for d in 0..total.len() {
            total[d] += l[d];
        }
    }
    let total = PartLoads {
        global: total[..6].try_into().expect("six DOF"),
        friction: [total[6], total[7], total[8]],
        contact_nodes: total[CONTACT_NODES],
        ..Default::default()
    };
    let mut row = format!("{t:.9e}");
    for (part, c) in columns::layout(prop.blades, groups) {
        row.push(',');
        c.write(&mut row, part.map_or(&total, |k| &parts[k as usize]));
    }
    Some(row)
}

/// The optional groups the header of the loads.csv at `path` has.
pub(super) fn file_layout(path: &Path) -> Layout {
    let first = File::open(path)
        .ok()
        .and_then(|f| BufReader::new(f).lines().next()?.ok());
    Layout::of_header(first.as_deref().unwrap_or(""))
}
