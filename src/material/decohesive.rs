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
//! with `E` the plane-stress elasticity ([`Elastic`]). In the crack's frame a jump increment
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
//!      by Newton's method on `ln(1 + R)` with the analytical `R'(x)`, safeguarded by a bracket and
//!      bisection (`R` need not be monotone: see `Cohesive::solve`), to
//!      `|F_n| <= SOLVE_TOL`; a typed [`MaterialError::NoConvergence`] if that fails in
//!      [`MAX_NEWTON`] iterations. Since `dF/dtau_n > 0`, the flow rule only opens (`du_n >= 0`).
//!      If the solution would pass `u_n = u_0`, the crack is opened to exactly `u_n = u_0` along the
//!      flow rule and becomes **fully open** (`broken`). If no cohesive state is consistent (snap-back,
//!      `L` larger than about `D u_0 / tau_nf`; or `F_n` cannot be brought to 0 by opening, which
//!      happens under strong compression along the crack, `sigma_tt << -f'_c`, where opening makes
//!      `sigma_tt` more compressive), the crack loses its cohesion at once (fully open, jumps
//!      unchanged) and the fully-open rules below apply.
//!    - **fully open crack** (`broken`): see "Closing model" below.
//! 4. New crack (crack branching), if fewer than [`MAX_CRACKS`]: after returning
//!    the existing cracks, a new crack is admitted when `max F_n` with `f_n = 1`, over the directions
//!    at least [`MIN_SEPARATION`] (30 deg) away from every existing crack, exceeds `TOL_F`
//!    ([`failure::max_over_directions_excluding`], preceded by the cheap bound); then step 3 repeats.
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
//! consistency solved to `SOLVE_TOL = 1e-12`. Cheap exp-free upper bounds
//! ([`failure::f_traction_upper`], the first stage of [`failure::elastic_bound`]) let admissible
//! states skip the exact evaluations.

use super::failure::{self, MIN_KB, Traction, line_distance, traction_sc};
use super::{Elastic, MAX_CRACKS, MaterialError, PointState};
use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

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

/// Elastic constants in the crack frame, divided by `L`.
#[derive(Copy, Clone, Debug)]
struct Frame {
    /// `D / L` (Pa/m).
    d_l: f64,
    nu: f64,
    /// `G / L` (Pa/m).
    g_l: f64,
    len: f64,
}

/// A correction of one crack: jump increments (m) and end tractions (Pa).
#[derive(Copy, Clone, Debug)]
struct Correction {
    /// Kinematic normal jump increment (m).
    dun: f64,
    dut: f64,
    /// Softening without opening (m, [`Flow::Dissipative`]).
    duc: f64,
    tn: f64,
    tt: f64,
    /// The crack reached `u_n = u_0` in this correction.
    breaks: bool,
    /// `u_n` is to be set to exactly 0 (closed).
    closes: bool,
    /// The crack is known to be admissible after this correction (no re-check needed if alone).
    done: bool,
}

/// Residual of the cohesive consistency equation and its derivative as functions of `x = du_n`.
#[derive(Copy, Clone, Debug)]
struct Cohesive<'a> {
    p: &'a DecohesiveParams,
    fr: Frame,
    tr: Traction,
    /// Softening opening `u_n + u_c` at the start (m).
    un0: f64,
    /// Kinematic cap (m): of the unknown `x`, `min(x, xk)` is opening and the rest softening
    /// without opening (`INFINITY` for the printed flow).
    xk: f64,
    /// `2 G / (L (s_m tau_sf)^2)` (1/(Pa m)): `tau_t = tau_t,tr / (1 + beta dw)`.
    beta: f64,
    inv_a2: f64,
    // reciprocals and products, so that the iteration does not divide by constants
    inv_u0: f64,
    inv_nf: f64,
    inv_fc2: f64,
    /// `tau_nf / kappa` (Pa).
    nf_k: f64,
    /// `D / (L tau_nf)` (1/m).
    dl_nf: f64,
    /// `nu D / L` (Pa/m).
    nu_dl: f64,
}

