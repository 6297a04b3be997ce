//! Failure function of the elastic-decohesive model (Schreyer et al. 2006; seed eqs 5-6) and the
//! search for the lead orientation `n = argmax_n F_n` (seed text after eq 4).
//!
//! For a lead with unit normal `n = (cos a, sin a)` and tangent `t = (-sin a, cos a)` (right-handed,
//! `a` the angle of `n` from +x in rad):
//!
//! ```text
//! tau_n = n.s.n,  tau_t = t.s.n,  sigma_tt = t.s.t                                   (Pa)
//! B_n = tau_n / tau_nf - f_n (1 - <-sigma_tt>^2 / f'_c^2)                            (seed eq 5, -)
//! F_n = (tau_t / (s_m tau_sf))^2 + exp(kappa B_n) - 1                                (seed eq 6, -)
//! ```
//!
//! `f_n` in [0, 1] is the softening factor (`<1 - u_n/u_0>`, see [`super::decohesive`]); `<x> = max(x, 0)`.
//! `F_n` is dimensionless; `F_n < 0` is elastic, `F_n > 0` is not admissible.
//!
//! # Orientation search
//! With principal stresses `s1 >= s2`, `p = (s1+s2)/2`, `q = (s1-s2)/2 >= 0` and `c = cos(2 phi)`
//! (`phi` the angle of `n` from the `s1` direction): `tau_n = p + q c`, `sigma_tt = p - q c`,
//! `tau_t^2 = q^2 (1 - c^2)`, so `F_n = A (1 - c^2) + exp(g(c)) - 1` with `A = q^2/(s_m tau_sf)^2` and
//! `g(c) = kappa [(p + q c)/tau_nf - f_n + f_n <q c - p>^2 / f'_c^2]`.
//! `g` is convex and increasing in `c`, so `h = dF/dc = -2 A c + exp(g) g'` has a non-decreasing
//! derivative `h' = -2A + exp(g) (g'^2 + g'')`: `h` is **convex** on [-1, 1]. A convex `h` changes sign
//! from + to - at most once, so `F(c)` has at most one interior local maximum `c*` (the first zero of
//! `h`, when `h(-1) > 0`) and the global maximum is one of `{-1, c*, 1}`. Newton's method started at
//! `c = -1` on a convex function approaches its first zero monotonically from the left without
//! overshooting (the tangent lies below `h`), so `c*` is found reliably; if there is no zero the
//! iteration leaves [-1, 1] or meets `h' >= 0`. This is exact (not a sampling heuristic): the result
//! is the global maximum over all directions, checked in the tests against a 0.01 deg brute-force scan.
//!
//! `F_n` is even in `tau_t`, so the directions `phi` and `-phi` tie; the reported normal is
//! `theta_1 + phi` with `phi = acos(c)/2 >= 0` and `theta_1` the `s1` direction of
//! [`Sym2::principal`] (rotation-equivariant), wrapped into (-pi/2, pi/2].

use super::DecohesiveParams;
use crate::elementary;
use crate::tensor::{Sym2, wrap_line_angle};
use std::f64::consts::FRAC_PI_2;

/// Lower clamp of `kappa B_n` before the exponential, so that `exp` never underflows to 0 (the
/// divisions by `exp(kappa B)` in the return mapping stay finite). `exp(-700) ~ 1e-304`.
pub const MIN_KB: f64 = -700.0;

/// Traction components on a plane: `tn = n.s.n`, `tt = t.s.n`, `stt = t.s.t` (Pa).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Traction {
    pub tn: f64,
    pub tt: f64,
    pub stt: f64,
}

/// Value and partial derivatives of `F_n` with respect to the traction components (1/Pa).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FGrad {
    /// `F_n` (-).
    pub f: f64,
    /// `dF/dtau_n = (kappa / tau_nf) exp(kappa B_n)` (1/Pa).
    pub d_tn: f64,
    /// `dF/dtau_t = 2 tau_t / (s_m tau_sf)^2` (1/Pa).
    pub d_tt: f64,
    /// `dF/dsigma_tt = -2 kappa f_n <-sigma_tt> exp(kappa B_n) / f'_c^2` (1/Pa).
    pub d_stt: f64,
}

/// Tractions of `s` on the plane with normal angle `angle` (rad).
#[inline]
pub fn traction(s: Sym2, angle: f64) -> Traction {
    let (sn, cs) = elementary::sin_cos(angle);
    traction_sc(s, sn, cs)
}

