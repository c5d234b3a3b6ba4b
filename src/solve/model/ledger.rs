//! The energy ledger of the model (SPEC §8) and the run's health beside it.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::io::{Column, Num};

impl Model {
    pub(super) fn kinetic_energy_plain(&mut self) -> Real {
        let mass = &self.nodes.mass;
        let v = &self.nodes.v;
        let s = &mut self.scratch[..v.len()];
        s.par_iter_mut().enumerate().for_each(|(i, k)| {
            let w = v[i];
            *k = 0.5 * mass[i] * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        });
        det_sum(s, &mut self.chunk_sums)
    }

    /// What shows a run's health now, beside its ledger (the columns after the ledger's in
    /// `energy.csv`): the step about to be taken, the steps so far, the live hexes and
    /// cohesive elements, and the contacts of the last evaluation.
    pub fn health(&self) -> Health {
        Health {
            dt: self.clock.dt,
            steps: self.clock.step,
            live_hexes: self.hexes.state.len() as u64 - self.counters.eroded_hexes,
            live_cohesive: self.cohesive.as_ref().map_or(0, |c| c.count as u64)
                - self.counters.deleted_cohesive,
            contact_nodes: self.counters.contact_active,
            ice_contact_pairs: self.counters.ice_contact_active,
            activated_cohesive: self.cohesive.as_ref().map_or(0, |c| c.activated().0),
            sleeping_hexes: self.sleeping_hexes() as u64,
        }
    }

    /// The energy ledger at the current time. Costs one pass over nodes and elements.
    ///
    /// Between steps only $\mathbf v_{n+1/2}$ is at hand, so the kinetic energy here is
    /// $\frac12 m v_{n+1/2}^2$; the ledger of [`Model::step_with_ledger`] uses the product
    /// form that leapfrog conserves.
    pub fn ledger(&mut self) -> Ledger {
        let kinetic = self.kinetic_energy_plain();
        // The steps keep the cohesive stored energy for their own ledgers only.
        if let Some(coh) = &mut self.cohesive {
            let stored = &mut self.scratch[..coh.state.len()];
            let (coh_ref, x) = (&*coh, &self.nodes.x);
            stored
                .par_iter_mut()
                .enumerate()
                .for_each(|(q, o)| *o = coh_ref.stored_energy(x, q));
            // A deleted element keeps the energy it held when it went (booked as eroded).
            for (s, &e) in coh.state.iter_mut().zip(stored.iter()) {
                if s.alive {
                    s.stored = e;
                }
            }
        }
        self.ledger_with_kinetic_at(kinetic, false)
    }

