//! The ice the blades can reach: the share of the ice the disc sweeps that some blade
//! section passes through, from the propeller's geometry and motion alone.
//!
//! In the propeller's frame an ice point at radius r turns by $-s\,2\pi n\,t$ about x
//! ($s$ the hand's sense, the angle $\alpha = \mathrm{atan2}(y, z)$) and moves $+V t$
//! along x, so $c = x + V\alpha/(2\pi n s)$ is constant on its path. A blade section at
//! radius r passes through exactly the ice points whose c falls in the section's image
//! $[c_{min}, c_{max}]$. c is defined modulo $L = V/n$ (one revolution's advance); the Z
//! blades' images lie a chip $V/(nZ)$ apart. Where one image is narrower than the chip,
//! the ice between two images is never touched by a blade at all: it stays behind as a
//! helical rib that only fracture can take away. The image's width is the section's
//! extent across the ice's path, about $c \sin(\theta - \beta)/\cos\beta$ plus the
//! thickness (pitch angle $\theta$, advance angle $\beta$), so it shrinks as the angle of
//! attack does, at a high advance ratio, while the chip grows.
//!
//! The coverage at r is the measure of the union of the blades' images modulo L, over L.
//! The share is the coverage weighted by the ice's arc at each radius: the part of the
//! circle of radius r inside the block's cross-section, so the weights sum to the section
//! of the block inside the tip circle, the area the disc sweeps.

use serde::Serialize;

use crate::mesh::ice::Block;
use crate::mesh::surface::TriSurface;

/// One radius of [`Reach`].
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ReachBand {
    pub r_m: f64,
    /// Share of the ice at this radius that some blade section passes through (0 to 1).
    pub coverage: f64,
    /// The ice's area at this radius (m^2): its arc inside the block times the band's width.
    pub area_m2: f64,
}

/// The share of the swept ice the blades reach ([module docs](self)).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Reach {
    /// Coverage weighted by the ice's area over the radii.
    pub share: f64,
    /// The chip, V / (n Z), m.
    pub chip_m: f64,
    /// The block's section inside the tip circle (m^2): the swept volume per metre advanced.
    pub swept_area_m2: f64,
    pub bands: Vec<ReachBand>,
}

/// Angles sampled to measure the ice's arc at one radius.
const ARC_SAMPLES: usize = 4096;

/// How the propeller moves: turning at `rotation_rps` in the sense `sense` (+1
/// right-handed: atan2(y, z) grows with time), advancing at `advance_mps` along -x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turning {
    pub sense: f64,
    pub rotation_rps: f64,
    pub advance_mps: f64,
}

/// [`Reach`] of `surface` (the propeller, any pose: the share does not depend on it) of
/// `blades` blades and tip radius `radius`, moving as `turning` says, against the ice
/// `block`, over `bands` equal radial bands from the block's nearest point to the tip.
/// `None` when the propeller does not turn (it then pushes, not mills) or the block does
/// not reach inside the tip circle. With no advance every blade passes through the same
/// ice again and again: the chip is zero and the share 1.
pub fn reach(
    surface: &TriSurface,
    blades: u32,
    radius: f64,
    turning: Turning,
    block: &Block,
    bands: usize,
) -> Option<Reach> {
    let Turning {
        sense,
        rotation_rps,
        advance_mps,
    } = turning;
    if rotation_rps <= 0.0 || bands == 0 || blades == 0 {
        return None;
    }
    let (y0, y1, z0, z1) = (block.min[1], block.max[1], block.min[2], block.max[2]);
    // The block's nearest distance to the axis, in its y-z section.
    let near = |lo: f64, hi: f64| {
        if lo > 0.0 {
            lo
        } else if hi < 0.0 {
            -hi
        } else {
            0.0
        }
    };
    let r_lo = near(y0, y1).hypot(near(z0, z1));
    if r_lo >= radius {
        return None;
    }
    let lead = advance_mps / rotation_rps; // L: one revolution's advance
    let k = lead / (2.0 * std::f64::consts::PI * sense);
    let dr = (radius - r_lo) / bands as f64;
    let mut out = Vec::with_capacity(bands);
    let mut intervals: Vec<(f64, f64)> = Vec::new();
    for b in 0..bands {
        let r = r_lo + (b as f64 + 0.5) * dr;
        let inside = (0..ARC_SAMPLES)
            .filter(|&i| {
                let a = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / ARC_SAMPLES as f64;
                let (y, z) = (r * a.sin(), r * a.cos());
                y >= y0 && y <= y1 && z >= z0 && z <= z1
            })
            .count();
        let area = 2.0 * std::f64::consts::PI * r * dr * inside as f64 / ARC_SAMPLES as f64;
        let coverage = if lead <= 0.0 {
            1.0
        } else {
            section_images(surface, r, k, lead, &mut intervals);
            union_on_circle(&mut intervals, lead) / lead
        };
        out.push(ReachBand {
            r_m: r,
            coverage,
            area_m2: area,
        });
    }
    let swept: f64 = out.iter().map(|b| b.area_m2).sum();
    if swept <= 0.0 {
        return None;
    }
    let share = out.iter().map(|b| b.coverage * b.area_m2).sum::<f64>() / swept;
    Some(Reach {
        share,
        chip_m: lead / blades as f64,
        swept_area_m2: swept,
        bands: out,
    })
}

