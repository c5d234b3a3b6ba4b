//! Selective, dynamic mass scaling (SPEC §7; LS-DYNA's negative DT2MS).
//!
//! # The rule
//! Every step, a live hex whose stable step $\Delta t_e = s_f\,2/\omega_e$ (its bulk
//! frequency with its thin or loose factor and its cohesive springs, the safety factor
//! $s_f$ applied) falls below the target $\Delta t_t$ takes the mass that brings it up to
//! the target: its density, its corner mass and its nodes' (groups') masses times
//! $s = (\Delta t_t/\Delta t_e)^2$, its wave speed over $\sqrt s$, its frequencies over $s$.
//! That is the stable-step formula's mass, $\omega^2 \propto 1/m$; the bulk viscosity's
//! quadratic term does not scale with the mass, so a hex crushing fast may fall a little
//! short and take the rest at its next step. Mass is never taken away: a hex that
//! recovers keeps what it took. The hex's step at the start ($\Delta t_0$, against which a
//! collapsed step erodes it) scales with it, so that erosion judges the hex's shape as
//! before and not its mass. The target is `time.mass_scaling_dt_s`, or
//! `time.mass_scaling_ratio` times the intact hexes' step at the build (their bulk
//! frequency alone, the safety factor applied: `icemill mesh --sizes`' dt bulk).
//!
//! # The ledger
//! A node keeps its velocity when it takes mass, so the kinetic energy grows by
//! $\tfrac12\Delta m\,|\mathbf v|^2$ with no force doing work: that is booked as supplied
//! energy, `mass_scaling_J` in `energy.csv` (with the half-step velocity
//! $\mathbf v_{n-1/2}$ of the step that adds it; the leapfrog ledger's kinetic energy takes
//! $\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$, which differs by $O(\Delta t)$ of a small
//! term). With it the balance closes as without scaling.
//!
//! # Where the mass goes
//! The added mass lives in the hex's corner mass. When the hex erodes its corner mass
//! leaves its nodes, added mass and all, with its kinetic energy booked as eroded (as any
//! eroded hex's): `added_mass_kg` in `energy.csv` and `run.json` is the added mass still in
//! live hexes, beside the largest any hex took and the count of live hexes that carry
//! some. A bound, `time.mass_scaling_max_share` of the ice's mass (default 5%), stops the
//! run with an error naming the time and the share: added mass never grows silently.

use super::*;

impl Model {
    /// The target's $\omega^2$ of the stable-step formula, or infinity without scaling.
    pub(super) fn scale_w2(&self) -> Real {
        match self.scaling.target {
            Some(t) => (2.0 * self.options.dt_safety / t).powi(2),
            None => Real::INFINITY,
        }
    }

    /// Scale the hexes the bulk pass flagged (see the module's doc), in hex order, and
    /// fold their new frequencies into `pass`.
    pub(super) fn scale_masses(&mut self, pass: &mut Pass) -> Result<(), SolveError> {
        let target = self.scale_w2();
        let ties = self.cohesive.as_ref().is_some_and(|c| c.ties.is_some());
        for e in 0..self.hexes.state.len() {
            if self.hexes.state[e].flag != FLAG_SCALE {
                continue;
            }
            self.hexes.state[e].flag = FLAG_NONE;
            let c = self.hexes.consts[e];
            let w2 = self.hexes.state[e].omega2 * c.detached + c.omega2_cohesive;
            let s = w2 / target;
            if !(s > 1.0) {
                continue;
            }
            let base = self.material.density * c.volume0 / 8.0;
            let was_scaled = c.corner_mass > base;
            let dm = (s - 1.0) * c.corner_mass;
            for &n in &self.hexes.conn[e] {
                let n = n as usize;
                let v = self.nodes.v[n];
                self.scaling.energy += 0.5 * dm * crate::math::dot(v, v);
                self.nodes.mass[n] += dm;
                self.scaling.added_node[n] += dm;
            }
            if let Some(t) = self.cohesive.as_mut().and_then(|c| c.ties.as_mut()) {
                for &n in &self.hexes.conn[e] {
                    t.refresh_mass(n, &self.nodes.mass);
                }
            }
            let hc = &mut self.hexes.consts[e];
            hc.corner_mass *= s;
            hc.density *= s;
            hc.wave_speed /= s.sqrt();
            hc.omega2_cohesive /= s;
            hc.dt0 *= s.sqrt();
            self.hexes.state[e].omega2 /= s;
            self.scaling.added_mass += 8.0 * dm;
            self.scaling.max_added_mass = self
                .scaling
                .max_added_mass
                .max(8.0 * (self.hexes.consts[e].corner_mass - base));
            if !was_scaled {
                self.scaling.scaled_hexes += 1;
            }
            if ties {
                // The groups' masses changed: the loose factors and springs of the hexes at
                // its corners follow them.
                self.refresh_at_corners(e, pass);
            }
            pass.fold(&self.hexes.state[e], &self.hexes.consts[e], e);
        }
        let share = self.scaling.added_mass / self.scaling.ice_mass;
        if share > self.options.mass_scaling_max_share {
            return Err(SolveError::MassScaling {
                time: self.clock.time,
                step: self.clock.step,
                share,
                limit: self.options.mass_scaling_max_share,
                hexes: self.scaling.scaled_hexes,
            });
        }
        Ok(())
    }

    /// An eroded hex takes its added mass with it (see the module's doc).
    pub(super) fn unscale_eroded(&mut self, e: usize) {
        let c = &self.hexes.consts[e];
        let base = self.material.density * c.volume0 / 8.0;
        if c.corner_mass > base {
            let added = c.corner_mass - base;
            for &n in &self.hexes.conn[e] {
                let a = &mut self.scaling.added_node[n as usize];
                *a = (*a - added).max(0.0);
            }
            self.scaling.added_mass -= 8.0 * added;
            self.scaling.scaled_hexes = self.scaling.scaled_hexes.saturating_sub(1);
            if self.scaling.scaled_hexes == 0 {
                self.scaling.added_mass = 0.0;
            }
        }
    }

    /// Whether every node's mass is its live hexes' corner masses (to a part in $10^9$):
    /// a state without added mass beyond the hexes' own.
    pub(crate) fn masses_are_the_hexes(&self) -> bool {
        let mut sum = vec![0.0; self.nodes.mass.len()];
        for (e, nodes) in self.hexes.conn.iter().enumerate() {
            if self.hexes.state[e].alive {
                for &n in nodes {
                    sum[n as usize] += self.hexes.consts[e].corner_mass;
                }
            }
        }
        self.nodes
            .mass
            .iter()
            .zip(&sum)
            .all(|(&m, &s)| (m - s).abs() <= 1e-9 * m.max(s))
    }
}
