//! The energy ledger (SPEC §8): every term in joules at one output time.
//!
//! Balance: $E_0 + W_{ext} = E_k + E_{el} + E_{coh} + D_p + D_f + D_{hg} + D_{bv} + D_\mu + E_{er}$,
//! with $E_0$ the kinetic energy at t = 0, $W_{ext}$ the work of prescribed motions, gravity
//! and the propeller, $E_k$ kinetic, $E_{el}$ and $E_{coh}$ the elastic energy stored in the
//! hexes and cohesive elements, $D_p$ plastic (crushing), $D_f$ fracture, $D_{hg}$
//! hourglass, $D_{bv}$ bulk-viscosity and $D_\mu$ friction dissipation, and $E_{er}$ the
//! energy that left with eroded elements, $E_{sl}$ the kinetic energy that nodes gave up
//! as they fell asleep (`numerics.sleep`, see `solve::model::sleep`; 0 without). The balance error is the difference of the two
//! sides over the larger of their magnitudes.

use serde::Serialize;

use crate::math::Real;

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Ledger {
    pub time: Real,
    pub kinetic: Real,
    pub elastic_bulk: Real,
    pub elastic_cohesive: Real,
    pub plastic: Real,
    pub fracture: Real,
    pub hourglass: Real,
    pub bulk_viscosity: Real,
    pub friction: Real,
    pub contact: Real,
    pub eroded: Real,
    /// Kinetic energy taken from nodes as they fell asleep (0 without sleeping).
    pub slept: Real,
    pub external_work: Real,
    pub initial: Real,
    /// Added mass of mass scaling, kg (0 without).
    pub added_mass: Real,
}

impl Ledger {
    /// Everything the system holds or has dissipated.
    pub fn accounted(&self) -> Real {
        self.kinetic
            + self.elastic_bulk
            + self.elastic_cohesive
            + self.plastic
            + self.fracture
            + self.hourglass
            + self.bulk_viscosity
            + self.friction
            + self.contact
            + self.eroded
            + self.slept
    }

    /// Internal energy: elastic + plastic + fracture (what hourglass energy is judged against).
    pub fn internal(&self) -> Real {
        self.elastic_bulk + self.elastic_cohesive + self.plastic + self.fracture
    }

    pub fn supplied(&self) -> Real {
        self.initial + self.external_work
    }

    /// Signed relative balance error.
    pub fn balance_error(&self) -> Real {
        let scale = self.supplied().abs().max(self.accounted().abs());
        if scale <= Real::MIN_POSITIVE {
            0.0
        } else {
            (self.accounted() - self.supplied()) / scale
        }
    }

    pub const CSV_HEADER: &'static str = "time_s,kinetic_J,elastic_bulk_J,elastic_cohesive_J,plastic_J,fracture_J,hourglass_J,bulk_viscosity_J,friction_J,contact_J,eroded_J,slept_J,external_work_J,initial_J,balance_error,added_mass_kg";

    pub fn csv_row(&self) -> String {
        format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{:.6e}",
            self.time,
            self.kinetic,
            self.elastic_bulk,
            self.elastic_cohesive,
            self.plastic,
            self.fracture,
            self.hourglass,
            self.bulk_viscosity,
            self.friction,
            self.contact,
            self.eroded,
            self.slept,
            self.external_work,
            self.initial,
            self.balance_error(),
            self.added_mass
        )
    }

    /// Warnings an analyst must see (SPEC §7): (kind, text).
    pub fn warnings(&self) -> Vec<(&'static str, String)> {
        let mut w = Vec::new();
        let internal = self.internal();
        if internal > 0.0 && self.hourglass > 0.1 * internal {
            w.push(("hourglass", format!(
                "t = {:.6} s: hourglass energy {:.3e} J is {:.0}% of the internal energy {:.3e} J (over 10%)",
                self.time,
                self.hourglass,
                100.0 * self.hourglass / internal,
                internal
            )));
        }
        if self.balance_error().abs() > 0.05 {
            w.push((
                "balance",
                format!(
                    "t = {:.6} s: energy balance error {:.1}% (over 5%)",
                    self.time,
                    100.0 * self.balance_error()
                ),
            ));
        }
        w
    }
}