/// The images in c of the pieces of the surface's section by the cylinder of radius `r`,
/// each as (start modulo `lead`, length), into `out`. Each triangle that the cylinder
/// crosses gives one segment between the two edges it crosses.
fn section_images(surface: &TriSurface, r: f64, k: f64, lead: f64, out: &mut Vec<(f64, f64)>) {
    out.clear();
    let v = &surface.vertices;
    for tri in &surface.triangles {
        let p = tri.map(|i| v[i as usize]);
        let rho = p.map(|q| q[1].hypot(q[2]));
        let mut pts = [[0.0; 3]; 2];
        let mut n = 0;
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            if (rho[a] >= r) != (rho[b] >= r) && n < 2 {
                let f = (r - rho[a]) / (rho[b] - rho[a]);
                pts[n] = std::array::from_fn(|j| p[a][j] + f * (p[b][j] - p[a][j]));
                n += 1;
            }
        }
        if n < 2 {
            continue;
        }
        let alpha = |q: [f64; 3]| q[1].atan2(q[2]);
        let c0 = pts[0][0] + k * alpha(pts[0]);
        // The segment is short: its angle difference is taken the short way round.
        let mut da = alpha(pts[1]) - alpha(pts[0]);
        da -= (2.0 * std::f64::consts::PI) * (da / (2.0 * std::f64::consts::PI)).round();
        let c1 = c0 + (pts[1][0] - pts[0][0]) + k * da;
        let (lo, hi) = (c0.min(c1), c0.max(c1));
        out.push((lo.rem_euclid(lead), hi - lo));
    }
}

