//! The return mapping of one strain increment (module doc of [`super`], "Return mapping"): trial
//! stress, crack creation, Gauss-Seidel sweeps that bring every crack to its admissible set, and
//! the search for a new crack.
//!
//! Per update, the quantities that do not change during the sweeps are computed once: the elastic
//! constants over `L` and the reciprocals of the consistency equation ([`Frame`]), and for every
//! crack the products of `sin`, `cos` of its normal that give its tractions and the strain
//! directions of its jumps ([`Axes`]). A crack whose `F_n` an exp-free bound proves admissible
//! skips the exact evaluation ([`admissible_without_exp`]), and a sweep does not check again a
//! crack whose correction is known to leave it admissible while the stress has not changed since
//! (`Relax`): both give the result of the checks they replace.

use super::cohesive::Cohesive;
use super::{
    Crack, DecohesiveParams, Flow, INITIATION_ITER, MAX_SWEEPS, MIN_SEPARATION, TOL_F, closing,
};
use crate::elementary;
use crate::material::failure::{self, MIN_KB, Traction, line_distance};
use crate::material::{Elastic, MAX_CRACKS, MaterialError, PointState};
use crate::tensor::Sym2;

/// Constants of the return mapping at a point of regularisation length `L`, computed once per
/// update: the elastic constants in the crack frame divided by `L`, and the reciprocals and
/// products the consistency equation uses (so that its iteration does not divide by constants).
#[derive(Copy, Clone, Debug)]
pub(super) struct Frame {
    /// `D / L` (Pa/m), `D = E/(1-nu^2)`.
    pub(super) d_l: f64,
    /// `G / L` (Pa/m).
    pub(super) g_l: f64,
    /// `2 G / L = D (1 - nu) / L` (Pa/m).
    pub(super) g2_l: f64,
    /// `1 / L` (1/m).
    pub(super) inv_len: f64,
    /// `1 / (s_m tau_sf)^2` (1/Pa^2).
    pub(super) inv_a2: f64,
    /// `1 / u_0` (1/m).
    pub(super) inv_u0: f64,
    /// `1 / tau_nf` (1/Pa).
    pub(super) inv_nf: f64,
    /// `1 / f'_c^2` (1/Pa^2).
    pub(super) inv_fc2: f64,
    /// `tau_nf / kappa` (Pa).
    pub(super) nf_k: f64,
    /// `D / (L tau_nf)` (1/m).
    pub(super) dl_nf: f64,
    /// `nu D / L` (Pa/m).
    pub(super) nu_dl: f64,
    /// `beta tau_nf / kappa` (1/m), `beta = 2 G / (L (s_m tau_sf)^2)`: along the flow rule
    /// `tau_t = tau_t,tr / (1 + beta dw) = tau_t,tr E / (E + c_t x)`.
    pub(super) c_t: f64,
    /// `1 / (s_m tau_sf)` (1/Pa).
    pub(super) inv_a: f64,
}

impl Frame {
    pub(super) fn new(el: &Elastic, p: &DecohesiveParams, len: f64) -> Self {
        let inv_len = 1.0 / len;
        let d_l = el.plate_modulus() * inv_len;
        let g2_l = d_l * (1.0 - el.nu);
        let g_l = 0.5 * g2_l;
        let inv_a = 1.0 / (p.s_m * p.tau_sf);
        let inv_a2 = inv_a * inv_a;
        let inv_nf = 1.0 / p.tau_nf;
        let beta = 2.0 * g_l * inv_a2;
        let nf_k = p.tau_nf / p.kappa;
        Frame {
            d_l,
            g_l,
            g2_l,
            inv_len,
            inv_a2,
            inv_u0: 1.0 / p.u0,
            inv_nf,
            inv_fc2: 1.0 / (p.fc * p.fc),
            nf_k,
            dl_nf: d_l * inv_nf,
            nu_dl: el.nu * d_l,
            c_t: beta * nf_k,
            inv_a,
        }
    }
}

