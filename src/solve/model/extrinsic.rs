//! Extrinsic fracture (`numerics.cohesive: extrinsic`, the default): an internal face is
//! not a cohesive element until the ice asks it to be one.
//!
//! # Before onset: one continuum
//! The hexes on the two sides of an intact face share its corners: the corner copies are
//! tied (`model::ties`), so the block steps as the plain mesh does, at the hexes' own
//! stable step, with no cohesive kernel and no cohesive compliance.
//!
//! # Activation
//! After the bulk pass of each step, a face whose two hexes are alive is activated when
//! the traction that their stress puts on it reaches the strength, by the quadratic
//! initiation criterion of SPEC §5:
//! $$\Big(\frac{\langle t_n\rangle}{T_0}\Big)^2 + \Big(\frac{t_s}{S_0}\Big)^2 \ge 1,\quad
//! \mathbf t = \tfrac12(\boldsymbol\sigma_a + \boldsymbol\sigma_b)\,\mathbf n,\;
//! t_n = \mathbf t\cdot\mathbf n,\; t_s = |\mathbf t - t_n\mathbf n|,$$
//! with $\boldsymbol\sigma$ each hex's volume-averaged Cauchy stress (the fully integrated
//! hex's mean over its Gauss points: the stress that its faces carry on average) and
//! $\mathbf n$ the face's current unit normal. A hex whose stress norm
//! $\|\boldsymbol\sigma\|_F$ is below $\min(T_0, S_0)$ cannot break any of its faces (the
//! criterion is at most $|\mathbf t|^2/\min(T_0,S_0)^2 \le \|\boldsymbol\sigma\|_F^2/\min^2$),
//! so only faces of hexes above it are looked at. Every face is judged from the state of
//! one step, and the activated faces are applied in face order, so the result is the same
//! for any number of threads.
//!
//! # After activation: the extrinsic law
//! An activated face is a cohesive element with the law of `solve::cohesive` (quadratic
//! onset, power-law mixed mode, linear softening, irreversible damage, unloading on the
//! damaged secant), with the penalty $K_n = \beta E/h$, $K_t = \beta G/h$
//! (`EXTRINSIC_STIFFNESS` $\beta$), and each pair's gap $\boldsymbol\Delta$ taken from a
//! pre-stretch $\mathbf s = [\langle t_n\rangle\mathbf n/K_n + (\mathbf t - t_n\mathbf n)/K_t]/\sqrt{\max(f, 1)}$
//! ($f$ the criterion's value: a step that overshoots the criterion, as a wave front
//! does, starts the face at its strength, not past it):
//! $\boldsymbol\psi = \boldsymbol\Delta + \mathbf s$. At activation $\boldsymbol\Delta = 0$, so the
//! face's traction is the activation traction (continuous in time) and it is at its onset:
//! from there it softens linearly to zero at full separation, and because the law's area
//! is $G_c$ whatever its stiffness, it dissipates $G_{IC}$ in pure mode I and $G_{IIC}$ in
//! pure mode II, as the intrinsic law. The penalty does not set the step (it is a quarter
//! of the hex's own stiffness across the face) and is the same in compression at any
//! damage, so closing an activated face brings back no stiff spring and no switch.
//! A pair whose two copies are still tied (a crack front inside a point's hexes) has no
//! gap: it takes no traction and no damage until its point is cut.
//! A compressive normal traction is not pre-stretched: the faces stay pressed together
//! through the compression penalty, which takes the pressure back within a few steps, at
//! a closure of $p h/(\beta E)$ (3.4 µm at 1 MPa on a 4.3 mm hex).
//! The pre-stretch is a fixed vector: a face that turns by an angle $\theta$ before it
//! separates carries its $|\mathbf s|$ (a micrometre or two) turned wrong by $\theta$, an
//! error of order $\theta\,T_0$ on a traction that is softening to zero anyway.
//!
//! # The step of a loose hex
//! The bulk step estimate $2/\omega$, $\omega = 2c/l$, is that of a hex among neighbours
//! that share its nodes. A hex cut loose on every side has only its own corner masses
//! $m$, and its breathing mode (every corner along its diagonal) is stiffer: its
//! $\omega^2$ is $r = 3K/(\lambda + 2G)$ times the estimate's (1.86 at $\nu$ = 0.3), and a
//! block fragmented at a 20 m/s impact blew up at the 0.9 safety factor. So each hex's
//! bulk $\omega^2$ is taken times $\max(1, r\,m/\bar M)$, $\bar M$ the mean mass of its
//! corners' groups: $r$ for a loose hex, 1 for a hex whose corners still carry the
//! neighbours' mass (an intact block's, at the rest of the block's step). Intrinsic
//! fracture never met this: its cohesive springs hold the step five times lower.
//!
//! # The ledger
//! The energy that a pair holds at the moment its copies come apart,
//! $\Psi(\boldsymbol\psi = \mathbf s)$, was not stored anywhere before: it is booked as
//! supplied, $W_{act}$, with the external work (measured against the work to break: at
//! most $T_0^2 h/(2\beta E) = 0.1$ J/m² against $G_{IC}$ = 30 J/m²). From then the kernel books
//! the stored energy and the dissipation as for intrinsic elements, so
//! $W_{act} + W_{bulk\to face} = \Psi + D_f$, and a face fully separated has
//! dissipated exactly $A\,G_c$. The cut's energy is taken as the difference of the
//! stored energies of every activated face at the cut points before and after the cut,
//! so a cut by erosion is booked the same way.

