//! Radial blade tables: the built-in Wageningen B-series (Z >= 4) or a user's file in the
//! same format (`assets/reference/bseries_z4.yaml`), so that real Meridian-series (or any)
//! distributions can replace the public B-series numbers.

use std::path::Path;

use serde::Deserialize;

use crate::math::{Pchip, Real};

/// The built-in table, compiled in so that the binary needs no files at run time.
pub const BSERIES_Z4: &str = include_str!("../../assets/reference/bseries_z4.yaml");
/// Name written into the output metadata for the built-in table.
pub const BSERIES_FAMILY: &str =
    "Wageningen B-series, Z >= 4 (Oosterveld & van Oossanen 1975; Kuiper 1992; Carlton)";

/// A table file as written. Optional `skew_deg` and `rake_mm` add radial distributions of
/// skew angle and rake on top of the scene's scalar `skew_deg` / `rake_deg`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTables {
    #[serde(default)]
    pub family: Option<String>,
    #[serde(rename = "r_over_R")]
    pub r_over_r: Vec<Real>,
    pub chord_coef: Vec<Real>,
    pub a_over_c: Vec<Real>,
    pub b_over_c: Vec<Real>,
    #[serde(rename = "Ar")]
    pub ar: Vec<Real>,
    #[serde(rename = "Br")]
    pub br: Vec<Real>,
    #[serde(alias = "pitch_factor")]
    pub pitch_factor_z4: Vec<Real>,
    #[serde(rename = "P")]
    pub p: Vec<Real>,
    #[serde(rename = "r_over_R_sections")]
    pub r_over_r_sections: Vec<Real>,
    #[serde(rename = "V1")]
    pub v1: Vec<Vec<Real>>,
    #[serde(rename = "V2")]
    pub v2: Vec<Vec<Real>>,
    #[serde(default)]
    pub skew_deg: Option<Vec<Real>>,
    #[serde(default)]
    pub rake_mm: Option<Vec<Real>>,
}

/// Why a table file was refused. How to fix: make every radial list as long as
/// `r_over_R`, increasing radii, and `V1`/`V2` one row per section radius, one column per `P`.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{file}: cannot read the table file: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: `{field}`: {message}")]
    Shape {
        file: String,
        field: String,
        message: String,
    },
}

/// Smooth radial distributions and section ordinates, ready to evaluate.
#[derive(Debug, Clone)]
pub struct BladeTables {
    pub family: String,
    pub chord_coef: Pchip,
    pub a_over_c: Pchip,
    pub b_over_c: Pchip,
    pub ar: Pchip,
    pub br: Pchip,
    pub pitch_factor: Pchip,
    pub skew_deg: Option<Pchip>,
    pub rake_mm: Option<Pchip>,
    /// Section radii, increasing.
    section_r: Vec<Real>,
    /// Per section radius, V1 and V2 interpolated along P.
    v1_rows: Vec<Pchip>,
    v2_rows: Vec<Pchip>,
}

impl BladeTables {
    pub fn builtin() -> Self {
        Self::parse(BSERIES_Z4, "built-in B-series table", Some(BSERIES_FAMILY))
            .expect("the built-in table is valid")
    }

