//! Zero-thickness cohesive elements: bilinear traction–separation in mode I and II with
//! power-law mixed-mode damage (SPEC §5), integrated at the four node pairs.
//!
//! # Kinematics
//! The mid-plane of the element is the quad through the midpoints of its node pairs; its
//! unit normal $\mathbf n$ is the normalised cross product of the mid-plane diagonals
//! (pointing from side a to side b). At node pair $p$ the gap is
//! $\boldsymbol\Delta_p = \mathbf x_{b,p} - \mathbf x_{a,p}$, split into the normal opening
//! $\delta_n = \boldsymbol\Delta\cdot\mathbf n$ and the tangential slip
//! $\boldsymbol\delta_t = \boldsymbol\Delta - \delta_n\mathbf n$: the current mid-plane frame.
//!
//! # Forces: the gradient of the stored energy
//! With $K_t|\boldsymbol\delta_t|^2 = K_t(|\boldsymbol\Delta|^2 - \delta_n^2)$ the energy of a pair
//! is $\Psi_p = \tfrac12 A_p[(1-d)K_t|\boldsymbol\Delta_p|^2 + c\,\delta_{n,p}^2]$ ($c = (1-d)(K_n-K_t)$
//! in opening, $K_c(d) - (1-d)K_t$ in compression), and the nodal forces are minus its whole
//! gradient: the tractions $\partial\Psi/\partial\boldsymbol\Delta_p$ (equal and opposite on the two
//! nodes of a pair) and the force of the normal's turn, $\mathbf m = \sum_p
//! \partial\Psi_p/\partial\delta_{n,p}\,\boldsymbol\Delta_p$ taken through $\mathbf n = \mathbf c/|\mathbf c|$,
//! $\mathbf c = \mathbf d_1\times\mathbf d_2$ to the nodes (the same on both sides). Without that
//! second part the element is not conservative: harmless while the gaps are small against
//! the element, but a heavily damaged element whose pairs have slid a millimetre apart
//! under the blade, pressed by its compression penalty, pumped energy into the baseline
//! at d/70 (44% of the ledger by 21 ms, docs/validation.md).
//!
//! # Law
//! Penalty stiffnesses $K_n = \alpha E/h$, $K_t = \alpha G/h$ ($h$ the edge across the face,
//! $\alpha$ = `stiffness_factor`, default 20: the layers add $\approx 1/\alpha$ compliance).
//! Onset and full-separation openings per mode: $\delta_{n1} = T_0/K_n$,
//! $\delta_{nf} = 2G_{IC}/T_0$, $\delta_{t1} = S_0/K_t$, $\delta_{tf} = 2G_{IIC}/S_0$ (so the
//! area under each curve is its $G_c$). Mixed mode with $\delta_I = \langle\delta_n\rangle$,
//! $\delta_{II} = |\boldsymbol\delta_t|$, $\delta_m = \sqrt{\delta_I^2+\delta_{II}^2}$,
//! $\beta = \delta_{II}/\delta_I$ (LS-DYNA `*MAT_COHESIVE_MIXED_MODE`, Camanho & Dávila):
//! quadratic-traction onset
//! $$\delta_0 = \delta_{n1}\delta_{t1}\sqrt{\frac{1+\beta^2}{\delta_{t1}^2 + \beta^2\delta_{n1}^2}},$$
//! and the **power-law** propagation criterion $(G_I/G_{IC})^a + (G_{II}/G_{IIC})^a = 1$
//! (`mixed_mode_exponent` a = 1), which gives the full-separation opening
//! $$\delta_F = \frac{2(1+\beta^2)}{\delta_0}\Big[\Big(\frac{K_n}{G_{IC}}\Big)^a + \Big(\frac{K_t\beta^2}{G_{IIC}}\Big)^a\Big]^{-1/a}.$$
//! Damage $d = \frac{\delta_F(\delta_m - \delta_0)}{\delta_m(\delta_F - \delta_0)}$ clipped to
//! [0, 1] and never decreasing (irreversible: unloading returns to the origin on the damaged
//! secant). Tractions $T_n = (1-d)K_n\delta_n$ in opening, $T_n = K_c(d)\,\delta_n$ in
//! compression (compression does not damage: a contact penalty, see "Closing"),
//! $\mathbf T_t = (1-d)K_t\boldsymbol\delta_t$.
//!
//! # Closing: the compression penalty falls to a contact's as the pair is damaged
//! $K_c(d) = (1-d)K_n + d\,E/h$: the intact pair's stiffness at d = 0, and at d = 1 the
//! penalty of crack faces in contact, as stiff as the hexes beside them (the usual
//! contact stiffness, a representative element stiffness $E/h$). Holding the penalty at
//! the undamaged $K_n$, as LS-DYNA's `*MAT_COHESIVE_MIXED_MODE` does, makes a damaged pair
//! switch between $K_n$ and $(1-d)K_n$ at every crossing of closure. $K_n$ sets the stable
//! step, so the stiffer branch sits at $\omega\Delta t$ near 2, and central differences
//! do not conserve the energy of such a switch: the leapfrog energy jumps by
//! $\tfrac12(k_{n+1}-k_n)\,\delta_n\delta_{n+1}$ at each crossing, and a pair rattling across
//! closure pumps energy into the ice (Ghesquière-Diérickx, Molinari & Anciaux,
//! arXiv:2511.14323, find the same for cohesive-to-contact switching). That was the
//! baseline's ledger drift once the blade mills (docs/validation.md). With $K_c(d)$ the
//! switch is $d\,E/h$, a $1/\alpha$ part of $K_n$, at $\omega\Delta t \le 2/\sqrt\alpha$:
//! the switches of a penalty contact. The price is the crack faces' closure under a
//! pressure p, at most $p h/E$ (0.9 µm at 1 MPa on a 4.28 mm hex). The energy that the
//! penalty gives up as the damage grows under compression (a pair sheared while closed),
//! $\tfrac12 A(K_n - E/h)\delta_c^2\,\Delta d$, is dissipated with the opening's.
//!
//! # The dissipation: the work the forces do as the damage grows
//! Central differences move a pair from its gap $\mathbf g_0$ to $\mathbf g_1$ under the
//! forces of the two ends of the step, at the damage of each: the work the kinetic energy
//! takes is the trapezoid's, $\tfrac12(\mathbf f_0 + \mathbf f_1)\cdot(\mathbf g_1 - \mathbf g_0)$.
//! With $\Psi_p = \tfrac12 A_p\,a(d)\,\mathbf g^T\mathbf M\mathbf g$ linear in $d$, that
//! work less the change of $\Psi_p$ is $\tfrac12 A_p\,\Delta d\,\mathbf g_0^T\mathbf M\mathbf g_1$:
//! the bilinear form of the release $R(\mathbf g) = \mathbf g^T\mathbf M\mathbf g$
//! ($= -2\,\partial\Psi_p/\partial d/A_p$) at the two gaps, not $R(\mathbf g_1)$. Booked
//! as $\tfrac12 A_p R(\mathbf g_1)\Delta d$, a face torn open by $\Delta g$ a step books
//! $\tfrac12 A_p\,\Delta d\,\mathbf g_1^T\mathbf M\Delta\mathbf g$ too much, about
//! $(\Delta g/\delta_F)\ln(\delta_F/\delta_0)$ of $G_c$ over the softening: 11% for an
//! extrinsic 3 mm face torn at 1 m/s at its own stable step, more than $G_c$ again at
//! 5 m/s, where the forces did $G_c$'s work
//! (`a_face_torn_at_speed_books_the_work_its_forces_did`). The
//! kernel keeps each pair's $R$ of the step before and books
//! $\tfrac12 A_p\sqrt{R_0R_1}\,\Delta d$: the bilinear form where the gap keeps its
//! direction through the step (Cauchy-Schwarz bounds it otherwise), the trapezoid's work
//! as the crush law's midpoint rule is the stress power's (`solve::crushing`).
//!
//! # Deletion
//! The element is deleted once `failed_points_to_delete` of its four pairs are fully
//! damaged (LS-DYNA's INTFAIL of `*MAT_COHESIVE_MIXED_MODE`), and its faces become free
//! surface for the ice-ice contact. The energy its pairs still hold leaves the model with
//! it and is booked as eroded (the ledger's ΣE stays closed through a deletion). The
//! default is 4, all of them: LS-DYNA's own default, 1, was measured on the baseline at
//! d/70 (with the compression penalty then held at $K_n$) and blew up a chip at 10 ms
//! (docs/validation.md).