#![allow(clippy::needless_range_loop)]

use super::ties::{Cut, Ties};
use super::*;

/// No face.
const NONE: u32 = u32::MAX;
/// Hexes per chunk of the activation's parallel passes.
const CHUNK_HEX: usize = 1024;

/// The extrinsic state of the cohesive model.
#[derive(Debug, Clone)]
pub(crate) struct Extrinsic {
    /// Activated faces still alive, in face order: the cohesive pass's list.
    pub(crate) active: Vec<u32>,
    /// Per hex: above the stress that can break a face; bits of its faces to activate.
    hot: Vec<u8>,
    trip: Vec<u8>,
    /// Scratch of one activation: faces, their corner points, the faces at them.
    pending: Vec<u32>,
    points: Vec<u32>,
    affected: Vec<u32>,
    /// $W_{act}$ (J), and the faces activated so far.
    pub(crate) activation_energy: Real,
    pub(crate) activated: u64,
    t0: Real,
    s0: Real,
    /// $r = 3K/M$ (see "The step of a loose hex").
    loose: Real,
}

impl Extrinsic {
    pub(crate) fn new(ne: usize, m: &crate::scene::CohesiveMaterial, bulk: &BulkMaterial) -> Self {
        Extrinsic {
            active: Vec::new(),
            hot: vec![0; ne],
            trip: vec![0; ne],
            pending: Vec::new(),
            points: Vec::new(),
            affected: Vec::new(),
            activation_energy: 0.0,
            activated: 0,
            t0: m.tensile_strength,
            s0: m.shear_strength,
            loose: 3.0 * bulk.bulk / (bulk.lambda + 2.0 * bulk.shear),
        }
    }

    /// $\|\boldsymbol\sigma\|_F^2$ below which a hex breaks none of its faces.
    fn quiet2(&self) -> Real {
        self.t0.min(self.s0).powi(2)
    }
}

/// Squared Frobenius norm of a Voigt stress.
#[inline]
fn frobenius2(s: &Voigt) -> Real {
    s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])
}

