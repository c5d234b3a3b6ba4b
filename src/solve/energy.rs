//! The energy ledger (SPEC §8): every term in joules at one output time.
//!
//! Balance: $E_0 + W_{ext} = E_k + E_{el} + E_{coh} + D_p + D_f + D_{hg} + D_{bv} + D_\mu + E_{er}$,
//! with $E_0$ the kinetic energy at t = 0, $W_{ext}$ the work of prescribed motions, gravity
//! and the propeller, $E_k$ kinetic, $E_{el}$ and $E_{coh}$ the elastic energy stored in the
//! hexes and cohesive elements, $D_p$ plastic (crushing), $D_f$ fracture, $D_{hg}$
//! hourglass, $D_{bv}$ bulk-viscosity and $D_\mu$ friction dissipation, and $E_{er}$ the
//! energy that left with eroded elements, $E_{sl}$ the kinetic energy that nodes gave up
//! as they fell asleep (`numerics.sleep`, see `solve::model::sleep`; 0 without). With mass
//! scaling, the kinetic energy its added mass was given, $E_{ms}$, is supplied too (see
//! `solve::model::mass_scaling`), and so is the energy the contacts' penalties (the
//! propeller's and the ice-ice pairs') supply as their stiffness follows the step, $E_{ks}$
//! (`contact_stiffening_J`; see `solve::contact` and `solve::ice_contact`). The balance error is the difference of the two sides over the
//! larger of their magnitudes.

use serde::Serialize;

use crate::io::{Column, Num};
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
    /// Added mass of mass scaling still in live hexes, kg (0 without).
    pub added_mass: Real,
    /// The kinetic energy the added mass was given when it was added (supplied).
    pub mass_scaling: Real,
    /// The energy the contacts' penalties supplied as their stiffness followed the step
    /// (`solve::contact`, "The stiffness follows the step", and `solve::ice_contact`;
    /// supplied).
    pub contact_stiffening: Real,
    /// The added mass as a share of the ice's mass at the start, and the live hexes that
    /// carry some.
    pub added_mass_share: Real,
    pub scaled_hexes: u64,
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
        self.initial + self.external_work + self.mass_scaling + self.contact_stiffening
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

    /// `energy.csv`'s ledger columns ([`LEDGER_COLUMNS`]).
    pub fn csv_header() -> String {
        crate::io::header(&LEDGER_COLUMNS)
    }

    pub fn csv_row(&self) -> String {
        crate::io::row(&LEDGER_COLUMNS, self)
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
        if self.balance_error().abs() > BALANCE_LIMIT {
            w.push((
                "balance",
                format!(
                    "t = {:.6} s: energy balance error {:.1}% (over 5%): {:.3e} J accounted for against {:.3e} J supplied",
                    self.time,
                    100.0 * self.balance_error(),
                    self.accounted(),
                    self.supplied()
                ),
            ));
        }
        w
    }
}

const fn col(
    name: &'static str,
    unit: &'static str,
    format: Num,
    get: fn(&Ledger) -> f64,
) -> Column<Ledger> {
    Column {
        name,
        unit,
        format,
        get,
    }
}

/// `energy.csv`'s ledger columns, in order (the run's health follows them,
/// `model::Health`): the terms, what was supplied, the balance error and mass scaling's
/// books.
pub const LEDGER_COLUMNS: [Column<Ledger>; 20] = [
    col("time_s", "s", Num::Sci(9), |l| l.time),
    col("kinetic_J", "J", Num::Sci(9), |l| l.kinetic),
    col("elastic_bulk_J", "J", Num::Sci(9), |l| l.elastic_bulk),
    col("elastic_cohesive_J", "J", Num::Sci(9), |l| {
        l.elastic_cohesive
    }),
    col("plastic_J", "J", Num::Sci(9), |l| l.plastic),
    col("fracture_J", "J", Num::Sci(9), |l| l.fracture),
    col("hourglass_J", "J", Num::Sci(9), |l| l.hourglass),
    col("bulk_viscosity_J", "J", Num::Sci(9), |l| l.bulk_viscosity),
    col("friction_J", "J", Num::Sci(9), |l| l.friction),
    col("contact_J", "J", Num::Sci(9), |l| l.contact),
    col("eroded_J", "J", Num::Sci(9), |l| l.eroded),
    col("slept_J", "J", Num::Sci(9), |l| l.slept),
    col("external_work_J", "J", Num::Sci(9), |l| l.external_work),
    col("initial_J", "J", Num::Sci(9), |l| l.initial),
    col("balance_error", "1", Num::Sci(6), |l| l.balance_error()),
    col("added_mass_kg", "kg", Num::Sci(6), |l| l.added_mass),
    col("mass_scaling_J", "J", Num::Sci(9), |l| l.mass_scaling),
    col("added_mass_share", "1", Num::Sci(6), |l| l.added_mass_share),
    col("scaled_hexes", "1", Num::Count, |l| l.scaled_hexes as f64),
    col("contact_stiffening_J", "J", Num::Sci(9), |l| {
        l.contact_stiffening
    }),
];

