//! Step 4, the node pass: accelerations, velocities with boundary conditions, positions.
#![allow(clippy::needless_range_loop)]

use super::sleep::{NODE_CHUNK, SKIP_BLOCK};
use super::*;

impl Model {
    /// The node pass's steps and gravity: $\Delta t_n = \tfrac12(\Delta t_{n-1/2} +
    /// \Delta t_{n+1/2})$ for the velocities, $\Delta t_{n+1/2}$ for the positions, and
    /// $\mathbf g$ when the scene names `gravity` (zero otherwise).
    pub(super) fn node_terms(&self) -> (Real, Real, Vec3) {
        let g = if self.effects.gravity {
            self.options.gravity
        } else {
            [0.0; 3]
        };
        (0.5 * (self.clock.dt_prev + self.clock.dt), self.clock.dt, g)
    }

    /// Step 4: accelerations, velocities (with boundary conditions), positions. With
    /// `energy`, leaves $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ per node in `scratch`.
    // Out of line: a stage of its own in profiles (`callgrind`, `perf`).
    #[inline(never)]
    pub(super) fn node_update(&mut self, energy: bool) {
        let (dt_n, dt, g) = self.node_terms();
        let scratch = &mut self.scratch[..self.nodes.x.len()];
        let simd = simd::isa();
        let node_skip = self.sleep.as_ref().map_or(&[][..], |s| &s.node_skip[..]);
        self.nodes
            .x
            .par_chunks_mut(NODE_CHUNK)
            .zip(self.nodes.v.par_chunks_mut(NODE_CHUNK))
            .zip(self.nodes.f.par_chunks(NODE_CHUNK))
            .zip(self.nodes.mass.par_chunks(NODE_CHUNK))
            .zip(self.nodes.bc.par_chunks(NODE_CHUNK))
            .zip(scratch.par_chunks_mut(NODE_CHUNK))
            .enumerate()
            .for_each(|(c, (((((x, v), f), mass), bc), ke))| {
                // Without sleeping the chunk at once; with, block by block, skipping the
                // blocks of held nodes (they keep their place at rest, see `model::sleep`).
                let n = x.len();
                let block = if node_skip.is_empty() { n } else { SKIP_BLOCK };
                for start in (0..n).step_by(block.max(1)) {
                    let r = start..(start + block).min(n);
                    if node_skip.get((c * NODE_CHUNK + start) / SKIP_BLOCK) == Some(&true) {
                        if energy {
                            ke[r].fill(0.0);
                        }
                        continue;
                    }
                    let k = NodeKernel {
                        x: &mut x[r.clone()],
                        v: &mut v[r.clone()],
                        f: &f[r.clone()],
                        mass: &mass[r.clone()],
                        bc: &bc[r.clone()],
                        ke: energy.then_some(&mut ke[r]),
                        dt_n,
                        dt,
                        g,
                    };
                    simd::dispatch(simd, k)
                }
            });
        self.apply_prescribed(dt_n, dt);
    }

    /// Prescribed velocities: the constraint force R = m (v_p - v_free)/dt_n does work
    /// R . (v_old + v_p)/2 dt_n.
    pub(super) fn apply_prescribed(&mut self, dt_n: Real, dt: Real) {
        for &(n, vp, mask) in &self.nodes.prescribed {
            let n = n as usize;
            let m = self.nodes.mass[n];
            let mut vnew = self.nodes.v[n];
            for k in 0..3 {
                if mask[k] {
                    let free = vnew[k];
                    let old = vp[k];
                    let r = m * (vp[k] - free) / dt_n.max(Real::MIN_POSITIVE);
                    self.books.external_work += r * 0.5 * (old + vp[k]) * dt_n;
                    vnew[k] = vp[k];
                }
            }
            self.nodes.v[n] = vnew;
            for k in 0..3 {
                self.nodes.x[n][k] += dt * vnew[k];
            }
        }
    }
}

/// The node pass over one chunk of nodes (step 4 of the step).
pub(super) struct NodeKernel<'a> {
    pub(super) x: &'a mut [Vec3],
    pub(super) v: &'a mut [Vec3],
    pub(super) f: &'a [Vec3],
    pub(super) mass: &'a [Real],
    pub(super) bc: &'a [NodeBc],
    /// With the ledger: $\tfrac12 m\,\mathbf v_{n-1/2}\cdot\mathbf v_{n+1/2}$ per node.
    pub(super) ke: Option<&'a mut [Real]>,
    pub(super) dt_n: Real,
    pub(super) dt: Real,
    pub(super) g: Vec3,
}