/// A crack's frame, from the `sin`, `cos` of its normal angle, computed once per update: `cos^2`,
/// `sin^2` and `sin cos`. They give its tractions and the strain directions of its jumps
/// (`n = (cos, sin)`, `t = (-sin, cos)`): `sym(n (x) n) = [c2, s2, sc]`,
/// `sym(t (x) n) = [-sc, sc, (c2 - s2)/2]`.
#[derive(Copy, Clone, Debug, Default)]
struct Axes {
    c2: f64,
    s2: f64,
    sc: f64,
}

impl Axes {
    #[inline]
    fn new(angle: f64) -> Self {
        let (sn, cs) = elementary::sin_cos(angle);
        Axes {
            c2: cs * cs,
            s2: sn * sn,
            sc: sn * cs,
        }
    }

    /// The stress change `-E : (du_n sym(n (x) n) + du_t sym(t (x) n)) / L` of jump increments
    /// (seed eqs 7-8): `E : sym(n (x) n) = D ((1 - nu) n (x) n + nu I)` and
    /// `E : sym(t (x) n) = 2 G sym(t (x) n)`, with `D (1 - nu) = 2 G`.
    #[inline]
    fn jump_stress(&self, fr: &Frame, dun: f64, dut: f64) -> Sym2 {
        let (n2, t2) = (fr.g2_l * dun, fr.g2_l * dut);
        let nu = fr.nu_dl * dun;
        Sym2::new(
            -(n2 * self.c2 + nu - t2 * self.sc),
            -(n2 * self.s2 + nu + t2 * self.sc),
            -(n2 * self.sc + t2 * (0.5 * (self.c2 - self.s2))),
        )
    }

    /// The tractions of `s` on the crack ([`failure::traction_sc`], the same operations).
    #[inline]
    fn traction(&self, s: Sym2) -> Traction {
        Traction {
            tn: self.c2 * s.xx + self.s2 * s.yy + 2.0 * self.sc * s.xy,
            tt: self.sc * (s.yy - s.xx) + (self.c2 - self.s2) * s.xy,
            stt: self.s2 * s.xx + self.c2 * s.yy - 2.0 * self.sc * s.xy,
        }
    }
}

/// A correction of one crack: jump increments (m) and end tractions (Pa).
#[derive(Copy, Clone, Debug)]
pub(super) struct Correction {
    /// Kinematic normal jump increment (m).
    pub(super) dun: f64,
    pub(super) dut: f64,
    /// Softening without opening (m, [`Flow::Dissipative`]).
    pub(super) duc: f64,
    pub(super) tn: f64,
    pub(super) tt: f64,
    /// The crack reached `u_n = u_0` in this correction.
    pub(super) breaks: bool,
    /// `u_n` is to be set to exactly 0 (closed).
    pub(super) closes: bool,
    /// The crack is admissible after this correction (`|F_n| <= SOLVE_TOL`, or a fully open
    /// crack's closed form): checking it again at the stress it leaves gives no correction.
    pub(super) done: bool,
}

/// Whether `F_n = r2 + exp(kb) - 1 <= TOL_F` is proven without an `exp` (`r2 = (tau_t/(s_m
/// tau_sf))^2`, `kb = kappa B_n`). For `kb <= 0`, `exp(kb) <= P(kb) = (12 + 6 kb + kb^2) / (12 - 6
/// kb + kb^2)`, the (2,2) Pade approximant: `h(x) = N(x) - e^x D(x)` has `h(0) = h'(0) = h''(0) = 0`
/// and `h'''(x) = -x^2 e^x <= 0`, so `h >= 0` on `x <= 0` (and `D > 0`). It is within 3e-5 of
/// `exp` at `kb = -0.5` and 1e-10 at `kb = -0.05`, so a crack a little inside its surface (an
/// unloading crack, or the other crack of a point after one was corrected) is decided here. The
/// test keeps a margin of 1e-13 for rounding (both sides are O(1) when it passes; the rounding of
/// either is below 1e-15). For `0 < kb < 1`, `exp(kb) <= 1/(1 - kb)`
/// ([`failure::f_traction_upper`]). Whenever this returns true, the exact `F_n` is `<= TOL_F`.
#[inline]
fn admissible_without_exp(r2: f64, kb: f64) -> bool {
    if kb <= 0.0 {
        // P(kb) <= 1 + TOL' - r2, multiplied by the positive denominator
        let q = kb * kb + 12.0;
        q + 6.0 * kb <= (1.0 + (TOL_F - 1e-13) - r2) * (q - 6.0 * kb)
    } else {
        kb < 1.0 && r2 + kb / (1.0 - kb) <= TOL_F
    }
}