impl<'a> Cohesive<'a> {
    fn new(p: &'a DecohesiveParams, fr: Frame, tr: Traction, un0: f64, xk: f64) -> Self {
        let a = p.s_m * p.tau_sf;
        let inv_a2 = 1.0 / (a * a);
        let inv_nf = 1.0 / p.tau_nf;
        Cohesive {
            p,
            fr,
            tr,
            un0,
            xk,
            beta: 2.0 * fr.g_l * inv_a2,
            inv_a2,
            inv_u0: 1.0 / p.u0,
            inv_nf,
            inv_fc2: 1.0 / (p.fc * p.fc),
            nf_k: p.tau_nf / p.kappa,
            dl_nf: fr.d_l * inv_nf,
            nu_dl: fr.nu * fr.d_l,
        }
    }

    /// `(R, dR/dx, dw, tau_t)` at `x`; `left`: derivatives from the left at the breakpoints
    /// (`u_n = u_0` for `f_n`, `x = xk` for the opening).
    #[inline]
    fn eval(&self, x: f64, left: bool) -> (f64, f64, f64, f64) {
        let p = self.p;
        let (k, dk) = if x < self.xk || (left && x <= self.xk) {
            (x, 1.0)
        } else {
            (self.xk, 0.0)
        };
        let tn = self.tr.tn - self.fr.d_l * k;
        let stt = self.tr.stt - self.nu_dl * k;
        let un = self.un0 + x;
        let (f, dfdx) = if un < p.u0 || left {
            ((1.0 - un * self.inv_u0).max(0.0), -self.inv_u0)
        } else {
            (0.0, 0.0)
        };
        let m = (-stt).max(0.0);
        let dmdx = if stt < 0.0 { self.nu_dl * dk } else { 0.0 };
        let r = 1.0 - m * m * self.inv_fc2;
        let b = tn * self.inv_nf - f * r;
        let db = -self.dl_nf * dk - dfdx * r + 2.0 * f * m * dmdx * self.inv_fc2;
        let kb = p.kappa * b;
        let (e, de) = if kb > MIN_KB {
            let e = kb.exp();
            (e, p.kappa * e * db)
        } else {
            (MIN_KB.exp(), 0.0)
        };
        let inv_ke = self.nf_k / e; // tau_nf / (kappa e)
        let dw = x * inv_ke;
        let ddw = inv_ke * (1.0 - x * p.kappa * db);
        let inv_den = 1.0 / (1.0 + self.beta * dw);
        let tt = self.tr.tt * inv_den;
        let dtt = -tt * self.beta * ddw * inv_den;
        (
            tt * tt * self.inv_a2 + e - 1.0,
            2.0 * tt * dtt * self.inv_a2 + de,
            dw,
            tt,
        )
    }

    /// `dR/dx` at `x = 0` given `R(0) = r0` (reuses `exp(kappa B_n) = r0 + 1 - (tau_t/a)^2`).
    #[inline]
    fn slope0(&self, r0: f64) -> f64 {
        let p = self.p;
        let tt = self.tr.tt;
        let e = r0 + 1.0 - tt * tt * self.inv_a2;
        let un = self.un0;
        let dfdx = if un < p.u0 { -self.inv_u0 } else { 0.0 };
        let f = (1.0 - un * self.inv_u0).max(0.0);
        let dk = if self.xk > 0.0 { 1.0 } else { 0.0 };
        let m = (-self.tr.stt).max(0.0);
        let dmdx = if self.tr.stt < 0.0 {
            self.nu_dl * dk
        } else {
            0.0
        };
        let db = -self.dl_nf * dk - dfdx * (1.0 - m * m * self.inv_fc2)
            + 2.0 * f * m * dmdx * self.inv_fc2;
        // dw/dx at 0 = tau_nf / (kappa e); d tau_t/dx = -tau_t beta dw/dx
        let ddw = self.nf_k / e;
        -2.0 * tt * tt * self.beta * ddw * self.inv_a2 + p.kappa * e * db
    }

    fn correction(&self, x: f64, breaks: bool) -> Correction {
        let (_, _, dw, tt) = self.eval(x, false);
        self.correction_with(x, dw, tt, breaks)
    }

