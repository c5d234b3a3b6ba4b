//! Output helpers: atomic file writes and VTK XML unstructured grids.
//!
//! Every output goes to `NAME.tmp-PID` beside its destination and is renamed into place
//! once complete, so a reader (or a killed run) never sees a half-written file.

use std::io::Write;
use std::path::{Path, PathBuf};

use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, IOBuffer, UnstructuredGridPiece,
    Version, VertexNumbers, Vtk,
};

use crate::math::Vec3;

/// Where a command's lines go: its results (the command line's stdout) and its progress
/// (stderr; a caller that wants quiet passes a sink that drops them).
pub struct Lines<'a> {
    pub result: &'a mut dyn FnMut(&str),
    pub progress: &'a mut dyn FnMut(&str),
}

/// Why an output could not be written. How to fix: check that the directory is writable
/// and the disk has room; nothing partial is left at the destination.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: cannot write: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: cannot encode VTK: {message}")]
    Vtk { path: PathBuf, message: String },
}

/// A column of one of the run's series (`energy.csv`, `loads.csv`): its name, unit, how
/// its numbers are written, and its value from a row's record. A series' columns are one
/// table that its writer and its readers share.
pub struct Column<T> {
    pub name: &'static str,
    pub unit: &'static str,
    pub format: Num,
    pub get: fn(&T) -> f64,
}

// By hand: a derive would ask `T: Clone`.
impl<T> Clone for Column<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Column<T> {}

/// How a column's numbers are written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Num {
    /// Scientific, with this many digits after the point.
    Sci(usize),
    /// A count (written as an integer).
    Count,
}

impl<T> Column<T> {
    /// The value of `record` in this column, as written.
    pub fn write(&self, out: &mut String, record: &T) {
        use std::fmt::Write as _;
        let v = (self.get)(record);
        // Writing to a String does not fail.
        let _ = match self.format {
            Num::Sci(digits) => write!(out, "{v:.digits$e}"),
            Num::Count => write!(out, "{}", v as u64),
        };
    }
}

/// The header of `columns`, joined by commas.
pub fn header<T>(columns: &[Column<T>]) -> String {
    let names: Vec<&str> = columns.iter().map(|c| c.name).collect();
    names.join(",")
}

/// A row of `record` in `columns`, joined by commas.
pub fn row<T>(columns: &[Column<T>], record: &T) -> String {
    let mut out = String::with_capacity(16 * columns.len());
    for (i, c) in columns.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        c.write(&mut out, record);
    }
    out
}

/// A CSV writer over a file being written.
pub type CsvWriter<'a> = csv::Writer<&'a mut dyn Write>;

/// Write a CSV file atomically through the `csv` crate (which quotes any field that needs
/// it): the `header` row, then the rows that `fill` writes.
pub fn write_csv(
    path: &Path,
    header: &[&str],
    fill: impl FnOnce(&mut CsvWriter) -> csv::Result<()>,
) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(header)?;
        fill(&mut c)?;
        c.flush()
    })
}

/// Write a file atomically: `fill` writes into a temporary file next to `path`, which is
/// then renamed over `path`. On any error the temporary file is removed.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let io = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = temp_path(path);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Remove the temporary files that a killed writer left in `dir`: `NAME.tmp-PID` whose
/// process is gone (no `/proc/PID`; a live writer's files are kept). Returns how many.
pub fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some((_, pid)) = name.to_str().and_then(|n| n.rsplit_once(".tmp-")) else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        let alive = pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists();
        if !alive
            && e.file_type().is_ok_and(|t| t.is_file())
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// Create a directory (and parents), naming it in the error.
/// A run directory owned by this process: the file `icemill.lock`, locked by the
/// operating system (an exclusive `flock`) while the guard lives, holds its PID. The lock
/// is the kernel's, taken atomically and let go when the process ends however it ends,
/// so a killed run's lock file is free to the next run and two starts can never both hold
/// it. The PID is only for the message.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
    _file: std::fs::File,
}

/// The lock's file name in a run directory.
pub const LOCK_FILE: &str = "icemill.lock";