/// The measure of the union of `intervals` (start in [0, period), length) on a circle of
/// length `period`. Sorts `intervals`.
fn union_on_circle(intervals: &mut Vec<(f64, f64)>, period: f64) -> f64 {
    // An interval past the end goes on from 0.
    let n = intervals.len();
    for i in 0..n {
        let (s, l) = intervals[i];
        if l >= period {
            return period;
        }
        if s + l > period {
            intervals[i].1 = period - s;
            intervals.push((0.0, s + l - period));
        }
    }
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut total = 0.0;
    let mut cur: Option<(f64, f64)> = None;
    for &(s, l) in intervals.iter() {
        match cur {
            Some((cs, ce)) if s <= ce => cur = Some((cs, ce.max(s + l))),
            Some((cs, ce)) => {
                total += ce - cs;
                cur = Some((s, s + l));
            }
            None => cur = Some((s, s + l)),
        }
    }
    if let Some((cs, ce)) = cur {
        total += ce - cs;
    }
    total.min(period)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `z` blades, each a prism between radii `r0` and `r1` whose section in (alpha, x) is
    /// the same quadrilateral `quad` at every radius (alpha about blade 0's, blades `2 pi /
    /// z` apart), its sides cut into 32 pieces each so that no triangle spans a wide angle
    /// (a straight edge across a wide angle dips inside the cylinder), triangulated as a
    /// closed surface.
    fn prism_blades(z: u32, r0: f64, r1: f64, rings: usize, quad: [[f64; 2]; 4]) -> TriSurface {
        const PIECES: usize = 32;
        let ring: Vec<[f64; 2]> = (0..4)
            .flat_map(|j| {
                let (a, b) = (quad[j], quad[(j + 1) % 4]);
                (0..PIECES).map(move |i| {
                    let f = i as f64 / PIECES as f64;
                    [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
                })
            })
            .collect();
        let m = ring.len();
        let mut s = TriSurface {
            vertices: Vec::new(),
            triangles: Vec::new(),
            part: Vec::new(),
        };
        for b in 0..z {
            let base = s.vertices.len() as u32;
            let da = 2.0 * PI * b as f64 / z as f64;
            for i in 0..=rings {
                let r = r0 + (r1 - r0) * i as f64 / rings as f64;
                for q in &ring {
                    let a = q[0] + da;
                    s.vertices.push([q[1], r * a.sin(), r * a.cos()]);
                }
            }
            // Each cap a fan about its centre.
            let centre = |r: f64| {
                let (ca, cx) = (
                    0.5 * (quad[0][0] + quad[2][0]) + da,
                    0.5 * (quad[0][1] + quad[2][1]),
                );
                [cx, r * ca.sin(), r * ca.cos()]
            };
            let caps = s.vertices.len() as u32;
            s.vertices.extend([centre(r0), centre(r1)]);
            let id = |i: usize, j: usize| base + (m * i + j % m) as u32;
            for i in 0..rings {
                for j in 0..m {
                    s.triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    s.triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                    s.part.extend([b, b]);
                }
            }
            for j in 0..m {
                s.triangles.push([caps, id(0, j + 1), id(0, j)]);
                s.triangles.push([caps + 1, id(rings, j), id(rings, j + 1)]);
                s.part.extend([b, b]);
            }
        }
        s
    }

    /// A flat plate of chord `chord` along the pitch helix of pitch `pitch` at radius
    /// `r_ref` (its angular chord is the same at every radius), thickness `t` along x.
    fn plate(chord: f64, pitch: f64, r_ref: f64, t: f64) -> [[f64; 2]; 4] {
        // Along the helix x = -pitch alpha / (2 pi): the leading edge at alpha = 0.
        let theta = (pitch / (2.0 * PI * r_ref)).atan();
        let da = chord * theta.cos() / r_ref;
        let dx = pitch * da / (2.0 * PI);
        [[0.0, 0.0], [-da, dx], [-da, dx + t], [0.0, t]]
    }

    fn turn(sense: f64, rotation_rps: f64, advance_mps: f64) -> Turning {
        Turning {
            sense,
            rotation_rps,
            advance_mps,
        }
    }

    fn block_above(r_in: f64) -> Block {
        Block {
            min: [-1.0, -1.0, r_in],
            max: [0.0, 1.0, 1.0],
        }
    }

    #[test]
    fn a_plate_reaches_its_width_across_the_path_over_the_chip() {
        // Z = 4 plates, 80 mm chord, pitch 0.228 m at 0.13 m, 5 mm thick, turning at 5 rps
        // against ice from r = 0.115 m to the tip, 0.15 m.
        let (z, n) = (4, 5.0);
        let quad = plate(0.08, 0.228, 0.13, 0.005);
        let s = prism_blades(z, 0.1, 0.15, 8, quad);
        for v in [0.2, 0.5, 0.8, 1.2] {
            let lead = v / n;
            let k = lead / (2.0 * PI);
            // The image of the section: c = x + k alpha over its corners.
            let c: Vec<f64> = quad.iter().map(|q| q[1] + k * q[0]).collect();
            let w = c.iter().cloned().fold(f64::MIN, f64::max)
                - c.iter().cloned().fold(f64::MAX, f64::min);
            let expected = (z as f64 * w / lead).min(1.0);
            let got = reach(&s, z, 0.15, turn(1.0, n, v), &block_above(0.115), 16).unwrap();
            // The section's corners are exact; between them a straight edge strays from
            // the helix by under 1e-4 of the image.
            assert!(
                (got.share - expected).abs() < 1e-3 * expected,
                "V = {v}: share {} against {expected}",
                got.share
            );
            assert!((got.chip_m - lead / z as f64).abs() < 1e-12);
            for b in &got.bands {
                assert!((b.coverage - expected).abs() < 1e-3 * expected);
            }
        }
    }

    #[test]
    fn a_plate_advancing_at_its_pitch_reaches_only_its_thickness() {
        // At V / n = P the ice's path runs along the plate's chord: only the thickness
        // (measured along x, the same in c) cuts, t Z / P of the ice.
        let (z, n, pitch, t) = (4, 5.0, 0.228, 0.004);
        let s = prism_blades(z, 0.1, 0.15, 8, plate(0.08, pitch, 0.13, t));
        let got = reach(&s, z, 0.15, turn(1.0, n, pitch * n), &block_above(0.115), 8).unwrap();
        let expected = t * z as f64 / pitch;
        assert!(
            (got.share - expected).abs() < 1e-2 * expected,
            "{} against {expected}",
            got.share
        );
        // Turned the other way, the same plate meets the ice with its chord across the
        // path: a far wider image.
        let other = reach(
            &s,
            z,
            0.15,
            turn(-1.0, n, pitch * n),
            &block_above(0.115),
            8,
        )
        .unwrap();
        assert!(other.share > 3.0 * got.share);
    }

    #[test]
    fn the_swept_area_is_the_circular_segment() {
        let s = prism_blades(4, 0.1, 0.15, 4, plate(0.08, 0.228, 0.13, 0.005));
        let (r, h) = (0.15_f64, 0.035_f64);
        let got = reach(&s, 4, r, turn(1.0, 5.0, 0.5), &block_above(r - h), 400).unwrap();
        let d = r - h;
        let segment = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
        assert!(
            (got.swept_area_m2 - segment).abs() < 2e-3 * segment,
            "{} against {segment}",
            got.swept_area_m2
        );
        // No advance: every blade passes through the same ice.
        let still = reach(&s, 4, r, turn(1.0, 5.0, 0.0), &block_above(r - h), 8).unwrap();
        assert_eq!((still.share, still.chip_m), (1.0, 0.0));
        assert!(reach(&s, 4, r, turn(1.0, 0.0, 0.5), &block_above(r - h), 8).is_none());
        assert!(reach(&s, 4, r, turn(1.0, 5.0, 0.5), &block_above(r + 0.01), 8).is_none());
    }

    #[test]
    fn the_union_on_a_circle_counts_overlaps_and_wraps_once() {
        let mut v = vec![(0.1, 0.2), (0.2, 0.2), (0.9, 0.2), (0.5, 0.05)];
        // [0.1, 0.4] + [0.9, 1.0] + [0, 0.1] + [0.5, 0.55]
        assert!((union_on_circle(&mut v, 1.0) - 0.55).abs() < 1e-12);
        let mut full = vec![(0.3, 1.5)];
        assert_eq!(union_on_circle(&mut full, 1.0), 1.0);
    }
}

#[cfg(test)]
mod generated {
    use super::*;
    use crate::scene::Scene;
    use std::path::Path;

    fn baseline(over: &[&str]) -> (Scene, crate::mesh::Propeller, Block) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/baseline.yaml");
        let over: Vec<String> = over.iter().map(|s| s.to_string()).collect();
        let scene = Scene::load(&path, &over).unwrap();
        let prop = crate::mesh::build_propeller(&scene).unwrap();
        let block = crate::mesh::place_block(&scene, &prop);
        (scene, prop, block)
    }

    fn share(
        scene: &Scene,
        prop: &crate::mesh::Propeller,
        block: &Block,
        sense: f64,
        v: f64,
    ) -> f64 {
        reach(
            &prop.surface,
            scene.propeller.blades,
            prop.radius,
            Turning {
                sense,
                rotation_rps: scene.motion.rotation_rps,
                advance_mps: v,
            },
            block,
            32,
        )
        .unwrap()
        .share
    }

    #[test]
    fn the_generated_blades_reach_less_of_the_ice_as_the_advance_nears_the_pitch() {
        // The baseline's propeller (P/D = 0.76, 5 rps, D = 0.3 m): at V = P n = 1.14 m/s
        // the ice's path at the pitch runs along the chord, so only the blades' thickness
        // and the pitch's spread over the radii reach it; turning the other way, the same
        // blades meet the ice with their chord across its path.
        let (scene, prop, block) = baseline(&[]);
        let n = scene.motion.rotation_rps;
        let at_pitch = 0.76 * scene.propeller.diameter * n;
        let s = |v: f64| share(&scene, &prop, &block, 1.0, v);
        let shares: Vec<f64> = [0.1, 0.2, 0.35, 0.5, 0.65, 0.8, at_pitch].map(s).to_vec();
        for w in shares.windows(2) {
            assert!(
                w[1] < w[0] || w[0] == 1.0,
                "the share grows with the advance: {shares:?}"
            );
        }
        assert!(shares[0] > 0.95, "{shares:?}");
        assert!(shares[6] < 0.1, "{shares:?}");
        assert!(share(&scene, &prop, &block, -1.0, at_pitch) > 0.6);
        // A left-handed propeller turns the other way too: the same reach.
        let (sl, pl, bl) = baseline(&["propeller.hand=left"]);
        let left = share(&sl, &pl, &bl, sl.propeller.hand.sense(), 0.5);
        assert!((left - s(0.5)).abs() < 1e-9, "{left} against {}", s(0.5));
    }
}
