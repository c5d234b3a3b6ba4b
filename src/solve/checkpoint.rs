//! Checkpoints: the whole evolving state of a [`Model`], written atomically, so that a
//! killed run resumes and ends bitwise as an uninterrupted one.
//!
//! Format (little endian): the magic `ICEMILL-CKPT-14\n`, a fingerprint of the resolved
//! scene and mesh (so a checkpoint is never applied to another model), then every field
//! as a length-prefixed array of f64 (integers and flags are stored as f64, exactly), and
//! last a checksum (FNV-1a, 64 bits) of everything before it, so that a checkpoint
//! changed or damaged after it was written is refused by name instead of resumed.
//! Derived data (mesh, constants, boundary conditions) is rebuilt from the scene.

use std::path::Path;

use crate::io::{OutputError, write_atomic};
use crate::solve::model::{CohState, HexState, Model};

/// The format's name and version: `PREFIX`, the version, a newline.
const PREFIX: &[u8] = b"ICEMILL-CKPT-";
const MAGIC: &[u8] = b"ICEMILL-CKPT-16\n";
/// The format before, read too: its loads' impulse has no moment about the spindle point
/// ([`OLD_LOAD_FIELDS`] a part), taken from the others when read.
const MAGIC_15: &[u8] = b"ICEMILL-CKPT-15\n";
/// The format before that, read too: also without the thin estimate's factors and queue
/// (judged again at once when read).
const MAGIC_14: &[u8] = b"ICEMILL-CKPT-14\n";
/// The fields of a part's load impulse in formats 14 and 15.
const OLD_LOAD_FIELDS: usize = 10;

/// Why a checkpoint could not be used. How to fix: resume with the run directory the
/// checkpoint was written in, unchanged; or start the run afresh without `--resume`.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: cannot read the checkpoint: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not an icemill checkpoint, or truncated ({what})")]
    Corrupt { path: String, what: &'static str },
    #[error(
        "{path}: the checkpoint's checksum does not match its contents: it was changed or damaged after it was written; start the run afresh (without --resume)"
    )]
    Checksum { path: String },
    #[error(
        "{path}: a checkpoint of format {found}, written by another icemill version; this one reads format {expected}: finish the run with that version, or start it afresh"
    )]
    Version {
        path: String,
        found: String,
        expected: String,
    },
    #[error(
        "{path}: the checkpoint belongs to another scene or mesh (fingerprint {found:016x}, this run {expected:016x})"
    )]
    Mismatch {
        path: String,
        found: u64,
        expected: u64,
    },
}

/// Extra run state that lives outside the model (output schedule).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Schedule {
    pub next_output: u64,
    pub next_field: u64,
    pub next_checkpoint: u64,
}