impl DirLock {
    /// Take `dir`'s lock; [`LockError::Busy`] with its PID when another icemill holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        use std::os::unix::fs::MetadataExt;
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        // A holder that ends removes the file while it still holds it: a start that opened
        // that file and then got its lock finds another (or no) file at the path, and
        // tries again.
        for _ in 0..16 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let pid = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    return Err(LockError::Busy {
                        path: path.clone(),
                        holder: pid.map_or("its process id not yet written".into(), |p| {
                            format!("process {p}")
                        }),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
            }
            let ours = file.metadata().map_err(io)?;
            let same = std::fs::metadata(&path)
                .is_ok_and(|m| m.ino() == ours.ino() && m.dev() == ours.dev());
            if !same {
                continue;
            }
            file.set_len(0).map_err(io)?;
            writeln!(file, "{}", std::process::id()).map_err(io)?;
            return Ok(DirLock { path, _file: file });
        }
        Err(io(std::io::Error::other(
            "the lock file keeps being replaced",
        )))
    }
}

impl Drop for DirLock {
    /// The file goes first, while it is still locked; the lock goes with the file handle.
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error(
        "{path}: the run directory is being written by another icemill ({holder}); wait for it to end, or choose another `-o`"
    )]
    Busy { path: PathBuf, holder: String },
    #[error("{path}: cannot take the run directory's lock: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

