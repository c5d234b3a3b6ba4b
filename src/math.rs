//! Scalar and small-vector aliases used throughout icemill (after parry's `math` module).

/// The one floating-point type of the solver.
pub type Real = f64;
/// A point or vector in 3D, stored as a plain array so that nodal fields are flat slices.
pub type Vec3 = [Real; 3];

#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn scale(a: Vec3, s: Real) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> Real {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub fn norm(a: Vec3) -> Real {
    dot(a, a).sqrt()
}

/// Monotone piecewise-cubic Hermite interpolation (Fritsch–Carlson, as SciPy's `PchipInterpolator`).
///
/// $C^1$, with no overshoot between data points, so a tabulated chord that falls to zero at
/// the tip stays non-negative. Outside the table the end values are held constant.
#[derive(Clone, Debug)]
pub struct Pchip {
    x: Vec<Real>,
    y: Vec<Real>,
    d: Vec<Real>,
}

impl Pchip {
    /// `x` must be strictly increasing with at least two points (checked by the caller's
    /// validation; a violation here is a programming error).
    pub fn new(x: &[Real], y: &[Real]) -> Self {
        assert!(
            x.len() >= 2 && x.len() == y.len(),
            "Pchip needs >= 2 matching points"
        );
        let n = x.len();
        let h: Vec<Real> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
        let delta: Vec<Real> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        let mut d = vec![0.0; n];
        if n == 2 {
            d[0] = delta[0];
            d[1] = delta[0];
        } else {
            for i in 1..n - 1 {
                if delta[i - 1] * delta[i] > 0.0 {
                    let w1 = 2.0 * h[i] + h[i - 1];
                    let w2 = h[i] + 2.0 * h[i - 1];
                    d[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i]);
                }
            }
            d[0] = end_slope(h[0], h[1], delta[0], delta[1]);
            d[n - 1] = end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
        }
        Pchip {
            x: x.to_vec(),
            y: y.to_vec(),
            d,
        }
    }

    pub fn eval(&self, t: Real) -> Real {
        let n = self.x.len();
        if t <= self.x[0] {
            return self.y[0];
        }
        if t >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let i = match self.x.partition_point(|&xi| xi <= t) {
            0 => 0,
            k => (k - 1).min(n - 2),
        };
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s),
            s * (1.0 - s) * (1.0 - s),
            s * s * (3.0 - 2.0 * s),
            s * s * (s - 1.0),
        );
        h00 * self.y[i] + h10 * h * self.d[i] + h01 * self.y[i + 1] + h11 * h * self.d[i + 1]
    }
}

/// SciPy's three-point end condition, limited to keep monotonicity.
fn end_slope(h0: Real, h1: Real, m0: Real, m1: Real) -> Real {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if d.signum() != m0.signum() {
        0.0
    } else if m0.signum() != m1.signum() && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pchip_reproduces_data_and_lines() {
        let x = [0.0, 1.0, 2.5, 4.0];
        let y = [1.0, 3.0, 6.0, 9.0]; // a line of slope 2
        let p = Pchip::new(&x, &y);
        for (xi, yi) in x.iter().zip(y) {
            assert!((p.eval(*xi) - yi).abs() < 1e-12);
        }
        assert!((p.eval(1.7) - 4.4).abs() < 1e-12);
    }

    #[test]
    fn pchip_does_not_overshoot_a_step() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 0.0, 1.0, 1.0];
        let p = Pchip::new(&x, &y);
        for k in 0..=300 {
            let v = p.eval(k as f64 * 0.01);
            assert!((-1e-12..=1.0 + 1e-12).contains(&v), "overshoot {v}");
        }
    }
}