/// The traction on face `q` from its hexes' mean stress, and its current unit normal
/// (from side a's corners: the diagonals' cross product, from a to b).
pub(crate) fn face_traction(
    coh: &CohesiveModel,
    hex: &[HexState],
    x: &[Vec3],
    q: usize,
) -> (Vec3, Vec3) {
    let [ha, hb] = coh.hexes[q];
    let (sa, sb) = (&hex[ha as usize].stress, &hex[hb as usize].stress);
    let s: Voigt = std::array::from_fn(|k| 0.5 * (sa[k] + sb[k]));
    let a = coh.side_a[q].map(|n| x[n as usize]);
    let d1 = crate::math::sub(a[2], a[0]);
    let d2 = crate::math::sub(a[3], a[1]);
    let c = crate::math::cross(d1, d2);
    let inv = 1.0 / crate::math::dot(c, c).sqrt();
    let n = c.map(|v| v * inv);
    // Voigt [xx, yy, zz, xy, yz, xz].
    let t = [
        s[0] * n[0] + s[3] * n[1] + s[5] * n[2],
        s[3] * n[0] + s[1] * n[1] + s[4] * n[2],
        s[5] * n[0] + s[4] * n[1] + s[2] * n[2],
    ];
    (t, n)
}

/// The initiation criterion's value f for a traction on a face of normal `n`, and the
/// pre-stretch it gives with `law`: the opening and shear parts of the traction taken
/// back onto the criterion's surface ($/\sqrt f$ when a step overshoots it, as a wave
/// front does in one step), over their penalties. A compressive normal part is not
/// pre-stretched: the faces stay pressed together through the compression penalty.
fn criterion(t: Vec3, n: Vec3, t0: Real, s0: Real, law: &CohesiveLaw) -> (Real, Vec3) {
    let tn = crate::math::dot(t, n);
    let ts = [0, 1, 2].map(|k| t[k] - tn * n[k]);
    let ts2 = crate::math::dot(ts, ts);
    let open = tn.max(0.0);
    let f = (open / t0).powi(2) + ts2 / (s0 * s0);
    let back = 1.0 / f.max(1.0).sqrt();
    let shift = [0, 1, 2].map(|k| back * (open * n[k] / law.k_n + ts[k] / law.k_t));
    (f, shift)
}

/// Face `q`'s two sides as the kernel takes them: side a's corners, and side b's moved by
/// the pre-stretch, or onto side a's where the two copies are still tied.
#[inline]
fn sides(coh: &CohesiveModel, ties: &Ties, x: &[Vec3], q: usize) -> ([Vec3; 4], [Vec3; 4]) {
    let s = coh.state[q].shift;
    let (mut xa, mut xb) = ([[0.0; 3]; 4], [[0.0; 3]; 4]);
    for p in 0..4 {
        let (a, b) = (coh.side_a[q][p], coh.side_b[q][p]);
        xa[p] = x[a as usize];
        xb[p] = if ties.tied(a, b) {
            xa[p]
        } else {
            let xb = x[b as usize];
            [xb[0] + s[0], xb[1] + s[1], xb[2] + s[2]]
        };
    }
    (xa, xb)
}

/// The energy that activated face `q` holds at positions `x` with its damage as it is
/// (the kernel's stored-energy formula, without the damage update).
pub(crate) fn stored_energy(coh: &CohesiveModel, ties: &Ties, x: &[Vec3], q: usize) -> Real {
    let st = &coh.state[q];
    if !st.alive || !st.active {
        return 0.0;
    }
    let law = &coh.laws[coh.axis[q] as usize];
    let ap = 0.25 * coh.area[q];
    let mut e = 0.0;
    for (p, (open2, closed2)) in pair_terms(coh, ties, x, q).into_iter().enumerate() {
        let keep = 1.0 - st.damage[p];
        e += 0.5 * ap * (keep * open2 + (keep * law.k_n + st.damage[p] * law.k_c) * closed2);
    }
    e
}

/// Each pair's release $R$ of activated face `q` at positions `x`, as the kernel takes it
/// (`cohesive::update`): what a cut leaves the face at, for the booking of its next step.
fn releases(coh: &CohesiveModel, ties: &Ties, x: &[Vec3], q: usize) -> [Real; 4] {
    let law = &coh.laws[coh.axis[q] as usize];
    pair_terms(coh, ties, x, q).map(|(open2, closed2)| open2 + (law.k_n - law.k_c) * closed2)
}

