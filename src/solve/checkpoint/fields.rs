//! The checkpoint's one list of fields, section by section: the writer and the reader
//! both walk it ([`walk`]), so a field is named once. Each part is destructured without
//! `..`: a field added to a part does not compile here until it is listed, or marked as
//! rebuilt from the scene (`_`). `tests/inputs/checkpoint.rs` checks that a model read
//! back is the written one, field by field.

use super::{Schedule, Walk};
use crate::solve::contact::ContactState;
use crate::solve::full::GaussPoint;
use crate::solve::model::{
    Books, Clock, CohState, Counters, HexConst, HexState, Hexes, MassScaling, Model, Nodes,
};

/// What the reader sets after the walk, in this order: the state that restoring rebuilds
/// derived data from (held nodes, tied groups, the thin estimate, the skip flags, the
/// face points' free faces).
pub(super) struct Restore {
    reading: bool,
    sleep: Option<(Vec<bool>, f64, f64)>,
    thin: (Vec<f64>, Vec<u32>),
    face_points: Option<FacePointState>,
}

struct FacePointState {
    state: ContactState,
    flag: Vec<u8>,
    offset: Vec<f64>,
}

impl Restore {
    /// After a read: the derived data from the state read. Err names what is out of range.
    pub(super) fn apply(self, model: &mut Model) -> Result<(), String> {
        if !self.reading {
            return Ok(());
        }
        let ne = model.hex_count();
        let (factors, queue) = self.thin;
        if !(factors.is_empty() || factors.len() == ne) {
            return Err("field thin.factors: not one per hex".into());
        }
        if queue.iter().any(|&e| e as usize >= ne) {
            return Err("field thin.queue: a hex out of range".into());
        }
        if let Some((asleep, next, slept)) = self.sleep {
            model.restore_sleep(&asleep, next, slept);
        }
        model.rebuild_extrinsic();
        if factors.is_empty() {
            model.rebuild_thin();
        } else {
            model.restore_thin(&factors, &queue);
        }
        model.refresh_sleep_skips();
        if let Some(fp) = self.face_points {
            let s = fp.state;
            model.restore_face_points(s.nodes, s.tangential, fp.flag, fp.offset, s.next_rebuild);
        }
        Ok(())
    }
}

/// Walk every field of the model and the schedule, section by section.
pub(super) fn walk<W: Walk>(w: &mut W, model: &mut Model, schedule: &mut Schedule) -> Restore {
    w.section("schedule");
    let Schedule {
        next_output,
        next_field,
        next_checkpoint,
    } = schedule;
    w.value("next_output", next_output);
    w.value("next_field", next_field);
    w.value("next_checkpoint", next_checkpoint);
    clock(w, &mut model.clock);
    books(w, &mut model.books);
    counters(w, &mut model.counters);
    nodes(w, &mut model.nodes);
    hexes(w, &mut model.hexes);
    scaling(w, &mut model.scaling);
    cohesive(w, model);
    contacts(w, model);
    let sleep = sleep(w, model);
    let thin = thin(w, model);
    let face_points = face_points(w, model);
    Restore {
        reading: w.reading(),
        sleep,
        thin,
        face_points,
    }
}

fn clock<W: Walk>(w: &mut W, c: &mut Clock) {
    w.section("clock");
    let Clock {
        time,
        step,
        dt_prev,
        dt_prev2,
        dt,
        dt_element,
    } = c;
    w.value("time", time);
    w.value("step", step);
    w.value("dt_prev", dt_prev);
    w.value("dt_prev2", dt_prev2);
    w.value("dt", dt);
    w.value("dt_element", dt_element);
}

fn books<W: Walk>(w: &mut W, b: &mut Books) {
    w.section("books");
    let Books {
        initial_energy,
        external_work,
        eroded_energy,
        gravity_work_eroded,
        friction_energy,
        propeller_work,
        contact_energy,
        contact_stiffening,
    } = b;
    w.value("initial_energy", initial_energy);
    w.value("external_work", external_work);
    w.value("eroded_energy", eroded_energy);
    w.value("gravity_work_eroded", gravity_work_eroded);
    w.value("friction_energy", friction_energy);
    w.value("propeller_work", propeller_work);
    w.value("contact_energy", contact_energy);
    w.value("contact_stiffening", contact_stiffening);
}

/// The counters that are state (what erosion and deletion did); the stage timers and
/// call counts are this process's.
fn counters<W: Walk>(w: &mut W, c: &mut Counters) {
    w.section("counters");
    w.value("eroded_hexes", &mut c.eroded_hexes);
    w.value("eroded_failed", &mut c.eroded_failed);
    w.value("eroded_inverted", &mut c.eroded_inverted);
    w.value("eroded_dt", &mut c.eroded_dt);
    w.value("deleted_cohesive", &mut c.deleted_cohesive);
}