    #[inline]
    fn correction_with(&self, x: f64, dw: f64, tt: f64, breaks: bool) -> Correction {
        let dun = x.min(self.xk);
        Correction {
            dun,
            dut: dw * 2.0 * tt * self.inv_a2,
            duc: x - dun,
            tn: self.tr.tn - self.fr.d_l * dun,
            tt,
            breaks,
            closes: false,
            done: !breaks,
        }
    }

    /// No jump increment; the crack becomes fully open (`f_n = 0`) and the closing model takes over.
    fn lose_cohesion(&self) -> Correction {
        Correction {
            dun: 0.0,
            dut: 0.0,
            duc: 0.0,
            tn: self.tr.tn,
            tt: self.tr.tt,
            breaks: true,
            closes: false,
            done: false,
        }
    }

    /// Solves `R(x) = 0` for the first root `x` in `[0, u_0 - u_n]` given `R(0) = r0 > 0`.
    ///
    /// `R` decreases from `x = 0` (elastic relief of `tau_n`, `tau_t`) but can turn up again: opening
    /// makes `sigma_tt` more compressive (`d sigma_tt = -nu D dx / L`) and, with `f_n > 0`, the term
    /// `f_n <-sigma_tt>^2 / f'_c^2` of `B_n` grows quadratically. The iteration keeps a bracket
    /// `[lo, hi]`: a point with `R > 0, R' < 0` moves `lo` (the root is to the right), a point with
    /// `R <= 0` moves `hi` (root bracketed), a point with `R > 0, R' >= 0` also moves `hi` (past the
    /// valley: the first root, if any, is to the left). Newton steps on `ln(1 + R)` (the same root;
    /// nearly linear in `x` where `exp(kappa B_n)` dominates, e.g. under high confinement) from the
    /// latest point are taken when they stay inside the bracket, bisection otherwise. If `R` stays
    /// positive down to its first local minimum before `x = u_0 - u_n` (under strong compression
    /// along the crack `R` can fall again far beyond a hump; that root is not taken), or if
    /// `R' >= 0` at
    /// `x = 0` (snap-back: the softening `df_n/du_n = -1/u_0` outruns the elastic relief
    /// `D/(L tau_nf)`, roughly when `L > D u_0 / tau_nf`), no cohesive state is consistent: the crack
    /// loses its cohesion at once (becomes fully open, `f_n = 0`, with its jumps unchanged) and the
    /// fully-open rules apply from the current stress. If `R > 0` at `u_n = u_0` with `R` still
    /// decreasing, the crack opens along the flow rule to exactly `u_n = u_0` and becomes fully open.
    /// That shortcut is tested only once the iterate has `R > 0, R' < 0` and Newton points past
    /// `u_0`; an earlier root would need `R` to rise above 0 again after it and fall at `u_0`. No such
    /// case was found on random states of both tables and flows (unit test
    /// `solve_takes_the_first_root_and_the_full_opening_shortcut_skips_none`, which also checks that
    /// a cohesive return is the first root).
    fn solve(&self, r0: f64) -> Result<Correction, MaterialError> {
        let xc = self.p.u0 - self.un0; // opening left until fully open (> 0)
        // R is smooth on [0, xk] and on [xk, xc]: search the first piece, then the second
        let mut kink = self.xk > 0.0 && self.xk < xc;
        let (mut lo, mut hi) = (0.0f64, if kink { self.xk } else { xc });
        let mut bracketed = false;
        let mut xc_tested = false;
        let (mut x, mut r) = (0.0, r0);
        let mut dr = self.slope0(r0);
        if !(dr < 0.0) {
            // snap-back: softening outruns the elastic relief (roughly L > D u_0 / tau_nf), F_n grows as
            // the crack opens and no cohesive state is consistent: the crack loses its cohesion
            return Ok(self.lose_cohesion());
        }
        for _ in 0..MAX_NEWTON {
            // Newton on ln(1 + R) (same root; nearly linear where exp(kappa B_n) dominates)
            let newton = if dr < 0.0 {
                let g = if r > 0.25 { (1.0 + r) * r.ln_1p() } else { r };
                x - g / dr
            } else {
                f64::NAN
            };
            let xn = if newton > lo && newton < hi {
                newton
            } else if kink && !bracketed && newton >= hi && hi == self.xk {
                // Newton points beyond the end of the opening (tau_n = 0): test it
                kink = false;
                let (rk, drk, _, _) = self.eval(self.xk, true);
                if rk.is_nan() {
                    return Err(MaterialError::NonFinite {
                        what: "failure function in the return mapping",
                    });
                }
                if rk <= 0.0 {
                    bracketed = true;
                    0.5 * (lo + hi)
                } else if drk < 0.0 {
                    // the root is beyond: continue on the softening piece from xk
                    let (_, drr, _, _) = self.eval(self.xk, false);
                    if !(drr < 0.0) {
                        // softening without opening raises F_n: no consistent cohesive state
                        return Ok(self.lose_cohesion());
                    }
                    lo = self.xk;
                    hi = xc;
                    x = self.xk;
                    r = rk;
                    dr = drr;
                    continue;
                } else {
                    0.5 * (lo + hi) // past a valley: the first root, if any, is to the left
                }
            } else if !xc_tested && !bracketed && newton >= hi && hi == xc {
                // Newton points beyond full opening: test the end of the cohesive range
                xc_tested = true;
                let (rc, drc, _, _) = self.eval(xc, true);
                if rc.is_nan() {
                    return Err(MaterialError::NonFinite {
                        what: "failure function in the return mapping",
                    });
                }
                if rc > 0.0 && drc < 0.0 {
                    return Ok(self.correction(xc, true));
                }
                if rc <= 0.0 {
                    bracketed = true;
                }
                0.5 * (lo + hi)
            } else {
                0.5 * (lo + hi)
            };
            let (rn, drn, dwn, ttn) = self.eval(xn, false);
            if rn.is_nan() {
                return Err(MaterialError::NonFinite {
                    what: "failure function in the return mapping",
                });
            }
            if rn == f64::INFINITY || drn.is_nan() {
                // exp(kappa B_n) overflowed: far up a rising side of R, the first root is to the left;
                // the next proposal (from the previous point) falls outside the bracket: bisection
                hi = xn;
                if hi - lo <= 4.0 * f64::EPSILON * hi {
                    return Ok(self.lose_cohesion());
                }
                continue;
            }
            if rn.abs() <= SOLVE_TOL {
                return Ok(self.correction_with(xn, dwn, ttn, false));
            }
            if rn < 0.0 {
                hi = xn;
                bracketed = true;
            } else if drn < 0.0 {
                lo = xn;
            } else {
                hi = xn;
            }
            if hi - lo <= 4.0 * f64::EPSILON * hi {
                if rn.abs() <= TOL_F {
                    return Ok(self.correction(xn, false));
                }
                if rn > 0.0 {
                    // the search ended in a local minimum of R above 0: no consistent cohesive state
                    // reachable from x = 0 (a root beyond the following hump, if any, would be a jump
                    // across states with F_n > 0), the crack loses its cohesion
                    return Ok(self.lose_cohesion());
                }
                return Err(MaterialError::NoConvergence {
                    iterations: MAX_NEWTON,
                    residual: rn.abs(),
                    tol: SOLVE_TOL,
                });
            }
            x = xn;
            r = rn;
            dr = drn;
        }
        Err(MaterialError::NoConvergence {
            iterations: MAX_NEWTON,
            residual: r.abs(),
            tol: SOLVE_TOL,
        })
    }
}

