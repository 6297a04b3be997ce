//! The consistency equation of a cohesive crack and its solution (seed eq 9 by backward Euler).
//!
//! With the flow rule `du_n = dw dF/dtau_n`, `du_t = dw dF/dtau_t` evaluated at the end state and
//! `x = du_n` as the unknown, `dw = x tau_nf / (kappa exp(kappa B_n))` and
//! `tau_t = tau_t,tr / (1 + 2 G dw / (L (s_m tau_sf)^2))` are explicit, so consistency `F_n = 0` is
//! one scalar equation `R(x) = 0` (module doc of [`super`]).

use super::return_mapping::{Correction, Frame};
use super::{DecohesiveParams, MAX_NEWTON, SOLVE_TOL, TOL_F};
use crate::elementary;
use crate::material::MaterialError;
use crate::material::failure::{MIN_KB, Traction};

/// Residual of the cohesive consistency equation and its derivative as functions of `x = du_n`.
#[derive(Copy, Clone, Debug)]
pub(super) struct Cohesive<'a> {
    p: &'a DecohesiveParams,
    fr: &'a Frame,
    tr: Traction,
    /// Softening opening `u_n + u_c` at the start (m).
    un0: f64,
    /// Kinematic cap (m): of the unknown `x`, `min(x, xk)` is opening and the rest softening
    /// without opening (`INFINITY` for the printed flow).
    xk: f64,
    /// `kappa B_n` and `E = exp(kappa B_n)` at `x = 0` (the crack's check computed them).
    kb0: f64,
    e0: f64,
}

/// `R` and `dR/dx` at a point `x`, with the tangential traction `tau_t = tau_t,tr E q` there and
/// `q = 1 / (E + c x)` (`E = exp(kappa B_n)`, `c` = [`Frame::c_t`]).
#[derive(Copy, Clone, Debug)]
pub(super) struct Eval {
    pub(super) r: f64,
    pub(super) dr: f64,
    tt: f64,
    q: f64,
}

impl<'a> Cohesive<'a> {
    /// The equation of a crack with tractions `tr` (Pa) and softening opening `un0` (m) at the
    /// start, kinematic cap `xk` (m), `kappa B_n = kb0` there and `e0 = exp(kb0)`.
    pub(super) fn new(
        p: &'a DecohesiveParams,
        fr: &'a Frame,
        tr: Traction,
        un0: f64,
        xk: f64,
        kb0: f64,
        e0: f64,
    ) -> Self {
        Cohesive {
            p,
            fr,
            tr,
            un0,
            xk,
            kb0,
            e0,
        }
    }

    /// `R`, `dR/dx` at `x`; `left`: derivatives from the left at the breakpoints (`u_n = u_0` for
    /// `f_n`, `x = xk` for the opening). With `dw = x tau_nf / (kappa E)`,
    /// `tau_t = tau_t,tr / (1 + beta dw) = tau_t,tr E / (E + c x)` (`c = beta tau_nf / kappa`), one
    /// division; `d tau_t/dx = tau_t,tr c (x dE/dx - E) / (E + c x)^2`.
    #[inline(always)]
    pub(super) fn eval(&self, x: f64, left: bool) -> Eval {
        let p = self.p;
        let fr = self.fr;
        let (k, dk) = if x < self.xk || (left && x <= self.xk) {
            (x, 1.0)
        } else {
            (self.xk, 0.0)
        };
        let tn = self.tr.tn - fr.d_l * k;
        let stt = self.tr.stt - fr.nu_dl * k;
        let un = self.un0 + x;
        let (f, dfdx) = if un < p.u0 || left {
            ((1.0 - un * fr.inv_u0).max(0.0), -fr.inv_u0)
        } else {
            (0.0, 0.0)
        };
        let m = (-stt).max(0.0);
        let dmdx = if stt < 0.0 { fr.nu_dl * dk } else { 0.0 };
        let g = 1.0 - m * m * fr.inv_fc2;
        let b = tn * fr.inv_nf - f * g;
        let db = -fr.dl_nf * dk - dfdx * g + 2.0 * f * m * dmdx * fr.inv_fc2;
        let kb = p.kappa * b;
        let (e, de) = if kb > MIN_KB {
            let e = elementary::exp(kb);
            (e, p.kappa * e * db)
        } else {
            (MIN_KB.exp(), 0.0)
        };
        // (an overflowed E: tau_t unrelieved, dw = 0, and R = +inf as the search expects)
        let (tt, dtt, q) = if e < f64::INFINITY {
            let q = 1.0 / (e + fr.c_t * x);
            (
                self.tr.tt * e * q,
                self.tr.tt * fr.c_t * q * q * (x * de - e),
                q,
            )
        } else {
            (self.tr.tt, 0.0, 0.0)
        };
        Eval {
            r: tt * tt * fr.inv_a2 + e - 1.0,
            dr: 2.0 * tt * dtt * fr.inv_a2 + de,
            tt,
            q,
        }
    }

