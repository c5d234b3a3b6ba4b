//! Step 1, the bulk pass: stress update and internal forces of every live hex, with what
//! both elements share (bulk viscosity, the stable frequency, the erosion flags).
#![allow(clippy::needless_range_loop)]

use super::*;

impl Model {
    /// Step 1: stress update and internal forces of every live hex. Returns how many
    /// hexes were flagged for erosion and the stiffest hex that stays.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    pub(super) fn bulk_update(&mut self) -> Pass {
        let dt = StepTimes {
            half: self.clock.dt_prev,
            full_prev: 0.5 * (self.clock.dt_prev2 + self.clock.dt_prev),
            guess_prev: self.clock.dt_prev2,
        };
        // The kernels index nodes without bounds checks (see `conn`).
        assert!(
            self.nodes.x.len() == self.nodes.total && self.nodes.v.len() == self.nodes.total,
            "the model's node arrays changed length since it was built"
        );
        let mat = self.material;
        let hg = (self.options.hourglass, self.options.hourglass_qh);
        let bv = self.options.bulk_viscosity;
        let erosion = self.effects.erosion;
        let (x, v) = (&self.nodes.x, &self.nodes.v);
        let simd = simd::isa();
        let p = BulkParams {
            mat: &mat,
            hg,
            bv,
            times: dt,
            erosion,
            scale_w2: self.scale_w2(),
            simd,
        };
        // Batches that sleep whole are skipped (see `model::sleep`): their nodes are held,
        // so their forces are not read.
        let skip = self.sleep.as_ref().map_or(&[][..], |s| &s.batch_skip[..]);
        let pass = if !self.hexes.gauss.is_empty() {
            self.full_update(&p)
        } else if self.hexes.disjoint {
            // With fracture the hex's nodes are contiguous: no gather.
            self.nodes
                .f
                .par_chunks_mut(8 * LANES)
                .zip(self.hexes.state.par_chunks_mut(LANES))
                .zip(self.hexes.consts.par_chunks(LANES))
                .enumerate()
                .map(|(k, ((f, h), c))| {
                    if skip.get(k) == Some(&true) {
                        return Pass::default();
                    }
                    let base = 8 * LANES * k;
                    // SAFETY: lane l < h.len() holds hex LANES k + l, whose nodes are
                    // 8 (LANES k + l) + i < x.len() = v.len() (checked when the model is
                    // built).
                    let node = |l: usize, i: usize| unsafe {
                        let j = base + 8 * l + i;
                        (*x.get_unchecked(j), *v.get_unchecked(j))
                    };
                    run_batch(&p, LANES * k, node, h, c, f)
                })
                .reduce(Pass::default, Pass::join)
        } else {
            let n = self
                .hexes
                .corner_f
                .par_chunks_mut(LANES)
                .zip(self.hexes.state.par_chunks_mut(LANES))
                .zip(self.hexes.consts.par_chunks(LANES))
                .zip(self.hexes.conn.par_chunks(LANES))
                .enumerate()
                .map(|(k, (((f, h), c), conn))| {
                    if skip.get(k) == Some(&true) {
                        return Pass::default();
                    }
                    // SAFETY: every node index is < x.len() = v.len() (checked when the
                    // model is built).
                    let node = |l: usize, i: usize| unsafe {
                        let k = conn[l][i] as usize;
                        (*x.get_unchecked(k), *v.get_unchecked(k))
                    };
                    run_batch(&p, LANES * k, node, h, c, f.as_flattened_mut())
                })
                .reduce(Pass::default, Pass::join);
            self.gather_corners();
            n
        };
        self.counters.bulk_calls += 1;
        if self.material.crush.is_some() {
            self.counters.plastic_calls += 1;
        }
        pass
    }

    /// Shared mesh: each node sums its corners' forces, in a fixed order.
    pub(super) fn gather_corners(&mut self) {
        let cf = &self.hexes.corner_f;
        let start = &self.hexes.node_corner_start;
        let corners = &self.hexes.node_corners;
        self.nodes
            .f
            .par_iter_mut()
            .enumerate()
            .for_each(|(node, f)| {
                let mut s = [0.0; 3];
                for &c in &corners[start[node] as usize..start[node + 1] as usize] {
                    let v = cf[c as usize / 8][c as usize % 8];
                    s[0] += v[0];
                    s[1] += v[1];
                    s[2] += v[2];
                }
                *f = s;
            });
    }

    /// Step 1 with the fully integrated element, [`LANES`] hexes per call.
    pub(super) fn full_update(&mut self, p: &BulkParams) -> Pass {
        let (x, v) = (&self.nodes.x, &self.nodes.v);
        let skip = self.sleep.as_ref().map_or(&[][..], |s| &s.batch_skip[..]);
        let states = self
            .hexes
            .state
            .par_chunks_mut(LANES)
            .zip(self.hexes.consts.par_chunks(LANES))
            .zip(self.hexes.gauss.par_chunks_mut(LANES));
        let pass = if self.hexes.disjoint {
            // With fracture each hex writes its own 8 nodes, in order.
            self.nodes
                .f
                .par_chunks_mut(8 * LANES)
                .zip(states)
                .enumerate()
                .map(|(k, (f, ((h, c), g)))| {
                    if skip.get(k) == Some(&true) {
                        return Pass::default();
                    }
                    let base = 8 * LANES * k;
                    // SAFETY: as in bulk_update's disjoint path.
                    let node = |l: usize, i: usize| unsafe {
                        let j = base + 8 * l + i;
                        (*x.get_unchecked(j), *v.get_unchecked(j))
                    };
                    run_full(p, LANES * k, node, h, c, g, f)
                })
                .reduce(Pass::default, Pass::join)
        } else {
            let conn = &self.hexes.conn;
            let pass = self
                .hexes
                .corner_f
                .par_chunks_mut(LANES)
                .zip(states)
                .enumerate()
                .map(|(k, (f, ((h, c), g)))| {
                    if skip.get(k) == Some(&true) {
                        return Pass::default();
                    }
                    let conn = &conn[LANES * k..];
                    // SAFETY: as in bulk_update's shared-node path.
                    let node = |l: usize, i: usize| unsafe {
                        let k = conn[l][i] as usize;
                        (*x.get_unchecked(k), *v.get_unchecked(k))
                    };
                    run_full(p, LANES * k, node, h, c, g, f.as_flattened_mut())
                })
                .reduce(Pass::default, Pass::join);
            self.gather_corners();
            pass
        };
        pass
    }
}