/// As [`traction`] with `sin`, `cos` of the normal angle given. `n = (cos, sin)`, `t = (-sin, cos)`.
#[inline]
pub fn traction_sc(s: Sym2, sn: f64, cs: f64) -> Traction {
    let (c2, s2, sc) = (cs * cs, sn * sn, sn * cs);
    Traction {
        tn: c2 * s.xx + s2 * s.yy + 2.0 * sc * s.xy,
        tt: sc * (s.yy - s.xx) + (c2 - s2) * s.xy,
        stt: s2 * s.xx + c2 * s.yy - 2.0 * sc * s.xy,
    }
}

/// `kappa B_n` (seed eq 5 times kappa), clamped below at [`MIN_KB`].
#[inline]
pub(crate) fn kappa_b(p: &DecohesiveParams, tn: f64, stt: f64, fn_soft: f64) -> f64 {
    let m = (-stt).max(0.0);
    let b = tn / p.tau_nf - fn_soft * (1.0 - m * m / (p.fc * p.fc));
    (p.kappa * b).max(MIN_KB)
}

/// `B_n` of seed eq 5 (-).
#[inline]
pub fn b_n(p: &DecohesiveParams, tn: f64, stt: f64, fn_soft: f64) -> f64 {
    let m = (-stt).max(0.0);
    tn / p.tau_nf - fn_soft * (1.0 - m * m / (p.fc * p.fc))
}

/// `F_n` of seed eq 6 from the tractions (Pa) and the softening factor `fn_soft` (-).
#[inline]
pub fn f_traction(p: &DecohesiveParams, t: Traction, fn_soft: f64) -> f64 {
    let a = p.s_m * p.tau_sf;
    let r = t.tt / a;
    r * r + elementary::exp(kappa_b(p, t.tn, t.stt, fn_soft)) - 1.0
}

/// `F_n(s, n)` (seed eq 6 with eq 5) for the normal at `angle` (rad) and softening factor `fn_soft`.
#[inline]
pub fn f_n(p: &DecohesiveParams, s: Sym2, angle: f64, fn_soft: f64) -> f64 {
    f_traction(p, traction(s, angle), fn_soft)
}

/// A cheap upper bound of `F_n` (no `exp`): `exp(x) <= 1/(1 - x)` for `x < 1`, so
/// `F_n <= (tau_t/(s_m tau_sf))^2 + kappa B_n / (1 - kappa B_n)`; `+inf` when `kappa B_n >= 1`.
#[inline]
pub fn f_traction_upper(p: &DecohesiveParams, t: Traction, fn_soft: f64) -> f64 {
    let a = p.s_m * p.tau_sf;
    let r = t.tt / a;
    let kb = kappa_b(p, t.tn, t.stt, fn_soft);
    if kb < 1.0 {
        r * r + kb / (1.0 - kb)
    } else {
        f64::INFINITY
    }
}

/// `F_n` and its partial derivatives with respect to `tau_n`, `tau_t`, `sigma_tt` (the flow rule,
/// seed eq 9, uses the first two).
#[inline]
pub fn f_grad_traction(p: &DecohesiveParams, t: Traction, fn_soft: f64) -> FGrad {
    let a = p.s_m * p.tau_sf;
    let e = elementary::exp(kappa_b(p, t.tn, t.stt, fn_soft));
    let m = (-t.stt).max(0.0);
    FGrad {
        f: (t.tt / a) * (t.tt / a) + e - 1.0,
        d_tn: p.kappa * e / p.tau_nf,
        d_tt: 2.0 * t.tt / (a * a),
        d_stt: -2.0 * p.kappa * fn_soft * m * e / (p.fc * p.fc),
    }
}

/// `F_n` and its gradient with respect to the stress tensor, as the symmetric tensor `G` with
/// `dF = G : ds` (so `dF/ds_xx = G.xx`, `dF/ds_yy = G.yy` and, for the shear component `s_xy = s_yx`
/// varied together, `dF/ds_xy = 2 G.xy`). `G = F_tn n(x)n + F_tt sym(t(x)n) + F_stt t(x)t` (1/Pa).
pub fn f_grad_stress(p: &DecohesiveParams, s: Sym2, angle: f64, fn_soft: f64) -> (f64, Sym2) {
    let (sn, cs) = elementary::sin_cos(angle);
    let g = f_grad_traction(p, traction_sc(s, sn, cs), fn_soft);
    let n = [cs, sn];
    let t = [-sn, cs];
    let grad = g.d_tn * Sym2::sym_outer(n, n)
        + g.d_tt * Sym2::sym_outer(t, n)
        + g.d_stt * Sym2::sym_outer(t, t);
    (g.f, grad)
}