impl NodeKernel<'_> {
    /// Node `i` alone.
    #[inline(always)]
    fn node(&mut self, i: usize) {
        let (m, old) = (self.mass[i], self.v[i]);
        let free = m > 0.0 && self.bc[i] != NodeBc::Fixed;
        let inv = 1.0 / m;
        let mut vn = [0.0; 3];
        for k in 0..3 {
            let moved = old[k] + self.dt_n * (self.f[i][k] * inv + self.g[k]);
            vn[k] = if free { moved } else { 0.0 };
        }
        self.v[i] = vn;
        if let Some(ke) = &mut self.ke {
            ke[i] = 0.5 * m * (old[0] * vn[0] + old[1] * vn[1] + old[2] * vn[2]);
        }
        let step = self.bc[i] != NodeBc::Velocity;
        for k in 0..3 {
            let moved = self.x[i][k] + self.dt * vn[k];
            self.x[i][k] = if step { moved } else { self.x[i][k] };
        }
    }
}

impl simd::Kernel for NodeKernel<'_> {
    type Output = ();
    /// Four nodes at a time as twelve flat components (three 4-lane vectors, with each
    /// node's factors spread over its three components), then the rest one by one:
    /// the same IEEE operations per component as [`NodeKernel::node`].
    #[inline(always)]
    fn run(mut self) {
        let n = self.x.len();
        let blocks = if self.ke.is_some() { 0 } else { n / 4 };
        let (dt_n, dt, g) = (self.dt_n, self.dt, self.g);
        let gc = [
            [g[0], g[1], g[2], g[0]],
            [g[1], g[2], g[0], g[1]],
            [g[2], g[0], g[1], g[2]],
        ];
        {
            let xs = self.x.as_flattened_mut();
            let vs = self.v.as_flattened_mut();
            let fs = self.f.as_flattened();
            for b in 0..blocks {
                let i = 4 * b;
                let (m, bc) = (&self.mass[i..i + 4], &self.bc[i..i + 4]);
                let mut inv4 = [0.0; 4];
                let mut free4 = [0.0; 4];
                let mut step4 = [0.0; 4];
                for l in 0..4 {
                    inv4[l] = 1.0 / m[l];
                    free4[l] = if m[l] > 0.0 && bc[l] != NodeBc::Fixed {
                        1.0
                    } else {
                        0.0
                    };
                    step4[l] = if bc[l] != NodeBc::Velocity { 1.0 } else { 0.0 };
                }
                // Component c = 4 j + l of the block is node c / 3's component c % 3.
                let spread = |a: [Real; 4]| -> [[Real; 4]; 3] {
                    [
                        [a[0], a[0], a[0], a[1]],
                        [a[1], a[1], a[2], a[2]],
                        [a[2], a[3], a[3], a[3]],
                    ]
                };
                let (inv, free, step) = (spread(inv4), spread(free4), spread(step4));
                let load = |s: &[Real]| -> [[Real; 4]; 3] {
                    let mut o = [[0.0; 4]; 3];
                    for j in 0..3 {
                        o[j].copy_from_slice(&s[4 * j..4 * j + 4]);
                    }
                    o
                };
                let r = 3 * i..3 * i + 12;
                let (mut x, mut v, f) = (
                    load(&xs[r.clone()]),
                    load(&vs[r.clone()]),
                    load(&fs[r.clone()]),
                );
                for j in 0..3 {
                    for l in 0..4 {
                        let moved = v[j][l] + dt_n * (f[j][l] * inv[j][l] + gc[j][l]);
                        let vn = if free[j][l] != 0.0 { moved } else { 0.0 };
                        v[j][l] = vn;
                        let xm = x[j][l] + dt * vn;
                        x[j][l] = if step[j][l] != 0.0 { xm } else { x[j][l] };
                    }
                }
                for j in 0..3 {
                    xs[3 * i + 4 * j..3 * i + 4 * j + 4].copy_from_slice(&x[j]);
                    vs[3 * i + 4 * j..3 * i + 4 * j + 4].copy_from_slice(&v[j]);
                }
            }
        }
        for i in 4 * blocks..n {
            self.node(i);
        }
    }
}