/// The correction crack `c` (frame `ax`) needs at stress `s`, or `None` if it is admissible.
#[inline(always)]
fn crack_correction(
    p: &DecohesiveParams,
    fr: &Frame,
    c: &Crack,
    s: Sym2,
    ax: &Axes,
) -> Result<Option<Correction>, MaterialError> {
    let tr = ax.traction(s);
    if c.is_broken(p) {
        return Ok(closing::correction(p, fr, tr, c.un));
    }
    // f_n (not fully open: u_n + u_c < u_0), (tau_t / (s_m tau_sf))^2 and kappa B_n (seed eq 5)
    let fs = (1.0 - (c.un + c.uc) * fr.inv_u0).max(0.0);
    let r = tr.tt * fr.inv_a;
    let r2 = r * r;
    let m = (-tr.stt).max(0.0);
    let kb = (p.kappa * (tr.tn * fr.inv_nf - fs * (1.0 - m * m * fr.inv_fc2))).max(MIN_KB);
    if admissible_without_exp(r2, kb) {
        return Ok(None);
    }
    cohesive_correction(p, fr, c, tr, r2, kb)
}

/// A cohesive crack the exp-free test did not decide: `F_n = r2 + exp(kb) - 1` (seed eq 6) and, if
/// it exceeds `TOL_F`, the return of the flow rule ([`Cohesive::solve`]).
#[inline(never)]
fn cohesive_correction(
    p: &DecohesiveParams,
    fr: &Frame,
    c: &Crack,
    tr: Traction,
    r2: f64,
    kb: f64,
) -> Result<Option<Correction>, MaterialError> {
    let e0 = elementary::exp(kb);
    let f0 = r2 + e0 - 1.0;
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
    Cohesive::new(p, fr, tr, c.un + c.uc, xk, kb, e0)
        .solve(f0)
        .map(Some)
}

/// Applies correction `k` to crack `c` (frame `ax`) and the stress `s`; the crack's dissipation
/// grows by `(tau_n du_n + tau_t du_t) / L` with the end tractions.
#[inline]
fn apply(fr: &Frame, s: &mut Sym2, c: &mut Crack, ax: &Axes, k: &Correction) {
    *s += ax.jump_stress(fr, k.dun, k.dut);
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
    c.dissipation += (k.tn * k.dun + k.tt * k.dut) * fr.inv_len;
}

/// The stress and cracks of a point during its return mapping.
#[derive(Copy, Clone, Debug)]
struct Work {
    stress: Sym2,
    n: usize,
    cracks: [Crack; MAX_CRACKS],
}

/// The states after the last two sweeps with corrections (oldest first), for the extrapolation.
struct History {
    s: [Option<(Sym2, [Crack; MAX_CRACKS])>; 2],
}

impl History {
    fn push(&mut self, w: &Work) {
        self.s[0] = self.s[1].take();
        self.s[1] = Some((w.stress, w.cracks));
    }
}