    pub(super) fn ledger_with_kinetic_at(&mut self, kinetic: Real, shifted: bool) -> Ledger {
        let mat = self.material;
        let n = self.hexes.state.len();
        let s = &mut self.scratch[..n];
        let hex = &self.hexes.state;
        let sum =
            |s: &mut [Real], chunks: &mut Vec<Real>, f: &(dyn Fn(&HexState) -> Real + Sync)| {
                s.par_iter_mut()
                    .zip(hex.par_iter())
                    .for_each(|(o, h)| *o = f(h));
                det_sum(s, chunks)
            };
        let gauss = &self.hexes.gauss;
        s.par_iter_mut().enumerate().for_each(|(e, o)| {
            *o = hex_elastic_energy(&mat, &hex[e], gauss.get(e));
        });
        let elastic_bulk = det_sum(s, &mut self.chunk_sums);
        let plastic = sum(s, &mut self.chunk_sums, &|h| h.plastic);
        let hourglass = sum(s, &mut self.chunk_sums, &|h| h.hourglass);
        let bulk_viscosity = sum(s, &mut self.chunk_sums, &|h| h.viscous);
        let (mut elastic_cohesive, mut fracture, mut released) = (0.0, 0.0, 0.0);
        if let Some(coh) = &self.cohesive {
            let m = coh.state.len();
            let s = &mut self.scratch[..m];
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = if c.alive { c.stored } else { 0.0 });
            elastic_cohesive = det_sum(s, &mut self.chunk_sums);
            // What separated elements held when they were deleted.
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = if c.alive { 0.0 } else { c.stored });
            released = det_sum(s, &mut self.chunk_sums);
            s.par_iter_mut()
                .zip(coh.state.par_iter())
                .for_each(|(o, c)| *o = c.dissipated);
            fracture = det_sum(s, &mut self.chunk_sums);
        }
        // Gravity: work = sum m g . (x - x0) over live mass, plus what left with erosion.
        let mut gravity_work = self.books.gravity_work_eroded;
        if self.effects.gravity {
            let g = self.options.gravity;
            let nn = self.nodes.x.len();
            let s = &mut self.scratch[..nn];
            let (x, x0, v, mass) = (
                &self.nodes.x,
                &self.nodes.x0,
                &self.nodes.v,
                &self.nodes.mass,
            );
            let dt = self.clock.dt;
            s.par_iter_mut().enumerate().for_each(|(i, o)| {
                let mut xi = x[i];
                if shifted {
                    for k in 0..3 {
                        xi[k] -= dt * v[i][k];
                    }
                }
                *o = mass[i] * crate::math::dot(g, crate::math::sub(xi, x0[i]));
            });
            gravity_work += det_sum(s, &mut self.chunk_sums);
        }
        Ledger {
            time: self.clock.time,
            kinetic,
            elastic_bulk,
            elastic_cohesive,
            plastic,
            fracture,
            hourglass,
            bulk_viscosity,
            friction: self.books.friction_energy,
            contact: self.books.contact_energy
                + self.contacts.ice.as_ref().map_or(0.0, |c| c.stored),
            eroded: self.books.eroded_energy + released,
            slept: self.sleep.as_ref().map_or(0.0, |s| s.slept),
            // With extrinsic fracture, the energy booked at the cuts (`model::extrinsic`).
            external_work: self.books.external_work
                + gravity_work
                + self.books.propeller_work
                + self.cohesive.as_ref().map_or(0.0, |c| c.activated().1),
            initial: self.books.initial_energy,
            added_mass: self.scaling.added_mass,
            mass_scaling: self.scaling.energy,
            contact_stiffening: self.books.contact_stiffening,
            added_mass_share: self.scaling.added_mass
                / self.scaling.ice_mass.max(Real::MIN_POSITIVE),
            scaled_hexes: self.scaling.scaled_hexes,
        }
    }
}

/// A run's state at an output time beyond its energies (see [`Model::health`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Health {
    pub dt: Real,
    pub steps: u64,
    pub live_hexes: u64,
    pub live_cohesive: u64,
    pub contact_nodes: u64,
    pub ice_contact_pairs: u64,
    /// Extrinsic fracture: faces activated so far (the intact ones are the live cohesive
    /// faces less the activated ones still alive).
    pub activated_cohesive: u64,
    /// Hexes asleep (`numerics.sleep`; 0 without).
    pub sleeping_hexes: u64,
}

impl Health {
    /// `energy.csv`'s health columns, after the ledger's ([`HEALTH_COLUMNS`]).
    pub fn csv_header() -> String {
        crate::io::header(&HEALTH_COLUMNS)
    }

    pub fn csv_row(&self) -> String {
        crate::io::row(&HEALTH_COLUMNS, self)
    }
}

const fn count(name: &'static str, get: fn(&Health) -> f64) -> Column<Health> {
    Column {
        name,
        unit: "1",
        format: Num::Count,
        get,
    }
}

/// `energy.csv`'s columns of the run's health, in order, after the ledger's
/// (`solve::energy::LEDGER_COLUMNS`).
pub const HEALTH_COLUMNS: [Column<Health>; 8] = [
    Column {
        name: "dt_s",
        unit: "s",
        format: Num::Sci(6),
        get: |h| h.dt,
    },
    count("steps", |h| h.steps as f64),
    count("live_hexes", |h| h.live_hexes as f64),
    count("live_cohesive", |h| h.live_cohesive as f64),
    count("contact_nodes", |h| h.contact_nodes as f64),
    count("ice_contact_pairs", |h| h.ice_contact_pairs as f64),
    count("activated_cohesive", |h| h.activated_cohesive as f64),
    count("sleeping_hexes", |h| h.sleeping_hexes as f64),
];