/// The kernel's terms of face `q`'s pairs at positions `x`: $K_n\delta_I^2 +
/// K_t\delta_{II}^2$ and the closure squared, in the face's current mid-plane frame.
fn pair_terms(coh: &CohesiveModel, ties: &Ties, x: &[Vec3], q: usize) -> [(Real, Real); 4] {
    let law = &coh.laws[coh.axis[q] as usize];
    let (xa, xb) = sides(coh, ties, x, q);
    let mid = |p: usize, k: usize| xa[p][k] + xb[p][k];
    let d1 = [0, 1, 2].map(|k| mid(2, k) - mid(0, k));
    let d2 = [0, 1, 2].map(|k| mid(3, k) - mid(1, k));
    let c = crate::math::cross(d1, d2);
    let inv = 1.0 / crate::math::dot(c, c).sqrt();
    let n = c.map(|v| v * inv);
    [0, 1, 2, 3].map(|p| {
        let gap = crate::math::sub(xb[p], xa[p]);
        let dn = crate::math::dot(gap, n);
        let dt = [0, 1, 2].map(|k| gap[k] - dn * n[k]);
        let (d_i, d_ii2) = (dn.max(0.0), crate::math::dot(dt, dt));
        let closed = (-dn).max(0.0);
        (law.k_n * d_i * d_i + law.k_t * d_ii2, closed * closed)
    })
}

/// The faces between the hexes around grid point `p` whose cohesive element is activated
/// and alive (pushed to `out`, possibly twice).
fn active_faces_at(coh: &CohesiveModel, ties: &Ties, p: u32, out: &mut Vec<u32>) {
    for n in ties.point_copies(p) {
        if n == NONE {
            continue;
        }
        let (e, c) = ((n / 8) as usize, n % 8);
        for (f, &q) in coh.hex_faces[e].iter().enumerate() {
            if q == NONE || !crate::mesh::ice::HEX_FACES[f].contains(&(c as usize)) {
                continue;
            }
            let st = &coh.state[q as usize];
            if st.active && st.alive {
                out.push(q);
            }
        }
    }
}

/// The stored energy of the activated faces at `points` (each once).
fn cut_energy(coh: &CohesiveModel, x: &[Vec3], points: &[u32], affected: &mut Vec<u32>) -> Real {
    let ties = coh.ties.as_ref().expect("tied copies");
    affected.clear();
    for &p in points {
        active_faces_at(coh, ties, p, affected);
    }
    affected.sort_unstable();
    affected.dedup();
    affected
        .iter()
        .map(|&q| stored_energy(coh, ties, x, q as usize))
        .sum()
}

/// After a cut, the release of each pair of the `affected` faces where the cut leaves it:
/// the booking of the face's next step starts from there, as its stored energy does from
/// the cut's (booked as supplied).
fn cut_releases(coh: &mut CohesiveModel, x: &[Vec3], affected: &[u32]) {
    for &q in affected {
        let r = releases(coh, coh.ties.as_ref().expect("tied copies"), x, q as usize);
        coh.state[q as usize].release = r;
    }
}

/// Cut the copies at `points` again from the live hexes and intact faces.
fn regroup(
    coh: &mut CohesiveModel,
    hex: &[HexState],
    mass: &[Real],
    bc: &[NodeBc],
    points: &[u32],
) {
    let CohesiveModel {
        ties,
        hex_faces,
        state,
        ..
    } = coh;
    let ties = ties.as_mut().expect("tied copies");
    let cut = Cut {
        hex,
        hex_faces,
        state,
    };
    for &p in points {
        ties.regroup(p, &cut, mass, bc);
    }
}

/// The model's parts that an activation reads and writes.
struct Parts<'a> {
    hex: &'a [HexState],
    hex_const: &'a mut [HexConst],
    x: &'a [Vec3],
    mass: &'a [Real],
    bc: &'a [NodeBc],
    /// Per hex, sleeping (empty without sleeping ice): a sleeping hex is not stepped, so
    /// it does not judge its faces either.
    asleep: &'a [bool],
}

