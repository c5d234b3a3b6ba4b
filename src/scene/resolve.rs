//! Validation of a [`RawScene`] into a [`Scene`]: ranges, units, required fields and the
//! relations between fields. All problems are collected, not just the first.

use std::path::Path;

use super::raw::RawScene;
use super::*;

mod controls;
mod sections;
use controls::*;
use sections::*;

struct Check<'a> {
    errors: Vec<FieldError>,
    locate: &'a dyn Fn(&str) -> String,
    /// Every bound a field was checked against and every required field, whether the
    /// value passed or not, when asked for: the JSON Schema is written from these
    /// ([`field_rules`]).
    rules: Option<Vec<FieldRule>>,
}

/// What the scene's validation asks of one field, as far as a JSON Schema can say it.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldRule {
    /// Dotted path, e.g. `time.end_s`.
    pub path: String,
    pub rule: Rule,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// The field must be given (no default).
    Required,
    /// `lo <(=) v <(=) hi`; an infinite bound is no bound (it depends on another field).
    Number {
        lo: f64,
        hi: f64,
        open_lo: bool,
        open_hi: bool,
    },
}

impl Rule {
    /// The looser of two numeric rules for one field: the lower of the lower bounds and
    /// the higher of the upper ones, a closed bound looser than an open one at the same
    /// value.
    fn widen(&mut self, other: Rule) {
        if let (
            Rule::Number {
                lo,
                hi,
                open_lo,
                open_hi,
            },
            Rule::Number {
                lo: l2,
                hi: h2,
                open_lo: ol2,
                open_hi: oh2,
            },
        ) = (self, other)
        {
            if l2 < *lo || (l2 == *lo && !ol2) {
                (*lo, *open_lo) = (l2, ol2);
            }
            if h2 > *hi || (h2 == *hi && !oh2) {
                (*hi, *open_hi) = (h2, oh2);
            }
        }
    }
}

impl Check<'_> {
    fn rule(&mut self, path: &str, rule: Rule) {
        if let Some(rules) = &mut self.rules {
            rules.push(FieldRule {
                path: path.to_string(),
                rule,
            });
        }
    }

    /// A whole number from `lo` to `hi`, with the message `allowed` when it is not.
    fn whole(&mut self, path: &str, v: u32, lo: u32, hi: u32, allowed: impl Into<String>) -> u32 {
        self.rule(
            path,
            Rule::Number {
                lo: lo.into(),
                hi: hi.into(),
                open_lo: false,
                open_hi: false,
            },
        );
        if !(lo..=hi).contains(&v) {
            self.fail(path, v, allowed);
        }
        v
    }

    fn fail(&mut self, path: &str, value: impl fmt::Display, allowed: impl Into<String>) {
        self.errors.push(FieldError {
            location: (self.locate)(path),
            path: path.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        });
    }

    fn missing(&mut self, path: &str, what: &str) {
        self.errors.push(FieldError {
            location: (self.locate)(path),
            path: path.to_string(),
            value: String::new(),
            allowed: format!("missing required field ({what})"),
        });
    }

    /// `lo < v <= hi` when `open_lo`, else `lo <= v <= hi`; always finite.
    fn range(&mut self, path: &str, v: f64, lo: f64, hi: f64, open_lo: bool, unit: &str) -> f64 {
        self.rule(
            path,
            Rule::Number {
                lo,
                hi,
                open_lo,
                open_hi: false,
            },
        );
        let ok = v.is_finite() && if open_lo { v > lo } else { v >= lo } && v <= hi;
        if !ok {
            let b = if open_lo { '(' } else { '[' };
            self.fail(
                path,
                v,
                format!("must be in {b}{lo}, {hi}] {unit}")
                    .trim_end()
                    .to_string(),
            );
        }
        v
    }

    /// A required field: missing is an error of its own (NaN returned, so that nothing
    /// derived from it is checked again); a given value, NaN and infinities included, is
    /// checked by `check`.
    fn required(
        &mut self,
        path: &str,
        v: Option<f64>,
        what: &str,
        check: impl FnOnce(&mut Self, f64) -> f64,
    ) -> f64 {
        self.rule(path, Rule::Required);
        match v {
            Some(v) => check(self, v),
            None => {
                self.missing(path, what);
                f64::NAN
            }
        }
    }
}

/// Validate a raw scene. `file` anchors relative paths; `locate` turns a field path into
/// `file:line` for messages.
pub fn resolve(
    raw: RawScene,
    file: &Path,
    locate: &dyn Fn(&str) -> String,
) -> Result<Scene, Vec<FieldError>> {
    resolve_with_rules(raw, file, locate, false).0
}

