//! Checkpoints: the whole evolving state of a [`Model`], written atomically, so that a
//! killed run resumes and ends bitwise as an uninterrupted one.
//!
//! # Format 21 (little endian)
//! The magic `ICEMILL-CKPT-21\n`, a fingerprint of the resolved scene and mesh (so a
//! checkpoint is never applied to another model), then named fields, and last a checksum
//! (FNV-1a, 64 bits) of everything before it, so that a checkpoint changed or damaged
//! after it was written is refused by name instead of resumed. A field is
//!
//! | bytes | what |
//! |---|---|
//! | u16 + that many | its name, `section.field` (`clock.time`, `hexes.stress`, ...) |
//! | u64 | its entries (one per node, hex, ... or 1 for a value) |
//! | u64 | the numbers per entry (6 for a stress, 1 for a scalar) |
//! | entries x numbers f64 | the numbers (integers and flags exactly as f64) |
//!
//! The sections are the model's parts (`model::parts`) and the run's schedule; each
//! part's fields are listed once, in `fields.rs`, and that one list is walked by the
//! writer and by the reader. Derived data (mesh, constants, boundary conditions, the
//! contacts' work arrays) is rebuilt from the scene. A reader refuses a checkpoint that
//! lacks a field it expects, holds one it does not know, or whose field has another size
//! than the model's, naming the field.
//!
//! Formats 14 to 20 are read too (`legacy.rs`): 20's named fields as 21's without the
//! ice-ice contact pairs' penalty stiffness of the last step (taken as zero: their
//! stiffening is booked from the step after the resume on); 19's as 20's without the
//! propeller contact's penalty of the last step and the energy its stiffening supplied
//! (taken as zero: the ledger books the stiffening from the resume on); 18's as 19's without the
//! cohesive pairs' release of the last step (taken as zero: the first step's growth of
//! damage after the resume is booked as none); 17's as 18's with the part loads' impulse
//! widened by the loads by side (zero: a run of 17 wrote none); 14 to 16's positional
//! arrays mapped onto the same named fields.

use std::collections::BTreeMap;
use std::path::Path;

use crate::io::{OutputError, write_atomic};
use crate::solve::model::Model;

mod fields;
mod legacy;

/// The format's name and version: `PREFIX`, the version, a newline.
const PREFIX: &[u8] = b"ICEMILL-CKPT-";
const MAGIC: &[u8] = b"ICEMILL-CKPT-21\n";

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
    Corrupt { path: String, what: Box<str> },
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

/// A value a checkpoint stores: `WIDTH` numbers, each an f64 (integers and flags
/// exactly).
pub(crate) trait Stored {
    const WIDTH: usize;
    fn put(&self, out: &mut Vec<u8>);
    /// From exactly `WIDTH` numbers.
    fn take(&mut self, from: &[f64]);
}

macro_rules! stored_as_f64 {
    ($($t:ty),*) => {$(
        impl Stored for $t {
            const WIDTH: usize = 1;
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&(*self as f64).to_le_bytes());
            }
            fn take(&mut self, from: &[f64]) {
                *self = from[0] as $t;
            }
        }
    )*};
}
stored_as_f64!(f64, u64, u32, u8, usize);

impl Stored for bool {
    const WIDTH: usize = 1;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&(*self as u8 as f64).to_le_bytes());
    }
    fn take(&mut self, from: &[f64]) {
        *self = from[0] != 0.0;
    }
}

impl<T: Stored, const N: usize> Stored for [T; N] {
    const WIDTH: usize = N * T::WIDTH;
    fn put(&self, out: &mut Vec<u8>) {
        for x in self {
            x.put(out);
        }
    }
    fn take(&mut self, from: &[f64]) {
        for (x, f) in self.iter_mut().zip(from.chunks_exact(T::WIDTH)) {
            x.take(f);
        }
    }
}