/// See [`Model::activate_faces`].
fn activate(ext: &mut Extrinsic, coh: &mut CohesiveModel, m: Parts, pass: &mut Pass) {
    let quiet2 = ext.quiet2();
    let (hex, asleep) = (m.hex, m.asleep);
    let hot_count: usize = ext
        .hot
        .par_chunks_mut(CHUNK_HEX)
        .zip(hex.par_chunks(CHUNK_HEX))
        .enumerate()
        .map(|(c, (hot, h))| {
            let mut n = 0;
            for (i, (o, h)) in hot.iter_mut().zip(h).enumerate() {
                // The sleeping flag first: a sleeping hex's state is not read.
                let is = asleep.get(c * CHUNK_HEX + i) != Some(&true)
                    && h.alive
                    && frobenius2(&h.stress) >= quiet2;
                *o = is as u8;
                n += is as usize;
            }
            n
        })
        .sum();
    if hot_count == 0 {
        return;
    }
    let (t0, s0, x) = (ext.t0, ext.s0, m.x);
    let hot = &ext.hot;
    let view: &CohesiveModel = coh;
    let tripped: usize = ext
        .trip
        .par_chunks_mut(CHUNK_HEX)
        .enumerate()
        .map(|(c, trip)| {
            let mut n = 0;
            for (i, t) in trip.iter_mut().enumerate() {
                let e = c * CHUNK_HEX + i;
                *t = 0;
                if hot[e] == 0 {
                    continue;
                }
                for f in 0..6 {
                    let q = view.hex_faces[e][f];
                    if q == NONE {
                        continue;
                    }
                    let st = &view.state[q as usize];
                    if !st.alive || st.active {
                        continue;
                    }
                    let [ha, hb] = view.hexes[q as usize];
                    // A + face (f odd) is judged by its lower hex; a - face by its upper
                    // hex only when the lower one is not hot (else that one judged it).
                    let other = if f % 2 == 1 { hb } else { ha } as usize;
                    if (f % 2 == 0 && hot[other] != 0) || !hex[other].alive {
                        continue;
                    }
                    let law = &view.laws[view.axis[q as usize] as usize];
                    let (tr, nrm) = face_traction(view, hex, x, q as usize);
                    if criterion(tr, nrm, t0, s0, law).0 >= 1.0 {
                        *t |= 1 << f;
                        n += 1;
                    }
                }
            }
            n
        })
        .sum();
    if tripped == 0 {
        return;
    }
    ext.pending.clear();
    for e in 0..ext.trip.len() {
        let t = ext.trip[e];
        for f in (0..6).filter(|f| t >> f & 1 == 1) {
            ext.pending.push(coh.hex_faces[e][f]);
        }
    }
    ext.pending.sort_unstable();
    ext.points.clear();
    {
        let ties = coh.ties.as_ref().expect("tied copies");
        for &q in &ext.pending {
            for k in 0..4 {
                ext.points.push(ties.point_of(coh.side_a[q as usize][k]));
            }
        }
    }
    ext.points.sort_unstable();
    ext.points.dedup();
    let before = cut_energy(coh, x, &ext.points, &mut ext.affected);
    for &q in &ext.pending {
        let qi = q as usize;
        let law = coh.laws[coh.axis[qi] as usize];
        let (t, n) = face_traction(coh, hex, x, qi);
        let shift = criterion(t, n, t0, s0, &law).1;
        let st = &mut coh.state[qi];
        st.active = true;
        st.shift = shift;
    }
    ext.activated += ext.pending.len() as u64;
    // The pass's list: the alive activated faces in face order.
    ext.active.extend_from_slice(&ext.pending);
    ext.active.sort_unstable();
    regroup(coh, hex, m.mass, m.bc, &ext.points);
    let after = cut_energy(coh, x, &ext.points, &mut ext.affected);
    ext.activation_energy += after - before;
    cut_releases(coh, x, &ext.affected);
    // The faces' springs and the loose corners, on this step's stable frequency too.
    refresh_hexes(
        coh,
        hex,
        m.hex_const,
        m.mass,
        ext.loose,
        &ext.points,
        Some(pass),
    );
}

