//! The sections of a scene that say what it is: the propeller, the ice block, the mesh
//! size, the materials and the contact (how it runs is `controls.rs`).

use super::*;

/// `propeller`: its size and hand, and its source, generated or a user's STL (the paths
/// relative to the scene's folder, `base`).
pub(super) fn propeller_section(
    c: &mut Check,
    p: &raw::RawPropeller,
    base: &Path,
) -> (f64, f64, Hand, Option<PropellerSource>) {
    c.whole(
        "propeller.blades",
        p.blades,
        2,
        12,
        "must be a whole number from 2 to 12",
    );
    let diameter = c.range(
        "propeller.diameter_mm",
        p.diameter_mm,
        10.0,
        20_000.0,
        false,
        "mm",
    ) * 1e-3;
    let hub_ratio = c.range("propeller.hub_ratio", p.hub_ratio, 0.15, 0.5, false, "");
    let hand = match p.hand.as_str() {
        "right" => Hand::Right,
        "left" => Hand::Left,
        other => {
            c.fail(
                "propeller.hand",
                format!("\"{other}\""),
                "must be `right` (clockwise seen from behind) or `left`",
            );
            Hand::Right
        }
    };
    let source = match (&p.generator, &p.stl) {
        (Some(_), Some(_)) => {
            c.fail(
                "propeller.stl",
                "(given)",
                "give either `propeller.generator` or `propeller.stl`, not both",
            );
            None
        }
        (_, Some(stl)) => {
            let unit_m = match stl.unit.as_str() {
                "mm" => 1e-3,
                "m" => 1.0,
                other => {
                    c.fail(
                        "propeller.stl.unit",
                        format!("\"{other}\""),
                        "must be `mm` or `m`",
                    );
                    1.0
                }
            };
            let path = base.join(&stl.path);
            if !path.is_file() {
                c.fail(
                    "propeller.stl.path",
                    format!("\"{}\"", stl.path),
                    format!("no such file ({} relative to the scene)", path.display()),
                );
            }
            Some(PropellerSource::Stl { path, unit_m })
        }
        (g, None) => {
            let g = g.clone().unwrap_or_default();
            let pre = "propeller.generator";
            let pitch_ratio = c.range(
                &format!("{pre}.pitch_ratio"),
                g.pitch_ratio,
                0.3,
                2.0,
                false,
                "",
            );
            let ear = c.range(&format!("{pre}.ear"), g.ear, 0.2, 1.5, false, "");
            let thickness_scale = c.range(
                &format!("{pre}.thickness_scale"),
                g.thickness_scale,
                0.0,
                5.0,
                true,
                "",
            );
            let le = c.range(
                &format!("{pre}.leading_edge_thickness_mm"),
                g.leading_edge_thickness_mm,
                0.0,
                0.05 * p.diameter_mm,
                true,
                "mm (0.05 D)",
            );
            let te = c.range(
                &format!("{pre}.trailing_edge_thickness_mm"),
                g.trailing_edge_thickness_mm,
                0.0,
                0.05 * p.diameter_mm,
                true,
                "mm (0.05 D)",
            );
            let rake = c.range(
                &format!("{pre}.rake_deg"),
                g.rake_deg,
                -30.0,
                30.0,
                false,
                "deg",
            );
            let skew = c.range(
                &format!("{pre}.skew_deg"),
                g.skew_deg,
                -60.0,
                60.0,
                false,
                "deg",
            );
            for (name, v, lo, hi) in [
                ("radial_sections", g.radial_sections, 8, 400),
                ("chordwise_points", g.chordwise_points, 8, 400),
                ("hub_segments", g.hub_segments, 16, 2000),
            ] {
                c.whole(
                    &format!("{pre}.{name}"),
                    v,
                    lo,
                    hi,
                    format!("must be a whole number from {lo} to {hi}"),
                );
            }
            let tables = g.tables.as_ref().map(|t| {
                let path = base.join(t);
                if !path.is_file() {
                    c.fail(
                        &format!("{pre}.tables"),
                        format!("\"{t}\""),
                        format!("no such file ({} relative to the scene)", path.display()),
                    );
                }
                path
            });
            Some(PropellerSource::Generator(GeneratorParams {
                pitch_ratio,
                ear,
                thickness_scale,
                leading_edge_thickness: le * 1e-3,
                trailing_edge_thickness: te * 1e-3,
                rake: rake.to_radians(),
                skew: skew.to_radians(),
                tables,
                radial_sections: g.radial_sections as usize,
                chordwise_points: g.chordwise_points as usize,
                hub_segments: g.hub_segments as usize,
            }))
        }
    };

    (diameter, hub_ratio, hand, source)
}