/// `F_n` in the principal frame as a function of `c = cos(2 phi)`: see the module doc.
#[derive(Copy, Clone, Debug)]
struct Profile {
    p: f64,
    q: f64,
    /// `q^2 / (s_m tau_sf)^2`.
    a: f64,
    kappa: f64,
    inv_nf: f64,
    inv_fc2: f64,
    f: f64,
}

impl Profile {
    #[inline]
    fn new(prm: &DecohesiveParams, p: f64, q: f64, fn_soft: f64) -> Self {
        let sa = prm.s_m * prm.tau_sf;
        Profile {
            p,
            q,
            a: (q / sa) * (q / sa),
            kappa: prm.kappa,
            inv_nf: 1.0 / prm.tau_nf,
            inv_fc2: 1.0 / (prm.fc * prm.fc),
            f: fn_soft,
        }
    }

    /// `g(c) = kappa B_n`.
    #[inline]
    fn g(&self, c: f64) -> f64 {
        let m = (self.q * c - self.p).max(0.0);
        (self.kappa
            * ((self.p + self.q * c) * self.inv_nf - self.f + self.f * m * m * self.inv_fc2))
            .max(MIN_KB)
    }

    #[inline]
    fn value(&self, c: f64) -> f64 {
        self.a * (1.0 - c * c) + elementary::exp(self.g(c)) - 1.0
    }

    /// `(h, h') = (dF/dc, d2F/dc2)`.
    #[inline]
    fn h(&self, c: f64) -> (f64, f64) {
        let m = (self.q * c - self.p).max(0.0);
        let e = elementary::exp(self.g(c));
        let g1 = self.kappa * self.q * (self.inv_nf + 2.0 * self.f * m * self.inv_fc2);
        let g2 = if m > 0.0 {
            2.0 * self.kappa * self.f * self.q * self.q * self.inv_fc2
        } else {
            0.0
        };
        (
            -2.0 * self.a * c + e * g1,
            -2.0 * self.a + e * (g1 * g1 + g2),
        )
    }

    /// The interior local maximum `c*` (first zero of the convex `h`), if any, by monotone Newton
    /// from `c = -1`.
    fn interior_max(&self) -> Option<f64> {
        let mut c = -1.0;
        let (h0, _) = self.h(c);
        if !(h0 > 0.0) {
            return None;
        }
        for _ in 0..200 {
            let (h, dh) = self.h(c);
            if h <= 0.0 {
                return Some(c);
            }
            if !(dh < 0.0) {
                return None; // h increasing from here on and positive: F increases up to c = 1
            }
            let cn = c - h / dh;
            if !(cn < 1.0) {
                return None; // no zero of h inside [-1, 1]
            }
            if cn - c <= 1e-15 * (1.0 + c.abs()) {
                return Some(cn);
            }
            c = cn;
        }
        Some(c)
    }
}

/// `theta_1` (angle of the `s1` direction) and the profile of `s`.
#[inline]
fn profile(prm: &DecohesiveParams, s: Sym2, fn_soft: f64) -> (f64, Profile) {
    let pr = s.principal();
    let p = 0.5 * (pr.s1 + pr.s2);
    let q = 0.5 * (pr.s1 - pr.s2);
    (pr.angle, Profile::new(prm, p, q, fn_soft))
}

/// `F(s) = max_n F_n(s, n)` over all directions and the angle (rad, in (-pi/2, pi/2]) of the
/// maximising normal: the global maximum (see the module doc for why it is exact). Ties
/// (equibiaxial stress, or `phi` vs `-phi`) are broken deterministically: the `s1` direction first,
/// then `theta_1 + phi*`, then the `s2` direction, each replaced only by a strictly larger value.
pub fn max_over_directions(prm: &DecohesiveParams, s: Sym2, fn_soft: f64) -> (f64, f64) {
    let (th1, pf) = profile(prm, s, fn_soft);
    let mut best_f = pf.value(1.0);
    let mut best_phi = 0.0;
    if pf.q > 0.0 {
        if let Some(c) = pf.interior_max() {
            let v = pf.value(c);
            if v > best_f {
                best_f = v;
                best_phi = 0.5 * c.clamp(-1.0, 1.0).acos();
            }
        }
        let v = pf.value(-1.0);
        if v > best_f {
            best_f = v;
            best_phi = FRAC_PI_2;
        }
    }
    (best_f, wrap_line_angle(th1 + best_phi))
}

