//! Hibler's (1979) viscous-plastic rheology: the ice strength and the elliptic yield curve (seed
//! eqs 10-11), used by the envelope comparison (the seed's Figure 3), and the constitutive model
//! [`ViscousPlastic`] (Hibler's viscous-plastic law advanced with an elastic-viscous-plastic scheme
//! after Hunke and Dukowicz 1997, see there) used by the single-point driver and the MPM.
//!
//! Strength per unit length `P = P* h A exp(-K (1 - A))` (N/m), elliptic yield curve with
//! eccentricity `e` in principal, thickness-integrated stress space:
//! `((s1 + s2 + P)/P)^2 + ((s1 - s2) e / P)^2 = 1`. Divided by `h` it is a curve in Cauchy stress
//! (Pa), which is what the decohesive surface is drawn in. Its uniaxial compressive strength is
//! `2 P / (1 + e^2)`. The seed's eq 11 prints `2 P* exp(-K(1-A))/(1+e^2)` (446 Pa for the seed's
//! values), i.e. it drops the factor `A`; keeping it gives 402 Pa. [`Ellipse::keep_a`] says which.

use crate::tensor::Sym2;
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

/// How the viscosities are capped at small strain rates (both keep the stress inside the ellipse,
/// because both use the replacement pressure `P_r = 2 zeta Delta`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regularisation {
    /// Hibler (1979): `zeta = P / (2 max(Delta, Delta_min))`, i.e. `zeta_max = P/(2 Delta_min)`
    /// (`= 2.5e8 P` s for `Delta_min = 2e-9 s^-1`); replacement pressure
    /// `P_r = 2 zeta Delta = P min(1, Delta/Delta_min)`.
    Hibler,
    /// Kreyscher et al. (2000) smooth form: `zeta = P / (2 (Delta + Delta_min))`,
    /// `P_r = 2 zeta Delta = P Delta / (Delta + Delta_min)`.
    Kreyscher,
}

impl Regularisation {
    pub const NAMES: &'static [&'static str] = &["hibler", "kreyscher"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "hibler" => Some(Regularisation::Hibler),
            "kreyscher" => Some(Regularisation::Kreyscher),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Regularisation::Hibler => "hibler",
            Regularisation::Kreyscher => "kreyscher",
        }
    }
}

/// The viscous coefficients of Hibler's law at one strain rate (per unit thickness).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Viscosities {
    /// Strength per unit thickness `P/h` (Pa).
    pub p: f64,
    /// `Delta` (1/s).
    pub delta: f64,
    /// Bulk viscosity `zeta` per unit thickness (Pa s).
    pub zeta: f64,
    /// Shear viscosity `eta = zeta / e^2` per unit thickness (Pa s).
    pub eta: f64,
    /// Replacement pressure per unit thickness `P_r = 2 zeta Delta` (Pa).
    pub p_r: f64,
}