/// Refresh the step's terms of every hex with a corner at `points`: its activated faces'
/// springs and its loose corners (see "The step of a loose hex"); fold them into `pass`.
fn refresh_hexes(
    coh: &CohesiveModel,
    hex: &[HexState],
    hex_const: &mut [HexConst],
    mass: &[Real],
    loose: Real,
    points: &[u32],
    mut pass: Option<&mut Pass>,
) {
    let ties = coh.ties.as_ref().expect("tied copies");
    for &p in points {
        for n in ties.point_copies(p) {
            if n == NONE {
                continue;
            }
            let e = (n / 8) as usize;
            let c = &mut hex_const[e];
            c.omega2_cohesive = active_omega2(coh, e, c.corner_mass);
            c.detached = detached(ties, e, mass, c.corner_mass, loose).max(c.thin);
            if let Some(pass) = pass.as_deref_mut().filter(|_| hex[e].alive) {
                pass.fold(&hex[e], c, e);
            }
        }
    }
}

/// The factor on hex `e`'s bulk omega^2 from its corners' group masses: $r\,m/ar M$, at
/// least 1, with $ar M$ the mean mass of its corners' groups and $m$ its corner mass.
fn detached(ties: &Ties, e: usize, mass: &[Real], corner_mass: Real, loose: Real) -> Real {
    let sum: Real = (0..8u32)
        .map(|c| ties.group_mass_of(8 * e as u32 + c, mass))
        .sum();
    (loose * corner_mass / (sum / 8.0)).max(1.0)
}

impl Model {
    /// Activate the faces that the stress of this step breaks (see the module's doc), cut
    /// the copies at their corners, and fold the faces' springs into this step's stable
    /// frequency (`pass`).
    pub(super) fn activate_faces(&mut self, pass: &mut Pass) {
        let Some(coh) = &mut self.cohesive else {
            return;
        };
        assert!(
            coh.state.len() == coh.count,
            "the model's node or cohesive arrays changed length since it was built"
        );
        let Some(mut ext) = coh.ext.take() else {
            return;
        };
        let parts = Parts {
            hex: &self.hexes.state,
            hex_const: &mut self.hexes.consts,
            x: &self.nodes.x,
            mass: &self.nodes.mass,
            bc: &self.nodes.bc,
            asleep: self.sleep.as_ref().map_or(&[][..], |s| &s.asleep[..]),
        };
        let before = ext.activated;
        activate(&mut ext, coh, parts, pass);
        if ext.activated != before {
            // The hexes at the cut points: their patches and thinness may have changed.
            if let (Some(thin), Some(ties)) = (self.thin.as_mut(), coh.ties.as_ref()) {
                thin.changed.clear();
                for &p in &ext.points {
                    for n in ties.point_copies(p) {
                        if n != NONE {
                            thin.changed.push(n / 8);
                        }
                    }
                }
            }
            coh.ext = Some(ext);
            self.thin_after_changed(Some(pass));
        } else {
            coh.ext = Some(ext);
        }
    }

    /// After hex `e`'s corners took mass: refresh the springs and loose factors of the
    /// hexes at its corners' points, folding them into `pass`.
    pub(super) fn refresh_at_corners(&mut self, e: usize, pass: &mut Pass) {
        let Some(coh) = &self.cohesive else {
            return;
        };
        let (Some(ties), Some(ext)) = (coh.ties.as_ref(), coh.ext.as_ref()) else {
            return;
        };
        let points: [u32; 8] = std::array::from_fn(|c| ties.point_of((8 * e + c) as u32));
        refresh_hexes(
            coh,
            &self.hexes.state,
            &mut self.hexes.consts,
            &self.nodes.mass,
            ext.loose,
            &points,
            Some(pass),
        );
    }