/// Distance (rad, in [0, pi/2]) between two undirected lines at angles `a`, `b`.
#[inline]
pub fn line_distance(a: f64, b: f64) -> f64 {
    wrap_line_angle(a - b).abs()
}

/// `max F_n` over the directions whose line distance to every angle in `exclude` is at least
/// `min_sep` (rad), and the maximising angle; `None` if no direction is allowed. With `exclude`
/// empty this is [`max_over_directions`]. Exact: on an arc of allowed directions the maximum of
/// `F_n(phi)` is at an arc end or at a local maximum of the profile (`phi = 0`, `pi/2`, `+-phi*`).
pub fn max_over_directions_excluding(
    prm: &DecohesiveParams,
    s: Sym2,
    fn_soft: f64,
    exclude: &[f64],
    min_sep: f64,
) -> Option<(f64, f64)> {
    if exclude.is_empty() {
        return Some(max_over_directions(prm, s, fn_soft));
    }
    let (th1, pf) = profile(prm, s, fn_soft);
    let allowed = |a: f64| {
        exclude
            .iter()
            .all(|&e| line_distance(a, e) >= min_sep * (1.0 - 1e-12))
    };
    let mut best: Option<(f64, f64)> = None;
    let mut consider = |phi: f64| {
        let a = wrap_line_angle(th1 + phi);
        if !allowed(a) {
            return;
        }
        let v = pf.value((2.0 * phi).cos());
        if best.is_none_or(|(bf, _)| v > bf) {
            best = Some((v, a));
        }
    };
    consider(0.0);
    if pf.q > 0.0
        && let Some(c) = pf.interior_max()
    {
        let phi = 0.5 * c.clamp(-1.0, 1.0).acos();
        consider(phi);
        consider(-phi);
    }
    consider(FRAC_PI_2);
    for &e in exclude {
        consider(e + min_sep - th1);
        consider(e - min_sep - th1);
    }
    best
}

/// The value of [`max_over_directions_excluding`]`(prm, s, fn_soft, &[e], min_sep)` (`min_sep` in
/// (0, pi/4]), without the maximiser's angle and without a search over angles. In the principal
/// frame the excluded line `e` has `c_e = cos 2(e - theta_1) = (tau_n(e) - p)/q`; a direction is
/// allowed if `2 phi` is at least `2 min_sep` from `2 (e - theta_1)`, and since `F_n` depends on
/// `c = cos 2 phi` only (`phi` and `-phi` tie), the allowed values of `c` form one interval
/// `[c_lo, c_hi]`: `c_hi = cos(2 min_sep - |theta_e|) < 1` only if the `s1` direction is excluded
/// (`c_e > cos 2 min_sep`), `c_lo = -cos(2 min_sep - (pi - |theta_e|)) > -1` only if the `s2`
/// direction is. With at most one interior local maximum `c*` of the profile, the maximum over
/// the interval is at `c_lo`, `c_hi` or `c*` if inside: the candidates of the angular search
/// include these, so the two agree to rounding.
pub fn max_excluding_one(
    prm: &DecohesiveParams,
    s: Sym2,
    fn_soft: f64,
    e: f64,
    min_sep: f64,
) -> f64 {
    let p = 0.5 * (s.xx + s.yy);
    let d = 0.5 * (s.xx - s.yy);
    let q = (d * d + s.xy * s.xy).sqrt();
    let pf = Profile::new(prm, p, q, fn_soft);
    if !(q > 0.0) {
        return pf.value(1.0); // every direction alike
    }
    let (sn, cs) = elementary::sin_cos(e);
    let (c2e, s2e) = (cs * cs - sn * sn, 2.0 * sn * cs);
    let ce = ((c2e * d + s2e * s.xy) / q).clamp(-1.0, 1.0);
    let se = (1.0 - ce * ce).max(0.0).sqrt();
    let (ss, cc) = elementary::sin_cos(2.0 * min_sep);
    let c_hi = if ce > cc { ce * cc + se * ss } else { 1.0 };
    let c_lo = if ce < -cc { ce * cc - se * ss } else { -1.0 };
    let mut best = pf.value(c_lo).max(pf.value(c_hi));
    if let Some(c) = pf.interior_max()
        && c > c_lo
        && c < c_hi
    {
        best = best.max(pf.value(c));
    }
    best
}