/// The step sizes a hex update needs.
///
/// A dissipative force $\mathbf f_n$ (hourglass, bulk viscosity), computed from
/// $\mathbf v_{n-1/2}$, acts over $\Delta t_n = \frac12(\Delta t_{n-1/2} + \Delta t_{n+1/2})$
/// and does the work $\mathbf f_n\cdot\frac12(\mathbf v_{n-1/2} + \mathbf v_{n+1/2})\Delta t_n$
/// that keeps the leapfrog energy $\frac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ in
/// balance. At step n the first half is booked with the guess $\Delta t_{n-1/2}$; at step
/// n + 1, with $\mathbf v_{n+1/2}$ and $\Delta t_n$ known, the second half and the guess's
/// correction.
#[derive(Debug, Clone, Copy)]
pub struct StepTimes {
    /// $\Delta t_{n-1/2}$: the interval of this step's strain increment.
    pub half: Real,
    /// $\Delta t_{n-1}$: the interval the previous step's forces acted over.
    pub full_prev: Real,
    /// $\Delta t_{n-3/2}$: what the previous step guessed for it.
    pub guess_prev: Real,
}

/// What the bulk kernel needs besides the hexes.
pub(super) struct BulkParams<'a> {
    pub(super) mat: &'a BulkMaterial,
    pub(super) hg: (HourglassForm, Real),
    pub(super) bv: (Real, Real),
    pub(super) times: StepTimes,
    pub(super) erosion: bool,
    /// The $\omega^2$ above which a hex is mass-scaled (infinite without).
    pub(super) scale_w2: Real,
    pub(super) simd: simd::Isa,
}

