//! The water's load added afterwards to a run's loads (`icemill post --hydrodynamic`):
//! what the run would have written with the effect `hydrodynamic_load` named
//! (`solve::hydrodynamic`).

use std::path::Path;

use super::columns::{self, PartLoads};
use super::{PostError, Table};
use crate::scene::Scene;
use crate::solve::contact::Propeller;
use crate::solve::hydrodynamic::OpenWater;

/// The water's load added afterwards to the loads of a run solved without
/// `hydrodynamic_load` (`icemill post --hydrodynamic`, [`PostOptions::hydrodynamic`](super::PostOptions)): every row of every blade, and the
/// total, take what the run would have written with the effect named, to the rows'
/// seven significant digits. Exact because the water's load moves no ice: the rest of the
/// run is the same with or without it. `scene_file` is the run's `scene.yaml`, resolved
/// again with the effect named so that the same checks refuse what they refuse before a
/// run. The friction part and the nodes in contact are the ice's and stay as they are.
pub fn add_water(
    loads: &mut Table,
    scene: &Scene,
    scene_file: &Path,
) -> Result<OpenWater, PostError> {
    let shown = loads.path.display().to_string();
    let table_err = |message: String| PostError::Table {
        path: shown.clone(),
        message,
    };
    if scene.effects.hydrodynamic_load {
        return Err(PostError::Option(
            "--hydrodynamic: the run's scene names `hydrodynamic_load`, so its loads carry the water's already".into(),
        ));
    }
    let mut names = scene.effects.names();
    names.push("hydrodynamic_load");
    let wet = Scene::load(scene_file, &[format!("effects=[{}]", names.join(", "))])?;
    let w = OpenWater::of_scene(&wet).expect("named");
    let mesh = crate::mesh::build_propeller(&wet)?;
    let prop = Propeller::of_scene(&wet, &mesh).map_err(|e| PostError::Option(e.to_string()))?;
    let col = |loads: &Table, part: Option<u32>, c: &columns::Column| {
        let name = columns::name(part, c);
        loads
            .col_index(&name)
            .ok_or_else(|| table_err(format!("no `{name}` column")))
    };
    let time = loads
        .col_index("time_s")
        .ok_or_else(|| table_err("no `time_s` column".into()))?;
    let spindle = columns::Layout::of_header(&loads.names.join(",")).spindle;
    let index = |loads: &Table, part, cols: &[columns::Column]| {
        cols.iter()
            .map(|c| col(loads, part, c))
            .collect::<Result<Vec<usize>, _>>()
    };
    let blades: Vec<(Vec<usize>, Vec<usize>)> = (0..prop.blades)
        .map(|k| {
            Ok((
                index(loads, Some(k), &columns::BLADE)?,
                if spindle {
                    index(loads, Some(k), &columns::SPINDLE)?
                } else {
                    Vec::new()
                },
            ))
        })
        .collect::<Result<_, PostError>>()?;
    let total = index(loads, None, &columns::TOTAL)?;
    let rows = loads.cols[time].len();
    let hand = wet.propeller.hand;
    for i in 0..rows {
        let t = loads.cols[time][i];
        // Each row is the mean over the interval since the row before (the first, since
        // one output interval before it, or the start).
        let before = if i > 0 {
            loads.cols[time][i - 1]
        } else {
            (t - wet.time.output_interval).max(0.0)
        };
        let mid = 0.5 * (t + before);
        let mut sum = [0.0; 6];
        for (k, (dof, sp)) in blades.iter().enumerate() {
            let k = k as u32;
            // The global six DOF lead the blade's columns (`columns::BLADE`).
            let mut global: [f64; 6] = std::array::from_fn(|d| loads.cols[dof[d]][i]);
            let mut about_spindle: [f64; 3] = if spindle {
                std::array::from_fn(|d| loads.cols[sp[d]][i])
            } else {
                [0.0; 3]
            };
            let share = w.blade_load(&prop, k, mid);
            columns::add_share(share, &mut global, &mut about_spindle);
            let part = PartLoads::of_blade(
                &prop,
                k,
                mid,
                hand,
                global,
                spindle.then_some(about_spindle),
            );
            for (c, &j) in columns::BLADE.iter().zip(dof) {
                loads.cols[j][i] = (c.get)(&part);
            }
            for (c, &j) in columns::SPINDLE.iter().zip(sp) {
                loads.cols[j][i] = (c.get)(&part);
            }
            for d in 0..3 {
                sum[d] += share[0][d];
                sum[3 + d] += share[1][d];
            }
        }
        let mut g: [f64; 6] = std::array::from_fn(|d| loads.cols[total[d]][i]);
        for d in 0..6 {
            g[d] += sum[d];
        }
        let part = PartLoads {
            global: g,
            ..Default::default()
        };
        for (c, &j) in columns::TOTAL.iter().zip(&total) {
            loads.cols[j][i] = (c.get)(&part);
        }
    }
    Ok(w)
}
