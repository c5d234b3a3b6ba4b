//! The scene file as written: serde structs that mirror the YAML one to one.
//!
//! Every field's doc gives its unit and default. Unknown keys are rejected. Fields that a
//! run cannot do without (`mesh.size`, `motion.*`, `ice.cutting_depth_mm`, `time.end_s`,
//! `effects`) have no default; everything else defaults to SPEC.md's values.
//! [`super::resolve`] turns this into the trusted [`super::Scene`].

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Free-text name of the scene (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Free-text description.
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub propeller: RawPropeller,
    #[serde(default)]
    pub ice: RawIce,
    #[serde(default)]
    pub mesh: RawMesh,
    #[serde(default)]
    pub materials: RawMaterials,
    #[serde(default)]
    pub contact: RawContact,
    #[serde(default)]
    pub motion: RawMotion,
    /// The physical effects this scene simulates (required). What is not named costs nothing.
    #[serde(default)]
    #[schemars(schema_with = "effects_schema")]
    pub effects: Option<Vec<String>>,
    #[serde(default)]
    pub time: RawTime,
    #[serde(default)]
    pub numerics: RawNumerics,
    #[serde(default)]
    pub post: RawPost,
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawPropeller {
    /// Number of blades Z. Default 4.
    pub blades: u32,
    /// Diameter D in mm. Default 300.
    pub diameter_mm: f64,
    /// Hub radius over tip radius r_h/R. Default 0.3.
    pub hub_ratio: f64,
    /// `right` (clockwise seen from behind) or `left`. Default `right`.
    #[schemars(with = "HandName")]
    pub hand: String,
    /// Parametric blade generator; the default when `stl` is not given.
    pub generator: Option<RawGenerator>,
    /// A user's own propeller surface instead of the generator.
    pub stl: Option<RawStl>,
}

impl Default for RawPropeller {
    fn default() -> Self {
        RawPropeller {
            blades: 4,
            diameter_mm: 300.0,
            hub_ratio: 0.3,
            hand: "right".into(),
            generator: None,
            stl: None,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawGenerator {
    /// Chord-weighted mean pitch ratio P/D. Default 0.76.
    pub pitch_ratio: f64,
    /// Expanded blade area ratio. Default 0.669.
    pub ear: f64,
    /// Factor on the table's maximum thickness (ice-class thickening). Default 1.5.
    pub thickness_scale: f64,
    /// Leading-edge thickness in mm. Default 1.0.
    pub leading_edge_thickness_mm: f64,
    /// Trailing-edge thickness in mm. Default 1.0.
    pub trailing_edge_thickness_mm: f64,
    /// Rake angle in degrees (positive aft). Default 0.
    pub rake_deg: f64,
    /// Extra skew at the tip in degrees, growing as ((r - r_h)/(R - r_h))^2. Default 0.
    pub skew_deg: f64,
    /// Radial tables in the format of `assets/reference/bseries_z4.yaml`; default: the
    /// built-in Wageningen B-series (Z >= 4).
    pub tables: Option<String>,
    /// Radial sections from hub to tip. Default 48.
    pub radial_sections: u32,
    /// Points along each side of a section. Default 36.
    pub chordwise_points: u32,
    /// Segments around the hub. Default 96.
    pub hub_segments: u32,
}

impl Default for RawGenerator {
    fn default() -> Self {
        RawGenerator {
            pitch_ratio: 0.76,
            ear: 0.669,
            thickness_scale: 1.5,
            leading_edge_thickness_mm: 1.0,
            trailing_edge_thickness_mm: 1.0,
            rake_deg: 0.0,
            skew_deg: 0.0,
            tables: None,
            radial_sections: 48,
            chordwise_points: 36,
            hub_segments: 96,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStl {
    /// Path to a closed STL surface in the propeller frame (axis along x, back facing -x),
    /// relative to the scene file.
    pub path: String,
    /// Length unit of the STL coordinates: `mm` or `m`. Default `mm`.
    #[serde(default = "default_stl_unit")]
    #[schemars(with = "StlUnit")]
    pub unit: String,
}

fn default_stl_unit() -> String {
    "mm".into()
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawIce {
    /// Block length along global Y, tangential to the blade path, in mm. Default 300.
    pub length_y_mm: f64,
    /// Block thickness along global X, the advance direction, in mm. Default 70.
    pub thickness_x_mm: f64,
    /// Block height along global Z, radial, in mm. Default 70.
    pub height_z_mm: f64,
    /// Radial overlap of the propeller disc with the block in mm (required).
    pub cutting_depth_mm: Option<f64>,
    /// Axial gap between the propeller's swept disc and the ice face at t = 0, in mm. Default 1.
    pub clearance_mm: f64,
}

impl Default for RawIce {
    fn default() -> Self {
        RawIce {
            length_y_mm: 300.0,
            thickness_x_mm: 70.0,
            height_z_mm: 70.0,
            cutting_depth_mm: None,
            clearance_mm: 1.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMesh {
    /// Hex edge length: `S1`..`S4` (d/120, d/100, d/80, d/70), `d/N`, or a number in mm (required).
    #[serde(default)]
    #[schemars(with = "Option<MeshSizeSchema>")]
    pub size: Option<yaml_serde::Value>,
}

// The words that string fields accept, for the JSON Schema only (the scene reads the
// strings and names what it accepts in its errors; `tests/inputs/schema.rs` checks both agree).
/// `effects`: a list of the names [`super::Effects::NAMES`] holds, the one list of them.
fn effects_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
    g.definitions_mut().insert(
        "EffectName".into(),
        serde_json::json!({"type": "string", "enum": super::Effects::NAMES}),
    );
    schemars::json_schema!({
        "type": ["array", "null"],
        "items": {"$ref": "#/$defs/EffectName"},
        "default": null
    })
}

#[derive(JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
enum HandName {
    Right,
    Left,
}

#[derive(JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
enum StlUnit {
    Mm,
    M,
}

#[derive(JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
enum HourglassName {
    Viscous,
    Stiffness,
}

#[derive(JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
enum ElementName {
    Reduced,
    Full,
}

#[derive(JsonSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
enum CohesiveName {
    Extrinsic,
    Intrinsic,
}

/// What `mesh.size` accepts, for the JSON Schema: a label (`S1`..`S4`, `d/N`, `3.0 mm`)
/// or a number in mm.
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
enum MeshSizeSchema {
    /// `S1`..`S4` (d/120, d/100, d/80, d/70), `d/N` (propeller diameter over N), or `N mm`.
    Label(String),
    /// Edge length in mm.
    Millimetres(f64),
}

#[derive(Debug, Clone, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawMaterials {
    pub ice: RawIceMaterial,
    pub cohesive: RawCohesive,
    pub propeller: RawSteel,
    /// The water, for the `hydrodynamic_load` effect.
    pub water: RawWater,
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawIceMaterial {
    /// Default 910 kg/m3.
    pub density_kgpm3: f64,
    /// Default 5 GPa.
    pub youngs_modulus_gpa: f64,
    /// Default 0.3.
    pub poisson_ratio: f64,
    /// Compressive strength sigma_Y, default 200 kPa.
    pub yield_stress_kpa: f64,
    /// Effective plastic strain at the end of softening, default 0.35.
    pub crushed_strain: f64,
    /// Effective plastic strain at erosion, default 0.5.
    pub failure_strain: f64,
    /// Residual yield stress of crushed ice over sigma_Y, default 0.05.
    pub residual_yield_ratio: f64,
    /// Off by default (SPEC's law, unregularised). A length L in mm: the thickness of the
    /// crushed layer that `crushed_strain` and `failure_strain` belong to. On hexes of
    /// characteristic length h both strains are scaled by L / h, so that the energy to
    /// crush through a unit area of ice is the same at every mesh size (a crush band, as
    /// the crack band of Bazant and Oh). Not for milling, where the blade removes a volume
    /// and the band makes the load go as 1/h (docs/validation.md, 2026-12-20).
    pub crushed_layer_mm: Option<f64>,
}

impl Default for RawIceMaterial {
    fn default() -> Self {
        RawIceMaterial {
            density_kgpm3: 910.0,
            youngs_modulus_gpa: 5.0,
            poisson_ratio: 0.3,
            yield_stress_kpa: 200.0,
            crushed_strain: 0.35,
            failure_strain: 0.5,
            residual_yield_ratio: 0.05,
            crushed_layer_mm: None,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawCohesive {
    /// Modulus the penalty stiffness is built from, default 5 GPa.
    pub youngs_modulus_gpa: f64,
    /// Poisson ratio for the shear penalty, default 0.3.
    pub poisson_ratio: f64,
    /// Mode I peak traction T0, default 500 kPa.
    pub tensile_strength_kpa: f64,
    /// Mode II peak traction S0, default 100 kPa.
    pub shear_strength_kpa: f64,
    /// G_IC, default 30 J/m2.
    pub mode1_energy_jpm2: f64,
    /// G_IIC, default 30 J/m2.
    pub mode2_energy_jpm2: f64,
    /// alpha in K_n = alpha E / s, K_t = alpha G / s. Default 20.
    pub stiffness_factor: f64,
    /// Exponent of the power-law mixed-mode criterion, default 1 (linear).
    pub mixed_mode_exponent: f64,
    /// How many of the element's four points (node pairs) must be fully damaged for it to
    /// be deleted (LS-DYNA's INTFAIL), 1 to 4; default 4 (see the cohesive module's notes).
    pub failed_points_to_delete: u32,
}

impl Default for RawCohesive {
    fn default() -> Self {
        RawCohesive {
            youngs_modulus_gpa: 5.0,
            poisson_ratio: 0.3,
            tensile_strength_kpa: 500.0,
            shear_strength_kpa: 100.0,
            mode1_energy_jpm2: 30.0,
            mode2_energy_jpm2: 30.0,
            stiffness_factor: 20.0,
            mixed_mode_exponent: 1.0,
            failed_points_to_delete: 4,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawSteel {
    /// Default 7850 kg/m3.
    pub density_kgpm3: f64,
    /// Default 200 GPa.
    pub youngs_modulus_gpa: f64,
    /// Default 0.3.
    pub poisson_ratio: f64,
}

impl Default for RawSteel {
    fn default() -> Self {
        RawSteel {
            density_kgpm3: 7850.0,
            youngs_modulus_gpa: 200.0,
            poisson_ratio: 0.3,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawWater {
    /// Default 1000 kg/m3 (an ice tank's fresh water).
    pub density_kgpm3: f64,
}

impl Default for RawWater {
    fn default() -> Self {
        RawWater {
            density_kgpm3: 1000.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawContact {
    /// Coulomb friction propeller-ice, default 0.2.
    pub propeller_ice_friction: f64,
    /// Coulomb friction ice-ice, default 0.1.
    pub ice_ice_friction: f64,
    /// Contact points per edge of each free ice face that meet the propeller besides the
    /// ice's nodes (n x n Gauss points, 1 to 4); 0 (the default): SPEC's eroding
    /// nodes-to-surface contact alone.
    pub ice_face_points: u32,
}

impl Default for RawContact {
    fn default() -> Self {
        RawContact {
            propeller_ice_friction: 0.2,
            ice_ice_friction: 0.1,
            ice_face_points: 0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMotion {
    /// Propeller rotation in revolutions per second (required).
    #[serde(default)]
    pub rotation_rps: Option<f64>,
    /// Advance speed along global -X in m/s (required).
    #[serde(default)]
    pub advance_mps: Option<f64>,
    /// Angle of blade 0 about the shaft at t = 0 in degrees, from +Z in the sense of
    /// rotation. Default (null): the foremost point of blade 0 in the cut radii stands 2
    /// degrees before the ice, so the first blade enters within the first milliseconds.
    #[serde(default)]
    pub initial_angle_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawTime {
    /// Simulated time from t = 0 in s (required).
    pub end_s: Option<f64>,
    /// Interval of load and energy rows in s. Default 1e-4.
    pub output_interval_s: f64,
    /// Interval of VTK field frames in s. Default 5e-3.
    pub field_interval_s: f64,
    /// Interval of checkpoints in s. Default 0.01.
    pub checkpoint_interval_s: f64,
    /// Safety factor on the stable time step. Default 0.9.
    pub dt_safety: f64,
    /// Selective, dynamic mass scaling (LS-DYNA's negative DT2MS): every step, a hex
    /// whose stable step falls below this target (s) takes the mass that brings it up to
    /// it. Off (null) by default; or give `mass_scaling_ratio`.
    pub mass_scaling_dt_s: Option<f64>,
    /// The mass-scaling target as a multiple of the intact ice's stable step at the start
    /// (`icemill mesh --sizes`' dt bulk), instead of `mass_scaling_dt_s`. 1.0 holds the
    /// step of intact ice while crushed hexes shorten (docs/validation.md: the loads it
    /// moves and the steps it saves). Off (null) by default.
    pub mass_scaling_ratio: Option<f64>,
    /// The most mass that mass scaling may add, as a share of the ice's: past it the run
    /// stops with an error. Default 0.05.
    pub mass_scaling_max_share: f64,
}

/// The stable step's safety factor unless the scene says otherwise (SPEC §7: 0.9 is
/// customary).
pub const DT_SAFETY_DEFAULT: f64 = 0.9;

impl Default for RawTime {
    fn default() -> Self {
        RawTime {
            end_s: None,
            output_interval_s: 1e-4,
            field_interval_s: 5e-3,
            checkpoint_interval_s: 0.01,
            dt_safety: DT_SAFETY_DEFAULT,
            mass_scaling_dt_s: None,
            mass_scaling_ratio: None,
            mass_scaling_max_share: 0.05,
        }
    }
}

/// Numerical controls, as LS-DYNA's *CONTROL_HOURGLASS and *CONTROL_BULK_VISCOSITY.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawNumerics {
    /// Hourglass control: "viscous" (Flanagan-Belytschko viscous form, LS-DYNA IHQ 3 in
    /// kind) or "stiffness" (the FB stiffness form, IHQ 5 in kind). Default "viscous".
    #[schemars(with = "HourglassName")]
    pub hourglass: String,
    /// Flanagan-Belytschko hourglass coefficient QH (either form). Default 0.1.
    pub hourglass_qh: f64,
    /// Bulk element: "reduced" (one-point hex with hourglass control, LS-DYNA ELFORM 1 in
    /// kind) or "full" (2x2x2 Gauss points, selectively reduced, ELFORM 2 in kind: no
    /// hourglass modes, several times the cost). Default "full".
    #[schemars(with = "ElementName")]
    pub element: String,
    /// Fracture: "extrinsic" (a face becomes a cohesive element when the stress on it
    /// reaches the strength; until then the ice is one continuum) or "intrinsic" (a
    /// penalty cohesive element in every internal face from the start, as the paper's
    /// LS-DYNA model). Default "extrinsic".
    #[schemars(with = "CohesiveName")]
    pub cohesive: String,
    /// Quadratic bulk-viscosity coefficient Q1. Default 1.5.
    pub bulk_viscosity_q1: f64,
    /// Linear bulk-viscosity coefficient Q2. Default 0.06.
    pub bulk_viscosity_q2: f64,
    /// The most hexes a mesh may have: a larger one is refused before it is built.
    /// Default 5,000,000 (a 600 mm sheet at S2 is about 450,000).
    pub max_elements: f64,
    /// Sleeping ice: ice farther than `look_ahead_mm` from where the propeller can reach
    /// before the next check is not stepped but held at rest, a fixed boundary to the
    /// live ice; it wakes before a blade can touch it. For long sheets. Default off.
    pub sleep: RawSleep,
}

/// `numerics.sleep`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawSleep {
    /// Let ice that the propeller cannot reach soon sleep. Needs `propeller_contact`.
    /// Default false.
    pub enabled: bool,
    /// How far from the propeller's reach (its blades' and hub's cylinders, swept by the
    /// advance until the next check) the ice stays awake, mm. Default 30.
    pub look_ahead_mm: f64,
}

/// The default of `numerics.sleep.look_ahead_mm`.
pub const LOOK_AHEAD_MM_DEFAULT: f64 = 30.0;

impl Default for RawSleep {
    fn default() -> Self {
        RawSleep {
            enabled: false,
            look_ahead_mm: LOOK_AHEAD_MM_DEFAULT,
        }
    }
}

/// The default of `numerics.max_elements`.
pub const MAX_ELEMENTS_DEFAULT: f64 = 5.0e6;

/// LS-DYNA's default bulk-viscosity coefficients (quadratic Q1, linear Q2), unless the
/// scene says otherwise.
pub const BV_Q1_DEFAULT: f64 = 1.5;
pub const BV_Q2_DEFAULT: f64 = 0.06;

impl Default for RawNumerics {
    fn default() -> Self {
        RawNumerics {
            hourglass: "viscous".to_string(),
            hourglass_qh: 0.1,
            element: "full".to_string(),
            cohesive: "extrinsic".to_string(),
            bulk_viscosity_q1: BV_Q1_DEFAULT,
            bulk_viscosity_q2: BV_Q2_DEFAULT,
            max_elements: MAX_ELEMENTS_DEFAULT,
            sleep: RawSleep::default(),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RawPost {
    /// Analysis window [start, end] in s. Default: the whole run.
    pub window_s: Option<Vec<f64>>,
}