// Lane loops index several arrays in lockstep by lane (and node) number: that is the
// form the compiler vectorizes, so clippy's iterator advice does not apply here.
#![allow(clippy::needless_range_loop)]

use crate::math::Real;
use crate::scene::CohesiveMaterial;
use crate::solve::hex8::Lanes;

/// The penalty factor $\beta$ of an activated extrinsic face, $K_n = \beta E/h$: a quarter of
/// the hex's own stiffness across the face, so that the faces activated around a hex
/// take at most about an eighth off its stable step (its springs' omega^2 is about 0.3
/// of the hex's with faces activated on all three axes), and the face opens by $T_0 h / (\beta E)$ (1.7 µm on a 4.3 mm hex) before it softens:
/// a few hundredths of the full-separation opening $2 G_{IC}/T_0$ (120 µm).
pub const EXTRINSIC_STIFFNESS: Real = 0.25;

/// Per-element constants of the law (built from the face's edge across).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveLaw {
    pub k_n: Real,
    /// Normal stiffness of a fully damaged pair in compression: the contact penalty that
    /// the closing crack faces fall to, $K_c = E/h$ (see the module's "Closing").
    pub k_c: Real,
    pub k_t: Real,
    pub delta_n1: Real,
    pub delta_t1: Real,
    pub delta_t_f: Real,
    pub g1: Real,
    pub g2: Real,
    pub exponent: Real,
    /// Below this mixed-mode opening no mode mix can damage (min of the onsets), squared.
    pub onset_min2: Real,
    /// The element is deleted once this many of its four pairs are fully damaged.
    pub failed_to_delete: u32,
}

