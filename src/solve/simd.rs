//! Run a kernel with the CPU's wider vector instructions when it has them.
//!
//! The kernels are written over lanes (`[f64; 4]` per quantity, see `hex8::Coords`) so that
//! the compiler vectorizes them; the default x86-64 target only has 128-bit SSE2. On a CPU
//! with AVX2 (every x86-64 server since 2013), [`dispatch`] runs the kernel compiled for
//! AVX2 instead, chosen at run time, so one binary runs everywhere. The arithmetic is the
//! same IEEE operations either way (Rust never fuses a multiply and an add on its own), so
//! the results are bitwise the same with and without AVX2.

static FORCE_BASELINE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Use the baseline kernels from now on (`icemill bench solve --baseline` compares them).
pub fn force_baseline(on: bool) {
    FORCE_BASELINE.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether [`dispatch`] may use AVX2 on this CPU (`ICEMILL_NO_SIMD=1` turns it off).
pub fn available() -> bool {
    if FORCE_BASELINE.load(std::sync::atomic::Ordering::Relaxed) {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static AVX2: OnceLock<bool> = OnceLock::new();
        *AVX2.get_or_init(|| {
            std::env::var_os("ICEMILL_NO_SIMD").is_none_or(|v| v.is_empty() || v == "0")
                && std::arch::is_x86_feature_detected!("avx2")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The instruction set [`dispatch`] uses: "avx2" or "baseline".
pub fn name() -> &'static str {
    if available() { "avx2" } else { "baseline" }
}

/// The instruction set to run kernels with, as found on this CPU. Only [`isa`] makes one,
/// so [`dispatch`] never runs AVX2 code on a CPU without it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Isa {
    avx2: bool,
}

/// The instruction set of this CPU (and of `ICEMILL_NO_SIMD`, [`force_baseline`]).
pub fn isa() -> Isa {
    Isa { avx2: available() }
}

/// A kernel call: the arguments in `self`, the body in [`Kernel::run`], which must be
/// `#[inline(always)]` so that it is compiled into [`dispatch`]'s AVX2 copy. (A closure
/// would not do: the compiler may leave it out of line, compiled without AVX2.)
pub trait Kernel {
    type Output;
    fn run(self) -> Self::Output;
}

/// Run `k`, compiled for AVX2 if `isa` has it.
#[inline(always)]
pub fn dispatch<K: Kernel>(isa: Isa, k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if isa.avx2 {
        // SAFETY: an `Isa` with AVX2 is only made when the CPU reported AVX2 (see `isa`).
        return unsafe { with_avx2(k) };
    }
    let _ = isa;
    k.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn with_avx2<K: Kernel>(k: K) -> K::Output {
    k.run()
}

impl Isa {
    /// Whether this is the AVX2 instruction set (for kernels with an explicit AVX2 form).
    pub fn avx2(self) -> bool {
        self.avx2
    }
}

/// Node gathers and scatters in AVX2 registers, for kernels whose lanes read scattered
/// nodes (the cohesive elements): each node's three components come in one masked load
/// and go out in one masked store, and a 4x4 shuffle turns four nodes into the three
/// lane vectors (x, y, z) and back. No memory past a node's three components is touched.
#[cfg(target_arch = "x86_64")]
pub mod avx2 {
    use std::arch::x86_64::*;

    use crate::math::Vec3;

    /// Transpose the 4x4 block of rows `r` (row l = lane l's four values).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let (t0, t1) = (
            _mm256_unpacklo_pd(r[0], r[1]),
            _mm256_unpackhi_pd(r[0], r[1]),
        );
        let (t2, t3) = (
            _mm256_unpacklo_pd(r[2], r[3]),
            _mm256_unpackhi_pd(r[2], r[3]),
        );
        [
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
            _mm256_permute2f128_pd(t1, t3, 0x31),
        ]
    }

    /// Twelve values per lane (`rows[l]`, e.g. a hex's four hourglass force vectors) as
    /// twelve lane vectors: `out[c][l] = rows[l][c]`.
    ///
    /// # Safety
    /// The CPU has AVX2.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub fn gather12(rows: [&[f64; 12]; 4]) -> [[f64; 4]; 12] {
        let mut out = [[0.0; 4]; 12];
        for b in 0..3 {
            // SAFETY: each row has 12 values; 4 b + 4 <= 12.
            let r = rows.map(|row| unsafe { _mm256_loadu_pd(row.as_ptr().add(4 * b)) });
            let t = transpose(r);
            for c in 0..4 {
                // SAFETY: out[4 b + c] has 4 values.
                unsafe { _mm256_storeu_pd(out[4 * b + c].as_mut_ptr(), t[c]) };
            }
        }
        out
    }

    /// The inverse of [`gather12`] for the lanes with `live[l]`: `rows[l][c] = v[c][l]`.
    ///
    /// # Safety
    /// The CPU has AVX2, and for every lane with `live[l]`, `rows[l]` is valid for writes
    /// of 12 `f64` and no other reference to that row is in use during the call.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn scatter12(v: &[[f64; 4]; 12], rows: [*mut [f64; 12]; 4], live: [bool; 4]) {
        for b in 0..3 {
            // SAFETY: each v[c] has 4 values.
            let c = [0, 1, 2, 3].map(|c| unsafe { _mm256_loadu_pd(v[4 * b + c].as_ptr()) });
            let t = transpose(c);
            for l in 0..4 {
                if live[l] {
                    // SAFETY: the caller's contract: a live lane's row is valid for 12 writes;
                    // 4 b + 4 <= 12.
                    unsafe { _mm256_storeu_pd((rows[l] as *mut f64).add(4 * b), t[l]) };
                }
            }
        }
    }

    /// The mask of a node's three components in a 4-lane register.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn xyz() -> __m256i {
        _mm256_set_epi64x(0, -1, -1, -1)
    }

    /// `[x, y, z]` of nodes `idx` as lane vectors: `out[k][l]` = component k of node
    /// `idx[l]`.
    ///
    /// # Safety
    /// Every `idx[l]` < `x.len()`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn gather(x: &[Vec3], idx: [u32; 4]) -> [[f64; 4]; 3] {
        let p = x.as_ptr() as *const f64;
        let m = xyz();
        // SAFETY: each node is in x (the caller's contract); the mask reads its three
        // components only.
        let rows = idx.map(|i| unsafe { _mm256_maskload_pd(p.add(3 * i as usize), m) });
        let [x, y, z, _] = transpose(rows);
        // SAFETY: __m256d and [f64; 4] have the same size and any bits are valid.
        [x, y, z].map(|v| unsafe { std::mem::transmute::<__m256d, [f64; 4]>(v) })
    }

    /// Add the lane vectors `v` (`v[k][l]` component k for node `idx[l]`) to the nodes, or
    /// subtract them with `negate`, for the lanes with `live[l]`; the same IEEE operation
    /// per component as `f[idx[l]][k] += v[k][l]` (or `-=`).
    ///
    /// # Safety
    /// `f` points to at least `idx[l] + 1` nodes for every live lane, no two live lanes
    /// share a node, and no other thread accesses these nodes during the call.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub unsafe fn scatter_add(
        f: *mut Vec3,
        idx: [u32; 4],
        v: &[[f64; 4]; 3],
        live: [bool; 4],
        negate: bool,
    ) {
        let p = f as *mut f64;
        let m = xyz();
        // SAFETY: [f64; 4] and __m256d have the same size and alignment requirements
        // that loadu does not need.
        let [x, y, z] = v.map(|r| unsafe { _mm256_loadu_pd(r.as_ptr()) });
        let nodes = transpose([x, y, z, _mm256_setzero_pd()]);
        for l in 0..4 {
            if live[l] {
                // SAFETY: the caller's contract; the mask touches the node's three
                // components only.
                unsafe {
                    let q = p.add(3 * idx[l] as usize);
                    let old = _mm256_maskload_pd(q, m);
                    let new = if negate {
                        _mm256_sub_pd(old, nodes[l])
                    } else {
                        _mm256_add_pd(old, nodes[l])
                    };
                    _mm256_maskstore_pd(q, m, new);
                }
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::avx2;
    use crate::math::Vec3;

    #[test]
    fn the_avx2_row_transposes_are_exact_and_write_only_live_lanes() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let rows: [[f64; 12]; 4] =
            std::array::from_fn(|l| std::array::from_fn(|c| (100 * l + c) as f64 + 0.5));
        // SAFETY: AVX2 is present.
        let v = unsafe { avx2::gather12([&rows[0], &rows[1], &rows[2], &rows[3]]) };
        for c in 0..12 {
            for l in 0..4 {
                assert_eq!(v[c][l], rows[l][c]);
            }
        }
        let mut out = [[-1.0; 12]; 4];
        let live = [true, false, true, true];
        let ptrs = out.each_mut().map(|r| r as *mut [f64; 12]);
        // SAFETY: AVX2 is present; four distinct rows.
        unsafe { avx2::scatter12(&v, ptrs, live) };
        for l in 0..4 {
            let want = if live[l] { rows[l] } else { [-1.0; 12] };
            assert_eq!(out[l], want, "lane {l}");
        }
    }

    #[test]
    fn the_avx2_gather_and_scatter_move_exactly_three_components_per_node() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let nodes: Vec<Vec3> = (0..9)
            .map(|i| [i as f64 + 0.1, -(i as f64) - 0.2, 1e3 * i as f64 + 0.3])
            .collect();
        // The last node too: the masked load reads nothing past it.
        let idx = [8, 0, 5, 3];
        // SAFETY: AVX2 is present; the indices are in bounds.
        let g = unsafe { avx2::gather(&nodes, idx) };
        for l in 0..4 {
            for k in 0..3 {
                assert_eq!(g[k][l], nodes[idx[l] as usize][k]);
            }
        }
        let v = [
            [1.5, 2.5, 3.5, 4.5],
            [-1.0, -2.0, -3.0, -4.0],
            [0.25, 0.5, 0.75, 1.0],
        ];
        for negate in [false, true] {
            let mut f = nodes.clone();
            let live = [true, true, false, true];
            // SAFETY: AVX2 is present; distinct in-bounds nodes, one thread.
            unsafe { avx2::scatter_add(f.as_mut_ptr(), idx, &v, live, negate) };
            for n in 0..nodes.len() {
                let lane = idx.iter().position(|&i| i as usize == n);
                for k in 0..3 {
                    let want = match lane {
                        Some(l) if live[l] && negate => nodes[n][k] - v[k][l],
                        Some(l) if live[l] => nodes[n][k] + v[k][l],
                        _ => nodes[n][k],
                    };
                    assert_eq!(f[n][k].to_bits(), want.to_bits(), "node {n} component {k}");
                }
            }
        }
    }
}