/// The correction a fully open crack needs at tractions `tr` with normal jump `un`, or `None`.
#[inline]
fn broken_correction(p: &DecohesiveParams, fr: Frame, tr: Traction, un: f64) -> Option<Correction> {
    let tol_s = TOL_F * p.tau_nf;
    let a = p.s_m * p.tau_sf;
    if un > 0.0 || tr.tn > tol_s {
        if tr.tn.abs() <= tol_s && tr.tt.abs() <= tol_s {
            return None; // free surface already
        }
        let dun = tr.tn / fr.d_l;
        if un + dun > 0.0 {
            // free surface: tau_n = tau_t = 0 at the end
            return Some(Correction {
                dun,
                dut: tr.tt / fr.g_l,
                duc: 0.0,
                tn: 0.0,
                tt: 0.0,
                breaks: false,
                closes: false,
                done: true,
            });
        }
        // shuts within this correction: u_n = 0, the rest of the compression is transmitted
        let tn = (tr.tn + fr.d_l * un).min(0.0);
        let cap = a * (1.0 - (p.kappa * tn / p.tau_nf).exp()).max(0.0).sqrt();
        let tt = tr.tt.clamp(-cap, cap);
        return Some(Correction {
            dun: -un,
            dut: (tr.tt - tt) / fr.g_l,
            duc: 0.0,
            tn,
            tt,
            breaks: false,
            closes: true,
            done: true,
        });
    }
    // closed, compression (or zero) across it: F_n <= 0 with f_n = 0 by adjusting u_t only
    let tn = tr.tn.min(0.0);
    let f = (tr.tt / a) * (tr.tt / a) + (p.kappa * tn / p.tau_nf).exp() - 1.0;
    if f <= TOL_F {
        return None;
    }
    let cap = a * (1.0 - (p.kappa * tn / p.tau_nf).exp()).max(0.0).sqrt();
    let tt = tr.tt.clamp(-cap, cap);
    Some(Correction {
        dun: 0.0,
        dut: (tr.tt - tt) / fr.g_l,
        duc: 0.0,
        tn: tr.tn,
        tt,
        breaks: false,
        closes: true,
        done: true,
    })
}

