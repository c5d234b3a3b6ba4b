//! Formats 14 to 20, read only. 20: named fields as 21's, without the ice-ice contact
//! pairs' penalty stiffness of the last step ([`add_penalty`]). 19: as 20's, without the propeller
//! contact's penalty of the last step and the energy its stiffening supplied
//! ([`add_penalty`]). 18: as 19's, without the cohesive pairs' release ([`add_release`]).
//! 17: as 18's, the part loads' impulse without the loads by
//! side ([`widen_loads`]). 14 to 16: positional arrays of f64, each
//! a u64 length and its numbers, in a fixed order, mapped here onto the named fields so
//! that one reader ([`super::fields`]) takes all.
//!
//! - 16: as 17's fields, packed per element (a hex's 29 numbers together) and the run's
//!   scalars in one array of 31 by position;
//! - 15: a part's load impulse without the moment about the spindle point (10 numbers,
//!   the moment taken from the one about the centre when read);
//! - 14: also without the thin estimate's factors and queue (judged again at once) and
//!   without the hexes' mass terms (the build's: refused with mass scaling).

use super::{Entries, Entry};
use crate::solve::contact::{LOAD_FIELDS, SPINDLE_M};
use crate::solve::model::Model;

/// The formats read here, by their magic.
const FORMATS: [(&[u8], u32); 7] = [
    (b"ICEMILL-CKPT-20\n", 20),
    (b"ICEMILL-CKPT-19\n", 19),
    (b"ICEMILL-CKPT-18\n", 18),
    (b"ICEMILL-CKPT-17\n", 17),
    (b"ICEMILL-CKPT-16\n", 16),
    (b"ICEMILL-CKPT-15\n", 15),
    (b"ICEMILL-CKPT-14\n", 14),
];
/// The fields of a part's load impulse in formats 14 and 15, and in 16 and 17 (which
/// added the moment about the part's point; 18 the loads by side).
const OLD_LOAD_FIELDS: usize = 10;
pub(super) const V17_LOAD_FIELDS: usize = 13;
/// A hex's numbers, in order: stress 6, eps_p, volume, plastic, hourglass, viscous,
/// omega2, hg_force 12, hg_power, bv_qv, bv_ev, alive, flag.
const HEX: [(&str, usize); 13] = [
    ("stress", 6),
    ("eps_p", 1),
    ("volume", 1),
    ("plastic", 1),
    ("hourglass", 1),
    ("viscous", 1),
    ("omega2", 1),
    ("hg_force", 12),
    ("hg_power", 1),
    ("bv_qv", 1),
    ("bv_ev", 1),
    ("alive", 1),
    ("flag", 1),
];
const GAUSS: [(&str, usize); 3] = [("gauss_stress", 6), ("gauss_eps_p", 1), ("gauss_volume", 1)];
const COHESIVE: [(&str, usize); 6] = [
    ("damage", 4),
    ("dissipated", 1),
    ("stored", 1),
    ("alive", 1),
    ("active", 1),
    ("shift", 3),
];
const HEX_MASS: [(&str, usize); 5] = [
    ("corner_mass", 1),
    ("density", 1),
    ("wave_speed", 1),
    ("omega2_cohesive", 1),
    ("dt0", 1),
];
/// The run's scalars by position (None: a section the model does not have is skipped).
const SCALARS: [&str; 31] = [
    "clock.time",
    "clock.step",
    "clock.dt_prev",
    "clock.dt_prev2",
    "clock.dt",
    "clock.dt_element",
    "books.initial_energy",
    "books.external_work",
    "books.eroded_energy",
    "books.gravity_work_eroded",
    "counters.eroded_hexes",
    "counters.deleted_cohesive",
    "schedule.next_output",
    "schedule.next_field",
    "schedule.next_checkpoint",
    "books.friction_energy",
    "books.propeller_work",
    "books.contact_energy",
    "contact.next_rebuild",
    "counters.eroded_failed",
    "counters.eroded_inverted",
    "counters.eroded_dt",
    "ice_contact.speed_bound",
    "ice_contact.travel",
    "ice_contact.stale",
    "ice_contact.rebuilds",
    "ice_contact.topology",
    "cohesive.activated",
    "cohesive.activation_energy",
    "sleep.next",
    "sleep.slept",
];

