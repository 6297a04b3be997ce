//! Plane-stress isotropic linear elasticity.
//!
//! `sigma = E/(1-nu^2) [ (1-nu) e + nu tr(e) I ]` for the in-plane 2x2 strain `e` (validation/physics.md; seed eq 8
//! with the plane-stress reduction). `E` in Pa, `nu` dimensionless, strain tensor components.
//! The seed's Table 1 gives the 3D bulk and shear moduli `B`, `G`; they map to `E`, `nu` through the 3D
//! relations `E = 9BG/(3B+G)`, `nu = (3B-2G)/(2(3B+G))` ([`Elastic::from_bulk_shear`]).

use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

/// Isotropic plane-stress elasticity, Young's modulus `e` (Pa) and Poisson's ratio `nu`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Elastic {
    /// Young's modulus E (Pa).
    pub e: f64,
    /// Poisson's ratio nu (-), in (-1, 0.5].
    pub nu: f64,
}

impl Elastic {
    /// From Young's modulus (Pa) and Poisson's ratio. No validation: see [`Elastic::validate`].
    pub const fn new(e: f64, nu: f64) -> Self {
        Elastic { e, nu }
    }

    /// From the 3D bulk modulus `b` and shear modulus `g` (Pa): `E = 9BG/(3B+G)`,
    /// `nu = (3B-2G)/(2(3B+G))`.
    pub fn from_bulk_shear(b: f64, g: f64) -> Self {
        Elastic {
            e: 9.0 * b * g / (3.0 * b + g),
            nu: (3.0 * b - 2.0 * g) / (2.0 * (3.0 * b + g)),
        }
    }

    /// The seed's Table 1: `B = 11.905e5 Pa`, `G = 3.6765e5 Pa` (E = 1.0e6 Pa, nu = 0.36).
    pub fn seed() -> Self {
        Self::from_bulk_shear(11.905e5, 3.6765e5)
    }