/// The correction crack `c` needs at stress `s`, or `None` if it is admissible.
#[inline]
fn crack_correction(
    p: &DecohesiveParams,
    fr: Frame,
    c: &Crack,
    s: Sym2,
    sc: (f64, f64),
) -> Result<Option<Correction>, MaterialError> {
    let tr = traction_sc(s, sc.0, sc.1);
    if c.is_broken(p) {
        return Ok(broken_correction(p, fr, tr, c.un));
    }
    let fs = c.softening(p);
    if failure::f_traction_upper(p, tr, fs) <= TOL_F {
        return Ok(None); // admissible, proven without an exp
    }
    let f0 = failure::f_traction(p, tr, fs);
    if !(f0 > TOL_F) {
        if f0.is_nan() {
            return Err(MaterialError::NonFinite {
                what: "failure function",
            });
        }
        return Ok(None);
    }
    // kinematic cap: the printed flow opens without limit; the dissipative one opens only until
    // tau_n = 0 (never against compression), the rest of du_n softens without opening
    let xk = match p.flow {
        Flow::Printed => f64::INFINITY,
        Flow::Dissipative => tr.tn.max(0.0) / fr.d_l,
    };
    Cohesive::new(p, fr, tr, c.un + c.uc, xk)
        .solve(f0)
        .map(Some)
}

/// Applies correction `k` to crack `c` and the stress `s`.
#[inline]
fn apply(el: &Elastic, fr: Frame, s: &mut Sym2, c: &mut Crack, sc: (f64, f64), k: &Correction) {
    let n = [sc.1, sc.0];
    let t = [-sc.0, sc.1];
    let ded = (k.dun * Sym2::sym_outer(n, n) + k.dut * Sym2::sym_outer(t, n)) * (1.0 / fr.len);
    *s -= el.stress(ded);
    c.un = if k.closes {
        0.0
    } else {
        (c.un + k.dun).max(0.0)
    };
    c.ut += k.dut;
    c.uc += k.duc;
    if k.breaks {
        c.broken = true;
    }
    c.dissipation += (k.tn * k.dun + k.tt * k.dut) / fr.len;
}