    /// `E R'(0)` and `E^2 R''(0)` at `x = 0`. With `A = (tau_t,tr/a)^2`, `E' = kappa B' E`,
    /// `E'' = kappa (B'' + kappa B'^2) E`: `R' = -2 A c / E + E'` and
    /// `R'' = 2 A c (3 c + 2 E') / E^2 + E''`, where `B' = -D/(L tau_nf) + g/u_0 + 2 f_n m m' /
    /// f'_c^2` and `B'' = -4 m m' / (u_0 f'_c^2) + 2 f_n m'^2 / f'_c^2` (`g = 1 - m^2/f'_c^2`,
    /// `m = <-sigma_tt>`, `m' = nu D / L` while `sigma_tt < 0`), on the first smooth piece of `R`.
    /// Scaled by powers of `E` so that no division is needed.
    #[inline]
    fn derivs0(&self) -> (f64, f64) {
        let p = self.p;
        let fr = self.fr;
        let a2 = self.tr.tt * self.tr.tt * fr.inv_a2;
        let e = self.e0;
        let un = self.un0;
        let dfdx = if un < p.u0 { -fr.inv_u0 } else { 0.0 };
        let f = (1.0 - un * fr.inv_u0).max(0.0);
        let dk = if self.xk > 0.0 { 1.0 } else { 0.0 };
        let m = (-self.tr.stt).max(0.0);
        let dm = if self.tr.stt < 0.0 {
            fr.nu_dl * dk
        } else {
            0.0
        };
        let db = -fr.dl_nf * dk - dfdx * (1.0 - m * m * fr.inv_fc2) + 2.0 * f * m * dm * fr.inv_fc2;
        let d2b = 2.0 * fr.inv_fc2 * dm * (2.0 * dfdx * m + f * dm);
        let de = p.kappa * e * db;
        let d2e = p.kappa * (d2b + p.kappa * db * db) * e;
        let ac = 2.0 * a2 * fr.c_t;
        (-ac + de * e, ac * (3.0 * fr.c_t + 2.0 * de) + d2e * e * e)
    }

    /// `R`, `dR/dx` at `x` on the first smooth piece (`x < x_k`, `u_n + x < u_0`), scaled by
    /// `S^3 = (E + c x)^3 > 0` so that no division is needed: `N = R S^3 = A E^2 S + (E - 1) S^3`,
    /// `D = R' S^3 = 2 A c E (x E' - E) + E' S^3`, and `E, S`. `E` from the previous point's
    /// `(kb_b, e_b)` as `e_b exp(kappa B_n - kb_b)` with [`elementary::exp_small`] while the
    /// exponent changes by at most `2^-8` (the steps of the iteration are small), else by
    /// [`elementary::exp`]. `None` where `kappa B_n` reaches [`MIN_KB`].
    #[inline(always)]
    fn eval_scaled(&self, x: f64, kb_b: f64, e_b: f64) -> Option<(f64, f64, f64, f64, f64)> {
        let p = self.p;
        let fr = self.fr;
        // the first piece opens (x < x_k), unless x_k = 0 (dissipative flow under compression:
        // the whole x softens without opening)
        let (k, dk) = if self.xk > 0.0 { (x, 1.0) } else { (0.0, 0.0) };
        let tn = self.tr.tn - fr.d_l * k;
        let stt = self.tr.stt - fr.nu_dl * k;
        let f = (1.0 - (self.un0 + x) * fr.inv_u0).max(0.0);
        let m = (-stt).max(0.0);
        let dm = if stt < 0.0 { fr.nu_dl * dk } else { 0.0 };
        let g = 1.0 - m * m * fr.inv_fc2;
        let b = tn * fr.inv_nf - f * g;
        let db = -fr.dl_nf * dk + fr.inv_u0 * g + 2.0 * f * m * dm * fr.inv_fc2;
        let kb = p.kappa * b;
        if !(kb > MIN_KB) {
            return None;
        }
        let y = kb - kb_b;
        let e = if y.abs() <= 0.00390625 {
            e_b * elementary::exp_small(y)
        } else {
            elementary::exp(kb)
        };
        let de = p.kappa * e * db;
        let s = e + fr.c_t * x;
        let s3 = s * s * s;
        let a2 = self.tr.tt * self.tr.tt * fr.inv_a2;
        let n = a2 * e * e * s + (e - 1.0) * s3;
        let d = 2.0 * a2 * fr.c_t * e * (x * de - e) + de * s3;
        Some((n, d, s3, e, kb))
    }