/// Brings every crack of `w` to its admissible set: Gauss-Seidel sweeps over the cracks, each
/// corrected from the stress the previous one left, until a sweep needs no correction (a single
/// crack: until its correction is `done`), accelerated by [`extrapolate`].
///
/// A sweep does not check the crack whose `done` correction changed the state last (`fresh`):
/// at the stress it left, its check gives no correction. Once every other crack has been checked
/// without a correction since then (`clean`), the next sweep would change nothing, so the sweeps
/// end there (after the extrapolation a sweep with corrections ends with, which may still move the
/// state). The result is the one of the sweeps that check every crack.
fn relax(
    p: &DecohesiveParams,
    fr: &Frame,
    w: &mut Work,
    axes: &[Axes; MAX_CRACKS],
) -> Result<(), MaterialError> {
    let n = w.n.min(MAX_CRACKS);
    let mut sw = Sweeps {
        fresh: usize::MAX,
        clean: 0,
    };
    // the first sweep: no history yet, so no extrapolation follows it
    let (changed, all_done, converged) = sweep(p, fr, w, axes, n, &mut sw)?;
    if !changed || (n == 1 && all_done) || converged {
        return Ok(());
    }
    relax_more(p, fr, w, axes, n, sw)
}

/// The sweeps after the first one (with the extrapolation), out of line: most updates end after one.
#[inline(never)]
fn relax_more(
    p: &DecohesiveParams,
    fr: &Frame,
    w: &mut Work,
    axes: &[Axes; MAX_CRACKS],
    n: usize,
    mut sw: Sweeps,
) -> Result<(), MaterialError> {
    let mut hist = History { s: [None, None] };
    if n > 1 {
        hist.push(w);
    }
    for it in 1..MAX_SWEEPS {
        let (changed, all_done, converged) = sweep(p, fr, w, axes, n, &mut sw)?;
        if !changed || (n == 1 && all_done) {
            return Ok(());
        }
        if n > 1 {
            // past SLOW_SWEEPS the sweeps contract so slowly that only a bolder extrapolation
            // ends them (a fully open lead beside a loaded cohesive crack a little over 30 deg
            // away: each sweep undoes all but a few 1e-4 of the other's correction)
            let rho_max = if it < SLOW_SWEEPS {
                RHO_MAX
            } else {
                RHO_MAX_SLOW
            };
            if extrapolate(w, &hist, rho_max) {
                hist.s = [None, None];
                sw = Sweeps {
                    fresh: usize::MAX,
                    clean: 0,
                };
                continue;
            }
            if converged {
                return Ok(());
            }
            hist.push(w);
        }
    }
    Err(MaterialError::NoConvergence {
        iterations: MAX_SWEEPS,
        residual: residual(p, w),
        tol: TOL_F,
    })
}

/// The largest violation of the cracks' admissibility at `w` (dimensionless, against [`TOL_F`]):
/// `F_n` of a cohesive crack, the tractions of an open fully open lead over `tau_nf`.
fn residual(p: &DecohesiveParams, w: &Work) -> f64 {
    w.cracks[..w.n.min(MAX_CRACKS)]
        .iter()
        .map(|c| {
            if c.is_broken(p) && c.un > 0.0 {
                let t = failure::traction(w.stress, c.angle);
                t.tn.abs().max(t.tt.abs()) / p.tau_nf
            } else {
                c.f_value(p, w.stress)
            }
        })
        .fold(0.0, f64::max)
}

/// The largest contraction factor of the sweeps [`extrapolate`] extrapolates by, and the larger one
/// it allows once [`SLOW_SWEEPS`] sweeps have not converged.
const RHO_MAX: f64 = 0.999;
const RHO_MAX_SLOW: f64 = 1.0 - 1e-9;
/// Sweeps after which the extrapolation may use [`RHO_MAX_SLOW`] (the updates that converge in
/// fewer sweeps are those of [`RHO_MAX`] alone, bit for bit).
const SLOW_SWEEPS: usize = 1000;

/// What the sweeps know between checks: the crack whose `done` correction changed the state last
/// (`fresh`, `usize::MAX` if none) and how many checks of other cracks found no correction since
/// (`clean`).
#[derive(Copy, Clone, Debug)]
struct Sweeps {
    fresh: usize,
    clean: usize,
}

