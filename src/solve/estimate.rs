//! What a mesh will cost to solve, before solving: stable time step (bulk and cohesive),
//! steps, element updates and memory.
//!
//! # Stable time step
//! Bulk hexahedron (one-point, lumped mass): $\Delta t_b = L_c / c_d$ with the
//! characteristic length $L_c = V / A_{max}$ (LS-DYNA's choice; the smallest edge for a
//! box) and $c_d = \sqrt{E(1-\nu)/(\rho(1+\nu)(1-2\nu))}$, with LS-DYNA's linear bulk
//! viscosity $Q_2 = 0.06$: $\omega_b = 2 (Q_2 c_d + \sqrt{Q_2^2 c_d^2 + c_d^2}) / L_c$.
//!
//! Cohesive layer: a node of mass $m = \rho V / 8$ is tied to its partner across each
//! face by a normal spring $k_n = K_n A/4$ and to the partners on the other two faces by
//! tangential springs $k_t = K_t A'/4$, with $K_n = \alpha E / h$, $K_t = \alpha G / h$ and
//! $h$ the edge across the face. For a pair moving against each other
//! $\omega_c^2 = 2 \sum k / m$, taken in the stiffest direction.
//! The node sees both, so $\omega^2 \le \omega_b^2 + \omega_c^2$ and
//! $\Delta t = f\, 2 / \sqrt{\omega_b^2 + \omega_c^2}$ with the safety factor $f$.
//!
//! Extrinsic fracture (`numerics.cohesive: extrinsic`, `solve::model::extrinsic`): an
//! intact face is no spring, so the run's step is the bulk one until faces activate;
//! an activated face has $\alpha = \beta$ ([`EXTRINSIC_STIFFNESS`]), and the cohesive
//! step reported is the one of a hex with every face active, which bounds the step of a
//! cracked region from below.
//!
//! Milling: a hex that the blade crushes shortens along the blade's path at constant
//! volume (plastic flow), so after a uniaxial log strain $\varepsilon$ its length
//! $L_c = V / A_{max}$ is $h e^{-\varepsilon}$: the bulk $\omega_b$ grows by
//! $e^{\varepsilon}$, up to the failure strain at which the hex erodes. The milling step
//! takes the bulk term at $\varepsilon_f$: $\Delta t_m = f\, 2 / \sqrt{\omega_b^2
//! e^{2\varepsilon_f} + \omega_c^2}$ (SPEC's $\varepsilon_f = 0.5$: 0.61 of the bulk step
//! with extrinsic fracture; the runs' sawtooth between erosions averages about that,
//! docs/performance.md). A scene with crushing and propeller contact is costed at the
//! milling step throughout, which a blade's entry in the first few ms hardly changes.

use serde::Serialize;

use crate::math::{Real, Vec3};
use crate::mesh::ice::IceMesh;
use crate::scene::{CohesiveForm, CohesiveMaterial, IceMaterial, Scene};
use crate::solve::cohesive::EXTRINSIC_STIFFNESS;
use crate::solve::timestep;

#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    /// Stable step of the bulk hexes alone (with the safety factor), s.
    pub dt_bulk_s: Real,
    /// Stable step of the cohesive springs alone (with the safety factor), s; null without
    /// fracture. Extrinsic: of a hex with every face activated.
    pub dt_cohesive_s: Option<Real>,
    /// The step the run starts with (both; extrinsic: the bulk one, until faces
    /// activate), s.
    pub dt_s: Real,
    /// The step once the blade crushes hexes up to the failure strain, s; null without
    /// crushing and propeller contact.
    pub dt_milling_s: Option<Real>,
    /// Steps to the end, at the milling step when there is one.
    pub steps: u64,
    /// steps x (hexes + cohesive elements); extrinsic: steps x hexes (an intact face costs
    /// no update).
    pub element_updates: f64,
    /// Estimated peak memory of the run, MB ([`memory_mb`]).
    pub memory_mb: Real,
}

/// The memory model of [`memory_mb`], fitted to the peak resident memory of short baseline
/// runs (mesh, model, contact, the first frame written) from d/25 to S2, with and without
/// fracture, within 6% of each; a milling run grows by [`MEMORY_MILLING_PER_HEX_KB`] more
/// to its end (the baseline's whole 0.2 s: 1.8x at S4, 1.2x at d/40). AMD EPYC,
/// 2026-12-17, docs/performance.md. The executable, the propeller and the thread pools:
/// the base.
pub const MEMORY_BASE_MB: Real = 25.0;
pub const MEMORY_PER_NODE_KB: Real = 0.15;
pub const MEMORY_PER_HEX_KB: Real = 1.2;
pub const MEMORY_PER_COHESIVE_KB: Real = 0.66;
pub const MEMORY_MILLING_PER_HEX_KB: Real = 4.6;

