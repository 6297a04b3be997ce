//! Elastic-decohesive model (Schreyer et al. 2006; seed eqs 5-9): parameters, crack state and the
//! return mapping that [`crate::material::Material::update`] runs for every material point.
//!
//! # Equations (SI units)
//! A crack (lead) has a unit normal `n = (cos a, sin a)`, tangent `t = (-sin a, cos a)` and a
//! displacement jump `[u] = u_n n + u_t t` (m). Its decohesion strain, regularised over the length
//! `L` (m) of the material point, is (seed eq 7, symmetric part)
//!
//! ```text
//! e_d = (1/L) sym([u] (x) n) = (u_n n(x)n + u_t sym(t(x)n)) / L                       (-)
//! sigma = E : (e - sum_cracks e_d)                                                    (seed eq 8, Pa)
//! ```
//!
//! with `E` the plane-stress elasticity ([`Elastic`](super::Elastic)). In the crack's frame a jump increment
//! `(du_n, du_t)` changes the tractions by
//! `d tau_n = -D du_n / L`, `d sigma_tt = -nu D du_n / L`, `d tau_t = -G du_t / L`
//! (`D = E/(1-nu^2)`, `G = E/(2(1+nu))`).
//! Failure function `F_n(tau_n, tau_t, sigma_tt; f_n)`: [`super::failure`] (seed eqs 5-6), softening
//! `f_n = <1 - u_n/u_0>`.
//!
//! # Return mapping (one strain increment `de`)
//! 1. Trial stress `sigma_tr = sigma + E : de`.
//! 2. Point without cracks: if [`failure::elastic_bound`]`(sigma_tr) < TOL_F` the step is elastic
//!    (no search). Otherwise `F = max_n F_n` ([`failure::max_over_directions`], `f_n = 1`); if
//!    `F > TOL_F` a crack is created at the normal that maximises `F_n` where the elastic stress path
//!    of the increment crosses `F = 0` (one or two Newton steps, `initiation_angle`; not at the
//!    overshooting trial stress, which would make the orientation first-order in the increment).
//! 3. Every crack is brought back to its admissible set ("sweeps", Gauss-Seidel over the cracks of the
//!    point, each correction starting from the stress left by the previous one, repeated until no crack
//!    needs a correction; at most [`MAX_SWEEPS`], accelerated by Aitken extrapolation when two cracks
//!    interact; a single crack needs one correction):
//!    - **cohesive crack** (`u_n < u_0`, never fully open): if `F_n > TOL_F`, normal flow rule
//!      (seed eq 9) integrated by backward Euler, `du_n = dw dF/dtau_n`, `du_t = dw dF/dtau_t`
//!      evaluated at the end state, with the consistency condition `F_n = 0`. With `x = du_n` as the
//!      unknown, `dw = x tau_nf / (kappa exp(kappa B_n))` and `tau_t = tau_t,tr / (1 + 2 G dw /
//!      (L (s_m tau_sf)^2))` are explicit, so consistency is one scalar equation `R(x) = F_n = 0`, solved
//!      by Newton's method on `ln(1 + R)` with the analytical `R'(x)` (the first step Halley's,
//!      with `R''(0)`: most returns need two evaluations of `R`), safeguarded by a bracket and
//!      bisection (`R` need not be monotone: see `Cohesive::solve`), to
//!      `|F_n| <= SOLVE_TOL`; a typed [`MaterialError::NoConvergence`](super::MaterialError::NoConvergence) if that fails in
//!      [`MAX_NEWTON`] iterations. Since `dF/dtau_n > 0`, the flow rule only opens (`du_n >= 0`).
//!      If the solution would pass `u_n = u_0`, the crack is opened to exactly `u_n = u_0` along the
//!      flow rule and becomes **fully open** (`broken`). If no cohesive state is consistent (snap-back,
//!      `L` larger than about `D u_0 / tau_nf`; or `F_n` cannot be brought to 0 by opening, which
//!      happens under strong compression along the crack, `sigma_tt << -f'_c`, where opening makes
//!      `sigma_tt` more compressive), the crack loses its cohesion at once (fully open, jumps
//!      unchanged) and the fully-open rules below apply.
//!    - **fully open crack** (`broken`): see "Closing model" below.
//! 4. New crack (crack branching), if fewer than [`MAX_CRACKS`](super::MAX_CRACKS): after returning
//!    the existing cracks, a new crack is admitted when `max F_n` with `f_n = 1`, over the directions
//!    at least [`MIN_SEPARATION`] (30 deg) away from every existing crack, exceeds `TOL_F`
//!    ([`failure::max_over_directions_excluding`], preceded by the cheap bound and, for one crack,
//!    by the exact maximum over the allowed interval of `cos 2 phi`, [`failure::max_excluding_one`],
//!    which decides without angles where the search finds nothing); then step 3 repeats.
//!    Directions closer than 30 deg to an existing crack are represented by that crack (a point can
//!    therefore sit outside the intact surface `f_n = 1` in directions within 30 deg of a softened
//!    crack). With `MAX_CRACKS` cracks no further direction is checked.
//!
//! # Closing model (choices the paper leaves open)
//! - A crack that has reached `u_n >= u_0` is marked fully open (`broken`) for good: it has no
//!   cohesion left (`f_n = 0`) even after it closes again (no healing). Before that, `f_n = <1 -
//!   u_n/u_0>` with the current `u_n`, exactly as printed (for a cohesive crack `u_n` never decreases,
//!   so this is also the largest opening reached).
//! - **Partially open (cohesive) cracks do not close**: on unloading they behave like plasticity,
//!   their jumps stay fixed and the point responds elastically (the cohesive zone transmits tension
//!   and compression) until `F_n` with the current `f_n` reaches 0 again. The paper's closing model is
//!   stated only for the fully open lead; applying it to partially open cracks (no normal traction
//!   until the gap is shut) is another model, which changes the calc-2 jumps (validation/physics.md).
//! - **Fully open crack with the gap open (`u_n > 0`)** is a free surface: its normal and tangential
//!   tractions are zero. Opening (tension across it) and closing (compression across it: `u_n`
//!   decreases) are both given by `du_n = L tau_n / D`, `du_t = L tau_t / G` from the current
//!   tractions, so that `tau_n = tau_t = 0` at the end ("the opening is determined to make the traction
//!   zero", seed).
//! - **`u_n` never goes below 0** (no interpenetration): if the closing `du_n` would make `u_n < 0`,
//!   `u_n = 0` and the remaining compression `tau_n = tau_n,tr + D u_n,old / L <= 0` is transmitted.
//! - **Closed fully open crack (`u_n = 0`)**: compression is transmitted; the tangential jump is
//!   adjusted (only `u_t`, not the flow rule) so that `F_n <= 0` with `f_n = 0`, i.e.
//!   `|tau_t| <= s_m tau_sf sqrt(1 - exp(kappa tau_n / tau_nf))` (a pressure-dependent sliding limit).
//!   Tension across a closed crack reopens it (free surface).
//!
//! # Regularisation length
//! `L` (m) is a parameter of the material point (argument `length` of the update), not of the material:
//! the MPM passes the point's size `sqrt(A_0)`, the single-point driver reads it from the path file.
//! `L` scales the jumps (`[u] = L x smeared strain`) and the energy dissipated per unit area of lead.
//!
//! # Dissipation
//! Each crack accumulates the energy density it dissipates (J/m3 = Pa), `sum (tau_n du_n + tau_t du_t)
//! / L` with the tractions at the end of each correction (consistent with the backward-Euler return).
//! The flow rule makes this `dw (tau_n dF/dtau_n + tau_t dF/dtau_t) / L`, which is positive except when
//! the crack opens against a compressive `tau_n` with little shear (possible only with
//! `sigma_tt < -f'_c`, axial splitting beyond the uniaxial compressive strength): the model of the
//! seed is not dissipative by construction there. (Proof of the rest: with `F_n = 0`,
//! `(tau_t/a)^2 = 1 - exp(z)`, `z = kappa B_n`; if `<-sigma_tt> <= f'_c` then
//! `kappa tau_n / tau_nf >= z`, and the rate is `>= dw (z e^z + 2 (1 - e^z)) >= 0` for `z <= 0`; for
//! `tau_n >= 0` both terms are `>= 0`.) Opening against compression also raises the compression
//! (`d tau_n = -D du_n / L`): in an MPM run where whole regions fail in strong compression (20 m/s
//! wind, ice pushed into a corner) this creates energy without bound (validation/hard-cases/report.md).
//!
//! The material key `flow` chooses ([`Flow`]): `"printed"` (default, the seed's eq 9) or
//! `"dissipative"`: the cohesive crack opens (kinematically, `u_n`) only until `tau_n = 0` is
//! reached (`x_k = <tau_n,tr> L / D` of the unknown `x = du_n` of the flow rule); the rest of `x`
//! softens the crack without opening it (`u_c`, crushing/loss of cohesion under compression:
//! `f_n = <1 - (u_n + u_c)/u_0>`). The consistency equation is then piecewise smooth in `x` (a kink
//! at `x_k`), solved piece by piece. Every increment dissipates `tau_n du_n + tau_t du_t >= 0`
//! (`tau_n >= 0` wherever `u_n` grows, `tau_t du_t >= 0` always), and where the printed increment
//! ends with tension across the crack both flows give the same increment (tests/decohesive.rs).
//!
//! # Tolerances
//! `TOL_F = 1e-10` (dimensionless, on `F_n`; stresses of fully open cracks to `TOL_F tau_nf`);
//! consistency solved to `SOLVE_TOL = 1e-12`. Cheap exp-free upper bounds (the (2,2) Pade
//! approximant of `exp` on a crack's `kappa B_n <= 0`, [`failure::f_traction_upper`] above, the
//! first stage of [`failure::elastic_bound`] for intact points) let admissible states skip the
//! exact evaluations; each gives the decision of the evaluation it replaces.
//!
//! # Layout
//! `decohesive/return_mapping.rs`: the update, the Gauss-Seidel sweeps over the cracks, their
//! extrapolation, the orientation of a new crack; `decohesive/cohesive.rs`: the consistency
//! equation `R(x) = 0` of a cohesive crack and its solution; `decohesive/closing.rs`: fully open
//! cracks (free surface, closing, sliding limit).