    pub fn load(path: &Path) -> Result<Self, TableError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| TableError::Read {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file, None)
    }

    pub fn parse(text: &str, file: &str, family: Option<&str>) -> Result<Self, TableError> {
        let raw: RawTables = yaml_serde::from_str(text).map_err(|e| TableError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        let shape = |field: &str, message: String| TableError::Shape {
            file: file.to_string(),
            field: field.to_string(),
            message,
        };
        // The lists along r_over_R.
        let radial: [(&str, &Vec<Real>); 6] = [
            ("chord_coef", &raw.chord_coef),
            ("a_over_c", &raw.a_over_c),
            ("b_over_c", &raw.b_over_c),
            ("Ar", &raw.ar),
            ("Br", &raw.br),
            ("pitch_factor_z4", &raw.pitch_factor_z4),
        ];
        // Every entry is a finite number (a NaN would pass every comparison below).
        let mut lists: Vec<(&str, &Vec<Real>)> = vec![
            ("r_over_R", &raw.r_over_r),
            ("P", &raw.p),
            ("r_over_R_sections", &raw.r_over_r_sections),
        ];
        lists.extend(radial);
        lists.extend(raw.skew_deg.as_ref().map(|v| ("skew_deg", v)));
        lists.extend(raw.rake_mm.as_ref().map(|v| ("rake_mm", v)));
        lists.extend(raw.v1.iter().map(|r| ("V1", r)));
        lists.extend(raw.v2.iter().map(|r| ("V2", r)));
        for (name, v) in lists {
            if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(shape(
                    name,
                    format!("entry {i} is {x}: every entry must be a finite number"),
                ));
            }
        }
        let n = raw.r_over_r.len();
        if n < 3 || raw.r_over_r.windows(2).any(|w| w[1] <= w[0]) {
            return Err(shape(
                "r_over_R",
                "needs at least 3 strictly increasing radii".into(),
            ));
        }
        for (name, v) in radial {
            if v.len() != n {
                return Err(shape(
                    name,
                    format!("has {} values, r_over_R has {n}", v.len()),
                ));
            }
        }
        for (name, v) in [("skew_deg", &raw.skew_deg), ("rake_mm", &raw.rake_mm)] {
            if let Some(v) = v
                && v.len() != n
            {
                return Err(shape(
                    name,
                    format!("has {} values, r_over_R has {n}", v.len()),
                ));
            }
        }
        if raw.p.len() < 3 || raw.p.windows(2).any(|w| w[1] <= w[0]) {
            return Err(shape(
                "P",
                "needs at least 3 strictly increasing values from -1 to 1".into(),
            ));
        }
        let ns = raw.r_over_r_sections.len();
        for (name, rows) in [("V1", &raw.v1), ("V2", &raw.v2)] {
            if rows.len() != ns || rows.iter().any(|r| r.len() != raw.p.len()) {
                return Err(shape(
                    name,
                    format!(
                        "needs {ns} rows (r_over_R_sections) of {} values (P)",
                        raw.p.len()
                    ),
                ));
            }
        }
        // Sort the section rows by increasing radius.
        let mut order: Vec<usize> = (0..ns).collect();
        order.sort_by(|&a, &b| raw.r_over_r_sections[a].total_cmp(&raw.r_over_r_sections[b]));
        let section_r: Vec<Real> = order.iter().map(|&i| raw.r_over_r_sections[i]).collect();
        if section_r.windows(2).any(|w| w[1] <= w[0]) {
            return Err(shape("r_over_R_sections", "radii must be distinct".into()));
        }
        let rows = |v: &Vec<Vec<Real>>| -> Vec<Pchip> {
            order.iter().map(|&i| Pchip::new(&raw.p, &v[i])).collect()
        };
        // The chordwise positions (a/c, b/c) are meaningless where the chord vanishes
        // (the tip row of the B-series lists 0): interpolate them over the rows with c > 0.
        let with_chord: Vec<usize> = (0..n).filter(|&i| raw.chord_coef[i] > 0.0).collect();
        if with_chord.len() < 2 {
            return Err(shape(
                "chord_coef",
                "needs at least 2 radii with a positive chord".into(),
            ));
        }
        let sub = |v: &Vec<Real>| -> (Vec<Real>, Vec<Real>) {
            (
                with_chord.iter().map(|&i| raw.r_over_r[i]).collect(),
                with_chord.iter().map(|&i| v[i]).collect(),
            )
        };
        let (xa, ya) = sub(&raw.a_over_c);
        let (xb, yb) = sub(&raw.b_over_c);
        let x = &raw.r_over_r;
        Ok(BladeTables {
            family: raw
                .family
                .clone()
                .or(family.map(str::to_string))
                .unwrap_or_else(|| format!("user tables ({file})")),
            chord_coef: Pchip::new(x, &raw.chord_coef),
            a_over_c: Pchip::new(&xa, &ya),
            b_over_c: Pchip::new(&xb, &yb),
            ar: Pchip::new(x, &raw.ar),
            br: Pchip::new(x, &raw.br),
            pitch_factor: Pchip::new(x, &raw.pitch_factor_z4),
            skew_deg: raw.skew_deg.as_ref().map(|v| Pchip::new(x, v)),
            rake_mm: raw.rake_mm.as_ref().map(|v| Pchip::new(x, v)),
            v1_rows: rows(&raw.v1),
            v2_rows: rows(&raw.v2),
            section_r,
        })
    }

    /// Section ordinates (V1, V2) at radius `x = r/R` and chordwise parameter `p` in [-1, 1]:
    /// PCHIP along P in each tabulated row, then PCHIP across the rows in r/R.
    pub fn v1_v2(&self, x: Real, p: Real) -> (Real, Real) {
        let v1: Vec<Real> = self.v1_rows.iter().map(|r| r.eval(p)).collect();
        let v2: Vec<Real> = self.v2_rows.iter().map(|r| r.eval(p)).collect();
        (
            Pchip::new(&self.section_r, &v1).eval(x),
            Pchip::new(&self.section_r, &v2).eval(x),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_reproduces_tabulated_values() {
        let t = BladeTables::builtin();
        assert!((t.chord_coef.eval(0.7) - 2.144).abs() < 1e-12);
        assert!((t.ar.eval(0.5) - 0.034).abs() < 1e-12);
        // V2 at max thickness is 1 for every radius; V1 there is 0.
        let (v1, v2) = t.v1_v2(0.55, 0.0);
        assert!(v1.abs() < 1e-12 && (v2 - 1.0).abs() < 1e-12);
        // Row r/R = 0.3 at the trailing edge.
        let (v1, _) = t.v1_v2(0.3, -1.0);
        assert!((v1 - 0.2306).abs() < 1e-12);
    }

    #[test]
    fn ragged_table_is_refused_with_the_field() {
        let bad = BSERIES_Z4.replace("Br: [0.004, ", "Br: [");
        let err = BladeTables::parse(&bad, "t.yaml", None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("t.yaml") && err.contains("`Br`") && err.contains("8 values"),
            "{err}"
        );
    }

    #[test]
    fn a_non_finite_entry_is_refused_with_its_field() {
        for (from, to, field) in [
            ("chord_coef: [1.662,", "chord_coef: [.nan,", "`chord_coef`"),
            ("chord_coef: [1.662,", "chord_coef: [.inf,", "`chord_coef`"),
        ] {
            let bad = BSERIES_Z4.replacen(from, to, 1);
            assert_ne!(bad, BSERIES_Z4);
            let err = BladeTables::parse(&bad, "t.yaml", None)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("t.yaml") && err.contains(field) && err.contains("finite"),
                "{err}"
            );
        }
        // In a section row too.
        let bad = BSERIES_Z4.replacen("V1:\n  - [0,", "V1:\n  - [.nan,", 1);
        assert_ne!(bad, BSERIES_Z4);
        let err = BladeTables::parse(&bad, "t.yaml", None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`V1`") && err.contains("finite"), "{err}");
    }
}