/// Brings every crack of `st` to its admissible set (Gauss-Seidel sweeps).
fn relax(
    el: &Elastic,
    p: &DecohesiveParams,
    fr: Frame,
    st: &mut PointState,
) -> Result<(), MaterialError> {
    let n = st.n_cracks as usize;
    let mut sc = [(0.0, 0.0); MAX_CRACKS];
    for i in 0..n {
        sc[i] = st.cracks[i].angle.sin_cos();
    }
    // states after the last two sweeps, for the extrapolation of a linearly converging sequence
    let mut hist: [Option<PointState>; 2] = [None, None];
    for _ in 0..MAX_SWEEPS {
        let mut changed = false;
        let mut all_done = true;
        for i in 0..n {
            if let Some(k) = crack_correction(p, fr, &st.cracks[i], st.stress, sc[i])? {
                apply(el, fr, &mut st.stress, &mut st.cracks[i], sc[i], &k);
                changed = true;
                all_done &= k.done;
            }
        }
        if !changed || (n == 1 && all_done) {
            return Ok(());
        }
        if n > 1 {
            extrapolate(st, &mut hist);
        }
    }
    Err(MaterialError::NoConvergence {
        iterations: MAX_SWEEPS,
        residual: f64::NAN,
        tol: TOL_F,
    })
}

/// Aitken extrapolation of the Gauss-Seidel sweeps over several cracks. The sweeps are alternating
/// projections; near the solution they converge linearly, `X_k - X* ~ rho^k`, slowly when the
/// cracks interact strongly (`rho` up to ~0.97). The stress and the jumps are affine in the jump
/// increments (`sigma = sigma_tr - E : sum e_d`), so extrapolating all of them by the same factor,
/// `X* = X_k + rho/(1-rho) (X_k - X_{k-1})`, keeps them consistent; the next sweep then corrects what
/// is left. Done only when the last two stress changes are nearly parallel (`cos > 0.999`),
/// `0 < rho < 0.999`, no crack changed its fully-open flag, and no normal jump would become negative.
fn extrapolate(st: &mut PointState, hist: &mut [Option<PointState>; 2]) {
    let cur = *st;
    if let (Some(h1), Some(h0)) = (hist[1], hist[0]) {
        let d1 = cur.stress - h1.stress;
        let d0 = h1.stress - h0.stress;
        let (a, b, c) = (d1.ddot(&d0), d0.ddot(&d0), d1.ddot(&d1));
        let n = cur.n_cracks as usize;
        let same_flags = (0..n).all(|i| {
            cur.cracks[i].broken == h1.cracks[i].broken
                && h1.cracks[i].broken == h0.cracks[i].broken
        });
        if b > 0.0 && c > 0.0 && a > 0.999 * (b * c).sqrt() && same_flags {
            let rho = a / b;
            if rho > 0.0 && rho < 0.999 {
                let w = rho / (1.0 - rho);
                let mut x = cur;
                x.stress = cur.stress + d1 * w;
                let mut ok = true;
                for i in 0..n {
                    let (ci, hi) = (&cur.cracks[i], &h1.cracks[i]);
                    x.cracks[i].un = ci.un + w * (ci.un - hi.un);
                    x.cracks[i].ut = ci.ut + w * (ci.ut - hi.ut);
                    x.cracks[i].uc = ci.uc + w * (ci.uc - hi.uc);
                    x.cracks[i].dissipation =
                        ci.dissipation + w * (ci.dissipation - hi.dissipation);
                    ok &= x.cracks[i].un >= 0.0 && (ci.un > 0.0 || x.cracks[i].un == 0.0);
                    ok &= x.cracks[i].uc >= 0.0;
                }
                if ok && x.stress.is_finite() {
                    *st = x;
                    *hist = [None, None];
                    return;
                }
            }
        }
    }
    hist[0] = hist[1];
    hist[1] = Some(cur);
}