impl CohesiveLaw {
    pub fn new(m: &CohesiveMaterial, h_across: Real) -> Self {
        let k_n = m.normal_stiffness(h_across);
        let k_t = m.shear_stiffness(h_across);
        CohesiveLaw {
            k_n,
            k_c: m.youngs_modulus / h_across,
            k_t,
            delta_n1: m.tensile_strength / k_n,
            delta_t1: m.shear_strength / k_t,
            delta_t_f: 2.0 * m.mode2_energy / m.shear_strength,
            g1: m.mode1_energy,
            g2: m.mode2_energy,
            exponent: m.mixed_mode_exponent,
            onset_min2: (m.tensile_strength / k_n)
                .min(m.shear_strength / k_t)
                .powi(2),
            failed_to_delete: m.failed_points_to_delete,
        }
    }

    /// The law of an extrinsic face (see `solve::model::extrinsic`): the same onset,
    /// mixed-mode and power-law criteria, with the penalty
    /// $K_n = \beta E/h$, $K_t = \beta G/h$ ([`EXTRINSIC_STIFFNESS`] $= \beta$) that the face
    /// starts from pre-stretched to the traction it was activated at, and the same $K_n$
    /// in compression at any damage (no stiffness switch at closure).
    pub fn extrinsic(m: &CohesiveMaterial, h_across: Real) -> Self {
        let scaled = CohesiveMaterial {
            stiffness_factor: EXTRINSIC_STIFFNESS,
            ..m.clone()
        };
        let mut law = CohesiveLaw::new(&scaled, h_across);
        law.k_c = law.k_n;
        law
    }

    /// Damage for openings (delta_I >= 0, delta_II >= 0), before the history max.
    #[inline]
    pub fn damage(&self, d_i: Real, d_ii: Real) -> Real {
        let dm2 = d_i * d_i + d_ii * d_ii;
        // The quadratic onset delta_0 lies between the pure-mode onsets.
        if dm2 <= self.onset_min2 {
            return 0.0;
        }
        let dm = dm2.sqrt();
        let b2 = (d_ii / d_i).powi(2);
        // A mix ratio beyond the range of f64 is pure mode II (its limit).
        let (d0, df) = if d_i > 0.0 && b2 < Real::INFINITY {
            let (n1, t1) = (self.delta_n1, self.delta_t1);
            let d0 = n1 * t1 * ((1.0 + b2) / (t1 * t1 + b2 * n1 * n1)).sqrt();
            let a = self.exponent;
            let (u, w) = (self.k_n / self.g1, self.k_t * b2 / self.g2);
            let inv = if a == 1.0 {
                1.0 / (u + w)
            } else {
                (u.powf(a) + w.powf(a)).powf(-1.0 / a)
            };
            (d0, 2.0 * (1.0 + b2) / d0 * inv)
        } else {
            (self.delta_t1, self.delta_t_f)
        };
        if dm <= d0 {
            0.0
        } else if dm >= df {
            1.0
        } else {
            df * (dm - d0) / (dm * (df - d0))
        }
    }

    /// [`CohesiveLaw::damage`] of `N` lanes from $\delta_I$ and $\delta_{II}^2$, branch-free
    /// (each lane takes the scalar law's IEEE operations, so the bits are the same).
    #[inline(always)]
    pub fn damage_lanes<const N: usize>(&self, d_i: &Lanes<N>, d_ii2: &Lanes<N>) -> Lanes<N> {
        let mut out = [0.0; N];
        if self.exponent != 1.0 {
            for l in 0..N {
                out[l] = self.damage(d_i[l], d_ii2[l].sqrt());
            }
            return out;
        }
        let (n1, t1) = (self.delta_n1, self.delta_t1);
        let u = self.k_n / self.g1;
        for l in 0..N {
            let di = d_i[l];
            let dii = d_ii2[l].sqrt();
            let dm2 = di * di + dii * dii;
            let dm = dm2.sqrt();
            let r = dii / di;
            let b2 = r * r;
            let d0m = n1 * t1 * ((1.0 + b2) / (t1 * t1 + b2 * n1 * n1)).sqrt();
            let inv = 1.0 / (u + self.k_t * b2 / self.g2);
            let dfm = 2.0 * (1.0 + b2) / d0m * inv;
            let mixed = di > 0.0 && b2 < Real::INFINITY;
            let d0 = if mixed { d0m } else { t1 };
            let df = if mixed { dfm } else { self.delta_t_f };
            let mid = df * (dm - d0) / (dm * (df - d0));
            let v = if dm >= df { 1.0 } else { mid };
            let v = if dm <= d0 { 0.0 } else { v };
            out[l] = if dm2 <= self.onset_min2 { 0.0 } else { v };
        }
        out
    }
}

