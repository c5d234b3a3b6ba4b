//! Step 3b and 3c: the glue to the propeller contact (`contact`) and the ice-ice contact
//! (`ice_contact`).
#![allow(clippy::needless_range_loop)]

use super::*;

impl Model {
    /// The step the contacts' penalties are scaled with: the one that led to the current
    /// positions ($\Delta t_{n-1/2}$), or before the first, the first.
    pub(super) fn penalty_dt(&self) -> Real {
        if self.clock.dt_prev > 0.0 {
            self.clock.dt_prev
        } else {
            self.clock.dt
        }
    }

    /// Step 3b: penalty contact with the propeller (positions x_n, time t_n).
    pub(super) fn contact_update(&mut self) {
        // Soft constraint with the current step (SPEC §6).
        let dt = self.penalty_dt();
        let (Some(prop), Some(state)) =
            (&self.contacts.propeller, &mut self.contacts.propeller_state)
        else {
            return;
        };
        if self.clock.step >= state.next_rebuild {
            // Nodes held by sleeping ice are out of reach (see `model::sleep`).
            let held = self.sleep.as_ref().map_or(&[][..], |s| &s.held_mask[..]);
            crate::solve::contact::rebuild_candidates(
                prop,
                state,
                &self.nodes.x,
                &self.nodes.mass,
                held,
                self.clock.time,
                dt,
                self.clock.step,
            );
        }
        let active = crate::solve::contact::propeller_contact(
            prop,
            state,
            &self.nodes.x,
            &self.nodes.v,
            &self.nodes.mass,
            &mut self.nodes.f,
            self.clock.time,
            dt,
            self.contacts.friction_mu,
        );
        let (mut stored, mut fric, mut work, mut stiffening) = (0.0, 0.0, 0.0, 0.0);
        for h in state.hits.iter().filter(|h| h.active) {
            stored += h.stored;
            fric += h.friction;
            work += h.work;
            stiffening += h.stiffening;
        }
        self.counters.contact_active = active as u64;
        self.books.contact_energy = stored;
        self.books.friction_energy += fric;
        self.books.propeller_work += work;
        self.books.contact_stiffening += stiffening;
        // Held for the step that the work is booked with.
        state.add_loads(prop, self.clock.time, dt);
        self.counters.contact_calls += 1;
    }

    /// Step 3c: ice-ice contact (positions x_n).
    pub(super) fn ice_contact_update(&mut self) {
        let dt = self.penalty_dt();
        let Some(ic) = &mut self.contacts.ice else {
            return;
        };
        let hex = &self.hexes.state;
        let alive = |e: usize| hex[e].alive;
        let coh = self.cohesive.as_ref();
        let nb = self.contacts.face_neighbours.as_deref();
        let free = |e: usize, f: usize| super::face_points::face_is_free(coh, nb, hex, e, f);
        // With fracture, node n's hex is n / 8 and its bonded neighbours are the other
        // sides of its cohesive faces. Without, nodes are shared: no crack faces.
        let shared_face = |n: usize, e: usize| -> Option<usize> {
            let c = coh?;
            let own = n / 8;
            c.hex_faces[own].iter().find_map(|&q| {
                if q == u32::MAX {
                    return None;
                }
                let [ha, hb] = c.hexes[q as usize];
                let axis = c.axis[q as usize] as usize;
                if ha as usize == e {
                    Some(2 * axis + 1)
                } else if hb as usize == e {
                    Some(2 * axis)
                } else {
                    None
                }
            })
        };
        // With sleeping ice, the nodes at rest until the next sleep rebuild: a held group
        // (or node) is a fixed one, stepped at velocity zero.
        let ties = coh.and_then(|c| c.ties.as_ref());
        let bc = &self.nodes.bc;
        let held = |n: usize| match ties {
            Some(t) => t.group_bc(n as u32).is_none_or(|b| b == NodeBc::Fixed),
            None => bc[n] == NodeBc::Fixed,
        };
        let view = crate::solve::ice_contact::IceView {
            x: &self.nodes.x,
            x0: &self.nodes.x0,
            v: &self.nodes.v,
            mass: &self.nodes.mass,
            conn: &self.hexes.conn,
            alive: &alive,
            free: &free,
            shared_face: &shared_face,
            disjoint: self.hexes.disjoint,
            held: self
                .sleep
                .is_some()
                .then_some(&held as &(dyn Fn(usize) -> bool + Sync)),
        };
        let topology = self.counters.eroded_hexes + self.counters.deleted_cohesive;
        if ic.stale || topology != ic.topology {
            ic.topology = topology;
            let surface_speed = self
                .contacts
                .propeller
                .as_ref()
                .map_or(0.0, |p| p.omega.abs() * p.radius + p.advance);
            ic.rebuild(&view, surface_speed);
            self.counters.ice_contact_rebuilds += 1;
        }
        let friction = ic.evaluate(&view, &mut self.nodes.f, dt);
        self.books.friction_energy += friction;
        self.books.contact_stiffening += ic.stiffening;
        self.counters.ice_contact_calls += 1;
        self.counters.ice_contact_pairs = ic.pairs.len() as u64;
        self.counters.ice_contact_active = ic.active as u64;
    }
}