/// FNV-1a over bytes: a stable fingerprint (not a security hash).
pub fn fingerprint(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

struct Out(Vec<u8>);
impl Out {
    fn arr(&mut self, v: impl ExactSizeIterator<Item = f64>) {
        self.0.extend_from_slice(&(v.len() as u64).to_le_bytes());
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// Three components per vector.
    fn vecs(&mut self, v: &[[f64; 3]]) {
        self.arr(
            v.iter()
                .flat_map(|t| t.iter().copied())
                .collect::<Vec<_>>()
                .into_iter(),
        );
    }
}

fn hex_fields(h: &HexState) -> impl ExactSizeIterator<Item = f64> + '_ {
    let mut v = Vec::with_capacity(HEX_FIELDS);
    v.extend_from_slice(&h.stress);
    v.extend_from_slice(&[
        h.eps_p,
        h.volume,
        h.plastic,
        h.hourglass,
        h.viscous,
        h.omega2,
    ]);
    for r in &h.hg_force {
        v.extend_from_slice(r);
    }
    v.extend_from_slice(&[
        h.hg_power,
        h.bv_qv,
        h.bv_ev,
        h.alive as u8 as f64,
        h.flag as f64,
    ]);
    v.into_iter()
}
const HEX_FIELDS: usize = 6 + 6 + 12 + 5;
/// The run's scalars (time, step, energies, counters).
const SCALARS: usize = 31;

const COH_FIELDS: usize = 11;

fn coh_fields(c: &CohState) -> [f64; COH_FIELDS] {
    [
        c.damage[0],
        c.damage[1],
        c.damage[2],
        c.damage[3],
        c.dissipated,
        c.stored,
        c.alive as u8 as f64,
        c.active as u8 as f64,
        c.shift[0],
        c.shift[1],
        c.shift[2],
    ]
}

/// Write the model's state and the schedule to `path` atomically.
pub fn write(
    path: &Path,
    model: &Model,
    schedule: &Schedule,
    print: u64,
) -> Result<(), OutputError> {
    let mut o = Out(Vec::with_capacity(
        64 * model.node_count() + 256 * model.hex_count(),
    ));
    o.0.extend_from_slice(MAGIC);
    o.0.extend_from_slice(&print.to_le_bytes());
    let flat = |v: &[[f64; 3]]| {
        v.iter()
            .flat_map(|p| p.iter().copied())
            .collect::<Vec<f64>>()
    };
    o.arr(flat(&model.nodes.x).into_iter());
    o.arr(flat(&model.nodes.v).into_iter());
    o.arr(model.nodes.mass.iter().copied());
    o.arr(
        model
            .hexes
            .state
            .iter()
            .flat_map(hex_fields)
            .collect::<Vec<_>>()
            .into_iter(),
    );
    o.arr(
        model
            .hexes
            .gauss
            .iter()
            .flatten()
            .flat_map(|g| {
                let mut f = [0.0; 8];
                f[..6].copy_from_slice(&g.stress);
                f[6] = g.eps_p;
                f[7] = g.volume;
                f
            })
            .collect::<Vec<_>>()
            .into_iter(),
    );
    match &model.cohesive {
        Some(c) => o.arr(
            c.state
                .iter()
                .flat_map(coh_fields)
                .collect::<Vec<_>>()
                .into_iter(),
        ),
        None => o.arr(std::iter::empty::<f64>().collect::<Vec<_>>().into_iter()),
    }
    match &model.contacts.propeller_state {
        Some(c) => {
            o.arr(
                c.nodes
                    .iter()
                    .map(|&n| n as f64)
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            o.vecs(&c.tangential);
            // The loads' impulse since the last loads.csv row, and its time.
            let mut l: Vec<f64> = c.load_sum.iter().flatten().copied().collect();
            l.push(c.load_time);
            o.arr(l.into_iter());
        }
        None => {
            for _ in 0..3 {
                o.arr(Vec::new().into_iter());
            }
        }
    }
    match &model.contacts.ice {
        Some(c) => {
            o.arr(
                c.pairs
                    .iter()
                    .flat_map(|p| p.map(|i| i as f64))
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            o.vecs(&c.tangential);
            // The face each pair touches through, remembered while the contact lasts.
            o.arr(
                c.hits
                    .iter()
                    .map(|h| if h.active { h.face as f64 } else { -1.0 })
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            o.arr(
                c.hits
                    .iter()
                    .map(|h| h.offset)
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            // Its depth: the penetration a contact carries to another face.
            o.arr(
                c.hits
                    .iter()
                    .map(|h| h.depth)
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
        }
        None => {
            for _ in 0..5 {
                o.arr(Vec::new().into_iter());
            }
        }
    }
    // Sleeping ice: which hexes sleep (the held nodes follow from them).
    o.arr(
        model
            .sleep
            .iter()
            .flat_map(|s| s.asleep.iter().map(|&a| a as u8 as f64))
            .collect::<Vec<_>>()
            .into_iter(),
    );
    // The face points: their candidates and stick forces, each point's flag and offset, and when
    // the candidates are rebuilt next (the free faces and masses follow from the model).
    match &model.contacts.face_points {
        Some(fp) => {
            o.arr(
                fp.state
                    .nodes
                    .iter()
                    .map(|&n| n as f64)
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            o.vecs(&fp.state.tangential);
            o.arr(
                fp.flag
                    .iter()
                    .map(|&f| f as f64)
                    .collect::<Vec<_>>()
                    .into_iter(),
            );
            o.arr(fp.offset.clone().into_iter());
            o.arr([fp.state.next_rebuild as f64].into_iter());
        }
        None => {
            for _ in 0..5 {
                o.arr(Vec::new().into_iter());
            }
        }
    }
    let ice = model.contacts.ice.as_ref();
    let sleep = model.sleep.as_ref();
    let scalars = [
        model.clock.time,
        model.clock.step as f64,
        model.clock.dt_prev,
        model.clock.dt_prev2,
        model.clock.dt,
        model.clock.dt_element as f64,
        model.books.initial_energy,
        model.books.external_work,
        model.books.eroded_energy,
        model.books.gravity_work_eroded,
        model.counters.eroded_hexes as f64,
        model.counters.deleted_cohesive as f64,
        schedule.next_output as f64,
        schedule.next_field as f64,
        schedule.next_checkpoint as f64,
        model.books.friction_energy,
        model.books.propeller_work,
        model.books.contact_energy,
        model
            .contacts
            .propeller_state
            .as_ref()
            .map_or(0.0, |c| c.next_rebuild as f64),
        model.counters.eroded_failed as f64,
        model.counters.eroded_inverted as f64,
        model.counters.eroded_dt as f64,
        ice.map_or(0.0, |c| c.speed_bound),
        ice.map_or(0.0, |c| c.travel),
        ice.map_or(0.0, |c| c.stale as u8 as f64),
        ice.map_or(0.0, |c| c.rebuilds as f64),
        ice.map_or(0.0, |c| c.topology as f64),
        model
            .cohesive
            .as_ref()
            .map_or(0.0, |c| c.activated().0 as f64),
        model.cohesive.as_ref().map_or(0.0, |c| c.activated().1),
        sleep.map_or(0.0, |s| s.next),
        sleep.map_or(0.0, |s| s.slept),
    ];
    o.arr(scalars.into_iter());
    // The thin estimate's factors and queue (`model::thin`: a hex waiting for its patch
    // has its bound).
    let (factors, queue) = model.thin_state();
    o.arr(factors.into_iter());
    o.arr(queue.into_iter().map(|e| e as f64));
    // Mass scaling: each hex's mass terms (they change as it takes mass), and the books.
    o.arr(
        model
            .hexes
            .consts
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
            .collect::<Vec<_>>()
            .into_iter(),
    );
    o.arr(
        [
            model.scaling.added_mass,
            model.scaling.max_added_mass,
            model.scaling.scaled_hexes as f64,
            model.scaling.energy,
        ]
        .into_iter(),
    );
    o.arr(model.scaling.added_node.iter().copied());
    let sum = fingerprint(&o.0);
    o.0.extend_from_slice(&sum.to_le_bytes());
    write_atomic(path, |w| w.write_all(&o.0))
}

/// Read a checkpoint into `model` (built from the same scene). Returns the schedule.
/// `accept`: the fingerprints this run takes, its own first (named in the error).
pub fn read(path: &Path, model: &mut Model, accept: &[u64]) -> Result<Schedule, CheckpointError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
        path: p.clone(),
        source,
    })?;
    let corrupt = |what| CheckpointError::Corrupt {
        path: p.clone(),
        what,
    };
    let v14 = bytes.starts_with(MAGIC_14);
    let old_loads = v14 || bytes.starts_with(MAGIC_15);
    if !bytes.starts_with(MAGIC) && !old_loads {
        if let Some(rest) = bytes.strip_prefix(PREFIX) {
            let version = |b: &[u8]| {
                let end = b.iter().position(|&c| c == b'\n').unwrap_or(b.len()).min(8);
                String::from_utf8_lossy(&b[..end]).into_owned()
            };
            return Err(CheckpointError::Version {
                path: p.clone(),
                found: version(rest),
                expected: version(&MAGIC[PREFIX.len()..]),
            });
        }
        return Err(corrupt("magic"));
    }
    let Some(body) = bytes.len().checked_sub(8).filter(|&n| n >= MAGIC.len()) else {
        return Err(corrupt("checksum"));
    };
    let (bytes, sum) = bytes.split_at(body);
    if fingerprint(bytes).to_le_bytes() != sum {
        return Err(CheckpointError::Checksum { path: p.clone() });
    }
    let mut at = MAGIC.len();
    let u64_at = |at: &mut usize| -> Option<u64> {
        let b = bytes.get(*at..*at + 8)?;
        *at += 8;
        Some(u64::from_le_bytes(b.try_into().ok()?))
    };
    let found = u64_at(&mut at).ok_or_else(|| corrupt("fingerprint"))?;
    if !accept.contains(&found) {
        return Err(CheckpointError::Mismatch {
            path: p.clone(),
            found,
            expected: accept.first().copied().unwrap_or_default(),
        });
    }
    // `n`: the expected length, or None for a list of any length.
    let mut arr = |what: &'static str, n: Option<usize>| -> Result<Vec<f64>, CheckpointError> {
        let len = u64_at(&mut at).ok_or_else(|| corrupt(what))? as usize;
        if n.is_some_and(|n| n != len) {
            return Err(corrupt(what));
        }
        let b = bytes.get(at..at + 8 * len).ok_or_else(|| corrupt(what))?;
        at += 8 * len;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect())
    };
    let nn = model.node_count();
    let ne = model.hex_count();
    let x = arr("positions", Some(3 * nn))?;
    let v = arr("velocities", Some(3 * nn))?;
    let mass = arr("masses", Some(nn))?;
    let hex = arr("hexes", Some(HEX_FIELDS * ne))?;
    let gauss = arr("gauss points", Some(64 * model.hexes.gauss.len()))?;
    let nc = model.cohesive.as_ref().map_or(0, |c| c.state.len());
    let coh = arr("cohesive", Some(COH_FIELDS * nc))?;
    let contact_nodes = arr("contact nodes", None)?;
    let tangential = arr("contact forces", Some(3 * contact_nodes.len()))?;
    let n_loads = model
        .contacts
        .propeller
        .as_ref()
        .filter(|_| model.contacts.propeller_state.is_some())
        .map_or(0, |p| {
            let fields = if old_loads {
                OLD_LOAD_FIELDS
            } else {
                crate::solve::contact::LOAD_FIELDS
            };
            fields * (p.blades as usize + 1) + 1
        });
    let load_sums = arr("contact loads", Some(n_loads))?;
    let ice_pairs = arr("ice contact pairs", None)?;
    let ice_tangential = arr("ice contact forces", Some(3 * ice_pairs.len() / 2))?;
    let ice_faces = arr("ice contact faces", Some(ice_pairs.len() / 2))?;
    let ice_offsets = arr("ice contact offsets", Some(ice_pairs.len() / 2))?;
    let ice_depths = arr("ice contact depths", Some(ice_pairs.len() / 2))?;
    let asleep = arr(
        "sleeping hexes",
        Some(model.sleep.as_ref().map_or(0, |_| ne)),
    )?;
    let fp_nodes = arr("face point candidates", None)?;
    let fp_tangential = arr("face point forces", Some(3 * fp_nodes.len()))?;
    let fp_flags = arr(
        "face point flags",
        Some(
            model
                .contacts
                .face_points
                .as_ref()
                .map_or(0, |f| f.flag.len()),
        ),
    )?;
    let fp_offsets = arr(
        "face point offsets",
        Some(
            model
                .contacts
                .face_points
                .as_ref()
                .map_or(0, |f| f.offset.len()),
        ),
    )?;
    let fp_next = arr(
        "face point rebuild",
        Some(model.contacts.face_points.as_ref().map_or(0, |_| 1)),
    )?;
    let s = arr("scalars", Some(SCALARS))?;
    let thin = if v14 {
        None
    } else {
        let factors = arr("thin factors", None)?;
        if !(factors.is_empty() || factors.len() == ne) {
            return Err(corrupt("thin factors"));
        }
        let queue = arr("thin queue", None)?;
        if queue.iter().any(|&e| !(e >= 0.0 && (e as usize) < ne)) {
            return Err(corrupt("thin queue"));
        }
        Some((
            factors,
            queue.iter().map(|&e| e as u32).collect::<Vec<u32>>(),
        ))
    };
    let scaling = if v14 {
        None
    } else {
        Some((
            arr("hex masses", Some(5 * ne))?,
            arr("mass scaling", Some(4))?,
            arr("added node masses", Some(model.scaling.added_node.len()))?,
        ))
    };
    for i in 0..nn {
        model.nodes.x[i] = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
        model.nodes.v[i] = [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
    }
    model.nodes.mass.copy_from_slice(&mass);
    for (e, gp) in model.hexes.gauss.iter_mut().enumerate() {
        for (k, g) in gp.iter_mut().enumerate() {
            let f = &gauss[64 * e + 8 * k..64 * e + 8 * k + 8];
            g.stress.copy_from_slice(&f[..6]);
            g.eps_p = f[6];
            g.volume = f[7];
        }
    }
    for (e, h) in model.hexes.state.iter_mut().enumerate() {
        let f = &hex[HEX_FIELDS * e..HEX_FIELDS * (e + 1)];
        h.stress.copy_from_slice(&f[0..6]);
        [
            h.eps_p,
            h.volume,
            h.plastic,
            h.hourglass,
            h.viscous,
            h.omega2,
        ] = f[6..12].try_into().unwrap();
        for a in 0..4 {
            h.hg_force[a] = [f[12 + 3 * a], f[13 + 3 * a], f[14 + 3 * a]];
        }
        h.hg_power = f[24];
        h.bv_qv = f[25];
        h.bv_ev = f[26];
        h.alive = f[27] != 0.0;
        h.flag = f[28] as u8;
    }
    match &scaling {
        Some((hm, books, added)) => {
            model.scaling.added_node.copy_from_slice(added);
            for (c, f) in model.hexes.consts.iter_mut().zip(hm.chunks_exact(5)) {
                [
                    c.corner_mass,
                    c.density,
                    c.wave_speed,
                    c.omega2_cohesive,
                    c.dt0,
                ] = f.try_into().unwrap();
            }
            model.scaling.added_mass = books[0];
            model.scaling.max_added_mass = books[1];
            model.scaling.scaled_hexes = books[2] as u64;
            model.scaling.energy = books[3];
        }
        // Format 14 kept no hex masses: they are the build's, so its node masses must be
        // their sums (a run of that format with mass scaling is refused).
        None => {
            if !model.masses_are_the_hexes() {
                return Err(CheckpointError::Version {
                    path: p.clone(),
                    found: "14 with mass scaling".into(),
                    expected: "15 (or 14 without mass scaling)".into(),
                });
            }
        }
    }
    if let Some(c) = &mut model.cohesive {
        for (q, st) in c.state.iter_mut().enumerate() {
            let f = &coh[COH_FIELDS * q..COH_FIELDS * (q + 1)];
            st.damage = [f[0], f[1], f[2], f[3]];
            st.dissipated = f[4];
            st.stored = f[5];
            st.alive = f[6] != 0.0;
            st.active = f[7] != 0.0;
            st.shift = [f[8], f[9], f[10]];
        }
        c.set_activated(s[27] as u64, s[28]);
    }
    if let Some(c) = &mut model.contacts.propeller_state {
        c.nodes = contact_nodes.iter().map(|&n| n as u32).collect();
        c.tangential = tangential
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        c.hits = vec![Default::default(); c.nodes.len()];
        c.next_rebuild = s[18] as u64;
        if let Some((&time, sums)) = load_sums.split_last() {
            use crate::solve::contact::{LOAD_FIELDS, SPINDLE_M};
            let fields = if old_loads {
                OLD_LOAD_FIELDS
            } else {
                LOAD_FIELDS
            };
            c.load_sum = sums
                .chunks_exact(fields)
                .map(|l| {
                    let mut sum = [0.0; LOAD_FIELDS];
                    sum[..fields].copy_from_slice(l);
                    sum
                })
                .collect();
            c.load_time = time;
            if old_loads && let Some(prop) = &model.contacts.propeller {
                // The moment about each part's point from the one about the centre: the
                // impulse since the last row (a part of one output interval) taken at the
                // checkpoint's pose.
                let (_, centre) = prop.pose(s[0]);
                for (part, sum) in c.load_sum.iter_mut().enumerate() {
                    let arm = crate::math::sub(prop.moment_point(part as u32, s[0]), centre);
                    let shift = crate::math::cross(arm, [sum[0], sum[1], sum[2]]);
                    for k in 0..3 {
                        sum[SPINDLE_M + k] = sum[3 + k] - shift[k];
                    }
                }
            }
        }
    }
    if let Some(c) = &mut model.contacts.ice {
        c.pairs = ice_pairs
            .chunks_exact(2)
            .map(|p| [p[0] as u32, p[1] as u32])
            .collect();
        c.tangential = ice_tangential
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        c.hits = ice_faces
            .iter()
            .zip(ice_offsets.iter().zip(&ice_depths))
            .map(
                |(&f, (&offset, &depth))| crate::solve::ice_contact::IceHit {
                    active: f >= 0.0,
                    offset,
                    depth,
                    face: f.max(0.0) as u8,
                    ..Default::default()
                },
            )
            .collect();
        c.speed_bound = s[22];
        c.travel = s[23];
        c.stale = s[24] != 0.0;
        c.rebuilds = s[25] as u64;
        c.topology = s[26] as u64;
    }
    model.counters.eroded_failed = s[19] as u64;
    model.counters.eroded_inverted = s[20] as u64;
    model.counters.eroded_dt = s[21] as u64;
    model.books.friction_energy = s[15];
    model.books.propeller_work = s[16];
    model.books.contact_energy = s[17];
    model.clock.time = s[0];
    model.clock.step = s[1] as u64;
    model.clock.dt_prev = s[2];
    model.clock.dt_prev2 = s[3];
    model.clock.dt = s[4];
    model.clock.dt_element = s[5] as usize;
    model.books.initial_energy = s[6];
    model.books.external_work = s[7];
    model.books.eroded_energy = s[8];
    model.books.gravity_work_eroded = s[9];
    model.counters.eroded_hexes = s[10] as u64;
    model.counters.deleted_cohesive = s[11] as u64;
    // The held nodes follow from the sleeping hexes, and the topology from the faces'
    // states and the live hexes.
    if model.sleep.is_some() {
        let asleep: Vec<bool> = asleep.iter().map(|&a| a != 0.0).collect();
        model.restore_sleep(&asleep, s[29], s[30]);
    }
    model.rebuild_extrinsic();
    match thin {
        Some((factors, queue)) if !factors.is_empty() => model.restore_thin(&factors, &queue),
        _ => model.rebuild_thin(),
    }
    model.refresh_sleep_skips();
    if let Some(&next) = fp_next.first() {
        model.restore_face_points(
            fp_nodes.iter().map(|&n| n as u32).collect(),
            fp_tangential
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            fp_flags.iter().map(|&f| f as u8).collect(),
            fp_offsets,
            next as u64,
        );
    }
    Ok(Schedule {
        next_output: s[12] as u64,
        next_field: s[13] as u64,
        next_checkpoint: s[14] as u64,
    })
}