    /// The factor of a loose hex on hex `e`'s bulk omega^2 ("The step of a loose hex"; 1
    /// without tied copies).
    pub(super) fn loose_factor(&self, e: usize) -> Real {
        match self.cohesive.as_ref() {
            Some(CohesiveModel {
                ties: Some(ties),
                ext: Some(ext),
                ..
            }) => detached(
                ties,
                e,
                &self.nodes.mass,
                self.hexes.consts[e].corner_mass,
                ext.loose,
            ),
            _ => 1.0,
        }
    }

    /// After erosion removed hex `e`: cut the copies at its corners again, booking the
    /// energy of the pairs that the cut frees as at an activation.
    pub(super) fn recut_eroded(&mut self, e: usize) {
        let Some(coh) = &mut self.cohesive else {
            return;
        };
        let (Some(mut ext), Some(ties)) = (coh.ext.take(), coh.ties.as_ref()) else {
            return;
        };
        let mut points: Vec<u32> = self.hexes.conn[e]
            .iter()
            .map(|&n| ties.point_of(n))
            .collect();
        points.sort_unstable();
        points.dedup();
        let before = cut_energy(coh, &self.nodes.x, &points, &mut ext.affected);
        regroup(
            coh,
            &self.hexes.state,
            &self.nodes.mass,
            &self.nodes.bc,
            &points,
        );
        let after = cut_energy(coh, &self.nodes.x, &points, &mut ext.affected);
        ext.activation_energy += after - before;
        cut_releases(coh, &self.nodes.x, &ext.affected);
        refresh_hexes(
            coh,
            &self.hexes.state,
            &mut self.hexes.consts,
            &self.nodes.mass,
            ext.loose,
            &points,
            None,
        );
        let state = &coh.state;
        ext.active.retain(|&q| state[q as usize].alive);
        coh.ext = Some(ext);
    }

    /// Rebuild what follows from the faces' states and the live hexes after a checkpoint
    /// was read: the pass's list, the groups, the activated faces' springs.
    pub(crate) fn rebuild_extrinsic(&mut self) {
        let Some(coh) = &mut self.cohesive else {
            return;
        };
        let Some(ext) = &mut coh.ext else {
            return;
        };
        ext.active = (0..coh.state.len() as u32)
            .filter(|&q| coh.state[q as usize].active && coh.state[q as usize].alive)
            .collect();
        let CohesiveModel {
            ties,
            hex_faces,
            state,
            ..
        } = coh;
        let cut = Cut {
            hex: &self.hexes.state,
            hex_faces,
            state,
        };
        let ties = ties.as_mut().expect("tied copies");
        ties.regroup_all(&cut, &self.nodes.mass, &self.nodes.bc);
        let points: Vec<u32> = (0..ties.point_count() as u32).collect();
        let loose = ext.loose;
        refresh_hexes(
            coh,
            &self.hexes.state,
            &mut self.hexes.consts,
            &self.nodes.mass,
            loose,
            &points,
            None,
        );
    }