/// `ice`: the block's size, the cutting depth (at most the block's height and the blade's
/// span) and the clearance ahead of the disc.
pub(super) fn ice_section(
    c: &mut Check,
    i: &raw::RawIce,
    p: &raw::RawPropeller,
    hub_ratio: f64,
) -> IceSpec {
    let length_y = c.range("ice.length_y_mm", i.length_y_mm, 0.0, 1e5, true, "mm") * 1e-3;
    let thickness_x = c.range("ice.thickness_x_mm", i.thickness_x_mm, 0.0, 1e5, true, "mm") * 1e-3;
    let height_z = c.range("ice.height_z_mm", i.height_z_mm, 0.0, 1e5, true, "mm") * 1e-3;
    let tip_to_hub_mm = 0.5 * p.diameter_mm * (1.0 - hub_ratio);
    let cutting_depth = c.required(
        "ice.cutting_depth_mm",
        i.cutting_depth_mm,
        "radial overlap of the propeller disc with the block, in mm",
        |c, depth_mm| {
            let limit = i.height_z_mm.min(tip_to_hub_mm);
            c.range(
                "ice.cutting_depth_mm",
                depth_mm,
                0.0,
                limit,
                true,
                &format!(
                    "mm (at most the block height ice.height_z_mm = {} and the blade span R - r_h = {:.1})",
                    i.height_z_mm, tip_to_hub_mm
                ),
            )
        },
    ) * 1e-3;
    if !(i.clearance_mm.is_finite() && i.clearance_mm >= 0.0 && i.clearance_mm <= 1000.0) {
        c.fail(
            "ice.clearance_mm",
            i.clearance_mm,
            "must be in [0, 1000] mm: a negative clearance starts the propeller inside the ice",
        );
    }
    let clearance = i.clearance_mm * 1e-3;

    IceSpec {
        length_y,
        thickness_x,
        height_z,
        cutting_depth,
        clearance,
    }
}

/// `mesh.size`: required, and at least 2 hexes through each of the block's sides.
pub(super) fn mesh_section(
    c: &mut Check,
    raw: &raw::RawMesh,
    diameter: f64,
    ice: &IceSpec,
) -> Option<MeshSpec> {
    let (length_y, thickness_x, height_z) = (ice.length_y, ice.thickness_x, ice.height_z);
    c.rule("mesh.size", Rule::Required);
    let mesh = match &raw.size {
        None => {
            c.missing("mesh.size", "`S1`..`S4`, `d/N` or an edge length in mm");
            None
        }
        Some(v) => match parse_size(v, diameter) {
            Ok(m) => Some(m),
            Err(msg) => {
                c.fail("mesh.size", show_value(v), msg);
                None
            }
        },
    };
    if let Some(m) = &mesh {
        for (name, dim) in [
            ("ice.length_y_mm", length_y),
            ("ice.thickness_x_mm", thickness_x),
            ("ice.height_z_mm", height_z),
        ] {
            if dim.is_finite() && (dim / m.size).round() < 2.0 {
                c.fail(
                    "mesh.size",
                    format!("{} ({:.3} mm)", m.label, m.size * 1e3),
                    format!(
                        "leaves fewer than 2 elements through {name} = {:.3} mm: use at most {:.3} mm",
                        dim * 1e3,
                        dim * 1e3 / 1.5
                    ),
                );
                break;
            }
        }
    }

    mesh
}