    /// The correction at `x` from `E` and `S = E + c x` there.
    #[inline]
    fn correction_scaled(&self, x: f64, e: f64, s: f64) -> Correction {
        let q = 1.0 / s;
        self.correction_with(
            x,
            &Eval {
                r: 0.0,
                dr: 0.0,
                tt: self.tr.tt * e * q,
                q,
            },
            false,
        )
    }

    fn correction(&self, x: f64, breaks: bool) -> Correction {
        let v = self.eval(x, false);
        self.correction_with(x, &v, breaks)
    }

    /// The correction of the flow rule's `x`, from the evaluation `v` at `x`: `du_t = 2 dw tau_t /
    /// a^2 = 2 x (tau_nf / kappa) tau_t,tr q / a^2`.
    #[inline]
    fn correction_with(&self, x: f64, v: &Eval, breaks: bool) -> Correction {
        let dun = x.min(self.xk);
        Correction {
            dun,
            dut: 2.0 * self.fr.inv_a2 * self.fr.nf_k * x * self.tr.tt * v.q,
            duc: x - dun,
            tn: self.tr.tn - self.fr.d_l * dun,
            tt: v.tt,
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
    ///
    /// The first step from `x = 0` is Halley's (third order, with `R''(0)` from `derivs0`),
    /// the following ones Newton's. The common case, every step inside the bracket, runs in
    /// `solve_newton`; at the first step that is not, the iteration starts again in
    /// `solve_bracketed`, which takes the same steps up to there.
    #[inline]
    pub(super) fn solve(&self, r0: f64) -> Result<Correction, MaterialError> {
        let (d1, d2) = self.derivs0();
        if !(d1 < 0.0) {
            // snap-back: softening outruns the elastic relief (roughly L > D u_0 / tau_nf), F_n grows as
            // the crack opens and no cohesive state is consistent: the crack loses its cohesion
            return Ok(self.lose_cohesion());
        }
        // Halley from 0: -2 R R' / (2 R'^2 - R R''), with R' = d1/E, R'' = d2/E^2
        let den = 2.0 * d1 * d1 - r0 * d2;
        let halley = if r0 <= 0.25 && den > 0.0 {
            -2.0 * r0 * d1 * self.e0 / den
        } else {
            f64::NAN
        };
        match self.solve_newton(halley) {
            Some(k) => Ok(k),
            None => self.solve_bracketed(r0, d1 / self.e0, halley),
        }
    }

    /// Start of the interval of `x` the iteration searches first: `(x_c, end)`, `x_c = u_0 - u_n -
    /// u_c` the opening left until fully open, `end = x_k` if the kinematic cap lies inside.
    #[inline]
    fn range(&self) -> (f64, f64) {
        let xc = self.p.u0 - self.un0;
        let end = if self.xk > 0.0 && self.xk < xc {
            self.xk
        } else {
            xc
        };
        (xc, end)
    }

    /// The iteration of `solve_bracketed` from its Halley step while each step stays inside the
    /// bracket, `R <= 1/4` (Newton on `R` itself) and every evaluation is finite: the same steps
    /// and bracket, evaluated with one division each ([`Cohesive::eval_scaled`]); `None` where
    /// `solve_bracketed` would take another branch (or at `MAX_NEWTON` steps).
    #[inline]
    fn solve_newton(&self, halley: f64) -> Option<Correction> {
        let (_, end) = self.range();
        let (mut lo, mut hi) = (0.0f64, end);
        let (mut kb, mut e) = (self.kb0, self.e0);
        let mut xn = halley;
        for _ in 0..MAX_NEWTON {
            if !(xn > lo && xn < hi) {
                return None;
            }
            let (n, d, s3, en, kbn) = self.eval_scaled(xn, kb, e)?;
            if !(n.abs() < f64::INFINITY && d.abs() < f64::INFINITY) {
                return None;
            }
            if n.abs() <= SOLVE_TOL * s3 {
                return Some(self.correction_scaled(xn, en, en + self.fr.c_t * xn));
            }
            if n < 0.0 {
                hi = xn;
            } else if d < 0.0 {
                lo = xn;
            } else {
                hi = xn;
            }
            if hi - lo <= 4.0 * f64::EPSILON * hi || !(d < 0.0) || n > 0.25 * s3 {
                return None;
            }
            (kb, e) = (kbn, en);
            xn -= n / d;
        }
        None
    }

    /// The bracketed iteration (see [`Cohesive::solve`]) from `x = 0`, `R(0) = r0`, `R'(0) = dr0 <
    /// 0`, first step `halley` (if finite).
    #[cold]
    #[inline(never)]
    fn solve_bracketed(&self, r0: f64, dr0: f64, halley: f64) -> Result<Correction, MaterialError> {
        let (xc, end) = self.range();
        // R is smooth on [0, xk] and on [xk, xc]: search the first piece, then the second
        let mut kink = end < xc;
        let (mut lo, mut hi) = (0.0f64, end);
        let mut bracketed = false;
        let mut xc_tested = false;
        let (mut x, mut r, mut dr) = (0.0, r0, dr0);
        let mut halley = halley;
        for _ in 0..MAX_NEWTON {
            // Newton on ln(1 + R) (same root; nearly linear where exp(kappa B_n) dominates)
            let newton = if halley.is_finite() {
                halley
            } else if dr < 0.0 {
                let g = if r > 0.25 { (1.0 + r) * r.ln_1p() } else { r };
                x - g / dr
            } else {
                f64::NAN
            };
            halley = f64::NAN;
            let xn = if newton > lo && newton < hi {
                newton
            } else if kink && !bracketed && newton >= hi && hi == self.xk {
                // Newton points beyond the end of the opening (tau_n = 0): test it
                kink = false;
                let Eval { r: rk, dr: drk, .. } = self.eval(self.xk, true);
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
                    let drr = self.eval(self.xk, false).dr;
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
                let Eval { r: rc, dr: drc, .. } = self.eval(xc, true);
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
            let v = self.eval(xn, false);
            let (rn, drn) = (v.r, v.dr);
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
                return Ok(self.correction_with(xn, &v, false));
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
                    // admissible but not to SOLVE_TOL: the sweeps check this crack again
                    return Ok(Correction {
                        done: false,
                        ..self.correction(xn, false)
                    });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Elastic;
    use crate::material::decohesive::Flow;
    use crate::material::failure;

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
            let fr = Frame::new(&el, &p, len);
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
            let kb0 = failure::kappa_b(&p, tr.tn, tr.stt, (1.0 - un0 / p.u0).max(0.0));
            let c = Cohesive::new(&p, &fr, tr, un0, xk, kb0, crate::elementary::exp(kb0));
            let m = 4000;
            let root = (1..=m)
                .map(|i| xc * i as f64 / m as f64)
                .find(|&x| c.eval(x, true).r <= 0.0);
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

    /// A random cohesive crack to correct (`F_n > TOL_F`): `(params, L, frame, tractions, u_n + u_c,
    /// x_k, kappa B_n, F_n)`, as in the first-root test; `None` if the draw is admissible.
    #[allow(clippy::type_complexity)]
    fn random_case(
        rng: &mut Rng,
        el: &Elastic,
    ) -> Option<(DecohesiveParams, f64, Frame, Traction, f64, f64, f64, f64)> {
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
        let fr = Frame::new(el, &p, len);
        // tractions from a tenth of tau_nf to its size: the range the MPM's increments reach
        let sc = p.tau_nf * 10f64.powf(-1.0 + 1.5 * rng.u());
        let tr = Traction {
            tn: (2.0 * rng.u() - 1.0) * sc,
            tt: (2.0 * rng.u() - 1.0) * sc,
            stt: (2.0 * rng.u() - 1.0) * sc * 3.0,
        };
        let un0 = p.u0 * rng.u() * rng.u();
        let fs = (1.0 - un0 * fr.inv_u0).max(0.0);
        let kb0 = failure::kappa_b(&p, tr.tn, tr.stt, fs);
        let f0 = failure::f_traction(&p, tr, fs);
        if !(f0 > TOL_F && f0.is_finite()) {
            return None;
        }
        let xk = match p.flow {
            Flow::Printed => f64::INFINITY,
            Flow::Dissipative => tr.tn.max(0.0) / fr.d_l,
        };
        Some((p, len, fr, tr, un0, xk, kb0, f0))
    }

    /// Every cohesive return satisfies, computed independently of the solver's formulas: the
    /// consistency `|F_n| <= 1e-11` at its end tractions ([`failure::f_traction`]) and the
    /// backward-Euler flow rule `dw = x tau_nf / (kappa exp(kappa B_n))`,
    /// `tau_t = tau_t,tr / (1 + 2 G dw / (L (s_m tau_sf)^2))`, `du_t = 2 dw tau_t / (s_m tau_sf)^2`
    /// (the one-division forms of `eval` and `eval_scaled` against the printed ones). No finite
    /// state gives a non-finite error (an overflowing `exp` is `R = +inf`).
    #[test]
    fn returns_satisfy_consistency_and_the_flow_rule() {
        let el = Elastic::seed();
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        let (mut checked, mut fast) = (0, 0);
        for _ in 0..20_000 {
            let Some((p, len, fr, tr, un0, xk, kb0, f0)) = random_case(&mut rng, &el) else {
                continue;
            };
            let c = Cohesive::new(&p, &fr, tr, un0, xk, kb0, crate::elementary::exp(kb0));
            let k = match c.solve(f0) {
                Ok(k) => k,
                Err(e) => {
                    assert!(
                        matches!(e, MaterialError::NoConvergence { .. }),
                        "{e}: {p:?} L {len} {tr:?} u {un0}"
                    );
                    continue;
                }
            };
            if k.breaks {
                continue;
            }
            let x = k.dun + k.duc;
            let tn = tr.tn - fr.d_l * k.dun;
            let stt = tr.stt - fr.nu_dl * k.dun;
            let fs = (1.0 - (un0 + x) / p.u0).max(0.0);
            let end = Traction { tn, tt: k.tt, stt };
            let f = failure::f_traction(&p, end, fs);
            let ctx = format!("{p:?} L {len} {tr:?} u {un0}: x {x}, F {f:e}");
            assert!(f.abs() <= 1e-11, "{ctx}");
            let a = p.s_m * p.tau_sf;
            let dw = x * p.tau_nf / (p.kappa * (p.kappa * failure::b_n(&p, tn, stt, fs)).exp());
            let g = el.shear_modulus();
            let tt = tr.tt / (1.0 + 2.0 * g * dw / (len * a * a));
            let dut = 2.0 * dw * tt / (a * a);
            assert!(
                (k.tt - tt).abs() <= 1e-12 * tr.tt.abs() + 1e-12 * p.tau_nf,
                "tau_t {} vs {tt}: {ctx}",
                k.tt
            );
            assert!(
                (k.dut - dut).abs() <= 1e-10 * dut.abs() + 1e-15 * p.u0,
                "du_t {} vs {dut}: {ctx}",
                k.dut
            );
            checked += 1;
            fast += c.solve_newton(halley_of(&c, f0)).is_some() as usize;
        }
        eprintln!("{checked} returns checked, {fast} by the Newton path");
        assert!(checked > 5000 && fast > checked / 2, "{checked} {fast}");
    }

    /// The Halley step `solve` starts from (NaN if none).
    fn halley_of(c: &Cohesive, r0: f64) -> f64 {
        let (d1, d2) = c.derivs0();
        let den = 2.0 * d1 * d1 - r0 * d2;
        if r0 <= 0.25 && den > 0.0 && d1 < 0.0 {
            -2.0 * r0 * d1 * c.e0 / den
        } else {
            f64::NAN
        }
    }

    /// Where the Newton path returns, the bracketed search from the same Halley step returns the
    /// same correction to the solver's tolerance: `x` within `1e-12` of `F_n` over `|R'|`.
    #[test]
    fn the_newton_path_agrees_with_the_bracketed_search() {
        let el = Elastic::seed();
        let mut rng = Rng(0x1234_5678_9ABC_DEF1);
        let mut n = 0;
        for _ in 0..20_000 {
            let Some((p, _, fr, tr, un0, xk, kb0, f0)) = random_case(&mut rng, &el) else {
                continue;
            };
            let c = Cohesive::new(&p, &fr, tr, un0, xk, kb0, crate::elementary::exp(kb0));
            let h = halley_of(&c, f0);
            let Some(a) = c.solve_newton(h) else { continue };
            let (d1, _) = c.derivs0();
            let b = c
                .solve_bracketed(f0, d1 / c.e0, h)
                .expect("bracketed search");
            let (xa, xb) = (a.dun + a.duc, b.dun + b.duc);
            let dr = c.eval(xa, false).dr.abs();
            assert!(!b.breaks, "{tr:?}");
            assert!(
                (xa - xb).abs() <= 3.0 * SOLVE_TOL / dr + 1e-14 * xa,
                "{xa} vs {xb}, R' {dr}: {tr:?}"
            );
            n += 1;
        }
        assert!(n > 2000, "{n}");
    }

    /// `derivs0` against central differences of `eval` on the first piece, and `eval_scaled`
    /// against `eval`: `N / S^3 = R`, `D / S^3 = R'`.
    #[test]
    fn derivatives_at_zero_and_the_scaled_residual() {
        let el = Elastic::seed();
        let mut rng = Rng(0x0DDB_1A5E_5BAD_5EED);
        let mut n = 0;
        for _ in 0..20_000 {
            let Some((p, _, fr, tr, un0, xk, kb0, f0)) = random_case(&mut rng, &el) else {
                continue;
            };
            if !(xk > 0.0) || tr.stt.abs() < 0.1 * p.tau_nf {
                continue; // the first piece opens; away from the kink of <-sigma_tt>
            }
            let c = Cohesive::new(&p, &fr, tr, un0, xk, kb0, crate::elementary::exp(kb0));
            let (d1, d2) = c.derivs0();
            let (e0, r0) = (c.e0, f0);
            let h = 1e-4 * r0 / (d1 / e0).abs();
            if !(2.0 * h < xk && 2.0 * h * fr.nu_dl < tr.stt.abs()) {
                continue;
            }
            let (rp, rm) = (c.eval(h, false), c.eval(-h, false));
            let fd1 = (rp.r - rm.r) / (2.0 * h);
            let fd2 = (rp.dr - rm.dr) / (2.0 * h);
            assert!(
                (fd1 - d1 / e0).abs() <= 1e-6 * fd1.abs() + 1e-12,
                "R' {fd1} vs {}",
                d1 / e0
            );
            assert!(
                (fd2 - d2 / (e0 * e0)).abs() <= 1e-4 * fd2.abs() + 1e-9 * (d1 / e0).abs(),
                "R'' {fd2} vs {}",
                d2 / (e0 * e0)
            );
            for x in [0.3 * h, 10.0 * h] {
                let v = c.eval(x, false);
                let (nn, dd, s3, _, _) = c.eval_scaled(x, c.kb0, c.e0).expect("finite");
                assert!(
                    (nn / s3 - v.r).abs() <= 1e-13 + 1e-12 * v.r.abs(),
                    "R {} vs {}",
                    nn / s3,
                    v.r
                );
                assert!(
                    (dd / s3 - v.dr).abs() <= 1e-12 * v.dr.abs() + 1e-15,
                    "R' {} vs {}",
                    dd / s3,
                    v.dr
                );
            }
            n += 1;
        }
        assert!(n > 2000, "{n}");
    }
}