/// A cheap upper bound of `max_n F_n(s, n)` (conservative: never below the true maximum), so a point
/// with a negative bound skips the orientation search. In the principal frame (module doc):
/// `tau_t^2 <= q^2`, `tau_n <= s1`, `<-sigma_tt> <= <-s2>`, and `g` is increasing in `c`, so
/// `F_n <= q^2/(s_m tau_sf)^2 + exp(kappa [s1/tau_nf - f_n + f_n <-s2>^2/f'_c^2]) - 1`. If that is
/// not negative, a second, tighter bound replaces `exp(g(c))` by its chord between `c = -1` and
/// `c = 1` (exp(g) is convex, so the chord lies above it) and maximises the resulting concave
/// quadratic in `c` exactly.
///
/// The exp-free first test is inlined into the caller (the MPM's per-point elastic check of intact
/// ice, where it nearly always decides); the rest is `elastic_bound_exp`, out of line.
#[inline(always)]
pub fn elastic_bound(prm: &DecohesiveParams, s: Sym2, fn_soft: f64) -> f64 {
    let p = 0.5 * (s.xx + s.yy);
    let d = 0.5 * (s.xx - s.yy);
    let q2 = d * d + s.xy * s.xy;
    let sa = prm.s_m * prm.tau_sf;
    let a = q2 / (sa * sa);
    let q = q2.sqrt();
    let s1 = p + q;
    let m2 = (q - p).max(0.0); // <-s2>
    let inv_fc2 = 1.0 / (prm.fc * prm.fc);
    let kb1 = (prm.kappa * (s1 / prm.tau_nf - fn_soft + fn_soft * m2 * m2 * inv_fc2)).max(MIN_KB);
    // exp(x) <= 1/(1 - x) for x < 1: a division instead of an exp when that already proves it
    if kb1 < 1.0 {
        let r = a + kb1 / (1.0 - kb1);
        if r < 0.0 {
            return r;
        }
    }
    elastic_bound_exp(prm, fn_soft, a, p, q, kb1, inv_fc2)
}