/// `materials`: the ice (with its crushed layer scaled to the hex's length), the cohesive
/// law and the propeller's steel.
pub(super) fn materials_section(
    c: &mut Check,
    m: &raw::RawMaterials,
    mesh: Option<&MeshSpec>,
    block: &IceSpec,
) -> Materials {
    let (length_y, thickness_x, height_z) = (block.length_y, block.thickness_x, block.height_z);
    let mut ice = IceMaterial {
        density: c.range(
            "materials.ice.density_kgpm3",
            m.ice.density_kgpm3,
            0.0,
            1e5,
            true,
            "kg/m3",
        ),
        youngs_modulus: c.range(
            "materials.ice.youngs_modulus_gpa",
            m.ice.youngs_modulus_gpa,
            0.0,
            1e4,
            true,
            "GPa",
        ) * 1e9,
        poisson_ratio: poisson(c, "materials.ice.poisson_ratio", m.ice.poisson_ratio),
        yield_stress: c.range(
            "materials.ice.yield_stress_kpa",
            m.ice.yield_stress_kpa,
            0.0,
            1e7,
            true,
            "kPa",
        ) * 1e3,
        crushed_strain: c.range(
            "materials.ice.crushed_strain",
            m.ice.crushed_strain,
            0.0,
            10.0,
            true,
            "",
        ),
        failure_strain: m.ice.failure_strain,
        residual_yield_ratio: c.range(
            "materials.ice.residual_yield_ratio",
            m.ice.residual_yield_ratio,
            0.0,
            1.0,
            false,
            "",
        ),
        crushed_layer: None,
    };
    if !(m.ice.failure_strain.is_finite() && m.ice.failure_strain > m.ice.crushed_strain) {
        c.fail(
            "materials.ice.failure_strain",
            m.ice.failure_strain,
            format!(
                "must be larger than materials.ice.crushed_strain = {}",
                m.ice.crushed_strain
            ),
        );
    }
    if let Some(mm) = m.ice.crushed_layer_mm {
        let length = c.range(
            "materials.ice.crushed_layer_mm",
            mm,
            0.0,
            1000.0,
            true,
            "mm",
        ) * 1e-3;
        let dims = [thickness_x, length_y, height_z];
        if let Some(ms) = mesh
            && length.is_finite()
            && length > 0.0
            && dims.iter().all(|d| d.is_finite() && *d > 0.0)
        {
            let layer = CrushedLayer {
                length,
                element: hex_length(dims, ms.size),
                crushed_strain: ice.crushed_strain,
                failure_strain: ice.failure_strain,
            };
            ice.crushed_strain *= layer.scale();
            ice.failure_strain *= layer.scale();
            ice.crushed_layer = Some(layer);
        }
    }
    let k = &m.cohesive;
    let pre = "materials.cohesive";
    let cohesive = CohesiveMaterial {
        youngs_modulus: c.range(
            &format!("{pre}.youngs_modulus_gpa"),
            k.youngs_modulus_gpa,
            0.0,
            1e4,
            true,
            "GPa",
        ) * 1e9,
        poisson_ratio: poisson(c, &format!("{pre}.poisson_ratio"), k.poisson_ratio),
        tensile_strength: c.range(
            &format!("{pre}.tensile_strength_kpa"),
            k.tensile_strength_kpa,
            0.0,
            1e7,
            true,
            "kPa",
        ) * 1e3,
        shear_strength: c.range(
            &format!("{pre}.shear_strength_kpa"),
            k.shear_strength_kpa,
            0.0,
            1e7,
            true,
            "kPa",
        ) * 1e3,
        mode1_energy: c.range(
            &format!("{pre}.mode1_energy_jpm2"),
            k.mode1_energy_jpm2,
            0.0,
            1e7,
            true,
            "J/m2",
        ),
        mode2_energy: c.range(
            &format!("{pre}.mode2_energy_jpm2"),
            k.mode2_energy_jpm2,
            0.0,
            1e7,
            true,
            "J/m2",
        ),
        stiffness_factor: c.range(
            &format!("{pre}.stiffness_factor"),
            k.stiffness_factor,
            0.0,
            1e4,
            true,
            "",
        ),
        mixed_mode_exponent: c.range(
            &format!("{pre}.mixed_mode_exponent"),
            k.mixed_mode_exponent,
            0.5,
            4.0,
            false,
            "",
        ),
        failed_points_to_delete: c.whole(
            &format!("{pre}.failed_points_to_delete"),
            k.failed_points_to_delete,
            1,
            4,
            "must be 1, 2, 3 or 4 (of the element's four points)",
        ),
    };
    let s = &m.propeller;
    let steel = SteelMaterial {
        density: c.range(
            "materials.propeller.density_kgpm3",
            s.density_kgpm3,
            0.0,
            1e5,
            true,
            "kg/m3",
        ),
        youngs_modulus: c.range(
            "materials.propeller.youngs_modulus_gpa",
            s.youngs_modulus_gpa,
            0.0,
            1e4,
            true,
            "GPa",
        ) * 1e9,
        poisson_ratio: poisson(c, "materials.propeller.poisson_ratio", s.poisson_ratio),
    };
    let water = WaterMaterial {
        density: c.range(
            "materials.water.density_kgpm3",
            m.water.density_kgpm3,
            0.0,
            1e4,
            true,
            "kg/m3",
        ),
    };
    Materials {
        ice,
        cohesive,
        propeller: steel,
        water,
    }
}

/// `contact`: the friction coefficients and the points on the ice's faces.
pub(super) fn contact_section(c: &mut Check, raw: &raw::RawContact) -> ContactSpec {
    ContactSpec {
        propeller_ice_friction: c.range(
            "contact.propeller_ice_friction",
            raw.propeller_ice_friction,
            0.0,
            2.0,
            false,
            "",
        ),
        ice_ice_friction: c.range(
            "contact.ice_ice_friction",
            raw.ice_ice_friction,
            0.0,
            2.0,
            false,
            "",
        ),
        ice_face_points: c.whole(
            "contact.ice_face_points",
            raw.ice_face_points,
            0,
            4,
            "must be 0 (the ice's nodes alone) or 1 to 4 points per face edge",
        ),
    }
}