/// What the one list of fields (`fields.rs`) is walked with: the writer copies each field
/// out of the model, the reader copies it back in.
pub(crate) trait Walk {
    /// Whether this walk reads (fields are set from the checkpoint).
    fn reading(&self) -> bool;
    /// The section the next fields belong to.
    fn section(&mut self, name: &'static str);
    /// One value.
    fn value<T: Stored>(&mut self, name: &'static str, x: &mut T);
    /// A list of any length (its length is read too).
    fn list<T: Stored + Default + Clone>(&mut self, name: &'static str, xs: &mut Vec<T>);
    /// One member of each element of an array whose length the model fixes (the reader
    /// refuses another length).
    fn column<E, T: Stored>(
        &mut self,
        name: &'static str,
        xs: &mut [E],
        member: impl Fn(&mut E) -> &mut T,
    );
}

/// The writer: fields appended to the bytes in walk order.
struct Writer {
    out: Vec<u8>,
    section: &'static str,
}

impl Writer {
    fn head(&mut self, name: &str, count: usize, width: usize) {
        let full = format!("{}.{name}", self.section);
        self.out
            .extend_from_slice(&(full.len() as u16).to_le_bytes());
        self.out.extend_from_slice(full.as_bytes());
        self.out.extend_from_slice(&(count as u64).to_le_bytes());
        self.out.extend_from_slice(&(width as u64).to_le_bytes());
    }
}

impl Walk for Writer {
    fn reading(&self) -> bool {
        false
    }
    fn section(&mut self, name: &'static str) {
        self.section = name;
    }
    fn value<T: Stored>(&mut self, name: &'static str, x: &mut T) {
        self.head(name, 1, T::WIDTH);
        x.put(&mut self.out);
    }
    fn list<T: Stored + Default + Clone>(&mut self, name: &'static str, xs: &mut Vec<T>) {
        self.column(name, xs, |x| x);
    }
    fn column<E, T: Stored>(
        &mut self,
        name: &'static str,
        xs: &mut [E],
        member: impl Fn(&mut E) -> &mut T,
    ) {
        self.head(name, xs.len(), T::WIDTH);
        self.out.reserve(8 * T::WIDTH * xs.len());
        for e in xs {
            member(e).put(&mut self.out);
        }
    }
}

/// One field as read: its entries and the numbers per entry.
pub(crate) struct Entry {
    count: usize,
    width: usize,
    data: Vec<f64>,
}

impl Entry {
    pub(crate) fn new(count: usize, width: usize, data: Vec<f64>) -> Self {
        debug_assert_eq!(data.len(), count * width);
        Entry { count, width, data }
    }
}

/// The fields of a checkpoint by name.
pub(crate) type Entries = BTreeMap<String, Entry>;

/// The reader: fields taken from the entries by name; the first problem is kept (and
/// the rest of the walk does nothing).
struct Reader {
    entries: Entries,
    section: &'static str,
    problem: Option<String>,
}

impl Reader {
    /// The entry `name` of the current section with `T`'s width and `count` entries (any
    /// count for None), taken out of the map.
    fn take<T: Stored>(&mut self, name: &str, count: Option<usize>) -> Option<Entry> {
        if self.problem.is_some() {
            return None;
        }
        let full = format!("{}.{name}", self.section);
        let problem = match self.entries.remove(&full) {
            None => format!("field {full} missing"),
            Some(e) if e.width != T::WIDTH => {
                format!(
                    "field {full}: {} numbers an entry, expected {}",
                    e.width,
                    T::WIDTH
                )
            }
            Some(e) if count.is_some_and(|n| n != e.count) => format!(
                "field {full}: {} entries, this model has {}",
                e.count,
                count.unwrap_or_default()
            ),
            Some(e) => return Some(e),
        };
        self.problem = Some(problem);
        None
    }
}

impl Walk for Reader {
    fn reading(&self) -> bool {
        true
    }
    fn section(&mut self, name: &'static str) {
        self.section = name;
    }
    fn value<T: Stored>(&mut self, name: &'static str, x: &mut T) {
        if let Some(e) = self.take::<T>(name, Some(1)) {
            x.take(&e.data);
        }
    }
    fn list<T: Stored + Default + Clone>(&mut self, name: &'static str, xs: &mut Vec<T>) {
        if let Some(e) = self.take::<T>(name, None) {
            xs.clear();
            xs.resize(e.count, T::default());
            for (x, f) in xs.iter_mut().zip(e.data.chunks_exact(T::WIDTH.max(1))) {
                x.take(f);
            }
        }
    }
    fn column<E, T: Stored>(
        &mut self,
        name: &'static str,
        xs: &mut [E],
        member: impl Fn(&mut E) -> &mut T,
    ) {
        if let Some(e) = self.take::<T>(name, Some(xs.len())) {
            for (x, f) in xs.iter_mut().zip(e.data.chunks_exact(T::WIDTH.max(1))) {
                member(x).take(f);
            }
        }
    }
}

/// Write the model's state and the schedule to `path` atomically. The model is taken
/// `&mut` because one list of fields serves the writer and the reader; writing changes
/// nothing in it.
pub fn write(
    path: &Path,
    model: &mut Model,
    schedule: &Schedule,
    print: u64,
) -> Result<(), OutputError> {
    let mut w = Writer {
        out: Vec::with_capacity(64 * model.node_count() + 256 * model.hex_count()),
        section: "",
    };
    w.out.extend_from_slice(MAGIC);
    w.out.extend_from_slice(&print.to_le_bytes());
    let mut schedule = *schedule;
    fields::walk(&mut w, model, &mut schedule);
    let sum = fingerprint(&w.out);
    w.out.extend_from_slice(&sum.to_le_bytes());
    write_atomic(path, |o| o.write_all(&w.out))
}

/// Read a checkpoint into `model` (built from the same scene). Returns the schedule.
/// `accept`: the fingerprints this run takes, its own first (named in the error).
pub fn read(path: &Path, model: &mut Model, accept: &[u64]) -> Result<Schedule, CheckpointError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
        path: p.clone(),
        source,
    })?;
    let corrupt = |what: &str| CheckpointError::Corrupt {
        path: p.clone(),
        what: what.into(),
    };
    let old = legacy::format(&bytes);
    if !bytes.starts_with(MAGIC) && old.is_none() {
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
    let Some(body) = bytes.len().checked_sub(8).filter(|&n| n >= MAGIC.len() + 8) else {
        return Err(corrupt("checksum"));
    };
    let (bytes, sum) = bytes.split_at(body);
    if fingerprint(bytes).to_le_bytes() != sum {
        return Err(CheckpointError::Checksum { path: p.clone() });
    }
    let found = u64::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 8].try_into().unwrap());
    if !accept.contains(&found) {
        return Err(CheckpointError::Mismatch {
            path: p.clone(),
            found,
            expected: accept.first().copied().unwrap_or_default(),
        });
    }
    let body = &bytes[MAGIC.len() + 8..];
    let entries = match old {
        Some(version @ (17..=20)) => {
            let mut e =
                parse(body).ok_or_else(|| corrupt(&format!("fields (format {version})")))?;
            legacy::widen_loads(&mut e);
            legacy::add_release(&mut e);
            legacy::add_penalty(&mut e);
            e
        }
        Some(version) => {
            let mut e = legacy::entries(body, version, model).map_err(|what| corrupt(&what))?;
            legacy::add_release(&mut e);
            legacy::add_penalty(&mut e);
            e
        }
        None => parse(body).ok_or_else(|| corrupt("fields"))?,
    };
    let mut r = Reader {
        entries,
        section: "",
        problem: None,
    };
    let mut schedule = Schedule::default();
    let restore = fields::walk(&mut r, model, &mut schedule);
    if let Some(problem) = r.problem {
        return Err(corrupt(&problem));
    }
    if let Some(name) = r.entries.keys().next() {
        return Err(corrupt(&format!(
            "field {name}, which this version does not know"
        )));
    }
    if old == Some(14) && !model.masses_are_the_hexes() {
        // Format 14 kept no hex masses: they are the build's, so its node masses must be
        // their sums (a run of that format with mass scaling is refused).
        return Err(CheckpointError::Version {
            path: p,
            found: "14 with mass scaling".into(),
            expected: "15 or later (or 14 without mass scaling)".into(),
        });
    }
    restore.apply(model).map_err(|what| corrupt(&what))?;
    Ok(schedule)
}

/// Format 18's (and 17's) fields, or None if they are cut short or malformed.
fn parse(mut b: &[u8]) -> Option<Entries> {
    fn u64_of(b: &mut &[u8]) -> Option<u64> {
        let (head, rest) = b.split_at_checked(8)?;
        *b = rest;
        Some(u64::from_le_bytes(head.try_into().ok()?))
    }
    let mut entries = Entries::new();
    while !b.is_empty() {
        let (len, rest) = b.split_at_checked(2)?;
        let len = u16::from_le_bytes(len.try_into().ok()?) as usize;
        let (name, rest) = rest.split_at_checked(len)?;
        let name = std::str::from_utf8(name).ok()?.to_string();
        b = rest;
        let count = usize::try_from(u64_of(&mut b)?).ok()?;
        let width = usize::try_from(u64_of(&mut b)?).ok()?;
        let bytes = count.checked_mul(width)?.checked_mul(8)?;
        let (data, rest) = b.split_at_checked(bytes)?;
        b = rest;
        let data = data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        if entries
            .insert(name, Entry::new(count, width, data))
            .is_some()
        {
            return None;
        }
    }
    Some(entries)
}