/// Orientation of a new lead in an increment whose stress path `s0 -> s1` leaves the intact
/// surface (`F(s1) = f1 > 0`, maximiser `a1`; `F = max F_n` with `f_n = 1` over the directions at least
/// [`MIN_SEPARATION`] from the angles `ex` of the existing cracks): the maximiser at the stress
/// `s0 + lam (s1 - s0)` where `F` reaches 0 (for a first crack the path is the elastic trial path;
/// for a second one, from the stress at the start of the increment to the stress after the existing
/// cracks were returned, a linear approximation of the returned path). `phi(lam) = F(s0 + lam ds)` is
/// convex (each `F_n` is convex in the stress, a maximum of convex functions is convex) and its
/// derivative is `dF_n/ds : ds` at the maximiser (Danskin), so Newton's method from `lam = 1`
/// approaches the crossing monotonically from above; at most [`INITIATION_ITER`] steps, to
/// `|F| <= 1e-7`. This removes the first-order error of orienting the lead at the overshooting trial
/// stress; the return mapping then starts from the trial stress as usual.
fn initiation_angle(p: &DecohesiveParams, s0: Sym2, s1: Sym2, f1: f64, a1: f64, ex: &[f64]) -> f64 {
    if f1 <= 1e-7 {
        return a1;
    }
    let ds = s1 - s0;
    let (mut lam, mut f, mut a) = (1.0, f1, a1);
    for _ in 0..INITIATION_ITER {
        let (_, g) = failure::f_grad_stress(p, s0 + ds * lam, a, 1.0);
        let df = g.ddot(&ds);
        if !(df > 0.0) {
            break;
        }
        let ln = (lam - f / df).clamp(0.0, lam);
        match failure::max_over_directions_excluding(p, s0 + ds * ln, 1.0, ex, MIN_SEPARATION) {
            Some((fnew, anew)) if fnew.is_finite() => {
                lam = ln;
                f = fnew;
                a = anew;
            }
            _ => break,
        }
        if f.abs() <= 1e-7 || ln == 0.0 {
            break;
        }
    }
    a
}