use super::failure;
use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

mod closing;
mod cohesive;
mod return_mapping;

pub use return_mapping::update;

/// Admissibility tolerance on `F_n` (-): a crack is corrected when `F_n > TOL_F`, and a new crack is
/// admitted when `max F_n > TOL_F`. Fully open cracks: tractions within `TOL_F * tau_nf` (Pa).
pub const TOL_F: f64 = 1e-10;
/// Convergence tolerance of the consistency equation `|F_n| <= SOLVE_TOL` (-).
pub const SOLVE_TOL: f64 = 1e-12;
/// Maximum Newton iterations of one crack's consistency solve.
pub const MAX_NEWTON: usize = 100;
/// Maximum Gauss-Seidel sweeps over the cracks of a point.
pub const MAX_SWEEPS: usize = 5000;
/// Maximum Newton steps locating where an increment leaves the intact surface.
pub const INITIATION_ITER: usize = 4;
/// Minimum angle (rad) between a new crack and every existing crack of the point: 30 deg.
pub const MIN_SEPARATION: f64 = std::f64::consts::PI / 6.0;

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
    /// Flow rule of cohesive cracks (default [`Flow::Printed`]).
    #[serde(default)]
    pub flow: Flow,
}

/// Flow rule of a cohesive crack: seed eq 9 as printed, or with its non-dissipative increments
/// replaced (a choice the paper leaves open; see "Dissipation" in the module documentation).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Flow {
    /// Seed eq 9 for every increment: `du_n = dw dF/dtau_n` is kinematic opening, also against a
    /// compressive `tau_n` (which, with `sigma_tt < -f'_c`, can release more elastic energy than the
    /// crack dissipates: the model then creates energy).
    #[default]
    Printed,
    /// Seed eq 9 wherever its increment dissipates (`tau_n du_n + tau_t du_t >= 0`); otherwise the
    /// crack opens only until `tau_n = 0` and the rest of `du_n` softens it without opening
    /// (crushing: `u_c` grows, `f_n = <1 - (u_n + u_c)/u_0>`). Every increment then dissipates.
    Dissipative,
}

