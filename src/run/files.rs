//! The run directory's files: where each lives, `mesh.json`, and the rows a resume cuts
//! back to its checkpoint or reads.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::io::{self, OutputError};
use crate::mesh::{MeshSet, MeshSummary};
use crate::scene::Scene;
use crate::solve::estimate::{self, Estimate};

/// Where a run directory's files are.
pub(super) struct Paths {
    pub energy: PathBuf,
    pub timing: PathBuf,
    pub loads: PathBuf,
    pub checkpoint: PathBuf,
    pub log: PathBuf,
    pub scene: PathBuf,
}

impl Paths {
    pub fn new(dir: &Path) -> Paths {
        Paths {
            energy: dir.join("energy.csv"),
            timing: dir.join("timing.csv"),
            loads: dir.join("loads.csv"),
            checkpoint: dir.join("checkpoint.bin"),
            log: dir.join("run.log"),
            scene: dir.join("scene.yaml"),
        }
    }
}

/// `mesh.json`: the mesh's summary with the step estimate of the scene.
#[derive(Debug, Clone, Serialize)]
pub struct MeshJson {
    #[serde(flatten)]
    pub mesh: MeshSummary,
    pub estimate: Estimate,
}

impl MeshJson {
    pub fn new(set: &MeshSet, scene: &Scene) -> MeshJson {
        MeshJson {
            mesh: set.summary(scene),
            estimate: estimate::for_scene(scene, &set.ice),
        }
    }
}

/// Write `mesh.json` into `dir`, atomically.
pub fn write_mesh_json(set: &MeshSet, scene: &Scene, dir: &Path) -> Result<(), OutputError> {
    let json = serde_json::to_vec_pretty(&MeshJson::new(set, scene)).expect("summary serialises");
    io::write_atomic(&dir.join("mesh.json"), |w| w.write_all(&json))
}

/// What `icemill mesh` writes: the grids and `mesh.json`.
pub fn write_mesh(set: &MeshSet, scene: &Scene, dir: &Path) -> Result<(), OutputError> {
    set.write(dir)?;
    write_mesh_json(set, scene, dir)
}

/// Keep the header and the rows with time < `t` (rows written after the checkpoint are
/// recomputed on resume). Rewritten atomically. With `header`, a file written with fewer
/// columns (an earlier icemill) takes this header, its rows 0 in the columns it lacked
/// (the columns added since are 0 in such a run: mass scaling's).
pub(super) fn truncate_rows(path: &Path, t: f64, header: Option<&str>) -> Result<(), String> {
    let f = File::open(path).map_err(|e| e.to_string())?;
    let mut keep = Vec::new();
    for (i, line) in BufReader::new(f).lines().enumerate() {
        let line = line.map_err(|e| e.to_string())?;
        if i == 0 {
            keep.push(line);
            continue;
        }
        let time: f64 = line
            .split(',')
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("line {}: no time", i + 1))?;
        if time < t {
            keep.push(line);
        }
    }
    if let Some(new) = header
        && keep.first().is_some_and(|h| h != new)
    {
        let old: Vec<String> = keep[0].split(',').map(str::to_string).collect();
        let names: Vec<&str> = new.split(',').collect();
        if let Some(lost) = old.iter().find(|c| !names.contains(&c.as_str())) {
            return Err(format!(
                "its column `{lost}` is not one this icemill writes: resume with the icemill that wrote it"
            ));
        }
        let at: Vec<Option<usize>> = names
            .iter()
            .map(|n| old.iter().position(|c| c == n))
            .collect();
        keep[0] = new.to_string();
        for row in keep.iter_mut().skip(1) {
            let v: Vec<&str> = row.split(',').collect();
            *row = at
                .iter()
                .map(|i| i.and_then(|i| v.get(i).copied()).unwrap_or("0"))
                .collect::<Vec<_>>()
                .join(",");
        }
    }
    io::write_atomic(path, |w| {
        for l in &keep {
            writeln!(w, "{l}")?;
        }
        Ok(())
    })
    .map_err(|e| e.to_string())
}

/// The time of the last row of a CSV whose first column is time (its header's row only:
/// -inf); an error when it is missing or unreadable.
pub(super) fn last_row_time(path: &Path) -> Result<f64, String> {
    let f = File::open(path).map_err(|e| format!("{e} (the run writes it from its start)"))?;
    let mut last = f64::NEG_INFINITY;
    for (i, line) in BufReader::new(f).lines().enumerate().skip(1) {
        let line = line.map_err(|e| e.to_string())?;
        if let Some(t) = line.split(',').next().and_then(|s| s.parse::<f64>().ok()) {
            last = t;
        } else {
            return Err(format!("line {}: no time", i + 1));
        }
    }
    Ok(last)
}

/// The sum of column `col` over the data rows of a CSV file.
pub(super) fn column_sum(path: &Path, col: usize) -> Result<f64, String> {
    let f = File::open(path).map_err(|e| e.to_string())?;
    let mut sum = 0.0;
    for (i, line) in BufReader::new(f).lines().enumerate().skip(1) {
        let line = line.map_err(|e| e.to_string())?;
        let v: f64 = line
            .split(',')
            .nth(col)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("line {}: no number in column {}", i + 1, col + 1))?;
        sum += v;
    }
    Ok(sum)
}