/// What the bulk pass reports: hexes flagged for erosion, and the largest stable
/// frequency squared (cohesive springs included) of the hexes that stay, with its hex
/// (the lowest index on a tie, so that any split of the pass gives the same answer).
#[derive(Debug, Clone, Copy)]
pub(super) struct Pass {
    pub(super) flagged: usize,
    /// Hexes flagged for mass scaling (`model::mass_scaling`).
    pub(super) scaled: usize,
    pub(super) omega2: Real,
    pub(super) element: usize,
}

impl Default for Pass {
    fn default() -> Self {
        Pass {
            flagged: 0,
            scaled: 0,
            omega2: 0.0,
            element: usize::MAX,
        }
    }
}

impl Pass {
    pub(super) fn join(a: Pass, b: Pass) -> Pass {
        let stiffer = b.omega2 > a.omega2 || (b.omega2 == a.omega2 && b.element < a.element);
        let (omega2, element) = if stiffer {
            (b.omega2, b.element)
        } else {
            (a.omega2, a.element)
        };
        Pass {
            flagged: a.flagged + b.flagged,
            scaled: a.scaled + b.scaled,
            omega2,
            element,
        }
    }

    /// Fold live hex `e`'s stable frequency (its step factor and springs) into the pass.
    pub(super) fn fold(&mut self, h: &HexState, c: &HexConst, e: usize) {
        *self = Pass::join(
            *self,
            Pass {
                flagged: 0,
                scaled: 0,
                omega2: h.omega2 * c.detached + c.omega2_cohesive,
                element: e,
            },
        );
    }

    /// The stable step (safety factor applied) and its hex; infinite with no hex left.
    pub(super) fn stable_dt(&self, safety: Real) -> (Real, usize) {
        if self.element == usize::MAX {
            return (Real::INFINITY, 0);
        }
        (timestep::stable_dt(self.omega2, safety), self.element)
    }
}

/// Bulk viscosity and stable frequency of a batch of hexes, the same for both elements.
pub(super) struct Viscosity<const N: usize> {
    /// Current density.
    pub(super) rho: Lanes<N>,
    /// The viscous pressure (compression only).
    pub(super) q: Lanes<N>,
    /// The hex's viscous dissipation so far, this step's share booked.
    pub(super) viscous: Lanes<N>,
    /// The stable frequency squared.
    pub(super) omega2: Lanes<N>,
}

/// [`Viscosity`] of the hexes `hs`, `cs` with current volume, characteristic length and
/// volumetric rate.
#[inline(always)]
pub(super) fn viscosity<const N: usize>(
    hs: &[&HexState; N],
    cs: &[&HexConst; N],
    vol: &Lanes<N>,
    len: &Lanes<N>,
    ev: &Lanes<N>,
    p: &BulkParams,
) -> Viscosity<N> {
    let (bv_q1, bv_q2) = p.bv;
    let (full, fix, dt) = (
        p.times.full_prev,
        p.times.full_prev - p.times.guess_prev,
        p.times.half,
    );
    // The per-hex scalars as lanes first, so that the arithmetic below is vector code.
    let mut cm = [0.0; N];
    let mut cw = [0.0; N];
    let mut visc0 = [0.0; N];
    let mut qv0 = [0.0; N];
    let mut ev0 = [0.0; N];
    for l in 0..N {
        cm[l] = cs[l].corner_mass;
        cw[l] = cs[l].wave_speed;
        visc0[l] = hs[l].viscous;
        qv0[l] = hs[l].bv_qv;
        ev0[l] = hs[l].bv_ev;
    }
    let mut v = Viscosity {
        rho: [0.0; N],
        q: [0.0; N],
        viscous: [0.0; N],
        omega2: [0.0; N],
    };
    for l in 0..N {
        // Bulk viscosity in compression: q = rho l (Q1 l e_v^2 - Q2 c e_v), with the
        // current density and wave speed (mass scaling lowers c by sqrt(rho0 / rho_scaled)).
        v.rho[l] = 8.0 * cm[l] / vol[l];
        let qc = v.rho[l] * len[l] * (bv_q1 * len[l] * ev[l] * ev[l] - bv_q2 * cw[l] * ev[l]);
        v.q[l] = if ev[l] < 0.0 { qc } else { 0.0 };
        // Dissipation consistent with the leapfrog kinetic energy (see StepTimes): the
        // last step's force with the velocity after it (known now), the correction of its
        // guessed step, and the first half of this step's force.
        v.viscous[l] = visc0[l]
            - (0.5 * qv0[l] * (full * ev[l] + fix * ev0[l]) + 0.5 * v.q[l] * vol[l] * ev[l] * dt);
        let w = timestep::hex_omega(cw[l], len[l], ev[l], bv_q1, bv_q2);
        v.omega2[l] = w * w;
    }
    v
}