/// The estimated peak memory (MB) of a run over `nodes`, `hexes` and `cohesive` elements,
/// the growth of milling included when the propeller crushes the ice (`milling`).
pub fn memory_mb(nodes: Real, hexes: Real, cohesive: Real, milling: bool) -> Real {
    let growth = if milling {
        MEMORY_MILLING_PER_HEX_KB
    } else {
        0.0
    };
    MEMORY_BASE_MB
        + (nodes * MEMORY_PER_NODE_KB
            + hexes * (MEMORY_PER_HEX_KB + growth)
            + cohesive * MEMORY_PER_COHESIVE_KB)
            * 1.024e-3
}

/// Stable-step estimate for hexes of edges `h` with or without cohesive layers, and in
/// which form; `milling_strain`, the strain a crushed hex reaches before it erodes, when
/// the blade crushes.
#[allow(clippy::too_many_arguments)]
pub fn estimate(
    h: Vec3,
    ice: &IceMaterial,
    cohesive: Option<(&CohesiveMaterial, CohesiveForm)>,
    q2: Real,
    safety: Real,
    end_time: Real,
    counts: (usize, usize, usize),
    milling_strain: Option<Real>,
) -> Estimate {
    let lc = h[0].min(h[1]).min(h[2]);
    let c = ice.dilatational_wave_speed();
    // The solver's step always allows for the linear bulk-viscosity term Q2 c.
    let w_b = timestep::hex_omega_at_rest(c, lc, q2);
    let mass = ice.density * h[0] * h[1] * h[2] / 8.0;
    let w_c = cohesive.map(|(k, form)| {
        let k = &match form {
            CohesiveForm::Intrinsic => k.clone(),
            CohesiveForm::Extrinsic => CohesiveMaterial {
                stiffness_factor: EXTRINSIC_STIFFNESS,
                ..k.clone()
            },
        };
        // The penalty of a face normal to axis a is built on the edge h[a] across it.
        let area = |a: usize| h[(a + 1) % 3] * h[(a + 2) % 3];
        let worst = (0..3)
            .map(|d| {
                let mut sum = k.normal_stiffness(h[d]) * area(d) / 4.0;
                for o in 0..3 {
                    if o != d {
                        sum += k.shear_stiffness(h[o]) * area(o) / 4.0;
                    }
                }
                sum
            })
            .fold(0.0, Real::max);
        timestep::cohesive_omega2(worst, mass).sqrt()
    });
    // An intact extrinsic face is no spring: the step is the bulk one.
    let w_run = match cohesive {
        Some((_, CohesiveForm::Intrinsic)) => w_c.unwrap_or(0.0),
        _ => 0.0,
    };
    let dt = timestep::stable_dt(w_b * w_b + w_run * w_run, safety);
    let dt_milling = milling_strain
        .map(|e| timestep::stable_dt(w_b * w_b * (2.0 * e).exp() + w_run * w_run, safety));
    let steps = (end_time / dt_milling.unwrap_or(dt)).ceil() as u64;
    let (nodes, hexes, coh) = counts;
    Estimate {
        dt_bulk_s: timestep::stable_dt(w_b * w_b, safety),
        dt_cohesive_s: w_c.map(|w| timestep::stable_dt(w * w, safety)),
        dt_s: dt,
        dt_milling_s: dt_milling,
        steps,
        element_updates: steps as f64
            * (hexes
                + match cohesive {
                    Some((_, CohesiveForm::Intrinsic)) => coh,
                    _ => 0,
                }) as f64,
        memory_mb: memory_mb(
            nodes as Real,
            hexes as Real,
            coh as Real,
            milling_strain.is_some(),
        ),
    }
}

/// The estimate of a scene's ice mesh: its materials, effects, bulk viscosity, safety
/// factor and end time; with mass scaling, no step below its target (the model's: the
/// target given, or its ratio times the intact step `dt_bulk_s`).
pub fn for_scene(scene: &Scene, ice: &IceMesh) -> Estimate {
    let mut e = estimate(
        ice.h,
        &scene.materials.ice,
        scene
            .effects
            .fracture
            .then_some((&scene.materials.cohesive, scene.numerics.cohesive)),
        scene.numerics.bulk_viscosity_q2,
        scene.time.dt_safety,
        scene.time.end,
        (ice.node_count(), ice.hex_count(), ice.cohesive_count()),
        (scene.effects.crushing && scene.effects.propeller_contact)
            .then_some(scene.materials.ice.failure_strain),
    );
    let t = &scene.time;
    let target = t
        .mass_scaling_dt
        .or(t.mass_scaling_ratio.map(|r| r * e.dt_bulk_s));
    if let Some(target) = target {
        let per_step = e.element_updates / e.steps.max(1) as f64;
        e.dt_s = e.dt_s.max(target);
        e.dt_milling_s = e.dt_milling_s.map(|d| d.max(target));
        e.steps = (t.end / e.dt_milling_s.unwrap_or(e.dt_s)).ceil() as u64;
        e.element_updates = per_step * e.steps as f64;
    }
    e
}