/// Result of one batch update: forces on side a (side b takes their negatives),
/// `force[k][pair][lane]`, the stored energy, the energy dissipated in the step, and
/// whether all four pairs are fully damaged.
#[derive(Debug, Clone, Copy)]
pub struct CohesiveOut<const N: usize> {
    /// Force on side a's node of each pair, and the force that side b's node takes the
    /// negative of: the traction $\partial\Psi/\partial\mathbf g$ (equal and opposite on the two)
    /// plus and minus the force of the normal's turn, which is the same on both sides.
    pub force: [[Lanes<N>; 4]; 3],
    pub force_b: [[Lanes<N>; 4]; 3],
    pub stored_energy: Lanes<N>,
    pub dissipated: Lanes<N>,
    /// Whether any pair of any lane was past the lowest onset: otherwise the damage is
    /// unchanged and nothing was dissipated.
    pub damaging: bool,
    pub separated: [bool; N],
}

/// Update `N` cohesive elements with one law (lanes as in `hex8::Coords`: `xa[k][pair][lane]`):
/// gaps in the current mid-plane frame, damage, tractions and forces. `area` is the
/// reference face area (a quarter per pair). Each lane takes the IEEE operations of an
/// element alone; the damage law runs only for the pairs past the lowest onset, and so
/// does the dissipation (below every onset the damage cannot grow: none is dissipated).
/// `release` holds each pair's $R = -2\,\partial\Psi_p/\partial d / A_p$ of the step before
/// and is given this step's (see "The dissipation" in the module's text).
/// The stored energy is only computed with `energy` (it is zero otherwise): the ledger's
/// steps need it, the others do not.
#[inline(always)]
pub fn update<const N: usize>(
    xa: &[[Lanes<N>; 4]; 3],
    xb: &[[Lanes<N>; 4]; 3],
    area: &Lanes<N>,
    law: &CohesiveLaw,
    damage: &mut [Lanes<N>; 4],
    release: &mut [Lanes<N>; 4],
    energy: bool,
) -> CohesiveOut<N> {
    // Twice the mid-plane points' diagonals: the factor 2 is exact and drops out of the
    // unit normal, bit for bit. Lane loops over plain arrays, so that they vectorize.
    let mut d1 = [[0.0; N]; 3];
    let mut d2 = [[0.0; N]; 3];
    for k in 0..3 {
        for l in 0..N {
            d1[k][l] = (xa[k][2][l] + xb[k][2][l]) - (xa[k][0][l] + xb[k][0][l]);
            d2[k][l] = (xa[k][3][l] + xb[k][3][l]) - (xa[k][1][l] + xb[k][1][l]);
        }
    }
    let mut nrm = [[0.0; N]; 3];
    let mut inv_c = [0.0; N];
    for l in 0..N {
        let n = [
            d1[1][l] * d2[2][l] - d1[2][l] * d2[1][l],
            d1[2][l] * d2[0][l] - d1[0][l] * d2[2][l],
            d1[0][l] * d2[1][l] - d1[1][l] * d2[0][l],
        ];
        let inv = 1.0 / (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        inv_c[l] = inv;
        for k in 0..3 {
            nrm[k][l] = n[k] * inv;
        }
    }
    // Sum over the pairs of dPsi/d(delta_n) times the gap: the energy's gradient with
    // respect to the normal.
    let mut m = [[0.0; N]; 3];
    let mut out = CohesiveOut {
        force: [[[0.0; N]; 4]; 3],
        force_b: [[[0.0; N]; 4]; 3],
        stored_energy: [0.0; N],
        dissipated: [0.0; N],
        damaging: false,
        separated: [true; N],
    };
    for p in 0..4 {
        // The pair's gap, formed where it is used (fewer vectors live at once).
        let mut gap = [[0.0; N]; 3];
        for k in 0..3 {
            for l in 0..N {
                gap[k][l] = xb[k][p][l] - xa[k][p][l];
            }
        }
        let mut dn = [0.0; N];
        let mut dt = [[0.0; N]; 3];
        let mut d_i = [0.0; N];
        let mut d_ii2 = [0.0; N];
        let mut past_onset = false;
        for l in 0..N {
            dn[l] = gap[0][l] * nrm[0][l] + gap[1][l] * nrm[1][l] + gap[2][l] * nrm[2][l];
            for k in 0..3 {
                dt[k][l] = gap[k][l] - dn[l] * nrm[k][l];
            }
            d_i[l] = dn[l].max(0.0);
            d_ii2[l] = dt[0][l] * dt[0][l] + dt[1][l] * dt[1][l] + dt[2][l] * dt[2][l];
            past_onset |= d_i[l] * d_i[l] + d_ii2[l] > law.onset_min2;
        }
        let d_old = damage[p];
        out.damaging |= past_onset;
        // Below every onset no damage can grow: skip the square root and the law.
        if past_onset {
            let grown = law.damage_lanes(&d_i, &d_ii2);
            for l in 0..N {
                let past = d_i[l] * d_i[l] + d_ii2[l] > law.onset_min2;
                damage[p][l] = if past {
                    grown[l].max(d_old[l])
                } else {
                    d_old[l]
                };
            }
        }
        let d = damage[p];
        let ap = area.map(|a| 0.25 * a);
        for l in 0..N {
            let keep = 1.0 - d[l];
            let tn = if dn[l] > 0.0 {
                keep * law.k_n * dn[l]
            } else {
                (keep * law.k_n + d[l] * law.k_c) * dn[l]
            };
            let tt = keep * law.k_t;
            for k in 0..3 {
                out.force[k][p][l] = ap[l] * (tn * nrm[k][l] + tt * dt[k][l]);
            }
            // Psi_p = A_p/2 [(1-d) K_t |g|^2 + c delta_n^2]: its derivative in delta_n is
            // A_p (t_n - t_t delta_n).
            let dpsi = ap[l] * (tn - tt * dn[l]);
            for k in 0..3 {
                m[k][l] += dpsi * gap[k][l];
            }
        }
        for l in 0..N {
            let open2 = law.k_n * d_i[l] * d_i[l] + law.k_t * d_ii2[l];
            let closed = (-dn[l]).max(0.0);
            let closed2 = closed * closed;
            if energy {
                let keep = 1.0 - d[l];
                out.stored_energy[l] +=
                    0.5 * ap[l] * (keep * open2 + (keep * law.k_n + d[l] * law.k_c) * closed2);
            }
            // -2 dPsi/dd / A_p at the pair's gap: the opening's energy and the part of the
            // closing penalty that falls from K_n to K_c.
            let r = open2 + (law.k_n - law.k_c) * closed2;
            if past_onset {
                // The work that central differences let the forces do as the damage
                // grows: R's bilinear form at the step before's gap and this one's,
                // taken as their geometric mean (see "The dissipation").
                out.dissipated[l] += 0.5 * ap[l] * (release[p][l] * r).sqrt() * (d[l] - d_old[l]);
            }
            release[p][l] = r;
        }
    }
    // The normal's turn: n = c / |c| with c = d1 x d2, so dPsi/dc = (I - n n^T) m / |c|
    // = w, dPsi/d(d1) = d2 x w, dPsi/d(d2) = w x d1; d1 is + at pair 2 and - at pair 0,
    // d2 + at pair 3 and - at pair 1, on both sides alike. The force is minus that.
    for l in 0..N {
        let mn = m[0][l] * nrm[0][l] + m[1][l] * nrm[1][l] + m[2][l] * nrm[2][l];
        let w = [0, 1, 2].map(|k| (m[k][l] - mn * nrm[k][l]) * inv_c[l]);
        let (a, b) = (
            [d1[0][l], d1[1][l], d1[2][l]],
            [d2[0][l], d2[1][l], d2[2][l]],
        );
        let e1 = [
            b[1] * w[2] - b[2] * w[1],
            b[2] * w[0] - b[0] * w[2],
            b[0] * w[1] - b[1] * w[0],
        ];
        let e2 = [
            w[1] * a[2] - w[2] * a[1],
            w[2] * a[0] - w[0] * a[2],
            w[0] * a[1] - w[1] * a[0],
        ];
        for k in 0..3 {
            let turn = [e1[k], e2[k], -e1[k], -e2[k]];
            for p in 0..4 {
                let f = out.force[k][p][l];
                out.force[k][p][l] = f + turn[p];
                out.force_b[k][p][l] = f - turn[p];
            }
        }
    }
    // Separated when `failed_to_delete` of the four pairs are fully damaged (damage is
    // never NaN: the law's `max` with the old value drops one).
    for l in 0..N {
        let failed = (0..4).filter(|&p| damage[p][l] >= 1.0).count() as u32;
        out.separated[l] = failed >= law.failed_to_delete;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> CohesiveLaw {
        CohesiveLaw::new(&crate::scene::Materials::spec_defaults().cohesive, 0.003)
    }

    #[test]
    fn the_lane_law_is_the_scalar_law_bit_for_bit() {
        // Openings from below the onset to past full separation, in every mode mix, with
        // both exponents (the lane form for a = 1, the scalar fallback otherwise).
        for exponent in [1.0, 1.7] {
            let mut l = law();
            l.exponent = exponent;
            let scale = [0.0, 0.3, 1.0, 1.5, 3.0, 30.0, 300.0, 3e4];
            for &a in &scale {
                for &b in &scale {
                    let d_i = [a * l.delta_n1, a * l.delta_n1 * 0.7, 0.0, 1e-300];
                    let d_ii = [b * l.delta_t1, 0.0, b * l.delta_t1 * 1.3, b * l.delta_t1];
                    let d_ii2 = d_ii.map(|v| v * v);
                    let lanes = l.damage_lanes(&d_i, &d_ii2);
                    for k in 0..4 {
                        let scalar = l.damage(d_i[k], d_ii2[k].sqrt());
                        assert_eq!(lanes[k].to_bits(), scalar.to_bits(), "a {a} b {b} lane {k}");
                        assert!(
                            (0.0..=1.0).contains(&scalar),
                            "a {a} b {b} lane {k}: {scalar}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn pure_modes_have_the_spec_onset_and_separation() {
        let l = law();
        assert_eq!(l.damage(0.999 * l.delta_n1, 0.0), 0.0);
        assert!(l.damage(1.001 * l.delta_n1, 0.0) > 0.0);
        let nf = 2.0 * 30.0 / 500e3;
        assert!(l.damage(0.999 * nf, 0.0) < 1.0);
        assert_eq!(l.damage(nf, 0.0), 1.0);
        assert_eq!(l.damage(0.0, 0.999 * l.delta_t1), 0.0);
        assert_eq!(l.damage(0.0, l.delta_t_f), 1.0);
        // Just-positive opening with large slip tends to pure mode II.
        let d = l.damage(1e-15, 0.5 * (l.delta_t1 + l.delta_t_f));
        let e = l.damage(0.0, 0.5 * (l.delta_t1 + l.delta_t_f));
        assert!((d - e).abs() < 1e-6);
    }

    /// The element's nodes: side a the unit face scaled to `h` in z = 0, side b the same
    /// shifted by `slip` per pair (pair p of side b at a + slip[p]).
    fn element(h: Real, slip: [[Real; 3]; 4]) -> ([[Lanes<1>; 4]; 3], [[Lanes<1>; 4]; 3]) {
        // Corners in the order the mid-plane diagonals assume (0-2 and 1-3 across).
        let corner = [[0.0, 0.0], [h, 0.0], [h, h], [0.0, h]];
        let (mut xa, mut xb) = ([[[0.0; 1]; 4]; 3], [[[0.0; 1]; 4]; 3]);
        for p in 0..4 {
            for k in 0..3 {
                let base = if k < 2 { corner[p][k] } else { 0.0 };
                xa[k][p][0] = base;
                xb[k][p][0] = base + slip[p][k];
            }
        }
        (xa, xb)
    }

    /// The forces are minus the gradient of the stored energy, compared with central
    /// differences of it, in a hinge: three pairs fully damaged and pressed together
    /// after sliding up to a millimetre apart (a third of the element), the fourth
    /// damaged and unloaded. Without the normal's turn the forces miss a part of the
    /// order of the slip over the element.
    #[test]
    fn forces_are_the_gradient_of_the_stored_energy_with_large_slips() {
        let h = 0.003;
        let l = law();
        let slip = [
            [1.0e-3, -0.4e-3, -2.0e-5],
            [0.6e-3, 0.5e-3, -3.0e-5],
            [-0.2e-3, 0.9e-3, -1.0e-5],
            [1.0e-9, -2.0e-9, 1.0e-9],
        ];
        let damage0 = [[1.0], [1.0], [1.0], [0.95]];
        let (xa, xb) = element(h, slip);
        let energy = |xa: &[[Lanes<1>; 4]; 3], xb: &[[Lanes<1>; 4]; 3]| {
            let mut d = damage0;
            update(xa, xb, &[h * h], &l, &mut d, &mut [[0.0]; 4], true).stored_energy[0]
        };
        let mut d = damage0;
        let out = update(&xa, &xb, &[h * h], &l, &mut d, &mut [[0.0]; 4], true);
        assert_eq!(d, damage0, "the damage stays");
        let scale = out
            .force
            .iter()
            .flatten()
            .map(|f| f[0].abs())
            .fold(0.0, Real::max);
        assert!(scale > 1.0, "the pressed pairs push: {scale} N");
        let eps = 1e-10;
        for side in 0..2 {
            for p in 0..4 {
                for k in 0..3 {
                    let (mut ap, mut bp) = (xa, xb);
                    let (mut am, mut bm) = (xa, xb);
                    if side == 0 {
                        ap[k][p][0] += eps;
                        am[k][p][0] -= eps;
                    } else {
                        bp[k][p][0] += eps;
                        bm[k][p][0] -= eps;
                    }
                    let grad = (energy(&ap, &bp) - energy(&am, &bm)) / (2.0 * eps);
                    let force = if side == 0 {
                        out.force[k][p][0]
                    } else {
                        -out.force_b[k][p][0]
                    };
                    assert!(
                        (force + grad).abs() < 1e-5 * scale,
                        "side {side} pair {p} axis {k}: force {force} N, -dPsi/dx {} N",
                        -grad
                    );
                }
            }
        }
    }

    /// Leapfrog energy $\tfrac12 m\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2} + \Psi(\mathbf x_n)$ of
    /// one free element (a corner hex's mass at each node) with every pair damaged to `d`,
    /// rocked across closure from rest for `steps` steps at the step that the model takes
    /// for it (0.9 of the pair's limit); returns the largest and the smallest energy over
    /// the start's, and the damage's largest growth.
    fn rock_across_closure(l: &CohesiveLaw, d0: Real, steps: usize) -> (Real, Real, Real) {
        let h = 0.003;
        let m = 910.0 * h * h * h / 8.0;
        let area = h * h;
        let dt = 0.9 * 2.0 / (2.0 * l.k_n * 0.25 * area / m).sqrt();
        // Openings below the one that damaged the pairs to d0 (pure mode I), different per
        // pair so that the element rocks and turns, and a slip below the shear onset.
        let n1 = l.delta_n1;
        let nf = 2.0 * l.g1 / (l.k_n * n1);
        let reach = nf * n1 / (nf - d0 * (nf - n1));
        let open = [0.6, -0.3, 0.45, -0.1].map(|f| f * reach);
        let slip = [[0.2 * l.delta_t1, -0.1 * l.delta_t1, 0.0]; 4];
        let (mut xa, mut xb) = element(h, [0, 1, 2, 3].map(|p| [slip[p][0], slip[p][1], open[p]]));
        let (mut va, mut vb) = ([[[0.0; 1]; 4]; 3], [[[0.0; 1]; 4]; 3]);
        let mut damage = [[d0]; 4];
        let mut release = [[0.0]; 4];
        let mut dissipated = 0.0;
        let dot = |u: &[[Lanes<1>; 4]; 3], w: &[[Lanes<1>; 4]; 3]| {
            (0..3)
                .flat_map(|k| (0..4).map(move |p| (k, p)))
                .map(|(k, p)| u[k][p][0] * w[k][p][0])
                .sum::<Real>()
        };
        let (mut lo, mut hi, mut e0) = (Real::INFINITY, 0.0 as Real, 0.0);
        for n in 0..steps {
            let (oa, ob) = (va, vb);
            let out = update(&xa, &xb, &[area], l, &mut damage, &mut release, true);
            dissipated += out.dissipated[0];
            for k in 0..3 {
                for p in 0..4 {
                    va[k][p][0] += dt * out.force[k][p][0] / m;
                    vb[k][p][0] -= dt * out.force_b[k][p][0] / m;
                }
            }
            let stored = out.stored_energy[0];
            let e = 0.5 * m * (dot(&oa, &va) + dot(&ob, &vb)) + stored + dissipated;
            if n == 0 {
                // From rest, v_{-1/2} = -v_{1/2}: the start's energy is the stored one.
                e0 = stored;
            } else {
                lo = lo.min(e / e0);
                hi = hi.max(e / e0);
            }
            for k in 0..3 {
                for p in 0..4 {
                    xa[k][p][0] += dt * va[k][p][0];
                    xb[k][p][0] += dt * vb[k][p][0];
                }
            }
        }
        let grown = damage.iter().map(|d| d[0] - d0).fold(0.0, Real::max);
        (hi, lo, grown)
    }

    /// One element torn open from its onset by two heavy sides moving apart at `speed` (m/s)
    /// in `direction` (of the face's frame, z its normal), by central differences at the
    /// step that the extrinsic face's corner mass would allow: the leapfrog energy
    /// $\tfrac12 m\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2} + \Psi + D_f$ at separation less the
    /// start's, and $D_f$, both over $A\,G_c$ of the direction's mode (mode I for a normal
    /// part); and the opening a step over $\delta_F$.
    fn tear(l: &CohesiveLaw, speed: Real, direction: [Real; 3]) -> (Real, Real, Real) {
        let h = 0.003;
        let corner = 910.0 * h * h * h / 8.0;
        // Sides a million corners heavy: their kinetic energy is a hundred times A G_c at
        // 0.1 m/s, and the opening's speed stays about the one given.
        let m = 1e6 * corner;
        let area = h * h;
        let ext = CohesiveLaw::extrinsic(&crate::scene::Materials::spec_defaults().cohesive, h);
        let dt = 0.9 * 2.0 / (2.0 * ext.k_n * 0.25 * area / corner).sqrt();
        let norm = direction.iter().map(|v| v * v).sum::<Real>().sqrt();
        let u = direction.map(|v| v / norm);
        // Start at the onset of the direction's mode mix.
        let (n, t) = (
            u[2] / l.delta_n1,
            (u[0] * u[0] + u[1] * u[1]).sqrt() / l.delta_t1,
        );
        let start = 1.0 / (n * n + t * t).sqrt();
        let (mut xa, mut xb) = element(h, [u.map(|v| v * start); 4]);
        let (mut va, mut vb) = ([[[0.0; 1]; 4]; 3], [[[0.0; 1]; 4]; 3]);
        for p in 0..4 {
            for k in 0..3 {
                va[k][p][0] = -0.5 * speed * u[k];
                vb[k][p][0] = 0.5 * speed * u[k];
            }
        }
        let (mut damage, mut release) = ([[0.0]; 4], [[0.0]; 4]);
        let (mut dissipated, mut e0, mut e) = (0.0, 0.0, 0.0);
        for n in 0..10_000_000 {
            let (oa, ob) = (va, vb);
            let out = update(&xa, &xb, &[area], l, &mut damage, &mut release, true);
            dissipated += out.dissipated[0];
            let mut kinetic = 0.0;
            for k in 0..3 {
                for p in 0..4 {
                    va[k][p][0] += dt * out.force[k][p][0] / m;
                    vb[k][p][0] -= dt * out.force_b[k][p][0] / m;
                    kinetic += 0.5 * m * (oa[k][p][0] * va[k][p][0] + ob[k][p][0] * vb[k][p][0]);
                    xa[k][p][0] += dt * va[k][p][0];
                    xb[k][p][0] += dt * vb[k][p][0];
                }
            }
            e = kinetic + out.stored_energy[0] + dissipated;
            if n == 0 {
                e0 = e;
            }
            if out.separated[0] {
                break;
            }
        }
        assert!(
            damage.iter().all(|d| d[0] >= 1.0),
            "{speed} m/s {direction:?}: torn through"
        );
        let g = if u[2] > 0.0 { l.g1 } else { l.g2 } * area;
        let delta_f = if u[2] > 0.0 {
            2.0 * l.g1 / (l.k_n * l.delta_n1)
        } else {
            l.delta_t_f
        };
        ((e - e0) / g, dissipated / g, speed * dt / delta_f)
    }

    /// Torn open in a few hundred steps or in a dozen, a face dissipates the work its
    /// forces did: the leapfrog energy stays the start's through the tear, and in a pure
    /// mode the dissipation is $A\,G_c$ (the forces' samples lie on the softening line,
    /// which the trapezoid integrates exactly). Booked at this step's release alone, the
    /// same tears booked 11% (1 m/s) and 119% (5 m/s) of $A\,G_c$ more than the forces did
    /// in mode I of an extrinsic face.
    #[test]
    fn a_face_torn_at_speed_books_the_work_its_forces_did() {
        let m = crate::scene::Materials::spec_defaults().cohesive;
        let h = 0.003;
        for (form, l) in [
            ("intrinsic", CohesiveLaw::new(&m, h)),
            ("extrinsic", CohesiveLaw::extrinsic(&m, h)),
        ] {
            for speed in [0.1, 1.0, 5.0] {
                for (mode, dir) in [
                    ("I", [0.0, 0.0, 1.0]),
                    ("II", [1.0, 0.5, 0.0]),
                    ("mixed", [1.0, 0.0, 1.0]),
                ] {
                    let (excess, dissipated, step) = tear(&l, speed, dir);
                    let what =
                        format!("{form}, mode {mode}, {speed} m/s ({step:.4} of delta_F a step)");
                    assert!(
                        excess.abs() < 1e-6,
                        "{what}: the energy moved by {excess} A G_c"
                    );
                    // G_IC = G_IIC and the power law's a = 1: G_c in any mix.
                    assert!(
                        (dissipated - 1.0).abs() < 5e-3,
                        "{what}: dissipated {dissipated} A G_c"
                    );
                }
            }
        }
    }

    /// A damaged pair is soft in opening, (1-d) K_n, and its compression penalty falls from
    /// K_n to the contact stiffness K_c = E/h as it is damaged. Held at K_n, the pair
    /// would switch between K_n and (1-d) K_n at every crossing of closure, at an
    /// omega dt near the stability limit that K_n sets, and central differences make
    /// energy at such switches: rocked from rest, such an element gained 60% and more
    /// of its energy (the baseline's drift from 13 ms, docs/validation.md). With the
    /// penalty falling to K_c the switch is d K_c, a twentieth of K_n, and the energy
    /// stays within a few percent of the start, over a hundred thousand steps.
    #[test]
    fn a_damaged_element_rocked_across_closure_keeps_its_energy() {
        let l = law();
        for d0 in [0.3, 0.8, 0.95, 0.99] {
            let (hi, lo, grown) = rock_across_closure(&l, d0, 100_000);
            assert_eq!(
                grown, 0.0,
                "d {d0}: rocked below its reach, the damage stays"
            );
            assert!(
                hi < 1.05 && lo > 0.9,
                "d {d0}: energy between {lo} and {hi} of the start's"
            );
        }
    }
}