/// The ledger's terms: what the system holds or has dissipated (columns 1 to 11 of
/// [`LEDGER_COLUMNS`]), summed against what was supplied.
pub const TERMS: std::ops::Range<usize> = 1..12;

/// The balance error a run warns about, as a fraction.
pub const BALANCE_LIMIT: Real = 0.05;

/// Which of a run's ledger warnings an analyst is shown: each kind once, the first time
/// it holds, except the balance, which must hold at two outputs in a row. At the
/// propeller's first touch the ledger holds micro-joules, and the work of the step that
/// finds a penetration is ahead of the penalty energy it stores (the step's work takes
/// the force at its end, k g^2 for a first depth g, where the spring stores k g^2 / 2):
/// -27% of 6 uJ on S1 of the model test's sheet, -0.2% at the next output, as the
/// energies grow past the lead. A drift does not shrink back, since every term is
/// cumulative. Shown once, the first touch hid any later drift.
#[derive(Debug, Default)]
pub struct Watch {
    shown: std::collections::BTreeSet<&'static str>,
    balance_over: u32,
}

impl Watch {
    /// The warnings to show at this output, each with its text.
    pub fn check(&mut self, ledger: &Ledger) -> Vec<String> {
        let mut out = Vec::new();
        let mut balance = false;
        for (kind, text) in ledger.warnings() {
            if kind == "balance" {
                balance = true;
                if self.balance_over < 1 {
                    continue;
                }
            }
            if self.shown.insert(kind) {
                out.push(text);
            }
        }
        self.balance_over = if balance { self.balance_over + 1 } else { 0 };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ledger at time t with `supplied` J of propeller work and `accounted` J kinetic.
    fn ledger(t: Real, supplied: Real, accounted: Real) -> Ledger {
        Ledger {
            time: t,
            external_work: supplied,
            kinetic: accounted,
            ..Default::default()
        }
    }

    #[test]
    fn a_balance_error_at_one_output_is_not_a_drift() {
        let mut watch = Watch::default();
        // The first touch: 27% short at one output, then within 0.2%.
        assert!(watch.check(&ledger(1.7e-3, 5.89e-6, 4.3e-6)).is_empty());
        assert!(watch.check(&ledger(1.8e-3, 3.6e-4, 3.592e-4)).is_empty());
        // A drift later in the run: over 5% at two outputs in a row is shown, once.
        assert!(watch.check(&ledger(0.10, 7.0, 6.5)).is_empty());
        let shown = watch.check(&ledger(0.11, 7.5, 6.9));
        assert_eq!(shown.len(), 1, "{shown:?}");
        assert!(
            shown[0].contains("-8.0%") && shown[0].contains("t = 0.110000 s"),
            "{}",
            shown[0]
        );
        assert!(watch.check(&ledger(0.12, 8.0, 7.0)).is_empty());
        // Hourglass energy over 10% of the internal energy is shown at once.
        let mut hg = ledger(0.13, 1.0, 0.9);
        hg.plastic = 0.05;
        hg.hourglass = 0.05;
        let shown = watch.check(&hg);
        assert_eq!(shown.len(), 1, "{shown:?}");
        assert!(shown[0].contains("hourglass"), "{}", shown[0]);
    }
}