/// The rules the validation applies to each field (the JSON Schema's source): the scene is
/// validated twice, once with every optional field and section given, once with none, so
/// that every branch is taken; a field's bounds are the loosest seen (a bound that follows
/// another field, such as `time.output_interval_s <= time.end_s`, is then unbounded).
pub fn field_rules() -> Vec<FieldRule> {
    let mut full = RawScene::default();
    full.propeller.generator = Some(Default::default());
    full.ice.cutting_depth_mm = Some(35.0);
    full.mesh.size = Some(yaml_serde::Value::String("S4".into()));
    full.materials.ice.crushed_layer_mm = Some(5.0);
    full.motion = raw::RawMotion {
        rotation_rps: Some(5.0),
        advance_mps: Some(0.5),
        initial_angle_deg: Some(0.0),
    };
    full.effects = Some(vec![]);
    full.time.end_s = Some(1.0);
    full.time.mass_scaling_dt_s = Some(1e-7);
    full.time.mass_scaling_ratio = Some(1.0);
    full.post.window_s = Some(vec![0.0, 1.0]);
    let none = |_: &str| String::new();
    let mut rules: Vec<FieldRule> = Vec::new();
    for raw in [full, RawScene::default()] {
        for r in resolve_with_rules(raw, Path::new("scene.yaml"), &none, true).1 {
            match rules.iter_mut().find(|s| {
                s.path == r.path
                    && std::mem::discriminant(&s.rule) == std::mem::discriminant(&r.rule)
            }) {
                None => rules.push(r),
                Some(seen) => seen.rule.widen(r.rule),
            }
        }
    }
    rules
}

/// Validate, and with `record` also return the rules applied (empty without). One
/// function per section of the scene, called in the file's order (the errors, and the
/// rules, come in that order); a section that another's checks depend on is passed to it.
fn resolve_with_rules(
    raw: RawScene,
    file: &Path,
    locate: &dyn Fn(&str) -> String,
    record: bool,
) -> (Result<Scene, Vec<FieldError>>, Vec<FieldRule>) {
    let mut c = Check {
        errors: Vec::new(),
        locate,
        rules: record.then(Vec::new),
    };
    let base = file.parent().unwrap_or(Path::new("."));
    let (diameter, hub_ratio, hand, source) = propeller_section(&mut c, &raw.propeller, base);
    let ice = ice_section(&mut c, &raw.ice, &raw.propeller, hub_ratio);
    let mesh = mesh_section(&mut c, &raw.mesh, diameter, &ice);
    let materials = materials_section(&mut c, &raw.materials, mesh.as_ref(), &ice);
    let contact = contact_section(&mut c, &raw.contact);
    let motion = motion_section(&mut c, &raw.motion);
    let effects = effects_section(&mut c, &raw.effects, &contact);
    hydrodynamic_check(
        &mut c,
        &effects,
        source.as_ref(),
        raw.propeller.blades,
        diameter,
        &motion,
    );
    let time = time_section(&mut c, &raw.time);
    let numerics = numerics_section(&mut c, &raw.numerics, &effects);
    let post = post_section(&mut c, &raw.post, time.end);
    name_check(&mut c, &raw.name);
    if !c.errors.is_empty() {
        return (Err(c.errors), c.rules.unwrap_or_default());
    }
    let name = raw.name.clone().unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    let scene = Ok(Scene {
        name,
        file: file.to_path_buf(),
        propeller: PropellerSpec {
            blades: raw.propeller.blades,
            diameter,
            hub_ratio,
            hand,
            source: source.expect("checked above"),
        },
        ice,
        mesh: mesh.expect("checked above"),
        materials,
        contact,
        motion,
        effects,
        time,
        numerics,
        post,
        raw,
    });
    (scene, c.rules.unwrap_or_default())
}

fn poisson(c: &mut Check, path: &str, v: f64) -> f64 {
    c.rule(
        path,
        Rule::Number {
            lo: 0.0,
            hi: 0.5,
            open_lo: false,
            open_hi: true,
        },
    );
    if !(v.is_finite() && (0.0..0.5).contains(&v)) {
        c.fail(path, v, "must be in [0, 0.5)");
    }
    v
}

fn show_value(v: &yaml_serde::Value) -> String {
    match v {
        yaml_serde::Value::String(s) => format!("\"{s}\""),
        other => yaml_serde::to_string(other)
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|_| "?".into()),
    }
}

/// `S1`..`S4`, `d/N` or a number in mm, against the propeller diameter (m).
fn parse_size(v: &yaml_serde::Value, diameter: f64) -> Result<MeshSpec, String> {
    const ALLOWED: &str = "must be `S1`..`S4` (d/120, d/100, d/80, d/70), `d/N` with N > 0, or an edge length in mm > 0";
    if let Some(mm) = v.as_f64() {
        if mm.is_finite() && mm > 0.0 {
            return Ok(MeshSpec {
                label: format!("{mm} mm"),
                size: mm * 1e-3,
            });
        }
        return Err(ALLOWED.into());
    }
    let s = v.as_str().ok_or_else(|| ALLOWED.to_string())?.trim();
    let divisor = match s {
        "S1" => 120.0,
        "S2" => 100.0,
        "S3" => 80.0,
        "S4" => 70.0,
        _ => match s.strip_prefix("d/").or_else(|| s.strip_prefix("D/")) {
            Some(n) => match n.trim().parse::<f64>() {
                Ok(n) if n.is_finite() && n > 0.0 => n,
                _ => return Err(ALLOWED.into()),
            },
            None => return Err(ALLOWED.into()),
        },
    };
    if !diameter.is_finite() {
        return Err("depends on propeller.diameter_mm, which is invalid".into());
    }
    Ok(MeshSpec {
        label: s.to_string(),
        size: diameter / divisor,
    })
}
