//! The parametric propeller generator, in the style of the Stone Marine *Meridian* series,
//! built on the Wageningen B-series tables (or a user's tables), after
//! `assets/reference/propeller.md`.
//!
//! # Conventions
//! - **Propeller frame** = global frame at t = 0: origin at the propeller centre, x along
//!   the shaft pointing aft (the propeller advances along -x), the blade **back** (suction
//!   side) faces -x, toward the ice. A right-handed propeller turns clockwise seen from
//!   behind, i.e. with angular velocity $-2\pi n\,\mathbf{e}_x$.
//!   propeller.md's formulas are written with the back toward +X; the generator evaluates
//!   them and maps $(X, Y, Z) \mapsto (-X, -Y, Z)$ (a rotation by pi about z), and mirrors
//!   y for a left-handed propeller.
//! - **Chords and EAR**: $c = k_c\, \text{chord\_coef}(r/R)\, D\, EAR / Z$, with $k_c$
//!   chosen so that $Z \int_{r_h}^{R} c\,dr / (\pi R^2) = EAR$ for the scene's hub ratio
//!   (the B-series table gives its nominal EAR only from r/R = 0.167).
//! - **Pitch**: $P(r) = k_p\, \text{pitch\_factor}(r/R)\,(P/D)\,D$ with $k_p$ such that
//!   the chord-weighted mean $\int c P\,dr / \int c\,dr$ over $r_h..R$ equals $(P/D)D$.
//! - **Thickness**: $t_{max} = (A_r - B_r Z) D \times$ `thickness_scale` (default 1.5 for
//!   ice class), never below the edge thickness.
//! - **Skew and rake**: $\theta_s(r) = $ `skew` $\,((r - r_h)/(R - r_h))^2$ plus the table's
//!   `skew_deg` if given; rake $= (r - r_h)\tan(\text{rake})$ plus the table's `rake_mm`.
//! - **Tip**: the tabulated chord falls to 0 at r = R; the generated chord is floored at
//!   four edge thicknesses so the tip is a short flat edge of finite thickness, capped, and
//!   the surface stays closed.
//! - **Root**: each blade is a closed shell that starts at 0.9 r_h, inside the hub, so the
//!   hub (a closed, chamfered body of revolution) and the blades together enclose the
//!   propeller. The surface is the union of Z + 1 closed, outward-oriented shells that
//!   overlap inside the hub; contact sees only the outer skin, and the measured EAR and
//!   projected area count only r >= r_h.

use crate::math::{Real, Vec3};
use crate::mesh::surface::TriSurface;
use crate::mesh::tables::BladeTables;
use crate::scene::{GeneratorParams, Hand};

use std::f64::consts::PI;

/// Radial distributions of the generated blade, for the output metadata.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RadialDistribution {
    pub r_over_r: Vec<Real>,
    pub chord_m: Vec<Real>,
    pub pitch_m: Vec<Real>,
    pub t_max_m: Vec<Real>,
    pub skew_rad: Vec<Real>,
    pub rake_m: Vec<Real>,
}

/// What the generator built, beside the surface.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GeneratorInfo {
    pub section_family: String,
    pub chord_scale: Real,
    pub pitch_scale: Real,
    /// Pitch at 0.7R from the distribution, m.
    pub pitch_07_m: Real,
    /// Z * integral(c cos(phi) dr, r_h..R) / (pi R^2): the projected area the sections imply.
    pub projected_area_ratio_sections: Real,
    /// Taylor's estimate EAR (1.067 - 0.229 P/D).
    pub projected_area_ratio_taylor: Real,
    pub hub_radius_m: Real,
    pub hub_x_range_m: [Real; 2],
    /// Each blade's spindle point, in the generator's frame (m): where its generator line
    /// (the reference line that skew and rake are measured from) meets the hub radius.
    /// The blade's spindle axis is the radial line through it, outward.
    pub spindle_points_m: Vec<Vec3>,
    pub distribution: RadialDistribution,
}

/// Continuous blade description: evaluates the distributions at any radius.
struct Blade<'a> {
    t: &'a BladeTables,
    z: Real,
    d: Real,
    r_tip: Real,
    r_hub: Real,
    params: &'a GeneratorParams,
    chord_scale: Real,
    pitch_scale: Real,
}

struct Station {
    r: Real,
    chord: Real,
    a: Real,
    b: Real,
    t_max: Real,
    pitch: Real,
    skew: Real,
    rake: Real,
}

