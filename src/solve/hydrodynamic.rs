//! The hydrodynamic load (the effect `hydrodynamic_load`): each blade's share of the
//! propeller's open-water thrust and torque, added to the blade's loads in `loads.csv`.
//!
//! A blade dynamometer in an ice tank measures the ice's load and the water's together;
//! between passes it reads the water's alone. Without this effect `loads.csv` holds the
//! ice's load only (SPEC sections 6 and 9). The water's load here is the open-water,
//! quasi-steady one of a Wageningen B-series propeller of the scene's pitch ratio, blade
//! area ratio and blade count at the scene's advance ratio J = V / (n D):
//!
//! - $K_T, K_Q = \sum_i C_i\, J^{s_i} (P/D)^{t_i} (A_E/A_0)^{u_i} Z^{v_i}$, the regression
//!   polynomials of Oosterveld and van Oossanen (1975, "Further computer-analyzed data of
//!   the Wageningen B-screw series", Int. Shipbuilding Progress 22, 251-262; their
//!   Table 1, as reprinted by Bernitsas, Ray and Kinley 1981), at the series' Reynolds
//!   number 2e6, valid for 0.5 <= P/D <= 1.4, 0.30 <= A_E/A_0 <= 1.05, 2 <= Z <= 7;
//! - thrust $T = K_T \rho n^2 D^4$ along the advance (-x), torque $Q = K_Q \rho n^2 D^5$
//!   against the rotation, a Z-th of each on every blade.
//!
//! Each blade's share acts at the point of its spindle axis at 0.7 R, the radius that
//! stands for a blade in propeller design: the thrust as an axial force, the torque as a
//! tangential force Q / (Z 0.7 R) there. So about the propeller's axis the blade's moment is
//! exactly Q / Z, its bending moments come from 0.7 R's lever, and its spindle torque is
//! zero (the point is on the spindle axis).
//!
//! What it leaves out, to say with every use: the ice's blockage of the flow (which raises
//! thrust and torque while a blade is in the ice), the wake of the ice, the flow's
//! unsteadiness over a pass, and the series' Reynolds number against a model propeller's
//! (about 4e5 at the model test's 0.75 R). The water's load does not act on the ice and
//! does not enter the energy ledger: the propeller is driven, so the load changes no
//! motion, only what its blades' load cells read.

use crate::math::{Real, Vec3, add, cross, scale, sub};
use crate::solve::contact::Propeller;

/// One term of a polynomial: C, then the exponents of J, P/D, A_E/A_0 and Z.
type Term = (Real, i32, i32, i32, i32);

/// K_T: Oosterveld and van Oossanen (1975), Table 1, 39 terms.
const KT: [Term; 39] = [
    (0.00880496, 0, 0, 0, 0),
    (-0.204554, 1, 0, 0, 0),
    (0.166351, 0, 1, 0, 0),
    (0.158114, 0, 2, 0, 0),
    (-0.147581, 2, 0, 1, 0),
    (-0.481497, 1, 1, 1, 0),
    (0.415437, 0, 2, 1, 0),
    (0.0144043, 0, 0, 0, 1),
    (-0.0530054, 2, 0, 0, 1),
    (0.0143481, 0, 1, 0, 1),
    (0.0606826, 1, 1, 0, 1),
    (-0.0125894, 0, 0, 1, 1),
    (0.0109689, 1, 0, 1, 1),
    (-0.133698, 0, 3, 0, 0),
    (0.00638407, 0, 6, 0, 0),
    (-0.00132718, 2, 6, 0, 0),
    (0.168496, 3, 0, 1, 0),
    (-0.0507214, 0, 0, 2, 0),
    (0.0854559, 2, 0, 2, 0),
    (-0.0504475, 3, 0, 2, 0),
    (0.010465, 1, 6, 2, 0),
    (-0.00648272, 2, 6, 2, 0),
    (-0.00841728, 0, 3, 0, 1),
    (0.0168424, 1, 3, 0, 1),
    (-0.00102296, 3, 3, 0, 1),
    (-0.0317791, 0, 3, 1, 1),
    (0.018604, 1, 0, 2, 1),
    (-0.00410798, 0, 2, 2, 1),
    (-0.000606848, 0, 0, 0, 2),
    (-0.0049819, 1, 0, 0, 2),
    (0.0025983, 2, 0, 0, 2),
    (-0.000560528, 3, 0, 0, 2),
    (-0.00163652, 1, 2, 0, 2),
    (-0.000328787, 1, 6, 0, 2),
    (0.000116502, 2, 6, 0, 2),
    (0.000690904, 0, 0, 1, 2),
    (0.00421749, 0, 3, 1, 2),
    (5.65229e-05, 3, 6, 1, 2),
    (-0.00146564, 0, 3, 2, 2),
];