/// One elastic-decohesive update of `state` by the strain increment `de` (tensor components) at a
/// point of regularisation length `length` (m). On error `state` is left unchanged.
pub fn update(
    el: &Elastic,
    p: &DecohesiveParams,
    state: &mut PointState,
    de: Sym2,
    length: f64,
) -> Result<(), MaterialError> {
    let trial = state.stress + el.stress(de);
    if !trial.is_finite() {
        return Err(MaterialError::NonFinite {
            what: "trial stress",
        });
    }
    let mut first = None;
    if state.n_cracks == 0 {
        if failure::elastic_bound(p, trial, 1.0) < TOL_F {
            state.stress = trial;
            return Ok(());
        }
        let (f, a) = failure::max_over_directions(p, trial, 1.0);
        if !(f > TOL_F) {
            if f.is_nan() {
                return Err(MaterialError::NonFinite {
                    what: "failure function",
                });
            }
            state.stress = trial;
            return Ok(());
        }
        first = Some(initiation_angle(p, state.stress, trial, f, a, &[]));
    }
    if !(length.is_finite() && length > 0.0) {
        return Err(MaterialError::InvalidLength { length });
    }
    let d = el.plate_modulus();
    let fr = Frame {
        d_l: d / length,
        nu: el.nu,
        g_l: el.shear_modulus() / length,
        len: length,
    };
    let mut st = *state;
    st.stress = trial;
    st.n_cracks = st.n_cracks.min(MAX_CRACKS as u8);
    if let Some(a) = first {
        st.cracks[0] = Crack::new(a);
        st.n_cracks = 1;
    }
    if st.n_cracks > 0 {
        relax(el, p, fr, &mut st)?;
    }
    while (st.n_cracks as usize) < MAX_CRACKS {
        if failure::elastic_bound(p, st.stress, 1.0) < TOL_F {
            break;
        }
        let n = st.n_cracks as usize;
        let mut ex = [0.0; MAX_CRACKS];
        for i in 0..n {
            ex[i] = st.cracks[i].angle;
        }
        match failure::max_over_directions_excluding(p, st.stress, 1.0, &ex[..n], MIN_SEPARATION) {
            Some((f, a)) if f > TOL_F => {
                debug_assert!(
                    ex[..n]
                        .iter()
                        .all(|&e| line_distance(a, e) >= MIN_SEPARATION * (1.0 - 1e-9))
                );
                let a = initiation_angle(p, state.stress, st.stress, f, a, &ex[..n]);
                st.cracks[n] = Crack::new(a);
                st.n_cracks += 1;
                relax(el, p, fr, &mut st)?;
            }
            _ => break,
        }
    }
    if !st.stress.is_finite() {
        return Err(MaterialError::NonFinite {
            what: "stress after the return mapping",
        });
    }
    *state = st;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64: reproducible samples without a dependency.
    struct Rng(u64);
    impl Rng {
        fn u(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `Cohesive::solve` returns the first root of `R` on `[0, x_c]` (`x_c = u_0 - u_n - u_c`), and its
    /// shortcut "`R > 0` and `R' < 0` at `x_c`: open to exactly `u_0`" never skips an earlier root:
    /// random crack states (Tables 2 and 3, both flows, `L` from 10 m to 5 km, tractions from 0.1 to
    /// 100 `tau_nf`, `|sigma_tt|` up to 1000 `tau_nf`, any `u_n`), `R` scanned on 4000 points.
    /// States where `solve` reports no convergence (only far outside the calibrated range) are
    /// skipped. A loss of cohesion with a root of `R` before `x_c` is the documented choice (the
    /// root lies beyond a local minimum of `R` above 0) and is not checked here.
    #[test]
    fn solve_takes_the_first_root_and_the_full_opening_shortcut_skips_none() {
        let el = Elastic::seed();
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut full, mut cohesive) = (0, 0);
        for _ in 0..20_000 {
            let mut p = if rng.u() < 0.5 {
                DecohesiveParams::table3()
            } else {
                DecohesiveParams::table2()
            };
            p.flow = if rng.u() < 0.5 {
                Flow::Printed
            } else {
                Flow::Dissipative
            };
            let len = [10.0, 100.0, 625.0, 1000.0, 5000.0][(rng.u() * 5.0) as usize];
            let fr = Frame {
                d_l: el.plate_modulus() / len,
                nu: el.nu,
                g_l: el.shear_modulus() / len,
                len,
            };
            let sc = p.tau_nf * 10f64.powf(-1.0 + 3.0 * rng.u());
            let tr = Traction {
                tn: (2.0 * rng.u() - 1.0) * sc,
                tt: (2.0 * rng.u() - 1.0) * sc,
                stt: (2.0 * rng.u() - 1.0) * sc * [1.0, 10.0][(rng.u() * 2.0) as usize],
            };
            let un0 = p.u0
                * match (rng.u() * 3.0) as usize {
                    0 => 0.0,
                    1 => rng.u(),
                    _ => 1.0 - 10f64.powf(-1.0 - 5.0 * rng.u()),
                };
            let xc = p.u0 - un0;
            let f0 = failure::f_traction(&p, tr, (1.0 - un0 / p.u0).max(0.0));
            if !(xc > 0.0 && f0 > TOL_F && f0.is_finite()) {
                continue;
            }
            let xk = match p.flow {
                Flow::Printed => f64::INFINITY,
                Flow::Dissipative => tr.tn.max(0.0) / fr.d_l,
            };
            let c = Cohesive::new(&p, fr, tr, un0, xk);
            let m = 4000;
            let root = (1..=m)
                .map(|i| xc * i as f64 / m as f64)
                .find(|&x| c.eval(x, true).0 <= 0.0);
            let Ok(k) = c.solve(f0) else { continue };
            let x = k.dun + k.duc;
            let ctx = format!(
                "{:?} {:?} L {len} {tr:?} u_n {un0} root {root:?}",
                p.flow, p
            );
            if k.breaks && x > 0.0 {
                full += 1;
                assert!((x - xc).abs() <= 1e-12 * xc, "x = {x}, x_c = {xc}: {ctx}");
                assert!(
                    root.is_none_or(|r| r >= xc * (1.0 - 1e-9)),
                    "full opening skips a root: {ctx}"
                );
            } else if !k.breaks {
                cohesive += 1;
                if let Some(r) = root {
                    assert!(x <= r * (1.0 + 1e-9), "x = {x} past the first root: {ctx}");
                }
            }
        }
        eprintln!("{full} full openings, {cohesive} cohesive returns checked");
        assert!(full > 1000 && cohesive > 1000, "{full} {cohesive}");
    }
}
