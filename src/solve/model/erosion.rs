//! Step 2, erosion: flagged hexes leave the model with their mass, their energy and
//! their cohesive faces (SPEC §4).
#![allow(clippy::needless_range_loop)]

use super::*;

pub const FLAG_NONE: u8 = 0;
pub const FLAG_FAILED: u8 = 1;
pub const FLAG_INVERTED: u8 = 2;
pub const FLAG_DT: u8 = 3;
pub const FLAG_NONFINITE: u8 = 4;
/// Not erosion: the hex takes mass (`model::mass_scaling`).
pub const FLAG_SCALE: u8 = 5;

/// An erosion is noted in the run's log once this many hexes have eroded, when it takes
/// more than this many times the mean eroded hex's energy.
const NOTE_AFTER: u64 = 20;
const NOTE_FACTOR: Real = 20.0;

impl Model {
    /// Step 2: remove flagged hexes (sequential; erosion is rare).
    pub(super) fn process_erosion(&mut self) -> Result<(), SolveError> {
        for e in 0..self.hexes.state.len() {
            let flag = self.hexes.state[e].flag;
            if flag == FLAG_NONE || flag == FLAG_SCALE {
                continue;
            }
            match flag {
                FLAG_NONFINITE => {
                    return Err(SolveError::NonFinite {
                        what: "hex",
                        index: e,
                        step: self.clock.step,
                        time: self.clock.time,
                    });
                }
                FLAG_INVERTED if !self.effects.erosion => {
                    return Err(SolveError::Inverted {
                        element: e,
                        volume: self.hexes.state[e].volume,
                        step: self.clock.step,
                        time: self.clock.time,
                    });
                }
                FLAG_INVERTED => self.counters.eroded_inverted += 1,
                FLAG_DT => self.counters.eroded_dt += 1,
                _ => self.counters.eroded_failed += 1,
            }
            self.erode_hex(e);
        }
        Ok(())
    }

    /// Delete hex `e`: its stored energy and the kinetic energy of its mass are booked as
    /// eroded, its nodal mass share leaves, its cohesive faces are removed.
    pub fn erode_hex(&mut self, e: usize) {
        let h = self.hexes.state[e];
        if !h.alive {
            return;
        }
        let before = (self.books.eroded_energy, self.counters.eroded_hexes);
        // The hex's step factor while it was alive (its cut below makes its corners empty).
        let loose_factor = self.hexes.consts[e].detached;
        let stored = hex_elastic_energy(&self.material, &h, self.hexes.gauss.get(e));
        self.books.eroded_energy += stored;
        let mut speed: Real = 0.0;
        for &n in &self.hexes.conn[e] {
            let v = self.nodes.v[n as usize];
            speed = speed.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
        }
        self.unscale_eroded(e);
        let dm = self.hexes.consts[e].corner_mass;
        let g = if self.effects.gravity {
            self.options.gravity
        } else {
            [0.0; 3]
        };
        for &n in &self.hexes.conn[e] {
            let n = n as usize;
            let v = self.nodes.v[n];
            let take = dm.min(self.nodes.mass[n]);
            self.books.eroded_energy += 0.5 * take * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            let du = crate::math::sub(self.nodes.x[n], self.nodes.x0[n]);
            self.books.gravity_work_eroded += take * crate::math::dot(g, du);
            self.nodes.mass[n] -= take;
            if self.nodes.mass[n] <= 1e-12 * dm {
                self.nodes.mass[n] = 0.0;
                self.nodes.v[n] = [0.0; 3];
            }
        }
        self.hexes.state[e].alive = false;
        self.hexes.state[e].flag = FLAG_NONE;
        self.hexes.state[e].stress = [0.0; 6];
        self.counters.eroded_hexes += 1;
        if let Some(coh) = &mut self.cohesive {
            for q in coh.hex_faces[e] {
                if q != u32::MAX && coh.state[q as usize].alive {
                    // The energy it holds now (the steps only keep it for the ledger's).
                    self.books.eroded_energy += coh.stored_energy(&self.nodes.x, q as usize);
                    let s = &mut coh.state[q as usize];
                    s.stored = 0.0;
                    s.alive = false;
                    self.counters.deleted_cohesive += 1;
                }
            }
        }
        self.recut_eroded(e);
        self.thin_after(&[e as u32], None);
        let taken = self.books.eroded_energy - before.0;
        let mean = before.0 / before.1.max(1) as Real;
        if before.1 >= NOTE_AFTER && taken > NOTE_FACTOR * mean {
            self.erosion_notes.push(format!(
                "hex {e} eroded at step {}, t = {:.6e} s ({}) with {taken:.3e} J, {:.0}x the mean eroded hex's: stored {stored:.3e} J, corner speeds up to {speed:.3} m/s, eps_p {:.3}, step factor of a loose hex {:.2}",
                self.clock.step,
                self.clock.time,
                match h.flag {
                    FLAG_INVERTED => "inverted",
                    FLAG_DT => "its step collapsed",
                    FLAG_FAILED => "failure strain",
                    _ => "deleted",
                },
                taken / mean.max(1e-300),
                h.eps_p,
                loose_factor,
            ));
        }
    }
}