/// K_Q: Oosterveld and van Oossanen (1975), Table 1, 47 terms.
const KQ: [Term; 47] = [
    (0.00379368, 0, 0, 0, 0),
    (0.00886523, 2, 0, 0, 0),
    (-0.032241, 1, 1, 0, 0),
    (0.00344778, 0, 2, 0, 0),
    (-0.0408811, 0, 1, 1, 0),
    (-0.108009, 1, 1, 1, 0),
    (-0.0885381, 2, 1, 1, 0),
    (0.188561, 0, 2, 1, 0),
    (-0.00370871, 1, 0, 0, 1),
    (0.00513696, 0, 1, 0, 1),
    (0.0209449, 1, 1, 0, 1),
    (0.00474319, 2, 1, 0, 1),
    (-0.00723408, 2, 0, 1, 1),
    (0.00438388, 1, 1, 1, 1),
    (-0.0269403, 0, 2, 1, 1),
    (0.0558082, 3, 0, 1, 0),
    (0.0161886, 0, 3, 1, 0),
    (0.00318086, 1, 3, 1, 0),
    (0.015896, 0, 0, 2, 0),
    (0.0471729, 1, 0, 2, 0),
    (0.0196283, 3, 0, 2, 0),
    (-0.0502782, 0, 1, 2, 0),
    (-0.030055, 3, 1, 2, 0),
    (0.0417122, 2, 2, 2, 0),
    (-0.0397722, 0, 3, 2, 0),
    (-0.00350024, 0, 6, 2, 0),
    (-0.0106854, 3, 0, 0, 1),
    (0.00110903, 3, 3, 0, 1),
    (-0.000313912, 0, 6, 0, 1),
    (0.0035985, 3, 0, 1, 1),
    (-0.00142121, 0, 6, 1, 1),
    (-0.00383637, 1, 0, 2, 1),
    (0.0126803, 0, 2, 2, 1),
    (-0.00318278, 2, 3, 2, 1),
    (0.00334268, 0, 6, 2, 1),
    (-0.00183491, 1, 1, 0, 2),
    (0.000112451, 3, 2, 0, 2),
    (-2.97228e-05, 3, 6, 0, 2),
    (0.000269551, 1, 0, 1, 2),
    (0.00083265, 2, 0, 1, 2),
    (0.00155334, 0, 2, 1, 2),
    (0.000302683, 0, 6, 1, 2),
    (-0.0001843, 0, 0, 2, 2),
    (-0.000425399, 0, 3, 2, 2),
    (8.69243e-05, 3, 3, 2, 2),
    (-0.0004659, 0, 6, 2, 2),
    (5.54194e-05, 1, 6, 2, 2),
];

/// The series' ranges, for the scene's checks: P/D, A_E/A_0, Z, and the advance ratios
/// the polynomials are used at here (the series' curves run from J = 0 to K_T = 0, below
/// 1.5 for every pitch ratio of the series).
pub const PITCH_RATIO: [Real; 2] = [0.5, 1.4];
pub const AREA_RATIO: [Real; 2] = [0.30, 1.05];
pub const BLADES: [u32; 2] = [2, 7];
pub const ADVANCE_RATIO: [Real; 2] = [0.0, 1.5];

/// The representative radius over R at which a blade's share acts.
pub const RADIUS_OVER_R: Real = 0.7;

fn polynomial(terms: &[Term], j: Real, pd: Real, ear: Real, z: Real) -> Real {
    terms
        .iter()
        .map(|&(c, s, t, u, v)| c * j.powi(s) * pd.powi(t) * ear.powi(u) * z.powi(v))
        .sum()
}

/// The B-series thrust coefficient K_T at advance ratio j.
pub fn kt(j: Real, pitch_ratio: Real, area_ratio: Real, blades: u32) -> Real {
    polynomial(&KT, j, pitch_ratio, area_ratio, blades as Real)
}

/// The B-series torque coefficient K_Q at advance ratio j.
pub fn kq(j: Real, pitch_ratio: Real, area_ratio: Real, blades: u32) -> Real {
    polynomial(&KQ, j, pitch_ratio, area_ratio, blades as Real)
}

/// The propeller's open-water operating point and each blade's share of it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OpenWater {
    pub advance_ratio: Real,
    pub kt: Real,
    pub kq: Real,
    pub water_density_kgpm3: Real,
    /// The whole propeller's thrust (N, along the advance) and torque (N m, against the
    /// rotation).
    pub thrust_n: Real,
    pub torque_nm: Real,
    /// Where each blade's share acts: the radius on its spindle axis (m).
    pub radius_m: Real,
    pub blades: u32,
}