impl Blade<'_> {
    fn raw_chord(&self, x: Real) -> Real {
        self.t.chord_coef.eval(x).max(0.0) * self.d * self.params.ear / self.z
    }

    fn station(&self, r: Real) -> Station {
        let x = r / self.r_tip;
        let p = self.params;
        let t_edge = p.leading_edge_thickness.max(p.trailing_edge_thickness);
        let chord = (self.chord_scale * self.raw_chord(x)).max(4.0 * t_edge);
        let t_max = ((self.t.ar.eval(x) - self.t.br.eval(x) * self.z) * self.d * p.thickness_scale)
            .max(t_edge);
        let u = ((r - self.r_hub) / (self.r_tip - self.r_hub)).max(0.0);
        let skew = p.skew * u * u
            + self
                .t
                .skew_deg
                .as_ref()
                .map_or(0.0, |s| s.eval(x).to_radians());
        let rake = (r - self.r_hub) * p.rake.tan()
            + self.t.rake_mm.as_ref().map_or(0.0, |s| s.eval(x) * 1e-3);
        Station {
            r,
            chord,
            a: self.t.a_over_c.eval(x) * chord,
            b: self.t.b_over_c.eval(x).clamp(0.05, 0.95) * chord,
            t_max,
            pitch: self.pitch_scale * self.t.pitch_factor.eval(x) * p.pitch_ratio * self.d,
            skew,
            rake,
        }
    }

    /// Closed section polygon at station `s`: face from LE to TE, then back from TE to LE,
    /// in propeller.md's frame (X toward the back), for blade angle offset `theta0`.
    fn section(&self, s: &Station, n: usize, theta0: Real, out: &mut Vec<Vec3>) {
        let x = s.r / self.r_tip;
        let phi = (s.pitch / (2.0 * PI * s.r)).atan();
        let (sp, cp) = phi.sin_cos();
        let p = self.params;
        let mut face = Vec::with_capacity(n);
        let mut back = Vec::with_capacity(n);
        for j in 0..n {
            let xi = 0.5 * (1.0 - (PI * j as Real / (n - 1) as Real).cos());
            let xc = xi * s.chord;
            let (pp, t_edge) = if xc < s.b {
                ((s.b - xc) / s.b, p.leading_edge_thickness)
            } else {
                (-(xc - s.b) / (s.chord - s.b), p.trailing_edge_thickness)
            };
            let (v1, v2) = self.t.v1_v2(x, pp.clamp(-1.0, 1.0));
            let span = (s.t_max - t_edge).max(0.0);
            let y_face = v1 * span;
            let y_back = (v1 + v2) * span + t_edge;
            face.push((s.a - xc, y_face));
            back.push((s.a - xc, y_back));
        }
        let mut put = |(x1, y): (Real, Real)| {
            let xr = x1 * cp - y * sp;
            let yr = x1 * sp + y * cp;
            let big_x = -s.rake - s.r * s.skew * phi.tan() + yr;
            let theta = s.skew - xr / s.r + theta0;
            out.push([big_x, s.r * theta.sin(), s.r * theta.cos()]);
        };
        for &f in &face {
            put(f);
        }
        for &b in back.iter().rev() {
            put(b);
        }
    }
}