    /// Step 3 with extrinsic fracture: the activated faces, in face order, [`LANES`] of one
    /// axis at a time, on one thread (they are the few faces near the cracks). Returns
    /// how many separated.
    pub(super) fn extrinsic_update(&mut self, energy: bool) -> u64 {
        let Some(coh) = &mut self.cohesive else {
            return 0;
        };
        let (Some(ext), Some(ties)) = (&coh.ext, &coh.ties) else {
            return 0;
        };
        assert!(
            coh.state.len() == coh.count && self.nodes.f.len() == self.nodes.total,
            "the model's node or cohesive arrays changed length since it was built"
        );
        const N: usize = LANES;
        let active = &ext.active;
        let mut separated = 0;
        let mut i = 0;
        while i < active.len() {
            let axis = coh.axis[active[i] as usize];
            let mut ids = [active[i]; N];
            let mut n = 1;
            while n < N && i + n < active.len() && coh.axis[active[i + n] as usize] == axis {
                ids[n] = active[i + n];
                n += 1;
            }
            i += n;
            let law = coh.laws[axis as usize];
            let mut xa = [[[0.0; N]; 4]; 3];
            let mut xb = [[[0.0; N]; 4]; 3];
            let mut area = [0.0; N];
            let mut damage = [[0.0; N]; 4];
            let mut release = [[0.0; N]; 4];
            for l in 0..N {
                let q = ids[l] as usize;
                let (a, b) = sides(coh, ties, &self.nodes.x, q);
                for p in 0..4 {
                    for k in 0..3 {
                        xa[k][p][l] = a[p][k];
                        xb[k][p][l] = b[p][k];
                    }
                    damage[p][l] = coh.state[q].damage[p];
                    release[p][l] = coh.state[q].release[p];
                }
                area[l] = coh.area[q];
            }
            let out = cohesive::update(&xa, &xb, &area, &law, &mut damage, &mut release, energy);
            for l in 0..n {
                let q = ids[l] as usize;
                if !coh.state[q].alive {
                    continue;
                }
                for p in 0..4 {
                    let (a, b) = (coh.side_a[q][p] as usize, coh.side_b[q][p] as usize);
                    for k in 0..3 {
                        self.nodes.f[a][k] += out.force[k][p][l];
                        self.nodes.f[b][k] -= out.force_b[k][p][l];
                    }
                }
                let s = &mut coh.state[q];
                for p in 0..4 {
                    s.release[p] = release[p][l];
                }
                if out.damaging {
                    for p in 0..4 {
                        s.damage[p] = damage[p][l];
                    }
                    s.dissipated += out.dissipated[l];
                }
                if energy {
                    s.stored = out.stored_energy[l];
                }
                if out.separated[l] {
                    // What its pairs hold as it goes is booked as eroded (see
                    // `cohesive_pass`).
                    s.stored = if energy {
                        out.stored_energy[l]
                    } else {
                        cohesive_pass::lane_stored_energy(&xa, &xb, area[l], &law, &damage, l)
                    };
                    s.alive = false;
                    separated += 1;
                }
            }
        }
        if separated > 0 {
            let ext = coh.ext.as_mut().expect("extrinsic");
            let state = &coh.state;
            ext.active.retain(|&q| state[q as usize].alive);
        }
        self.counters.cohesive_calls += 1;
        self.counters.deleted_cohesive += separated;
        separated
    }
}

/// $\omega^2$ of hex `e`'s activated faces' springs (as `Model::new` takes every face's
/// with intrinsic fracture): per axis the stiffer of its two faces, summed per direction.
pub(crate) fn active_omega2(coh: &CohesiveModel, e: usize, corner_mass: Real) -> Real {
    faces_omega2(coh, e, corner_mass, |q| {
        let s = &coh.state[q];
        s.active && s.alive
    })
}

/// $\omega^2$ of the springs of hex `e`'s faces that `counts`, on a corner of mass
/// `corner_mass`.
pub(crate) fn faces_omega2(
    coh: &CohesiveModel,
    e: usize,
    corner_mass: Real,
    counts: impl Fn(usize) -> bool,
) -> Real {
    // A node of the hex lies on one face per axis at most: per axis take the stiffer of
    // the hex's two faces, then sum the axes per direction.
    let mut k_dir = [0.0; 3];
    for axis in 0..3 {
        let law = &coh.laws[axis];
        let ap = (0..2)
            .map(|side| coh.hex_faces[e][2 * axis + side])
            .filter(|&q| q != NONE && counts(q as usize))
            .map(|q| 0.25 * coh.area[q as usize])
            .fold(0.0, Real::max);
        for (d, k) in k_dir.iter_mut().enumerate() {
            *k += if d == axis {
                law.k_n * ap
            } else {
                law.k_t * ap
            };
        }
    }
    let kmax = k_dir.iter().copied().fold(0.0, Real::max);
    if kmax == 0.0 {
        0.0
    } else {
        timestep::cohesive_omega2(kmax, corner_mass)
    }
}

#[cfg(test)]
mod loose_tests;