/// Hibler's (1979) viscous-plastic sea-ice rheology, advanced with an elastic-viscous-plastic
/// (EVP) relaxation so that it can run at the MPM's explicit elastic-wave time step.
///
/// **Viscous-plastic law** (Hibler 1979), in Cauchy stress per unit thickness (Pa; the
/// thickness-integrated quantities of Hibler are these times `h`, and `h` cancels throughout):
///
/// - strength `P = P* A exp(-K (1 - A))` (Pa) (`P* h A exp(-K(1-A))` N/m divided by `h`; with
///   [`ViscousPlastic::keep_a`] false the factor `A` is dropped as the seed's eq 11 does);
/// - `Delta = sqrt((e11^2 + e22^2)(1 + e^-2) + 4 e^-2 e12^2 + 2 e11 e22 (1 - e^-2))` (1/s),
///   `e_ij` the strain rate (tensor components);
/// - `zeta = P / (2 Delta)`, `eta = zeta / e^2` (Pa s), capped at small `Delta` as set by
///   [`Regularisation`] with `Delta_min` (Hibler: `zeta_max = P/(2 Delta_min) = 2.5e8 P` s);
/// - `sigma_VP = 2 eta e_dot + (zeta - eta) tr(e_dot) I - P_r/2 I`, `P_r = 2 zeta Delta`.
///
/// For `Delta > Delta_min` (Hibler cap) `sigma_VP` lies exactly on the ellipse
/// `((s1 + s2 + P)/P)^2 + ((s1 - s2) e / P)^2 = 1` (plastic flow, normal to the curve); below it it
/// is the plastic stress of the same flow direction scaled by `Delta/Delta_min < 1` (inside).
///
/// **EVP scheme.** Hunke and Dukowicz (1997) add an artificial elastic term,
/// `(1/E) d sigma/dt + sigma/(2 eta) + (eta - zeta)/(4 eta zeta) tr(sigma) I + P_r/(4 zeta) I = e_dot`.
/// As in CICE (Hunke 2001; `E = zeta/T` there, so that every stress component relaxes to
/// `sigma_VP` on one damping time), the three stress invariants here relax on a single time `T`:
///
/// `d sigma/dt = (sigma_VP(e_dot) - sigma) / T`, `T = zeta (1 + e^-2) / M` (s),
///
/// which is the Hunke-Dukowicz form with an elasticity of bulk stiffness `2 zeta/T = 2M/(1+e^-2)`
/// on `tr(sigma)` and `2 eta/T = 2M e^-2/(1+e^-2)` on the deviator: a linear part of
/// P-wave modulus exactly `M` (Pa) and Poisson ratio `(1 - e^-2)/(1 + e^-2)` (0.6 for e = 2), see
/// [`ViscousPlastic::linear_elastic`]. Unlike CICE, whose modulus scales with `zeta` and whose
/// stability comes from subcycling the momentum equation (default 120 subcycles of `dt/120`,
/// damping `T = E0 dt`, `E0 = 0.36`), the modulus `M` here is a constant chosen from the MPM's
/// CFL condition: the MPM step plays the part of CICE's subcycle. With the replacement pressure
/// the incremental stiffness in the elastic (rigid-ice) regime is largest in compression along a
/// plane wave, `M (1 + (1 + e^-2)^-1/2)` (1.894 M for e = 2; derivation: `d sigma_11/d e_11`
/// of `dt (sigma_VP - sigma)/T` with `d Delta/d e_11 = -(1+e^-2)^1/2`), so the wave speed the CFL
/// must use is [`ViscousPlastic::wave_speed`] `= sqrt(M (1 + (1 + e^-2)^-1/2) / rho)`.
/// The preset [`ViscousPlastic::hibler`] sets `M` so that this speed equals the Table 1 elastic
/// speed (35.4 m/s at 917 kg/m3): the VP run steps at exactly the CFL step of calc 2.
///
/// **Time integration.** Over a step of length `dt` the strain rate `e_dot = de/dt` (and with
/// it `zeta`, `eta`, `P_r`, `sigma_VP`, `T`) is frozen and the linear relaxation is integrated
/// exactly, `sigma_new = sigma_VP + (sigma_old - sigma_VP) f`, `f = exp(-dt/T)`
/// (`subcycles = 0`), or with `n` backward-Euler stress subcycles of `dt/n` as CICE does,
/// `f = (1 + dt/(n T))^-n` (`subcycles = n`). Both are unconditionally stable for the stress
/// and make `sigma_new` a convex combination of `sigma_old` and `sigma_VP`, so a stress inside the
/// (convex) ellipse stays inside it exactly (up to rounding): no projection is needed. Under
/// sustained flow the stress converges to `sigma_VP`, i.e. onto the yield curve.
///
/// Sources: Hibler (1979) J. Phys. Oceanogr. 9, 815-846; Hunke and Dukowicz (1997) J. Phys.
/// Oceanogr. 27, 1849-1867; Hunke (2001) J. Comput. Phys. 170, 18-38; Kreyscher et al. (2000)
/// J. Geophys. Res. 105, 11299-11320; seed eqs 10-11.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousPlastic {
    /// P* (N/m2 = Pa): strength constant (seed, Schulkes et al.: 5e3).
    pub p_star: f64,
    /// K (-): concentration constant (15).
    pub k: f64,
    /// e (-): eccentricity of the ellipse (2).
    pub e: f64,
    /// Delta_min (1/s): the viscous cap (Hibler: 2e-9).
    pub delta_min: f64,
    /// Keep the factor A in the strength (Hibler's eq 10, default) or drop it (seed eq 11).
    pub keep_a: bool,
    pub regularisation: Regularisation,
    /// M (Pa): P-wave modulus of the linear part of the EVP artificial elasticity.
    pub evp_modulus: f64,
    /// 0: exact exponential integration of the frozen-rate relaxation; n > 0: n backward-Euler
    /// stress subcycles per step.
    pub subcycles: u32,
}

