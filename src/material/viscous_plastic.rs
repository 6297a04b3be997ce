//! Hibler's (1979) viscous-plastic rheology: the ice strength and the elliptic yield curve (seed
//! eqs 10-11), used by the envelope comparison (the seed's Figure 3).
//!
//! Strength per unit length `P = P* h A exp(-K (1 - A))` (N/m), elliptic yield curve with
//! eccentricity `e` in principal, thickness-integrated stress space:
//! `((s1 + s2 + P)/P)^2 + ((s1 - s2) e / P)^2 = 1`. Divided by `h` it is a curve in Cauchy stress
//! (Pa), which is what the decohesive surface is drawn in. Its uniaxial compressive strength is
//! `2 P / (1 + e^2)`. The seed's eq 11 prints `2 P* exp(-K(1-A))/(1+e^2)` (446 Pa for the seed's
//! values), i.e. it drops the factor `A`; keeping it gives 402 Pa. [`Ellipse::keep_a`] says which.

use serde::{Deserialize, Serialize};

/// Parameters of Hibler's ellipse. Defaults are the seed's / Schulkes et al.'s values.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ellipse {
    /// P* (N/m2): strength constant, default 5e3.
    pub p_star: f64,
    /// K (-): concentration constant, default 15.
    pub k: f64,
    /// A (-): compactness in (0, 1], default 0.9.
    pub a: f64,
    /// h (m): ice thickness, default 2 (only matters for the thickness-integrated strength).
    pub h: f64,
    /// e (-): eccentricity (ratio of the axes), default 2.
    pub e: f64,
    /// Keep the factor A in the strength per unit thickness (`true`, Hibler's eq 10 divided by h)
    /// or drop it as the seed's eq 11 does (`false`, the default, which reproduces the seed's
    /// "about 450 Pa" and its Figure 3).
    pub keep_a: bool,
}

impl Default for Ellipse {
    fn default() -> Self {
        Ellipse {
            p_star: 5.0e3,
            k: 15.0,
            a: 0.9,
            h: 2.0,
            e: 2.0,
            keep_a: false,
        }
    }
}

impl Ellipse {
    /// Ice strength per unit length `P = P* h A exp(-K(1-A))` (N/m).
    pub fn strength_per_length(&self) -> f64 {
        self.p_star * self.h * self.a * (-self.k * (1.0 - self.a)).exp()
    }

    /// Strength per unit thickness (Pa): `P/h` with `A` kept, or `P* exp(-K(1-A))` with it dropped.
    pub fn strength(&self) -> f64 {
        let a = if self.keep_a { self.a } else { 1.0 };
        self.p_star * a * (-self.k * (1.0 - self.a)).exp()
    }

    /// Uniaxial compressive strength per unit thickness `2 P/(1 + e^2)` (Pa), positive.
    pub fn uniaxial_compressive_strength(&self) -> f64 {
        2.0 * self.strength() / (1.0 + self.e * self.e)
    }

    /// The yield function value `((s1+s2+P)/P)^2 + ((s1-s2) e/P)^2 - 1` (dimensionless; < 0 inside)
    /// for principal Cauchy stresses (Pa).
    pub fn yield_value(&self, s1: f64, s2: f64) -> f64 {
        let p = self.strength();
        ((s1 + s2 + p) / p).powi(2) + ((s1 - s2) * self.e / p).powi(2) - 1.0
    }

    /// Point of the ellipse at parameter `t` (rad): `s1 + s2 = -P + P cos t`, `s1 - s2 = (P/e) sin t`.
    pub fn point(&self, t: f64) -> (f64, f64) {
        let p = self.strength();
        let u = -p + p * t.cos();
        let w = p / self.e * t.sin();
        (0.5 * (u + w), 0.5 * (u - w))
    }

    /// Distance from the origin to the ellipse along the direction `(cos beta, sin beta)` in the
    /// principal plane, or `None` if that ray misses it (the ellipse passes through the origin and
    /// lies in the compressive half-plane `s1 + s2 <= 0`).
    pub fn radius(&self, beta: f64) -> Option<f64> {
        // ((r(c+s) + P)/P)^2 + (r(c-s) e/P)^2 = 1  =>  r [ r ((c+s)^2 + e^2 (c-s)^2) + 2P (c+s) ] = 0
        let (s, c) = beta.sin_cos();
        let a = (c + s).powi(2) + self.e * self.e * (c - s).powi(2);
        let r = -2.0 * self.strength() * (c + s) / a;
        (r > 0.0).then_some(r)
    }

    /// Checks the parameters, with a message naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            ("p_star", self.p_star),
            ("k", self.k),
            ("h", self.h),
            ("e", self.e),
        ];
        for (n, v) in checks {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "ellipse parameter {n} = {v}: must be finite and > 0"
                ));
            }
        }
        if !(self.a > 0.0 && self.a <= 1.0) {
            return Err(format!(
                "ellipse parameter a = {}: compactness must lie in (0, 1]",
                self.a
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_strengths() {
        let el = Ellipse::default();
        // the seed's eq 11 value (A dropped): 2 * 5e3 * exp(-1.5) / 5
        assert!((el.uniaxial_compressive_strength() - 446.26).abs() < 0.01);
        let kept = Ellipse { keep_a: true, ..el };
        assert!((kept.uniaxial_compressive_strength() - 401.6).abs() < 0.1);
        assert!((el.strength_per_length() - 5e3 * 2.0 * 0.9 * (-1.5f64).exp()).abs() < 1e-9);
    }

    #[test]
    fn points_and_radii_lie_on_the_curve() {
        let el = Ellipse::default();
        for i in 0..64 {
            let (s1, s2) = el.point(i as f64 * 0.1);
            assert!(el.yield_value(s1, s2).abs() < 1e-12);
        }
        // uniaxial compression along -s2 meets it at 2P/(1+e^2)
        let r = el.radius(-std::f64::consts::FRAC_PI_2).unwrap();
        assert!((r - el.uniaxial_compressive_strength()).abs() < 1e-9);
        let beta = 3.5f64;
        let r = el.radius(beta).unwrap();
        assert!(el.yield_value(r * beta.cos(), r * beta.sin()).abs() < 1e-12);
        assert!(el.radius(0.3).is_none());
    }
}