fn nodes<W: Walk>(w: &mut W, n: &mut Nodes) {
    w.section("nodes");
    let Nodes {
        x,
        v,
        mass,
        // From the scene: the mesh, the boundary conditions (and sleeping ice's, from the
        // sleep section), the count; the forces are each step's.
        x0: _,
        f: _,
        bc: _,
        prescribed: _,
        total: _,
    } = n;
    w.column("x", x, |p| p);
    w.column("v", v, |p| p);
    w.column("mass", mass, |m| m);
}

fn hexes<W: Walk>(w: &mut W, h: &mut Hexes) {
    w.section("hexes");
    let Hexes {
        state,
        consts,
        gauss,
        // From the scene: the mesh; the corner forces are each step's.
        conn: _,
        disjoint: _,
        corner_f: _,
        node_corner_start: _,
        node_corners: _,
    } = h;
    hex_state(w, state);
    hex_consts(w, consts);
    let points = gauss.as_flattened_mut();
    let _all = |g: GaussPoint| {
        let GaussPoint {
            stress: _,
            eps_p: _,
            volume: _,
        } = g;
    };
    w.column("gauss_stress", points, |g| &mut g.stress);
    w.column("gauss_eps_p", points, |g| &mut g.eps_p);
    w.column("gauss_volume", points, |g| &mut g.volume);
}

fn hex_state<W: Walk>(w: &mut W, s: &mut [HexState]) {
    let _all = |h: HexState| {
        let HexState {
            stress: _,
            eps_p: _,
            volume: _,
            plastic: _,
            hourglass: _,
            viscous: _,
            omega2: _,
            hg_force: _,
            hg_power: _,
            bv_qv: _,
            bv_ev: _,
            alive: _,
            flag: _,
        } = h;
    };
    w.column("stress", s, |h| &mut h.stress);
    w.column("eps_p", s, |h| &mut h.eps_p);
    w.column("volume", s, |h| &mut h.volume);
    w.column("plastic", s, |h| &mut h.plastic);
    w.column("hourglass", s, |h| &mut h.hourglass);
    w.column("viscous", s, |h| &mut h.viscous);
    w.column("omega2", s, |h| &mut h.omega2);
    w.column("hg_force", s, |h| &mut h.hg_force);
    w.column("hg_power", s, |h| &mut h.hg_power);
    w.column("bv_qv", s, |h| &mut h.bv_qv);
    w.column("bv_ev", s, |h| &mut h.bv_ev);
    w.column("alive", s, |h| &mut h.alive);
    w.column("flag", s, |h| &mut h.flag);
}

/// The constants that mass scaling changes as a hex takes mass; the thin and loose
/// factors come with the thin section, the initial volumes from the mesh.
fn hex_consts<W: Walk>(w: &mut W, c: &mut [HexConst]) {
    let _all = |c: HexConst| {
        let HexConst {
            corner_mass: _,
            density: _,
            wave_speed: _,
            omega2_cohesive: _,
            dt0: _,
            detached: _,
            thin: _,
            volume0: _,
            cbrt_volume0: _,
        } = c;
    };
    w.column("corner_mass", c, |c| &mut c.corner_mass);
    w.column("density", c, |c| &mut c.density);
    w.column("wave_speed", c, |c| &mut c.wave_speed);
    w.column("omega2_cohesive", c, |c| &mut c.omega2_cohesive);
    w.column("dt0", c, |c| &mut c.dt0);
}

fn scaling<W: Walk>(w: &mut W, s: &mut MassScaling) {
    w.section("scaling");
    let MassScaling {
        added_mass,
        max_added_mass,
        scaled_hexes,
        energy,
        added_node,
        // From the scene and the build.
        target: _,
        ice_mass: _,
    } = s;
    w.value("added_mass", added_mass);
    w.value("max_added_mass", max_added_mass);
    w.value("scaled_hexes", scaled_hexes);
    w.value("energy", energy);
    w.column("added_node", added_node, |m| m);
}

