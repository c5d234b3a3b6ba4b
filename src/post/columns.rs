//! `loads.csv`'s columns: one table, by name, unit and getter, that the run's writer
//! (`run::loads`) and the readers here share. A column is named after its part:
//! `blade{k}_` for blade k, `total_` for the sum over the blades.
//!
//! | group | parts | columns |
//! |---|---|---|
//! | [`BLADE`] | each blade | the six DOF in the global frame, in the blade's turning frame, the force and moment resultants |
//! | [`TOTAL`] | the total | the six DOF (global) and the resultants |
//! | [`FRICTION`] | each blade, then the total | the friction part of the force (its magnitude) |
//! | [`CONTACT_NODES`] | each blade, then the total | the ice nodes in contact |
//! | [`SPINDLE`] | each blade, with a propeller that names its spindle axes | the moment about the spindle point (SPEC section 6), global and turning, its resultant and the spindle torque |
//! | [`SIDES`] | each blade | the ice nodes in contact and the force's resultant on the blade's back, face and edges (`solve::contact::Side`) |

use crate::math::Vec3;
use crate::scene::Hand;
use crate::solve::contact::{self, Propeller};

/// One part's loads over a row's interval, from which its columns are taken.
#[derive(Debug, Clone, Copy, Default)]
pub struct PartLoads {
    /// Fx, Fy, Fz (N), Mx, My, Mz about the propeller centre (N m), global frame.
    pub global: [f64; 6],
    /// The same in the frame turning with the blade (a blade only).
    pub rot: [f64; 6],
    /// The friction part of the force (N).
    pub friction: [f64; 3],
    /// Ice nodes in contact (a mean over the interval).
    pub contact_nodes: f64,
    /// The moment about the blade's spindle point, global and turning (N m), and the
    /// spindle torque, its component about the outward spindle axis (right-handed about
    /// the axis from the hub toward the tip).
    pub spindle: [f64; 3],
    pub spindle_rot: [f64; 3],
    pub spindle_torque: f64,
    /// The ice nodes in contact on the blade's back, face and edges (means over the
    /// interval), and the force on each (N, global frame).
    pub side_nodes: [f64; 3],
    pub side_force: [[f64; 3]; 3],
}

impl PartLoads {
    /// Blade k's loads at time `mid` from its six DOF about the propeller centre (global
    /// frame) and, where the propeller names spindle axes, its moment about its spindle
    /// point: the turning frame's components and the spindle torque follow from them.
    pub fn of_blade(
        prop: &Propeller,
        k: u32,
        mid: f64,
        hand: Hand,
        global: [f64; 6],
        about_spindle: Option<[f64; 3]>,
    ) -> PartLoads {
        let mut part = PartLoads {
            global,
            rot: contact::to_blade_frame(prop, &global, k, mid, hand),
            ..Default::default()
        };
        if let Some(ms) = about_spindle {
            let g = [global[0], global[1], global[2], ms[0], ms[1], ms[2]];
            let r = contact::to_blade_frame(prop, &g, k, mid, hand);
            let axis = prop.spindle_axis(k, mid).unwrap_or_default();
            part.spindle = ms;
            part.spindle_rot = [r[3], r[4], r[5]];
            part.spindle_torque = crate::math::dot(axis, ms);
        }
        part
    }
}

/// Add a blade's share of the water's load (`OpenWater::blade_load`: its force, its
/// moment about the centre and about the spindle point) to its six DOF about the centre
/// and its moment about the spindle point.
pub fn add_share(share: [Vec3; 3], global: &mut [f64; 6], about_spindle: &mut [f64; 3]) {
    let [f, m, ms] = share;
    for d in 0..3 {
        global[d] += f[d];
        global[3 + d] += m[d];
        about_spindle[d] += ms[d];
    }
}

/// A column: its name after the part's prefix, its unit, and its value from the part.
pub type Column = crate::io::Column<PartLoads>;