/// The exp-based tests of [`elastic_bound`], from its intermediate values.
#[inline(never)]
fn elastic_bound_exp(
    prm: &DecohesiveParams,
    fn_soft: f64,
    a: f64,
    p: f64,
    q: f64,
    kb1: f64,
    inv_fc2: f64,
) -> f64 {
    let e1 = elementary::exp(kb1);
    let b1 = a + e1 - 1.0;
    if b1 < 0.0 {
        return b1;
    }
    // chord bound: exp(g(c)) <= al + be c on [-1, 1]
    let m0 = (-q - p).max(0.0); // <-sigma_tt> at c = -1 (sigma_tt = s1)
    let em = elementary::exp(
        (prm.kappa * ((p - q) / prm.tau_nf - fn_soft + fn_soft * m0 * m0 * inv_fc2)).max(MIN_KB),
    );
    let al = 0.5 * (e1 + em);
    let be = 0.5 * (e1 - em);
    // max over c in [-1,1] of a (1 - c^2) + al + be c - 1
    let c = if a > 0.0 {
        (be / (2.0 * a)).clamp(-1.0, 1.0)
    } else if be >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let b2 = a * (1.0 - c * c) + al + be * c - 1.0;
    // guard against rounding: the bound must not fall below the exact end values
    let b = b2.min(b1).max(e1 - 1.0).max(em - 1.0);
    b + 8.0 * f64::EPSILON * (1.0 + a + al)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn params(which: bool) -> DecohesiveParams {
        if which {
            DecohesiveParams::table2()
        } else {
            DecohesiveParams::table3()
        }
    }

    /// Brute-force max over the normal angle: scan at 0.01 deg over (-90, 90], then refine the best
    /// sample by golden-section search in its +-0.01 deg neighbourhood. Returns (max F, angle, all
    /// samples).
    fn brute(p: &DecohesiveParams, s: Sym2, f: f64) -> (f64, f64, Vec<(f64, f64)>) {
        let n = 18000;
        let step = PI / n as f64;
        let mut samples = Vec::with_capacity(n);
        let mut best = (f64::NEG_INFINITY, 0.0);
        for i in 0..n {
            let a = -FRAC_PI_2 + (i + 1) as f64 * step;
            let v = f_n(p, s, a, f);
            samples.push((a, v));
            if v > best.0 {
                best = (v, a);
            }
        }
        let (mut lo, mut hi) = (best.1 - step, best.1 + step);
        let gr = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let x1 = hi - gr * (hi - lo);
            let x2 = lo + gr * (hi - lo);
            if f_n(p, s, x1, f) >= f_n(p, s, x2, f) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let a = 0.5 * (lo + hi);
        let v = f_n(p, s, a, f);
        if v > best.0 {
            (v, a, samples)
        } else {
            (best.0, best.1, samples)
        }
    }

    fn check_max(p: &DecohesiveParams, s: Sym2, f: f64) -> Result<(), TestCaseError> {
        let (fm, ang) = max_over_directions(p, s, f);
        let (fb, ab, samples) = brute(p, s, f);
        let scale = 1.0 + fb.abs();
        // the reported angle achieves the reported value
        prop_assert!(
            (f_n(p, s, ang, f) - fm).abs() <= 1e-12 * scale,
            "F at angle {} vs {}",
            f_n(p, s, ang, f),
            fm
        );
        // global: no sample exceeds it; agrees with the refined scan to 1e-9 relative
        prop_assert!(
            (fm - fb).abs() <= 1e-9 * scale,
            "max {fm} vs brute {fb} (s = {s:?}, f = {f})"
        );
        // angle, where the maximum is unique up to the +-phi mirror
        let pr = s.principal();
        let mirror = wrap_line_angle(2.0 * pr.angle - ang);
        let near = |a: f64| line_distance(a, ang).min(line_distance(a, mirror));
        let far_best = samples
            .iter()
            .filter(|(a, _)| near(*a) > 1f64.to_radians())
            .map(|x| x.1)
            .fold(f64::NEG_INFINITY, f64::max);
        if far_best < fb - 1e-6 * scale {
            prop_assert!(
                near(ab) <= 0.02f64.to_radians(),
                "angle {} vs brute {} deg",
                ang.to_degrees(),
                ab.to_degrees()
            );
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        #[test]
        fn max_over_directions_is_global(which in any::<bool>(), s1 in -1.5f64..1.2, s2 in -1.5f64..1.2, th in -3.2f64..3.2,
                                          f in prop_oneof![Just(1.0), Just(0.0), 0.0f64..1.0]) {
            let p = params(which);
            // principal values scaled by f'_c (compression) and tau_nf (tension)
            let sc = |x: f64| if x < 0.0 { x * p.fc } else { x * p.tau_nf };
            let s = Sym2::from_principal(sc(s1).max(sc(s2)), sc(s1).min(sc(s2)), th);
            check_max(&p, s, f)?;
        }

        #[test]
        fn elastic_bound_is_conservative(which in any::<bool>(), xx in -2.0f64..1.5, yy in -2.0f64..1.5, xy in -1.5f64..1.5,
                                         f in prop_oneof![Just(1.0), Just(0.0), 0.0f64..1.0]) {
            let p = params(which);
            let s = Sym2::new(xx * p.fc, yy * p.fc, xy * p.fc) * 0.5;
            let (fm, _) = max_over_directions(&p, s, f);
            prop_assert!(elastic_bound(&p, s, f) >= fm, "bound {} < max {}", elastic_bound(&p, s, f), fm);
        }

        #[test]
        fn derivatives_match_central_differences(which in any::<bool>(), xx in -2.0f64..1.5, yy in -2.0f64..1.5, xy in -1.5f64..1.5,
                                                 a in -1.6f64..1.6, f in 0.0f64..1.0) {
            let p = params(which);
            let s = Sym2::new(xx * p.fc, yy * p.fc, xy * p.fc) * 0.5;
            let t = traction(s, a);
            let g = f_grad_traction(&p, t, f);
            let h = 1e-3 * p.tau_nf;
            let fd = |dt: Traction| (f_traction(&p, Traction { tn: t.tn + dt.tn, tt: t.tt + dt.tt, stt: t.stt + dt.stt }, f)
                - f_traction(&p, Traction { tn: t.tn - dt.tn, tt: t.tt - dt.tt, stt: t.stt - dt.stt }, f)) / (2.0 * h);
            let tol = |x: f64| 1e-6 * (x.abs() + 1e-3 / p.tau_nf);
            let d_tn = fd(Traction { tn: h, tt: 0.0, stt: 0.0 });
            let d_tt = fd(Traction { tn: 0.0, tt: h, stt: 0.0 });
            prop_assert!((d_tn - g.d_tn).abs() <= tol(g.d_tn), "dtn {} vs {}", d_tn, g.d_tn);
            prop_assert!((d_tt - g.d_tt).abs() <= tol(g.d_tt), "dtt {} vs {}", d_tt, g.d_tt);
            if (t.stt.abs()) > 2.0 * h {
                // away from the kink of <-sigma_tt>
                let d_stt = fd(Traction { tn: 0.0, tt: 0.0, stt: h });
                prop_assert!((d_stt - g.d_stt).abs() <= tol(g.d_stt), "dstt {} vs {}", d_stt, g.d_stt);
            }
            // stress gradient
            let (fv, gs) = f_grad_stress(&p, s, a, f);
            prop_assert!((fv - g.f).abs() <= 1e-14);
            let fds = |ds: Sym2| (f_n(&p, s + ds, a, f) - f_n(&p, s - ds, a, f)) / (2.0 * h);
            let dxx = fds(Sym2::new(h, 0.0, 0.0));
            let dyy = fds(Sym2::new(0.0, h, 0.0));
            let dxy = fds(Sym2::new(0.0, 0.0, h));
            let kink = t.stt.abs() <= 4.0 * h;
            if !kink {
                prop_assert!((dxx - gs.xx).abs() <= tol(gs.xx) + 1e-9 / p.tau_nf, "dxx {} vs {}", dxx, gs.xx);
                prop_assert!((dyy - gs.yy).abs() <= tol(gs.yy) + 1e-9 / p.tau_nf, "dyy {} vs {}", dyy, gs.yy);
                prop_assert!((dxy - 2.0 * gs.xy).abs() <= tol(2.0 * gs.xy) + 1e-9 / p.tau_nf, "dxy {} vs {}", dxy, 2.0 * gs.xy);
            }
        }
    }

    #[test]
    fn cheap_upper_bound_of_f() {
        let p = DecohesiveParams::table3();
        for i in 0..2000 {
            let x = i as f64 * 0.618;
            let t = Traction {
                tn: 900.0 * x.sin(),
                tt: 500.0 * (1.3 * x).cos(),
                stt: 2000.0 * (0.7 * x).sin(),
            };
            let f = (i % 11) as f64 / 10.0;
            assert!(
                f_traction_upper(&p, t, f) >= f_traction(&p, t, f) - 1e-15,
                "{t:?}"
            );
        }
    }

    /// Failure stress along the stress ray `lambda * dir` (Pa per unit lambda), computed independently
    /// of the search: bisection on `lambda` of the brute-force maximum over angles ([`brute`]).
    fn ray_strength(p: &DecohesiveParams, dir: Sym2) -> f64 {
        bisect_ray(|l| brute(p, dir * l, 1.0).0)
    }

    fn bisect_ray(fmax: impl Fn(f64) -> f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 1.0);
        while fmax(hi) < 0.0 {
            hi *= 2.0;
        }
        for _ in 0..50 {
            let m = 0.5 * (lo + hi);
            if fmax(m) < 0.0 { lo = m } else { hi = m }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn table3_strengths() {
        let p = DecohesiveParams::table3();
        // equibiaxial tension fails exactly at tau_nf: F_n = exp(kappa (s/tau_nf - 1)) - 1 in every direction
        let (fm, _) = max_over_directions(&p, Sym2::iso(p.tau_nf), 1.0);
        assert!(fm.abs() < 1e-14, "{fm}");
        let s_eq = ray_strength(&p, Sym2::iso(1.0));
        assert!(
            (s_eq - p.tau_nf).abs() < 1e-9 * p.tau_nf,
            "equibiaxial {s_eq}"
        );
        for (name, dir) in [
            ("uniaxial tension", Sym2::new(1.0, 0.0, 0.0)),
            ("pure shear", Sym2::new(0.0, 0.0, 1.0)),
            ("uniaxial compression", Sym2::new(0.0, -1.0, 0.0)),
            ("confined compression", Sym2::new(-0.5625, -1.0, 0.0)),
        ] {
            let s_brute = ray_strength(&p, dir);
            let s_search = bisect_ray(|l| max_over_directions(&p, dir * l, 1.0).0);
            assert!(
                (s_brute - s_search).abs() < 1e-8 * s_brute,
                "{name}: brute {s_brute} search {s_search}"
            );
            // the lead orientation is the brute-force maximiser (up to the +-phi mirror)
            let s = dir * s_search;
            let (_, ang) = max_over_directions(&p, s, 1.0);
            let (_, ab, _) = brute(&p, s, 1.0);
            let pr = s.principal();
            let d = line_distance(ab, ang)
                .min(line_distance(ab, wrap_line_angle(2.0 * pr.angle - ang)));
            assert!(
                d < 0.02f64.to_radians(),
                "{name}: angle {} vs brute {}",
                ang.to_degrees(),
                ab.to_degrees()
            );
            eprintln!(
                "{name}: strength {s_search:.6} Pa, lead normal at {:.4} deg",
                ang.to_degrees()
            );
        }
        // uniaxial tension fails below tau_nf on an inclined plane (the shear term adds to F_n)
        let s_ut = ray_strength(&p, Sym2::new(1.0, 0.0, 0.0));
        assert!(s_ut < p.tau_nf && s_ut > 0.8 * p.tau_nf, "{s_ut}");
        // pure shear s_xy = tau: the plane with tau_n = sigma_tt = 0 alone gives F_n = (tau/(s_m tau_sf))^2
        // + exp(-kappa) - 1 = 0 at tau = tau_sf (the definition of kappa); planes with some tension fail
        // earlier, so the strength is below tau_sf.
        let s_ps = ray_strength(&p, Sym2::new(0.0, 0.0, 1.0));
        assert!(f_n(&p, Sym2::new(0.0, 0.0, p.tau_sf), 0.0, 1.0).abs() < 1e-14);
        assert!(
            s_ps < p.tau_sf && s_ps > 0.8 * p.tau_sf,
            "pure shear strength {s_ps}"
        );
        // uniaxial compression: axial splitting at f'_c at the latest (tau_n = 0, sigma_tt = -f'_c, B = 0)
        let s_uc = ray_strength(&p, Sym2::new(-1.0, 0.0, 0.0));
        assert!(s_uc <= p.fc * (1.0 + 1e-9), "uniaxial compression {s_uc}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// The interval form of the one-crack exclusion gives the value of the angular search.
        #[test]
        fn excluding_one_crack_by_its_c_interval(which in any::<bool>(), s1 in -1.5f64..1.2, s2 in -1.5f64..1.2,
                                                 th in -3.2f64..3.2, e in -1.57f64..1.57,
                                                 f in prop_oneof![Just(1.0), 0.0f64..1.0]) {
            let p = params(which);
            let sc = |x: f64| if x < 0.0 { x * p.fc } else { x * p.tau_nf };
            let s = Sym2::from_principal(sc(s1).max(sc(s2)), sc(s1).min(sc(s2)), th);
            let sep = 30f64.to_radians();
            let (fx, _) = max_over_directions_excluding(&p, s, f, &[e], sep).unwrap();
            let v = max_excluding_one(&p, s, f, e, sep);
            prop_assert!((v - fx).abs() <= 1e-12 * (1.0 + fx.abs()), "{v} vs {fx}: {s:?} e {e}");
        }
    }

    #[test]
    fn excluding_directions() {
        let p = DecohesiveParams::table3();
        for (s, ex) in [
            (Sym2::new(320.0, 100.0, 0.0), 0.0),
            (Sym2::new(-600.0, 200.0, 300.0), 0.3),
            (Sym2::new(-900.0, -100.0, 0.0), 1.2),
        ] {
            let sep = 30f64.to_radians();
            let (fx, ax) = max_over_directions_excluding(&p, s, 1.0, &[ex], sep).unwrap();
            assert!(line_distance(ax, ex) >= sep - 1e-12);
            // brute force over allowed directions
            let mut best = f64::NEG_INFINITY;
            for i in 0..18000 {
                let a = -FRAC_PI_2 + (i as f64 + 0.5) * PI / 18000.0;
                if line_distance(a, ex) >= sep {
                    best = best.max(f_n(&p, s, a, 1.0));
                }
            }
            assert!(fx >= best - 1e-12 && fx - best < 1e-6, "{fx} {best}");
        }
        assert!(
            max_over_directions_excluding(
                &p,
                Sym2::iso(1.0),
                1.0,
                &[0.0, 0.5 * PI],
                50f64.to_radians()
            )
            .is_none()
        );
    }
}