impl ViscousPlastic {
    /// `1 + (1 + e^-2)^-1/2`: largest incremental P-wave stiffness of the scheme in units of `M`.
    #[inline]
    pub fn stiffness_factor(e: f64) -> f64 {
        1.0 + 1.0 / (1.0 + 1.0 / (e * e)).sqrt()
    }

    /// Hibler's values as used by Schulkes et al. (1998) and the seed: P* = 5e3 Pa, K = 15, e = 2,
    /// Delta_min = 2e-9 1/s (Hibler cap), A kept, exact integration, and
    /// `M = (D + G) / (k_p + k_s)` with Table 1's `D = E/(1 - nu^2)`, `G = E/(2(1+nu))` and the
    /// factors [`Self::stiffness_factor`], [`Self::shear_stiffness_factor`] (7.242e5 Pa), so that the
    /// CFL speed of the EVP scheme equals that of the Table 1 elasticity: the VP run steps at calc 2's step.
    pub fn hibler() -> Self {
        let el = super::Elastic::seed();
        let e = 2.0;
        ViscousPlastic {
            p_star: 5.0e3,
            k: 15.0,
            e,
            delta_min: 2.0e-9,
            keep_a: true,
            regularisation: Regularisation::Hibler,
            evp_modulus: (el.plate_modulus() + el.shear_modulus())
                / (Self::stiffness_factor(e) + Self::shear_stiffness_factor(e)),
            subcycles: 0,
        }
    }

    /// The ellipse of this model at compactness `a` (thickness `h` only matters for
    /// [`Ellipse::strength_per_length`]).
    pub fn ellipse(&self, a: f64, h: f64) -> Ellipse {
        Ellipse {
            p_star: self.p_star,
            k: self.k,
            a,
            h,
            e: self.e,
            keep_a: self.keep_a,
        }
    }

    /// Strength per unit thickness `P/h = P* A exp(-K(1-A))` (Pa) (A dropped if `!keep_a`).
    #[inline]
    pub fn strength(&self, a: f64) -> f64 {
        let f = if self.keep_a { a } else { 1.0 };
        self.p_star * f * (-self.k * (1.0 - a)).exp()
    }

    /// `Delta` (1/s) of the strain rate `d` (tensor components, 1/s).
    #[inline]
    pub fn delta(&self, d: Sym2) -> f64 {
        let ie2 = 1.0 / (self.e * self.e);
        let div = d.xx + d.yy;
        let ten = d.xx - d.yy;
        (div * div + ie2 * (ten * ten + 4.0 * d.xy * d.xy)).sqrt()
    }

    /// `zeta`, `eta`, `P_r` at strain rate `d` (1/s) and compactness `a`.
    #[inline]
    pub fn viscosities(&self, d: Sym2, a: f64) -> Viscosities {
        let p = self.strength(a);
        let delta = self.delta(d);
        let denom = match self.regularisation {
            Regularisation::Hibler => delta.max(self.delta_min),
            Regularisation::Kreyscher => delta + self.delta_min,
        };
        let zeta = 0.5 * p / denom;
        Viscosities {
            p,
            delta,
            zeta,
            eta: zeta / (self.e * self.e),
            p_r: p * delta / denom,
        }
    }

    /// The viscous-plastic stress `2 eta d + (zeta - eta) tr(d) I - P_r/2 I` (Pa).
    #[inline]
    pub fn vp_stress(&self, d: Sym2, a: f64) -> Sym2 {
        let v = self.viscosities(d, a);
        Self::stress_of(&v, d)
    }

    #[inline]
    fn stress_of(v: &Viscosities, d: Sym2) -> Sym2 {
        let iso = (v.zeta - v.eta) * (d.xx + d.yy) - 0.5 * v.p_r;
        Sym2::new(
            2.0 * v.eta * d.xx + iso,
            2.0 * v.eta * d.yy + iso,
            2.0 * v.eta * d.xy,
        )
    }

    /// EVP relaxation time `T = zeta (1 + e^-2) / M` (s).
    #[inline]
    pub fn relaxation_time(&self, zeta: f64) -> f64 {
        zeta * (1.0 + 1.0 / (self.e * self.e)) / self.evp_modulus
    }

    /// The linear part of the EVP artificial elasticity as a plane-stress [`super::Elastic`]: P-wave
    /// modulus `E/(1-nu^2) = M`, `nu = (1 - e^-2)/(1 + e^-2)` (used for the elastic-energy
    /// diagnostic; the CFL uses [`ViscousPlastic::wave_speed`]).
    pub fn linear_elastic(&self) -> super::Elastic {
        let ie2 = 1.0 / (self.e * self.e);
        let nu = (1.0 - ie2) / (1.0 + ie2);
        super::Elastic::new(self.evp_modulus * (1.0 - nu * nu), nu)
    }