impl OpenWater {
    /// The operating point of a propeller of `diameter` (m) and `blades`, turning at
    /// `rotation_rps` and advancing at `advance_mps` in water of `density` (kg/m3).
    pub fn new(
        pitch_ratio: Real,
        area_ratio: Real,
        blades: u32,
        diameter: Real,
        rotation_rps: Real,
        advance_mps: Real,
        density: Real,
    ) -> Self {
        let (n, d) = (rotation_rps, diameter);
        let j = advance_mps / (n * d);
        let (kt, kq) = (
            kt(j, pitch_ratio, area_ratio, blades),
            kq(j, pitch_ratio, area_ratio, blades),
        );
        OpenWater {
            advance_ratio: j,
            kt,
            kq,
            water_density_kgpm3: density,
            thrust_n: kt * density * n * n * d.powi(4),
            torque_nm: kq * density * n * n * d.powi(5),
            radius_m: RADIUS_OVER_R * 0.5 * d,
            blades,
        }
    }

    /// The scene's, where it names `hydrodynamic_load` (its checks have made sure the
    /// propeller is the generator's and inside the series' ranges).
    pub fn of_scene(scene: &crate::scene::Scene) -> Option<Self> {
        use crate::scene::PropellerSource;
        let p = &scene.propeller;
        match (&p.source, scene.effects.hydrodynamic_load) {
            (PropellerSource::Generator(g), true) => Some(Self::new(
                g.pitch_ratio,
                g.ear,
                p.blades,
                p.diameter,
                scene.motion.rotation_rps,
                scene.motion.advance_mps,
                scene.materials.water.density,
            )),
            _ => None,
        }
    }

    /// Blade k's share at time t in the global frame: its force (N), its moment about
    /// the propeller centre and about the blade's spindle point (N m). Zero for a
    /// propeller that names no spindle axes (the scene's checks refuse the effect there).
    pub fn blade_load(&self, prop: &Propeller, k: u32, t: Real) -> [Vec3; 3] {
        let Some(axis) = prop.spindle_axis(k, t) else {
            return [[0.0; 3]; 3];
        };
        let (_, centre) = prop.pose(t);
        let spindle = prop.moment_point(k, t);
        // The spindle point's axial place, then out along the axis to the radius.
        let p = [spindle[0], 0.0, 0.0];
        let at = add(
            add(p, scale(axis, self.radius_m)),
            [0.0, centre[1], centre[2]],
        );
        let z = self.blades as Real;
        // The blade's direction of travel about +x: omega e_x cross r, unit.
        let travel = scale(cross([1.0, 0.0, 0.0], axis), prop.omega.signum());
        let force = add(
            [-self.thrust_n / z, 0.0, 0.0],
            scale(travel, -self.torque_nm / (z * self.radius_m)),
        );
        [
            force,
            cross(sub(at, centre), force),
            cross(sub(at, spindle), force),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series' curves as a naval architect knows them: K_T and K_Q fall with J, the
    /// efficiency J K_T / (2 pi K_Q) lies in (0, 1) where K_T > 0 and peaks before K_T
    /// vanishes; a larger pitch ratio gives more thrust at the same J.
    #[test]
    fn the_b_series_curves_fall_with_j_and_their_efficiency_stays_below_one() {
        for &(pd, ear, z) in &[
            (0.76, 0.669, 4),
            (1.0, 0.7, 4),
            (0.6, 0.4, 3),
            (1.4, 1.0, 6),
        ] {
            let mut last = (Real::MAX, Real::MAX);
            let mut eta_max: Real = 0.0;
            for i in 0..=100 {
                let j = 1.5 * i as Real / 100.0;
                let (t, q) = (kt(j, pd, ear, z), kq(j, pd, ear, z));
                if t <= 0.0 {
                    break;
                }
                assert!(
                    t < last.0 && q < last.1,
                    "P/D {pd} at J {j}: {t} {q} after {last:?}"
                );
                let eta = j * t / (2.0 * std::f64::consts::PI * q);
                assert!((0.0..1.0).contains(&eta), "P/D {pd} at J {j}: eta {eta}");
                eta_max = eta_max.max(eta);
                last = (t, q);
                assert!(
                    kt(j, pd + 0.1, ear, z) > t,
                    "more pitch, more thrust at J {j}"
                );
            }
            assert!(eta_max > 0.4, "P/D {pd}: the best efficiency {eta_max}");
        }
    }
}