/// Build the propeller surface (blades + hub) in the propeller frame.
pub fn generate(
    blades: u32,
    diameter: Real,
    hub_ratio: Real,
    hand: Hand,
    params: &GeneratorParams,
    tables: &BladeTables,
) -> (TriSurface, GeneratorInfo) {
    let r_tip = 0.5 * diameter;
    let r_hub = hub_ratio * r_tip;
    let mut blade = Blade {
        t: tables,
        z: blades as Real,
        d: diameter,
        r_tip,
        r_hub,
        params,
        chord_scale: 1.0,
        pitch_scale: 1.0,
    };
    // Chord scale for the requested EAR over r_h..R, and pitch scale for the mean P/D,
    // by composite Simpson on the continuous distributions.
    let simpson = |f: &dyn Fn(Real) -> Real| -> Real {
        let n = 2000;
        let h = (r_tip - r_hub) / n as Real;
        let mut s = f(r_hub) + f(r_tip);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * f(r_hub + i as Real * h);
        }
        s * h / 3.0
    };
    let raw_area = simpson(&|r| blade.raw_chord(r / r_tip));
    blade.chord_scale = params.ear * PI * r_tip * r_tip / (blades as Real * raw_area);
    let c_int = simpson(&|r| blade.station(r).chord);
    let cp_int = simpson(&|r| blade.station(r).chord * blade.t.pitch_factor.eval(r / r_tip));
    blade.pitch_scale = c_int / cp_int;
    let par_sections = blades as Real
        * simpson(&|r| {
            let s = blade.station(r);
            s.chord * (s.pitch / (2.0 * PI * r)).atan().cos()
        })
        / (PI * r_tip * r_tip);

    // Radial stations: embedded root, hub, then clustered toward the tip; 0.7R exactly.
    let n = params.radial_sections;
    let mut radii = vec![0.9 * r_hub, r_hub];
    for i in 1..=n {
        let u = i as Real / n as Real;
        radii.push(r_hub + (r_tip - r_hub) * (0.5 * PI * u).sin());
    }
    let k07 = (2..radii.len())
        .min_by(|&a, &b| {
            (radii[a] - 0.7 * r_tip)
                .abs()
                .total_cmp(&(radii[b] - 0.7 * r_tip).abs())
        })
        .expect("stations");
    radii[k07] = 0.7 * r_tip;
    let stations: Vec<Station> = radii.iter().map(|&r| blade.station(r)).collect();

    let nc = params.chordwise_points;
    let ring = 2 * nc;
    let mut surface = TriSurface::default();
    // Seen from behind the blades turn in the hand's sense: y mirrored for the right hand.
    let map = |v: Vec3| -> Vec3 { [-v[0], -hand.sense() * v[1], v[2]] };
    for k in 0..blades {
        let theta0 = 2.0 * PI * k as Real / blades as Real;
        let mut pts = Vec::with_capacity(stations.len() * ring);
        for s in &stations {
            blade.section(s, nc, theta0, &mut pts);
        }
        let base = surface.vertices.len() as u32;
        let t0 = surface.triangles.len();
        surface.vertices.extend(pts.into_iter().map(map));
        let id = |i: usize, j: usize| base + (i * ring + j % ring) as u32;
        for i in 0..stations.len() - 1 {
            for j in 0..ring {
                surface
                    .triangles
                    .push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
                surface
                    .triangles
                    .push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            }
        }
        // Caps: a ladder between face point j and back point j (ring index 2nc-1-j).
        let last = stations.len() - 1;
        for j in 0..nc - 1 {
            let (a, b, c, d) = (j, j + 1, ring - 2 - j, ring - 1 - j);
            surface
                .triangles
                .push([id(last, a), id(last, b), id(last, c)]);
            surface
                .triangles
                .push([id(last, a), id(last, c), id(last, d)]);
            surface.triangles.push([id(0, b), id(0, a), id(0, c)]);
            surface.triangles.push([id(0, c), id(0, a), id(0, d)]);
        }
        let t1 = surface.triangles.len();
        surface.part.extend(std::iter::repeat_n(k, t1 - t0));
        surface.orient_outward(t0..t1);
    }

    // Hub: a chamfered cylinder covering the root sections' axial extent.
    let mut xr = [Real::MAX, Real::MIN];
    for v in &surface.vertices {
        if v[1].hypot(v[2]) <= r_hub * (1.0 + 1e-9) {
            xr = [xr[0].min(v[0]), xr[1].max(v[0])];
        }
    }
    let margin = 0.3 * r_hub;
    let (xa, xb) = (xr[0] - margin, xr[1] + margin);
    let ch = 0.2 * r_hub;
    let profile = [
        (xa, 0.8 * r_hub),
        (xa + ch, r_hub),
        (xb - ch, r_hub),
        (xb, 0.8 * r_hub),
    ];
    let m = params.hub_segments;
    let base = surface.vertices.len() as u32;
    let t0 = surface.triangles.len();
    surface.vertices.push([xa, 0.0, 0.0]);
    surface.vertices.push([xb, 0.0, 0.0]);
    for &(x, rho) in &profile {
        for q in 0..m {
            let th = 2.0 * PI * q as Real / m as Real;
            surface.vertices.push([x, rho * th.sin(), rho * th.cos()]);
        }
    }
    let hid = |p: usize, q: usize| base + 2 + (p * m + q % m) as u32;
    for q in 0..m {
        surface.triangles.push([base, hid(0, q + 1), hid(0, q)]);
        for p in 0..profile.len() - 1 {
            surface
                .triangles
                .push([hid(p, q), hid(p, q + 1), hid(p + 1, q + 1)]);
            surface
                .triangles
                .push([hid(p, q), hid(p + 1, q + 1), hid(p + 1, q)]);
        }
        let p = profile.len() - 1;
        surface.triangles.push([base + 1, hid(p, q), hid(p, q + 1)]);
    }
    let t1 = surface.triangles.len();
    surface.part.extend(std::iter::repeat_n(blades, t1 - t0));
    surface.orient_outward(t0..t1);

    let dist = RadialDistribution {
        r_over_r: radii.iter().map(|r| r / r_tip).collect(),
        chord_m: stations.iter().map(|s| s.chord).collect(),
        pitch_m: stations.iter().map(|s| s.pitch).collect(),
        t_max_m: stations.iter().map(|s| s.t_max).collect(),
        skew_rad: stations.iter().map(|s| s.skew).collect(),
        rake_m: stations.iter().map(|s| s.rake).collect(),
    };
    let info = GeneratorInfo {
        section_family: tables.family.clone(),
        chord_scale: blade.chord_scale,
        pitch_scale: blade.pitch_scale,
        pitch_07_m: blade.station(0.7 * r_tip).pitch,
        projected_area_ratio_sections: par_sections,
        projected_area_ratio_taylor: params.ear * (1.067 - 0.229 * params.pitch_ratio),
        hub_radius_m: r_hub,
        hub_x_range_m: [xa, xb],
        spindle_points_m: (0..blades)
            .map(|k| {
                // The generator line's point at the hub (chord and thickness offsets 0),
                // as `Blade::section` places it, and mirrored as `map` does.
                let s = blade.station(r_hub);
                let phi = (s.pitch / (2.0 * PI * s.r)).atan();
                let big_x = -s.rake - s.r * s.skew * phi.tan();
                let theta = s.skew + 2.0 * PI * k as Real / blades as Real;
                map([big_x, s.r * theta.sin(), s.r * theta.cos()])
            })
            .collect(),
        distribution: dist,
    };
    (surface, info)
}