    /// Checks `E > 0` and `-1 < nu < 0.5` (plane stress needs `nu != +-1`; `nu <= 0.5` for a positive
    /// 3D bulk modulus, and `nu = 0.5` is allowed). Returns a message naming what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.e.is_finite() && self.e > 0.0) {
            return Err(format!(
                "Young's modulus E = {} Pa: must be finite and > 0",
                self.e
            ));
        }
        if !(self.nu.is_finite() && self.nu > -1.0 && self.nu <= 0.5) {
            return Err(format!(
                "Poisson's ratio nu = {}: must lie in (-1, 0.5]",
                self.nu
            ));
        }
        Ok(())
    }

    /// Shear modulus `G = E / (2 (1 + nu))` (Pa).
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        self.e / (2.0 * (1.0 + self.nu))
    }

    /// 3D bulk modulus `B = E / (3 (1 - 2 nu))` (Pa); infinite for nu = 0.5.
    #[inline]
    pub fn bulk_modulus(&self) -> f64 {
        self.e / (3.0 * (1.0 - 2.0 * self.nu))
    }

    /// Plane-stress P-wave modulus `E / (1 - nu^2)` (Pa): the stiffness of a longitudinal wave in a
    /// thin plate.
    #[inline]
    pub fn plate_modulus(&self) -> f64 {
        self.e / (1.0 - self.nu * self.nu)
    }

    /// Plane-stress longitudinal wave speed `sqrt(E / ((1 - nu^2) rho))` (m/s) for density `rho` (kg/m3).
    #[inline]
    pub fn wave_speed(&self, rho: f64) -> f64 {
        (self.plate_modulus() / rho).sqrt()
    }

    /// Speed of the explicit MPM's CFL condition on a 2D grid, `sqrt((D + G) / rho)` (m/s) with
    /// `D = E/(1-nu^2)`, `G = E/(2(1+nu))`: the P- and S-wave speeds combined, `sqrt(c_p^2 + c_s^2)`
    /// (40.67 m/s for Table 1 at 917 kg/m3, 1.149 `c_p`). The 1D bound `dx / c_p` is not a stable step
    /// in 2D: measured with it, calc 1 (bilinear, 4 points per cell) is stable at 0.8 of it and not at
    /// 0.9, and calc 2 gains energy at 0.9 (validation/hard-cases/report.md). With this speed the
    /// CFL factor is the fraction of a step that is stable in the studies (validation/report).
    #[inline]
    pub fn cfl_speed(&self, rho: f64) -> f64 {
        ((self.plate_modulus() + self.shear_modulus()) / rho).sqrt()
    }

    /// Stress (Pa) from strain: `sigma = E/(1-nu^2) [ (1-nu) e + nu tr(e) I ]`.
    #[inline]
    pub fn stress(&self, e: Sym2) -> Sym2 {
        let d = self.plate_modulus();
        let tr = e.xx + e.yy;
        let a = d * (1.0 - self.nu);
        Sym2::new(
            a * e.xx + d * self.nu * tr,
            a * e.yy + d * self.nu * tr,
            a * e.xy,
        )
    }

    /// Strain from stress (the compliance): `e = [(1+nu) sigma - nu tr(sigma) I] / E`.
    #[inline]
    pub fn strain(&self, s: Sym2) -> Sym2 {
        let tr = s.xx + s.yy;
        let a = (1.0 + self.nu) / self.e;
        let b = self.nu / self.e;
        Sym2::new(a * s.xx - b * tr, a * s.yy - b * tr, a * s.xy)
    }

    /// Recoverable elastic energy density `sigma : E^-1 : sigma / 2` (J/m3 = Pa).
    #[inline]
    pub fn energy(&self, s: Sym2) -> f64 {
        0.5 * s.ddot(&self.strain(s))
    }

    /// Tangent stiffness as a 3x3 matrix acting on `[e_xx, e_yy, e_xy]` (tensor shear) giving
    /// `[s_xx, s_yy, s_xy]`.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let d = self.plate_modulus();
        [
            [d, d * self.nu, 0.0],
            [d * self.nu, d, 0.0],
            [0.0, 0.0, d * (1.0 - self.nu)],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_moduli() {
        let el = Elastic::seed();
        assert!((el.e - 1.0e6).abs() < 50.0, "E = {}", el.e);
        assert!((el.nu - 0.36).abs() < 1e-4, "nu = {}", el.nu);
        assert!((el.shear_modulus() - 3.6765e5).abs() < 1.0);
        assert!((el.bulk_modulus() - 11.905e5).abs() < 5.0);
    }

    #[test]
    fn uniaxial_stress_and_pure_shear() {
        let el = Elastic::new(1.0e6, 0.3);
        // uniaxial stress: e_xx = s/E, e_yy = -nu s/E gives sigma = (s, 0, 0)
        let s = 1234.0;
        let sig = el.stress(Sym2::new(s / el.e, -el.nu * s / el.e, 0.0));
        assert!((sig.xx - s).abs() < 1e-9 && sig.yy.abs() < 1e-9 && sig.xy.abs() < 1e-12);
        // pure shear: sigma_xy = 2 G e_xy
        let sig = el.stress(Sym2::new(0.0, 0.0, 1e-3));
        assert!((sig.xy - 2.0 * el.shear_modulus() * 1e-3).abs() < 1e-9);
        // compliance inverts stiffness
        let e = Sym2::new(1e-3, -2e-4, 3e-4);
        assert!((el.strain(el.stress(e)) - e).norm() < 1e-15);
    }

    #[test]
    fn validation_messages() {
        assert!(
            Elastic::new(-1.0, 0.3)
                .validate()
                .unwrap_err()
                .contains("E = -1")
        );
        assert!(
            Elastic::new(1.0, 0.7)
                .validate()
                .unwrap_err()
                .contains("nu = 0.7")
        );
        assert!(Elastic::seed().validate().is_ok());
    }
}