impl Flow {
    /// The names accepted in material files.
    pub const NAMES: [&'static str; 2] = ["printed", "dissipative"];

    pub fn parse(s: &str) -> Option<Flow> {
        match s {
            "printed" => Some(Flow::Printed),
            "dissipative" => Some(Flow::Dissipative),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Flow::Printed => "printed",
            Flow::Dissipative => "dissipative",
        }
    }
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
            flow: Flow::default(),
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
            flow: Flow::default(),
        }
    }
}

/// One crack (lead) at a material point: normal at `angle` (rad from +x, in (-pi/2, pi/2]), jumps
/// `un`, `ut` (m) along the normal `n = (cos, sin)` and the tangent `t = (-sin, cos)`.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Crack {
    pub angle: f64,
    /// Normal jump u_n (m), >= 0.
    pub un: f64,
    /// Tangential jump u_t (m).
    pub ut: f64,
    /// The crack has been fully open (`u_n >= u_0`) at some time: no cohesion, `f_n = 0` for good,
    /// and the closing model applies.
    #[serde(default)]
    pub broken: bool,
    /// Energy density dissipated on this crack so far (J/m3 = Pa).
    #[serde(default)]
    pub dissipation: f64,
    /// Softening without opening u_c (m, >= 0; [`Flow::Dissipative`] only): the part of the flow
    /// rule's `du_n` taken as loss of cohesion under compression instead of kinematic opening.
    /// `f_n = <1 - (u_n + u_c)/u_0>`; `u_c` does not enter the decohesion strain.
    #[serde(default)]
    pub uc: f64,
}

impl Crack {
    /// A new crack at `angle` (rad) with zero jumps.
    pub fn new(angle: f64) -> Self {
        Crack {
            angle,
            ..Default::default()
        }
    }

    /// Softening factor `f_n = <1 - u_n/u_0>` (0 once fully open).
    #[inline]
    pub fn softening(&self, p: &DecohesiveParams) -> f64 {
        if self.is_broken(p) {
            0.0
        } else {
            (1.0 - (self.un + self.uc) / p.u0).max(0.0)
        }
    }

    /// Fully open now or in the past.
    #[inline]
    pub fn is_broken(&self, p: &DecohesiveParams) -> bool {
        self.broken || self.un + self.uc >= p.u0
    }

    /// `F_n` of this crack at stress `s` (-).
    pub fn f_value(&self, p: &DecohesiveParams, s: Sym2) -> f64 {
        failure::f_n(p, s, self.angle, self.softening(p))
    }
}