/// The head of a lane's write-back: a dead hex gives zero forces; an inverted one (or one
/// whose volume is not positive) is flagged with zero forces. Returns whether the lane's
/// results are to be stored; records the volume of a live hex.
#[inline(always)]
pub(super) fn accept(
    h: &mut HexState,
    o: &mut [Vec3],
    vol: Real,
    inverted: bool,
    pass: &mut Pass,
) -> bool {
    if !h.alive {
        o.fill([0.0; 3]);
        return false;
    }
    h.volume = vol;
    if inverted || !(vol > 0.0) {
        h.flag = if vol.is_finite() {
            FLAG_INVERTED
        } else {
            FLAG_NONFINITE
        };
        o.fill([0.0; 3]);
        pass.flagged += 1;
        return false;
    }
    true
}

/// The elastic energy a live hex stores: at its one point, or summed over its Gauss points.
pub(super) fn hex_elastic_energy(
    mat: &BulkMaterial,
    h: &HexState,
    gauss: Option<&[GaussPoint; 8]>,
) -> Real {
    if !h.alive {
        return 0.0;
    }
    match gauss {
        Some(gp) => gp
            .iter()
            .map(|g| mat.elastic_energy_density(&g.stress) * g.volume)
            .sum(),
        None => mat.elastic_energy_density(&h.stress) * h.volume,
    }
}

/// The stable steps $2/\omega$ of a batch's hexes with their cohesive springs, from their
/// new `omega2` (a vector square root and division for the lanes, where [`judge`] would
/// take one of each per hex).
#[inline(always)]
pub(super) fn stable_steps<const N: usize>(omega2: &Lanes<N>, c: &[HexConst]) -> Lanes<N> {
    let n = c.len();
    let mut w2 = [0.0; N];
    for l in 0..N {
        let c = &c[if l < n { l } else { 0 }];
        w2[l] = omega2[l] * c.detached + c.omega2_cohesive;
    }
    let mut dt = [0.0; N];
    for l in 0..N {
        dt[l] = 2.0 / w2[l].sqrt();
    }
    dt
}

/// After its update: flag hex `e` for erosion (non-finite stress, failure strain, collapsed
/// step `dt_e`, see [`stable_steps`]) or for mass scaling (its $\omega^2$ above
/// `scale_w2`), or count it in the pass's stiffest hex.
#[inline(always)]
pub(super) fn judge(
    h: &mut HexState,
    c: &HexConst,
    e: usize,
    erosion: bool,
    mat: &BulkMaterial,
    dt_e: Real,
    scale_w2: Real,
    pass: &mut Pass,
) {
    if !h.stress.iter().all(|v| v.is_finite()) {
        h.flag = FLAG_NONFINITE;
        pass.flagged += 1;
        return;
    }
    if erosion {
        if let Some(law) = &mat.crush
            && h.eps_p >= law.failure_strain
        {
            h.flag = FLAG_FAILED;
            pass.flagged += 1;
            return;
        }
        if dt_e < DT_COLLAPSE * c.dt0 {
            h.flag = FLAG_DT;
            pass.flagged += 1;
            return;
        }
    }
    let w2 = h.omega2 * c.detached + c.omega2_cohesive;
    if w2 > scale_w2 {
        h.flag = FLAG_SCALE;
        pass.scaled += 1;
        return;
    }
    if w2 > pass.omega2 || pass.element == usize::MAX {
        pass.omega2 = w2;
        pass.element = e;
    }
}