/// One Gauss-Seidel sweep over the `n` cracks of `w`, skipping the `fresh` crack; returns whether
/// it changed the state, whether all its corrections were `done`, and whether the state is
/// converged (every crack but the `fresh` one checked without a correction since its correction:
/// the next sweep would change nothing), in which case it stops there.
#[inline(always)]
fn sweep(
    p: &DecohesiveParams,
    fr: &Frame,
    w: &mut Work,
    axes: &[Axes; MAX_CRACKS],
    n: usize,
    sw: &mut Sweeps,
) -> Result<(bool, bool, bool), MaterialError> {
    let mut changed = false;
    let mut all_done = true;
    for i in 0..n {
        if i == sw.fresh {
            continue;
        }
        match crack_correction(p, fr, &w.cracks[i], w.stress, &axes[i])? {
            Some(k) => {
                apply(fr, &mut w.stress, &mut w.cracks[i], &axes[i], &k);
                changed = true;
                all_done &= k.done;
                sw.fresh = if k.done { i } else { usize::MAX };
                sw.clean = 0;
            }
            None => sw.clean += 1,
        }
        if sw.fresh != usize::MAX && sw.clean + 1 >= n {
            return Ok((changed, all_done, true));
        }
    }
    Ok((changed, all_done, false))
}