    /// Largest wave speed of the EVP scheme `sqrt(M (1 + (1 + e^-2)^-1/2) / rho)` (m/s) at
    /// density `rho` (kg/m3).
    pub fn wave_speed(&self, rho: f64) -> f64 {
        (self.evp_modulus * Self::stiffness_factor(self.e) / rho).sqrt()
    }

    /// `e^-2 / (1 + e^-2)`: the incremental shear modulus of the scheme in units of `M`
    /// (`d sigma_12 = 2 G_vp d e_12`, `G_vp = M e^-2/(1 + e^-2)`, 0.2 M for e = 2).
    #[inline]
    pub fn shear_stiffness_factor(e: f64) -> f64 {
        let ie2 = 1.0 / (e * e);
        ie2 / (1.0 + ie2)
    }

    /// Speed of the MPM's CFL condition, `sqrt(M (k_p + k_s) / rho)` (m/s): the P-wave stiffness
    /// [`Self::stiffness_factor`] and the shear stiffness [`Self::shear_stiffness_factor`] combined,
    /// as [`super::Elastic::cfl_speed`] combines `D` and `G`.
    pub fn cfl_speed(&self, rho: f64) -> f64 {
        (self.evp_modulus * (Self::stiffness_factor(self.e) + Self::shear_stiffness_factor(self.e))
            / rho)
            .sqrt()
    }

    /// Step of an explicit (non-EVP) VP scheme at cell size `dx` (m): the viscous diffusion limit
    /// `dt = rho h dx^2 / (2 zeta_max h) = rho dx^2 Delta_min / P` (s), with `zeta_max = P/(2
    /// Delta_min)` per unit thickness, density `rho` (kg/m3) and compactness `a`.
    pub fn explicit_vp_step(&self, rho: f64, dx: f64, a: f64) -> f64 {
        rho * dx * dx / (2.0 * 0.5 * self.strength(a) / self.delta_min)
    }

    /// Advances `state` over a step `dt` (s) with strain increment `de`: strain rate `de/dt`
    /// frozen over the step, stress relaxed toward `sigma_VP` (see the type's documentation).
    /// Compactness and thickness are read from the state and not changed. Allocation-free.
    #[inline]
    pub fn update(
        &self,
        state: &mut super::PointState,
        de: Sym2,
        dt: f64,
    ) -> Result<(), super::MaterialError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(super::MaterialError::InvalidTimeStep { dt });
        }
        let a = state.compactness;
        if !(a.is_finite() && a > 0.0 && a <= 1.0) {
            return Err(super::MaterialError::InvalidCompactness { a });
        }
        let d = de * (1.0 / dt);
        let v = self.viscosities(d, a);
        let target = Self::stress_of(&v, d);
        let x = dt / self.relaxation_time(v.zeta);
        let f = if self.subcycles == 0 {
            (-x).exp()
        } else {
            let n = self.subcycles as f64;
            (1.0 + x / n).powf(-n)
        };
        let s = target + (state.stress - target) * f;
        if !(s.xx.is_finite() && s.yy.is_finite() && s.xy.is_finite()) {
            return Err(super::MaterialError::NonFinite { what: "VP stress" });
        }
        state.stress = s;
        Ok(())
    }

    /// Checks the parameters, with a message naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        for (n, v) in [
            ("p_star", self.p_star),
            ("eccentricity", self.e),
            ("delta_min", self.delta_min),
            ("evp_modulus", self.evp_modulus),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{n} = {v}: must be finite and > 0"));
            }
        }
        if !(self.k.is_finite() && self.k >= 0.0) {
            return Err(format!("k = {}: must be finite and >= 0", self.k));
        }
        Ok(())
    }
}

/// Drives a point along a constant strain-rate path: `steps` steps of `dt` (s) at strain rate
/// `rate` (1/s), each a [`crate::material::Material::update`] with `de = rate dt`. A minimal
/// rate-driven loop for tests and quick checks (the full path driver is `crate::driver`).
pub fn drive_rate(
    mat: &super::Material,
    state: &mut super::PointState,
    rate: Sym2,
    dt: f64,
    steps: usize,
    length: f64,
) -> Result<(), super::MaterialError> {
    for _ in 0..steps {
        mat.update(state, rate * dt, dt, length)?;
    }
    Ok(())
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