/// Format 17's part loads' impulse (`contact.load_sum`, [`V17_LOAD_FIELDS`] a part)
/// widened to this build's [`LOAD_FIELDS`], the loads by side zero: the impulse since the
/// last row of a run that counted none (its loads.csv has no columns by side, and the
/// resumed run writes none).
pub(super) fn widen_loads(e: &mut Entries) {
    if let Some(entry) = e.get_mut("contact.load_sum")
        && entry.width == V17_LOAD_FIELDS
    {
        let mut data = Vec::with_capacity(entry.count * LOAD_FIELDS);
        for part in entry.data.chunks_exact(V17_LOAD_FIELDS) {
            data.extend_from_slice(part);
            data.extend_from_slice(&[0.0; LOAD_FIELDS - V17_LOAD_FIELDS]);
        }
        *entry = Entry::new(entry.count, LOAD_FIELDS, data);
    }
}

/// The contacts' penalties of the last step (the propeller contact's `contact.penalty`,
/// format 20; the ice-ice pairs' stiffness `ice_contact.k`, format 21) and the energy their
/// stiffening supplied (`books.contact_stiffening`) for a format that kept them not: zero,
/// so that the ledger books the stiffening from the resume on (the forces do not read
/// them).
pub(super) fn add_penalty(e: &mut Entries) {
    add_zeros(e, "contact.penalty", "contact.nodes", 2);
    add_zeros(e, "ice_contact.k", "ice_contact.depth", 1);
    if !e.contains_key("books.contact_stiffening") {
        e.insert(
            "books.contact_stiffening".into(),
            Entry::new(1, 1, vec![0.0]),
        );
    }
}

/// The cohesive pairs' release of the last step (`cohesive.release`, format 19) for a
/// format that kept none: zero, so that the first growth of damage after the resume is
/// booked as none (a step's share of the dissipation, on the ledger only: the forces do
/// not read it).
pub(super) fn add_release(e: &mut Entries) {
    add_zeros(e, "cohesive.release", "cohesive.damage", 4);
}

/// A field `name` of zeros, `width` a entry and as many entries as the field `like`,
/// where `like` is present and `name` is not.
fn add_zeros(e: &mut Entries, name: &str, like: &str, width: usize) {
    if let Some(count) = e.get(like).map(|l| l.count)
        && !e.contains_key(name)
    {
        e.insert(
            name.into(),
            Entry::new(count, width, vec![0.0; count * width]),
        );
    }
}

/// The legacy format of these bytes, if one.
pub(super) fn format(bytes: &[u8]) -> Option<u32> {
    FORMATS
        .iter()
        .find(|(magic, _)| bytes.starts_with(magic))
        .map(|&(_, v)| v)
}

/// The arrays of a legacy body, in order; Err names the one cut short.
struct Arrays<'a> {
    body: &'a [u8],
    version: u32,
}