pub fn create_dir(path: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(path).map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// An unstructured grid being assembled for output.
pub struct Grid {
    pub points: Vec<f64>,
    pub connectivity: Vec<u64>,
    pub offsets: Vec<u64>,
    pub types: Vec<CellType>,
    pub point_data: Vec<Attribute>,
    pub cell_data: Vec<Attribute>,
}

impl Grid {
    pub fn new(points: &[Vec3]) -> Self {
        Grid {
            points: points.iter().flat_map(|p| p.iter().copied()).collect(),
            connectivity: Vec::new(),
            offsets: Vec::new(),
            types: Vec::new(),
            point_data: Vec::new(),
            cell_data: Vec::new(),
        }
    }

    pub fn add_cells<const N: usize>(
        &mut self,
        cells: impl Iterator<Item = [u32; N]>,
        kind: CellType,
    ) {
        for c in cells {
            self.connectivity.extend(c.iter().map(|&v| v as u64));
            self.offsets.push(self.connectivity.len() as u64);
            self.types.push(kind);
        }
    }

    pub fn cell_scalar(&mut self, name: &str, data: impl Into<IOBuffer>) {
        self.cell_data
            .push(Attribute::scalars(name, 1).with_data(data));
    }

    /// A cell array of `n` components per cell (6 for a symmetric tensor in VTK's order
    /// xx, yy, zz, xy, yz, xz, which ParaView shows as a tensor).
    pub fn cell_array(&mut self, name: &str, n: u32, data: impl Into<IOBuffer>) {
        self.cell_data
            .push(Attribute::scalars(name, n).with_data(data));
    }

    /// A point vector (3 components per point).
    pub fn point_vectors(&mut self, name: &str, data: impl Into<IOBuffer>) {
        self.point_data
            .push(Attribute::vectors(name).with_data(data));
    }

    fn into_vtk(self) -> Vtk {
        Vtk {
            version: Version::new_xml(1, 0),
            title: String::new(),
            byte_order: ByteOrder::LittleEndian,
            file_path: None,
            data: DataSet::inline(UnstructuredGridPiece {
                points: IOBuffer::F64(self.points),
                cells: Cells {
                    cell_verts: VertexNumbers::XML {
                        connectivity: self.connectivity,
                        offsets: self.offsets,
                    },
                    types: self.types,
                },
                data: Attributes {
                    point: self.point_data,
                    cell: self.cell_data,
                },
            }),
        }
    }

    /// Write as a binary (base64, uncompressed) `.vtu`, atomically.
    pub fn write_vtu(self, path: &Path) -> Result<(), OutputError> {
        self.write_vtu_with(path, vtkio::xml::Compressor::None, 0)
    }

    /// Write as a zlib-compressed binary `.vtu` (fastest level), atomically: what field
    /// frames use (ParaView, VTK and meshio read it).
    pub fn write_vtu_zlib(self, path: &Path) -> Result<(), OutputError> {
        self.write_vtu_with(path, vtkio::xml::Compressor::ZLib, 1)
    }

    fn write_vtu_with(
        self,
        path: &Path,
        compressor: vtkio::xml::Compressor,
        level: u32,
    ) -> Result<(), OutputError> {
        let vtk_err = |e: vtkio::Error| OutputError::Vtk {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = self
            .into_vtk()
            .try_into_xml_format(compressor, level)
            .map_err(|e| vtk_err(e.into()))?;
        let mut bytes = Vec::new();
        file.write(&mut bytes).map_err(|e| vtk_err(e.into()))?;
        let text = String::from_utf8(bytes).map_err(|e| OutputError::Vtk {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let text = signed_cell_arrays(text).map_err(|message| OutputError::Vtk {
            path: path.to_path_buf(),
            message,
        })?;
        write_atomic(path, |w| w.write_all(text.as_bytes()))
    }
}

/// The cells' `connectivity` and `offsets` declared Int64, as VTK's own writers do, instead
/// of vtkio's UInt64: readers that add a signed offset to them (meshio) would otherwise
/// promote them to floats. The bytes are the same (every index is far below 2^63), so only
/// the declared type changes; an unexpected layout is an error, not a silent skip.
fn signed_cell_arrays(mut text: String) -> Result<String, String> {
    for name in ["connectivity", "offsets"] {
        let from = format!("<DataArray type=\"UInt64\" Name=\"{name}\"");
        if text.matches(&from).count() != 1 {
            return Err(format!("vtkio wrote no single UInt64 `{name}` array"));
        }
        text = text.replacen(
            &from,
            &format!("<DataArray type=\"Int64\" Name=\"{name}\""),
            1,
        );
    }
    Ok(text)
}

/// Write a ParaView `.pvd` collection: one `DataSet` per (time, file), files relative to
/// the collection. (vtkio cannot write .pvd; it is a short XML file.)
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">"
        )?;
        writeln!(w, "  <Collection>")?;
        for (t, file) in frames {
            writeln!(
                w,
                "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{file}\"/>"
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_temporaries_go_and_live_ones_stay() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // A process id that is not running: past the kernel's largest (4,194,304).
        std::fs::write(d.join("loads.csv.tmp-4999999"), b"half").unwrap();
        let mine = format!("energy.csv.tmp-{}", std::process::id());
        std::fs::write(d.join(&mine), b"being written").unwrap();
        std::fs::write(d.join("loads.csv"), b"whole").unwrap();
        std::fs::write(d.join("notes.tmp-x"), b"not ours").unwrap();
        assert_eq!(remove_stale_temporaries(d), 1);
        assert!(!d.join("loads.csv.tmp-4999999").exists());
        assert!(d.join(&mine).exists() && d.join("loads.csv").exists());
        assert!(d.join("notes.tmp-x").exists());
    }

    #[test]
    fn atomic_write_leaves_no_partial_file_on_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(err.is_err());
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        write_atomic(&path, |w| w.write_all(b"whole")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
    }
}

#[cfg(test)]
mod lock_tests {
    use super::*;

    /// The lock is the kernel's: a held lock refuses every other start with the holder's
    /// PID, an empty lock file that no process holds (a start killed before it wrote its
    /// PID) is taken, and of many starts at once exactly one holds it, round after round.
    #[test]
    fn one_start_holds_the_lock_and_a_stale_file_is_no_lock() {
        let dir = tempfile::tempdir().unwrap();
        let held = DirLock::acquire(dir.path()).unwrap();
        match DirLock::acquire(dir.path()) {
            Err(LockError::Busy { holder, .. }) => {
                assert_eq!(holder, format!("process {}", std::process::id()))
            }
            other => panic!("a second start took a held lock: {other:?}"),
        }
        drop(held);
        assert!(!dir.path().join(LOCK_FILE).exists());
        std::fs::write(dir.path().join(LOCK_FILE), "").unwrap();
        drop(DirLock::acquire(dir.path()).expect("an empty file that no one holds"));
        for round in 0..50 {
            let barrier = std::sync::Barrier::new(8);
            let won: usize = std::thread::scope(|s| {
                let starts: Vec<_> = (0..8)
                    .map(|_| {
                        s.spawn(|| {
                            barrier.wait();
                            let lock = DirLock::acquire(dir.path());
                            // Hold it until every start has tried.
                            barrier.wait();
                            lock.is_ok()
                        })
                    })
                    .collect();
                starts.into_iter().map(|h| h.join().unwrap() as usize).sum()
            });
            assert_eq!(won, 1, "round {round}: {won} starts hold the lock");
        }
    }
}