fn norm(a: &[f64]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

const fn col(name: &'static str, unit: &'static str, get: fn(&PartLoads) -> f64) -> Column {
    Column {
        name,
        unit,
        format: crate::io::Num::Sci(6),
        get,
    }
}

/// The six DOF and the two resultants (global frame).
const DOF: [Column; 8] = [
    col("Fx_N", "N", |l| l.global[0]),
    col("Fy_N", "N", |l| l.global[1]),
    col("Fz_N", "N", |l| l.global[2]),
    col("Mx_Nm", "N m", |l| l.global[3]),
    col("My_Nm", "N m", |l| l.global[4]),
    col("Mz_Nm", "N m", |l| l.global[5]),
    col("F_N", "N", |l| norm(&l.global[0..3])),
    col("M_Nm", "N m", |l| norm(&l.global[3..6])),
];

/// Each blade's columns, in order.
pub const BLADE: [Column; 14] = [
    DOF[0],
    DOF[1],
    DOF[2],
    DOF[3],
    DOF[4],
    DOF[5],
    col("rot_Fx_N", "N", |l| l.rot[0]),
    col("rot_Fy_N", "N", |l| l.rot[1]),
    col("rot_Fz_N", "N", |l| l.rot[2]),
    col("rot_Mx_Nm", "N m", |l| l.rot[3]),
    col("rot_My_Nm", "N m", |l| l.rot[4]),
    col("rot_Mz_Nm", "N m", |l| l.rot[5]),
    DOF[6],
    DOF[7],
];

/// The total's columns.
pub const TOTAL: [Column; 8] = DOF;

pub const FRICTION: Column = col("friction_F_N", "N", |l| norm(&l.friction));

pub const CONTACT_NODES: Column = col("contact_nodes", "1", |l| l.contact_nodes);

/// Each blade's moment about its spindle point; the moment about the centre keeps its
/// names (`Mx_Nm`, ...).
pub const SPINDLE: [Column; 8] = [
    col("spindle_Mx_Nm", "N m", |l| l.spindle[0]),
    col("spindle_My_Nm", "N m", |l| l.spindle[1]),
    col("spindle_Mz_Nm", "N m", |l| l.spindle[2]),
    col("spindle_rot_Mx_Nm", "N m", |l| l.spindle_rot[0]),
    col("spindle_rot_My_Nm", "N m", |l| l.spindle_rot[1]),
    col("spindle_rot_Mz_Nm", "N m", |l| l.spindle_rot[2]),
    col("spindle_M_Nm", "N m", |l| norm(&l.spindle)),
    col("spindle_torque_Nm", "N m", |l| l.spindle_torque),
];

/// Each blade's contact by side: the nodes in contact and the force's resultant on its
/// back, face and edges.
pub const SIDES: [Column; 6] = [
    col("back_contact_nodes", "1", |l| l.side_nodes[0]),
    col("face_contact_nodes", "1", |l| l.side_nodes[1]),
    col("edge_contact_nodes", "1", |l| l.side_nodes[2]),
    col("back_F_N", "N", |l| norm(&l.side_force[0])),
    col("face_F_N", "N", |l| norm(&l.side_force[1])),
    col("edge_F_N", "N", |l| norm(&l.side_force[2])),
];

/// Which of the optional groups a `loads.csv` has: a fresh run's every group its
/// propeller gives; a run resumed from an earlier icemill's file keeps that file's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// [`SPINDLE`]: with a propeller that names its spindle axes.
    pub spindle: bool,
    /// [`SIDES`]: from 2026-12-25.
    pub sides: bool,
}

impl Layout {
    /// The groups in the header line `header`.
    pub fn of_header(header: &str) -> Layout {
        let has = |c: &Column| header.split(',').any(|h| h == name(Some(0), c));
        Layout {
            spindle: has(&SPINDLE[0]),
            sides: has(&SIDES[0]),
        }
    }

    /// The groups of both: a run's that `file` also has.
    pub fn within(self, file: Layout) -> Layout {
        Layout {
            spindle: self.spindle && file.spindle,
            sides: self.sides && file.sides,
        }
    }
}

/// The names of the six DOF and the resultants, as the readers take them (after
/// `bladeK_` or `total_`).
pub const DOFS: [&str; 8] = [
    DOF[0].name,
    DOF[1].name,
    DOF[2].name,
    DOF[3].name,
    DOF[4].name,
    DOF[5].name,
    DOF[6].name,
    DOF[7].name,
];

/// The spindle point's columns that the readers take: components, resultant, torque.
pub const SPINDLE_DOFS: [&str; 5] = [
    SPINDLE[0].name,
    SPINDLE[1].name,
    SPINDLE[2].name,
    SPINDLE[6].name,
    SPINDLE[7].name,
];

/// A column's full name for its part (`Some(k)` for blade k, None for the total).
pub fn name(part: Option<u32>, c: &Column) -> String {
    match part {
        Some(k) => format!("blade{k}_{}", c.name),
        None => format!("total_{}", c.name),
    }
}

/// Every column of a run's `loads.csv` in order, after `time_s`: (part, column), where
/// part is `Some(k)` for blade k and None for the total. An iterator: a row takes it
/// without allocating.
pub fn layout(blades: u32, groups: Layout) -> impl Iterator<Item = (Option<u32>, Column)> {
    let per_blade = |cols: &'static [Column]| {
        (0..blades).flat_map(move |k| cols.iter().map(move |&c| (Some(k), c)))
    };
    let blades_then_total =
        move |c: Column| (0..blades).map(move |k| (Some(k), c)).chain([(None, c)]);
    per_blade(&BLADE)
        .chain(TOTAL.iter().map(|&c| (None, c)))
        .chain(blades_then_total(FRICTION))
        .chain(blades_then_total(CONTACT_NODES))
        .chain(per_blade(if groups.spindle { &SPINDLE } else { &[] }))
        .chain(per_blade(if groups.sides { &SIDES } else { &[] }))
}