impl Arrays<'_> {
    fn next(&mut self, what: &str) -> Result<Vec<f64>, String> {
        let cut = || format!("{what} (format {})", self.version);
        let (len, rest) = self.body.split_at_checked(8).ok_or_else(cut)?;
        let len = u64::from_le_bytes(len.try_into().unwrap()) as usize;
        let (data, rest) = rest
            .split_at_checked(len.checked_mul(8).ok_or_else(cut)?)
            .ok_or_else(cut)?;
        self.body = rest;
        Ok(data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
}

/// Named entries from packed elements: `fields` (name, width) per element of `data`.
fn unpack(
    e: &mut Entries,
    section: &str,
    fields: &[(&str, usize)],
    data: &[f64],
) -> Result<(), String> {
    let stride: usize = fields.iter().map(|f| f.1).sum();
    if data.len() % stride != 0 {
        return Err(format!("{section}: not whole elements"));
    }
    let count = data.len() / stride;
    let mut at = 0;
    for &(name, width) in fields {
        let column = data
            .chunks_exact(stride)
            .flat_map(|el| el[at..at + width].iter().copied())
            .collect();
        e.insert(
            format!("{section}.{name}"),
            Entry::new(count, width, column),
        );
        at += width;
    }
    Ok(())
}

fn put(e: &mut Entries, name: &str, width: usize, data: Vec<f64>) -> Result<(), String> {
    if data.len() % width != 0 {
        return Err(format!("{name}: not whole entries"));
    }
    e.insert(
        name.to_string(),
        Entry::new(data.len() / width, width, data),
    );
    Ok(())
}

/// A legacy body (after the magic and the fingerprint) as format 17's named fields, for
/// `model` (its sections say which of the positional arrays, written always, are read).
pub(super) fn entries(body: &[u8], version: u32, model: &Model) -> Result<Entries, String> {
    let mut a = Arrays { body, version };
    let mut e = Entries::new();
    put(&mut e, "nodes.x", 3, a.next("positions")?)?;
    put(&mut e, "nodes.v", 3, a.next("velocities")?)?;
    put(&mut e, "nodes.mass", 1, a.next("masses")?)?;
    unpack(&mut e, "hexes", &HEX, &a.next("hexes")?)?;
    unpack(&mut e, "hexes", &GAUSS, &a.next("gauss points")?)?;
    let cohesive = a.next("cohesive")?;
    if model.cohesive.is_some() {
        unpack(&mut e, "cohesive", &COHESIVE, &cohesive)?;
    }
    let contact = [
        a.next("contact nodes")?,
        a.next("contact forces")?,
        a.next("contact loads")?,
    ];
    let ice: Vec<_> = ["pairs", "forces", "faces", "offsets", "depths"]
        .iter()
        .map(|w| a.next(w))
        .collect::<Result<_, _>>()?;
    let asleep = a.next("sleeping hexes")?;
    let fp: Vec<_> = ["candidates", "forces", "flags", "offsets", "rebuild"]
        .iter()
        .map(|w| a.next(w))
        .collect::<Result<_, _>>()?;
    let s = a.next("scalars")?;
    if s.len() != SCALARS.len() {
        return Err("scalars".into());
    }
    let has = |section: &str| match section {
        "contact" => model.contacts.propeller_state.is_some(),
        "ice_contact" => model.contacts.ice.is_some(),
        "cohesive" => model.cohesive.is_some(),
        "sleep" => model.sleep.is_some(),
        _ => true,
    };
    for (name, &x) in SCALARS.iter().zip(&s) {
        if has(name.split('.').next().unwrap_or_default()) {
            e.insert(name.to_string(), Entry::new(1, 1, vec![x]));
        }
    }
    if let (Some(prop), true) = (&model.contacts.propeller, has("contact")) {
        let [nodes, tangential, loads] = contact;
        put(&mut e, "contact.nodes", 1, nodes)?;
        put(&mut e, "contact.tangential", 3, tangential)?;
        let old = version < 16;
        let fields = if old {
            OLD_LOAD_FIELDS
        } else {
            V17_LOAD_FIELDS
        };
        let (&time, sums) = loads.split_last().ok_or("contact loads")?;
        let mut out = Vec::new();
        for (part, l) in sums.chunks_exact(fields).enumerate() {
            let mut sum = [0.0; LOAD_FIELDS];
            sum[..fields].copy_from_slice(l);
            if old {
                // The moment about the part's point from the one about the centre: the
                // impulse since the last row (a part of one output interval) taken at
                // the checkpoint's pose.
                let (_, centre) = prop.pose(s[0]);
                let arm = crate::math::sub(prop.moment_point(part as u32, s[0]), centre);
                let shift = crate::math::cross(arm, [sum[0], sum[1], sum[2]]);
                for k in 0..3 {
                    sum[SPINDLE_M + k] = sum[3 + k] - shift[k];
                }
            }
            out.extend_from_slice(&sum);
        }
        put(&mut e, "contact.load_sum", LOAD_FIELDS, out)?;
        e.insert("contact.load_time".into(), Entry::new(1, 1, vec![time]));
    }
    if has("ice_contact") {
        let [pairs, tangential, faces, offsets, depths] = <[Vec<f64>; 5]>::try_from(ice).unwrap();
        put(&mut e, "ice_contact.pairs", 2, pairs)?;
        put(&mut e, "ice_contact.tangential", 3, tangential)?;
        // -1: no contact (the face is then unused).
        let active = faces.iter().map(|&f| (f >= 0.0) as u8 as f64).collect();
        let face = faces.iter().map(|&f| f.max(0.0)).collect();
        put(&mut e, "ice_contact.active", 1, active)?;
        put(&mut e, "ice_contact.face", 1, face)?;
        put(&mut e, "ice_contact.offset", 1, offsets)?;
        put(&mut e, "ice_contact.depth", 1, depths)?;
        // Not kept: false between steps (a sleep rebuild's broad phase is that step's).
        e.insert(
            "ice_contact.after_sleep".into(),
            Entry::new(1, 1, vec![0.0]),
        );
    }
    if has("sleep") {
        put(&mut e, "sleep.asleep", 1, asleep)?;
        // Not kept: the statistics of the rebuilds start again.
        e.insert("sleep.rebuilds".into(), Entry::new(1, 1, vec![0.0]));
        let none = usize::MAX as f64;
        e.insert("sleep.min_sleeping".into(), Entry::new(1, 1, vec![none]));
    }
    if model.contacts.face_points.is_some() {
        let [nodes, tangential, flags, offsets, next] = <[Vec<f64>; 5]>::try_from(fp).unwrap();
        put(&mut e, "face_points.nodes", 1, nodes)?;
        put(&mut e, "face_points.tangential", 3, tangential)?;
        put(&mut e, "face_points.flag", 1, flags)?;
        put(&mut e, "face_points.offset", 1, offsets)?;
        put(&mut e, "face_points.next_rebuild", 1, next)?;
    }
    if version == 14 {
        // No thin estimate (judged again at once), and the hexes' mass terms and the books
        // of mass scaling as built (the reader checks that the masses are the build's).
        put(&mut e, "thin.factors", 1, Vec::new())?;
        put(&mut e, "thin.queue", 1, Vec::new())?;
        let consts = &model.hexes.consts;
        let hm = consts
            .iter()
            .flat_map(|c| {
                [
                    c.corner_mass,
                    c.density,
                    c.wave_speed,
                    c.omega2_cohesive,
                    c.dt0,
                ]
            })
            .collect::<Vec<_>>();
        unpack(&mut e, "hexes", &HEX_MASS, &hm)?;
        let s = &model.scaling;
        let books = vec![
            s.added_mass,
            s.max_added_mass,
            s.scaled_hexes as f64,
            s.energy,
        ];
        scaling_books(&mut e, books, s.added_node.clone())?;
    } else {
        put(&mut e, "thin.factors", 1, a.next("thin factors")?)?;
        put(&mut e, "thin.queue", 1, a.next("thin queue")?)?;
        unpack(&mut e, "hexes", &HEX_MASS, &a.next("hex masses")?)?;
        let books = a.next("mass scaling")?;
        if books.len() != 4 {
            return Err("mass scaling".into());
        }
        scaling_books(&mut e, books, a.next("added node masses")?)?;
    }
    if !a.body.is_empty() {
        return Err("trailing bytes".into());
    }
    Ok(e)
}

fn scaling_books(e: &mut Entries, books: Vec<f64>, added: Vec<f64>) -> Result<(), String> {
    for (name, x) in ["added_mass", "max_added_mass", "scaled_hexes", "energy"]
        .iter()
        .zip(books)
    {
        e.insert(format!("scaling.{name}"), Entry::new(1, 1, vec![x]));
    }
    put(e, "scaling.added_node", 1, added)
}