/// Aitken extrapolation of the Gauss-Seidel sweeps over several cracks, from the states after the
/// last two sweeps (`hist`) and the current one; true if it moved `w`. The sweeps are alternating
/// projections; near the solution they converge linearly, `X_k - X* ~ rho^k`, slowly when the
/// cracks interact strongly (`rho` up to ~0.97). The stress and the jumps are affine in the jump
/// increments (`sigma = sigma_tr - E : sum e_d`), so extrapolating all of them by the same factor,
/// `X* = X_k + rho/(1-rho) (X_k - X_{k-1})`, keeps them consistent; the next sweep then corrects what
/// is left. Done only when the last two stress changes are nearly parallel (`cos > 0.999`),
/// `0 < rho < 0.999`, no crack changed its fully-open flag, and no normal jump would become negative.
fn extrapolate(w: &mut Work, hist: &History, rho_max: f64) -> bool {
    let (Some(h0), Some(h1)) = (&hist.s[0], &hist.s[1]) else {
        return false;
    };
    let d1 = w.stress - h1.0;
    let d0 = h1.0 - h0.0;
    let (a, b, c) = (d1.ddot(&d0), d0.ddot(&d0), d1.ddot(&d1));
    let n = w.n;
    let same_flags =
        (0..n).all(|i| w.cracks[i].broken == h1.1[i].broken && h1.1[i].broken == h0.1[i].broken);
    if !(b > 0.0 && c > 0.0 && a > 0.999 * (b * c).sqrt() && same_flags) {
        return false;
    }
    let rho = a / b;
    if !(rho > 0.0 && rho < rho_max) {
        return false;
    }
    let wt = rho / (1.0 - rho);
    let mut x = *w;
    x.stress = w.stress + d1 * wt;
    let mut ok = true;
    for i in 0..n {
        let (ci, hi) = (&w.cracks[i], &h1.1[i]);
        let xi = &mut x.cracks[i];
        xi.un = ci.un + wt * (ci.un - hi.un);
        xi.ut = ci.ut + wt * (ci.ut - hi.ut);
        xi.uc = ci.uc + wt * (ci.uc - hi.uc);
        xi.dissipation = ci.dissipation + wt * (ci.dissipation - hi.dissipation);
        ok &= xi.un >= 0.0 && (ci.un > 0.0 || xi.un == 0.0);
        ok &= xi.uc >= 0.0;
    }
    if ok && x.stress.is_finite() {
        *w = x;
        return true;
    }
    false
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
    let fr = Frame::new(el, p, length);
    let mut w = Work {
        stress: trial,
        n: (state.n_cracks as usize).min(MAX_CRACKS),
        cracks: state.cracks,
    };
    if let Some(a) = first {
        w.cracks[0] = Crack::new(a);
        w.n = 1;
    }
    let mut axes = [Axes::default(); MAX_CRACKS];
    for i in 0..w.n {
        axes[i] = Axes::new(w.cracks[i].angle);
    }
    if w.n > 0 {
        relax(p, &fr, &mut w, &axes)?;
    }
    while w.n < MAX_CRACKS {
        if failure::elastic_bound(p, w.stress, 1.0) < TOL_F {
            break;
        }
        let n = w.n;
        // one crack: the largest F_n (f_n = 1) of the allowed directions first, without their
        // angles; the angular search only where it may exceed TOL_F (the two agree to rounding)
        if n == 1
            && failure::max_excluding_one(p, w.stress, 1.0, w.cracks[0].angle, MIN_SEPARATION)
                <= TOL_F - 1e-12
        {
            break;
        }
        let mut ex = [0.0; MAX_CRACKS];
        for i in 0..n {
            ex[i] = w.cracks[i].angle;
        }
        match failure::max_over_directions_excluding(p, w.stress, 1.0, &ex[..n], MIN_SEPARATION) {
            Some((f, a)) if f > TOL_F => {
                debug_assert!(
                    ex[..n]
                        .iter()
                        .all(|&e| line_distance(a, e) >= MIN_SEPARATION * (1.0 - 1e-9))
                );
                let a = initiation_angle(p, state.stress, w.stress, f, a, &ex[..n]);
                w.cracks[n] = Crack::new(a);
                axes[n] = Axes::new(a);
                w.n += 1;
                relax(p, &fr, &mut w, &axes)?;
            }
            _ => break,
        }
    }
    if !w.stress.is_finite() {
        return Err(MaterialError::NonFinite {
            what: "stress after the return mapping",
        });
    }
    state.stress = w.stress;
    state.n_cracks = w.n as u8;
    state.cracks = w.cracks;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::decohesive::Flow;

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

    /// The (2,2) Pade approximant bounds `exp` from above on `x <= 0`, and whenever
    /// `admissible_without_exp` holds, the exact `F_n <= TOL_F` (library `exp`), near the surface
    /// above all.
    #[test]
    fn pade_bound_and_the_exp_free_test() {
        for i in 0..=700_000 {
            let x = -(i as f64) * 1e-3;
            let q = x * x + 12.0;
            // to rounding: near 0 the two agree to far below an ulp (the test keeps its margin)
            assert!(
                (q + 6.0 * x) / (q - 6.0 * x) >= x.exp() * (1.0 - 4.0 * f64::EPSILON),
                "{x}"
            );
        }
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut decided, mut below) = (0, 0);
        for _ in 0..1_000_000 {
            // kappa B_n of cracks near their surface (calc 2: -0.2 to 0) and beyond
            let kb = -0.5 * rng.u() * rng.u() + 0.01 * rng.u();
            // r2 so that F = r2 + e^kb - 1 lies within +-1e-3 of 0, many within 1e-9
            let f = (2.0 * rng.u() - 1.0) * 10f64.powf(-3.0 - 9.0 * rng.u());
            let r2 = (f + 1.0 - kb.exp()).max(0.0);
            let exact = r2 + kb.exp() - 1.0;
            if exact < -1e-6 {
                below += 1;
            }
            if admissible_without_exp(r2, kb) {
                assert!(exact <= TOL_F, "r2 {r2} kb {kb}: F {exact:e}");
                decided += (exact < -1e-6) as usize;
            }
        }
        eprintln!("{decided} of {below} states with F < -1e-6 decided without exp");
        assert!(decided * 10 > below * 6, "{decided} {below}");
    }

    /// The sweeps as first written: every crack checked in every sweep, until one changes nothing.
    fn relax_plain(
        p: &DecohesiveParams,
        fr: &Frame,
        w: &mut Work,
        axes: &[Axes; MAX_CRACKS],
    ) -> Result<(), MaterialError> {
        let n = w.n;
        let mut hist = History { s: [None, None] };
        for _ in 0..MAX_SWEEPS {
            let mut changed = false;
            let mut all_done = true;
            for i in 0..n {
                if let Some(k) = crack_correction(p, fr, &w.cracks[i], w.stress, &axes[i])? {
                    apply(fr, &mut w.stress, &mut w.cracks[i], &axes[i], &k);
                    changed = true;
                    all_done &= k.done;
                }
            }
            if !changed || (n == 1 && all_done) {
                return Ok(());
            }
            if n > 1 {
                if extrapolate(w, &hist, RHO_MAX) {
                    hist.s = [None, None];
                    continue;
                }
                hist.push(w);
            }
        }
        Err(MaterialError::NoConvergence {
            iterations: MAX_SWEEPS,
            residual: f64::NAN,
            tol: TOL_F,
        })
    }

    /// `relax` (the sweeps skip the crack whose `done` correction changed the state last, and end
    /// once every other crack was checked since) gives bit for bit the result of the plain sweeps:
    /// random points with one or two cracks (Tables 2 and 3, both flows, cohesive and fully open
    /// cracks, stresses up to a few `tau_nf`), many of them needing several sweeps.
    #[test]
    fn skipping_the_fresh_crack_changes_nothing() {
        let el = Elastic::seed();
        let mut rng = Rng(0xC0FF_EE00_DEAD_BEEF);
        let (mut multi, mut corrected) = (0, 0);
        for _ in 0..20_000 {
            let mut p = if rng.u() < 0.5 {
                DecohesiveParams::table3()
            } else {
                DecohesiveParams::table2()
            };
            if rng.u() < 0.3 {
                p.flow = Flow::Dissipative;
            }
            let len = [100.0, 625.0, 5000.0][(rng.u() * 3.0) as usize];
            let fr = Frame::new(&el, &p, len);
            let sc = p.tau_nf * (0.3 + 3.0 * rng.u());
            let mut w = Work {
                stress: Sym2::new(
                    (2.0 * rng.u() - 1.5) * sc,
                    (2.0 * rng.u() - 1.5) * sc,
                    (2.0 * rng.u() - 1.0) * sc,
                ),
                n: 1 + (rng.u() < 0.8) as usize,
                cracks: [Crack::default(); MAX_CRACKS],
            };
            let a0 = std::f64::consts::PI * (rng.u() - 0.5);
            let mut axes = [Axes::default(); MAX_CRACKS];
            for i in 0..w.n {
                let a = crate::tensor::wrap_line_angle(a0 + (i as f64) * (0.6 + 1.5 * rng.u()));
                w.cracks[i] = Crack {
                    angle: a,
                    un: p.u0 * 0.5 * rng.u() * rng.u(),
                    ut: p.u0 * (rng.u() - 0.5) * rng.u(),
                    broken: rng.u() < 0.1,
                    ..Default::default()
                };
                axes[i] = Axes::new(a);
            }
            let (mut a, mut b) = (w, w);
            let ra = relax(&p, &fr, &mut a, &axes);
            let rb = relax_plain(&p, &fr, &mut b, &axes);
            assert_eq!(ra.is_ok(), rb.is_ok(), "{w:?}");
            if ra.is_err() {
                continue;
            }
            assert_eq!(a.stress, b.stress, "{w:?}");
            assert_eq!(a.cracks, b.cracks, "{w:?}");
            if a.stress != w.stress {
                corrected += 1;
                // several sweeps: the second crack checked after the first's correction needed one too
                let mut c = w;
                let _ = sweep(
                    &p,
                    &fr,
                    &mut c,
                    &axes,
                    w.n,
                    &mut Sweeps {
                        fresh: usize::MAX,
                        clean: 0,
                    },
                );
                multi += (c.stress != a.stress) as usize;
            }
        }
        eprintln!("{corrected} corrected points, {multi} needing more than one sweep");
        assert!(corrected > 5000 && multi > 500, "{corrected} {multi}");
    }
}