fn cohesive<W: Walk>(w: &mut W, model: &mut Model) {
    let Some(c) = &mut model.cohesive else {
        return;
    };
    w.section("cohesive");
    let _all = |s: CohState| {
        let CohState {
            damage: _,
            release: _,
            dissipated: _,
            stored: _,
            alive: _,
            active: _,
            shift: _,
        } = s;
    };
    let s = &mut c.state;
    w.column("damage", s, |c| &mut c.damage);
    w.column("release", s, |c| &mut c.release);
    w.column("dissipated", s, |c| &mut c.dissipated);
    w.column("stored", s, |c| &mut c.stored);
    w.column("alive", s, |c| &mut c.alive);
    w.column("active", s, |c| &mut c.active);
    w.column("shift", s, |c| &mut c.shift);
    // Extrinsic fracture's activations so far (the active list and the tied groups are
    // rebuilt from the faces' states).
    let (mut count, mut energy) = c.activated();
    w.value("activated", &mut count);
    w.value("activation_energy", &mut energy);
    c.set_activated(count, energy);
}

/// A contact's candidates and stick forces (its hits are each evaluation's).
fn contact_state<W: Walk>(w: &mut W, c: &mut ContactState) {
    w.list("nodes", &mut c.nodes);
    w.list("tangential", &mut c.tangential);
    w.list("penalty", &mut c.penalty);
    w.value("next_rebuild", &mut c.next_rebuild);
    if w.reading() {
        c.tangential.resize(c.nodes.len(), [0.0; 3]);
        c.penalty.resize(c.nodes.len(), [0.0; 2]);
        c.hits = vec![Default::default(); c.nodes.len()];
    }
}

fn contacts<W: Walk>(w: &mut W, model: &mut Model) {
    if let Some(c) = &mut model.contacts.propeller_state {
        w.section("contact");
        contact_state(w, c);
        // The loads' impulse since the last loads.csv row, and its time.
        w.column("load_sum", &mut c.load_sum, |l| l);
        w.value("load_time", &mut c.load_time);
    }
    if let Some(c) = &mut model.contacts.ice {
        w.section("ice_contact");
        w.list("pairs", &mut c.pairs);
        w.list("tangential", &mut c.tangential);
        if w.reading() {
            c.tangential.resize(c.pairs.len(), [0.0; 3]);
            c.hits = vec![Default::default(); c.pairs.len()];
        }
        // Each pair's face, remembered while the contact lasts, and the penetration it
        // carries to another face.
        w.column("active", &mut c.hits, |h| &mut h.active);
        w.column("face", &mut c.hits, |h| &mut h.face);
        w.column("offset", &mut c.hits, |h| &mut h.offset);
        w.column("depth", &mut c.hits, |h| &mut h.depth);
        // Each pair's penalty stiffness, for the energy its stiffening supplies next step.
        w.column("k", &mut c.hits, |h| &mut h.k);
        w.value("speed_bound", &mut c.speed_bound);
        w.value("travel", &mut c.travel);
        w.value("stale", &mut c.stale);
        w.value("rebuilds", &mut c.rebuilds);
        w.value("topology", &mut c.topology);
        w.value("after_sleep", &mut c.after_sleep);
    }
}

/// Sleeping ice: which hexes sleep (the held nodes follow from them).
fn sleep<W: Walk>(w: &mut W, model: &mut Model) -> Option<(Vec<bool>, f64, f64)> {
    let s = model.sleep.as_mut()?;
    let (mut asleep, mut next, mut slept) = (s.asleep.clone(), s.next, s.slept);
    w.section("sleep");
    w.column("asleep", &mut asleep, |a| a);
    w.value("next", &mut next);
    w.value("slept", &mut slept);
    // The run's statistics of its rebuilds (its summary reports them).
    w.value("rebuilds", &mut s.rebuilds);
    w.value("min_sleeping", &mut s.min_sleeping);
    Some((asleep, next, slept))
}

/// The thin estimate's factors and queue (`model::thin`: a hex waiting for its patch has
/// its bound); both empty without the estimate.
fn thin<W: Walk>(w: &mut W, model: &mut Model) -> (Vec<f64>, Vec<u32>) {
    let (mut factors, mut queue) = model.thin_state();
    w.section("thin");
    w.list("factors", &mut factors);
    w.list("queue", &mut queue);
    (factors, queue)
}

/// The face points: their candidates and stick forces, each point's flag and offset, and
/// when the candidates are rebuilt next (the free faces and masses follow from the model).
fn face_points<W: Walk>(w: &mut W, model: &mut Model) -> Option<FacePointState> {
    let fp = model.contacts.face_points.as_ref()?;
    let mut state = ContactState::default();
    state.nodes = fp.state.nodes.clone();
    state.tangential = fp.state.tangential.clone();
    state.next_rebuild = fp.state.next_rebuild;
    let mut s = FacePointState {
        state,
        flag: fp.flag.clone(),
        offset: fp.offset.clone(),
    };
    w.section("face_points");
    contact_state(w, &mut s.state);
    w.column("flag", &mut s.flag, |f| f);
    w.column("offset", &mut s.offset, |o| o);
    Some(s)
}
