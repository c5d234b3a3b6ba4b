//! The model as seen from outside the crate: read access to its state, and write access
//! that cannot change an array's length (a `&mut [T]` cannot grow or shrink), so that the
//! lengths the unchecked kernels rely on stay private invariants. Set-up goes through
//! [`Model::fix_nodes`], [`Model::prescribe_velocity`], [`Model::set_velocity`],
//! [`Model::add_propeller`] and [`Model::add_ice_contact`].

use super::*;
use crate::solve::contact::{ContactState, Propeller};
use crate::solve::ice_contact::IceContact;

impl Model {
    /// The effects the model was built with.
    pub fn effects(&self) -> &Effects {
        &self.effects
    }

    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// The bulk law (elastic without `crushing`).
    pub fn material(&self) -> &BulkMaterial {
        &self.material
    }

    /// Node positions at t = 0 and now (m), velocities at t_{n-1/2} (m/s), lumped masses
    /// (kg, mass scaling included).
    pub fn x0(&self) -> &[Vec3] {
        &self.nodes.x0
    }

    pub fn x(&self) -> &[Vec3] {
        &self.nodes.x
    }

    pub fn x_mut(&mut self) -> &mut [Vec3] {
        &mut self.nodes.x
    }

    pub fn v(&self) -> &[Vec3] {
        &self.nodes.v
    }

    pub fn v_mut(&mut self) -> &mut [Vec3] {
        &mut self.nodes.v
    }

    /// The nodal forces of the last step (N): internal, cohesive and contact, before the
    /// node pass divides them by the masses (not kept for the nodes that sleeping ice
    /// holds).
    pub fn forces(&self) -> &[Vec3] {
        &self.nodes.f
    }

    pub fn mass(&self) -> &[Real] {
        &self.nodes.mass
    }

    /// The prescribed velocities: (node, velocity, component mask).
    pub fn prescribed(&self) -> &[(u32, Vec3, [bool; 3])] {
        &self.nodes.prescribed
    }

    /// Change prescribed velocities in place (a ramp, say); add nodes with
    /// [`Model::prescribe_velocity`].
    pub fn prescribed_mut(&mut self) -> &mut [(u32, Vec3, [bool; 3])] {
        &mut self.nodes.prescribed
    }

    /// Whether every node belongs to exactly one hex (the fractured mesh).
    pub fn disjoint(&self) -> bool {
        self.hexes.disjoint
    }

    /// Each hex's state, and its constants.
    pub fn hex(&self) -> &[HexState] {
        &self.hexes.state
    }

    pub fn hex_mut(&mut self) -> &mut [HexState] {
        &mut self.hexes.state
    }

    pub fn hex_const(&self) -> &[HexConst] {
        &self.hexes.consts
    }

    /// With the fully integrated element, each hex's Gauss points (empty otherwise).
    pub fn gauss(&self) -> &[[GaussPoint; 8]] {
        &self.hexes.gauss
    }

    /// The cohesive elements (with `fracture`).
    pub fn cohesive(&self) -> Option<&CohesiveModel> {
        self.cohesive.as_ref()
    }

    /// Mutable cohesive elements: their state's length is checked before every pass.
    pub fn cohesive_mut(&mut self) -> Option<&mut CohesiveModel> {
        self.cohesive.as_mut()
    }

    /// The rigid propeller and its contact state (with `propeller_contact`).
    pub fn propeller(&self) -> Option<&Propeller> {
        self.contacts.propeller.as_ref()
    }

    /// The face points' contact (scene `contact.ice_face_points`): their hits this step,
    /// one per candidate point.
    pub fn face_point_contact(&self) -> Option<&ContactState> {
        self.contacts.face_points.as_ref().map(|f| &f.state)
    }

    pub fn contact(&self) -> Option<&ContactState> {
        self.contacts.propeller_state.as_ref()
    }

    /// The contact state, to take its mean loads ([`ContactState::take_mean_loads`]).
    pub fn contact_mut(&mut self) -> Option<&mut ContactState> {
        self.contacts.propeller_state.as_mut()
    }

    /// Ice-ice contact (with `ice_ice_contact`).
    pub fn ice_contact(&self) -> Option<&IceContact> {
        self.contacts.ice.as_ref()
    }

    /// Without fracture, with ice-ice contact: the hex across each face (`u32::MAX` for
    /// none).
    pub fn face_neighbours(&self) -> Option<&[[u32; 6]]> {
        self.contacts.face_neighbours.as_deref()
    }

    /// Cumulative friction dissipation and propeller work (J); penalty energy stored now.
    pub fn friction_energy(&self) -> Real {
        self.books.friction_energy
    }

    pub fn propeller_work(&self) -> Real {
        self.books.propeller_work
    }

    pub fn contact_energy(&self) -> Real {
        self.books.contact_energy
    }

    /// The time t_n (s) and the steps taken.
    pub fn time(&self) -> Real {
        self.clock.time
    }

    pub fn steps(&self) -> u64 {
        self.clock.step
    }

    /// Delta t_{n+1/2}, the step about to be taken, and Delta t_{n-1/2}, the last one (s).
    pub fn dt(&self) -> Real {
        self.clock.dt
    }

    pub fn dt_prev(&self) -> Real {
        self.clock.dt_prev
    }

    /// The hex that set the last time step.
    pub fn dt_element(&self) -> usize {
        self.clock.dt_element
    }

    /// Mass added by mass scaling in all and to one hex at most (kg).
    pub fn added_mass(&self) -> Real {
        self.scaling.added_mass
    }

    pub fn max_added_mass(&self) -> Real {
        self.scaling.max_added_mass
    }

    /// Mass scaling's target step, if it is on (`model::mass_scaling`).
    pub fn mass_scaling_target(&self) -> Option<Real> {
        self.scaling.target
    }

    /// The ice's mass at the build (kg).
    pub fn ice_mass(&self) -> Real {
        self.scaling.ice_mass
    }

    /// Live hexes that carry added mass.
    pub fn scaled_hexes(&self) -> u64 {
        self.scaling.scaled_hexes
    }

    /// The kinetic energy the added mass was given (J, supplied in the ledger).
    pub fn mass_scaling_energy(&self) -> Real {
        self.scaling.energy
    }

    /// Stage times and event counts.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    pub fn counters_mut(&mut self) -> &mut Counters {
        &mut self.counters
    }
}
