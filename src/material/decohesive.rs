//! Elastic-decohesive model (Schreyer et al. 2006; seed eqs 5-9). OWNED BY THE MATERIAL WORK:
//! this is the contract other modules rely on; the return mapping is filled in there.

use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

/// Strength parameters of the decohesive failure function (seed Tables 2 and 3).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecohesiveParams {
    /// Tensile failure stress tau_nf (Pa).
    pub tau_nf: f64,
    /// Shear failure stress tau_sf (Pa).
    pub tau_sf: f64,
    /// Normal jump at full opening u_0 (m).
    pub u0: f64,
    /// Shear magnification factor s_m (-).
    pub s_m: f64,
    /// Exponent kappa (-), derived from s_m by s_m^2 (1 - exp(-kappa)) = 1.
    pub kappa: f64,
    /// Uniaxial compressive failure stress f'_c (Pa).
    pub fc: f64,
}

impl DecohesiveParams {
    /// `kappa = -ln(1 - 1/s_m^2)` from `s_m^2 (1 - exp(-kappa)) = 1` (needs s_m > 1).
    pub fn kappa_from_sm(s_m: f64) -> f64 {
        -(1.0 - 1.0 / (s_m * s_m)).ln()
    }

    /// Seed Table 2 (calc 1, intact ice).
    pub fn table2() -> Self {
        let s_m = 4.0;
        DecohesiveParams {
            tau_nf: 15.0e3,
            tau_sf: 9.0e3,
            u0: 100.0,
            s_m,
            kappa: Self::kappa_from_sm(s_m),
            fc: 75.0e3,
        }
    }

    /// Seed Table 3 (calc 2, weakened ice).
    pub fn table3() -> Self {
        let s_m = 4.0;
        DecohesiveParams {
            tau_nf: 300.0,
            tau_sf: 180.0,
            u0: 100.0,
            s_m,
            kappa: Self::kappa_from_sm(s_m),
            fc: 1500.0,
        }
    }
}

/// One crack (lead) at a material point: normal at `angle` (rad from +x), jumps `un`, `ut` (m).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Crack {
    pub angle: f64,
    pub un: f64,
    pub ut: f64,
}

/// Placeholder until the return mapping lands: elastic update.
pub fn update_stress_placeholder(stress: Sym2, de_stress: Sym2) -> Sym2 {
    stress + de_stress
}
