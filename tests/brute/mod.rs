//! Brute-force references for the failure surface, independent of the model's own orientation
//! search and root finding: shared by the material, driver and envelope tests.
#![allow(dead_code)]

use seaice::material::DecohesiveParams;
use seaice::material::failure;
use seaice::tensor::Sym2;
use std::f64::consts::{FRAC_PI_2, PI};

/// `max_n F_n` with `f_n = 1` by a 0.005 deg scan over [-90, 90) deg plus golden-section refinement
/// around the best sample: `(value, angle of the normal)`.
pub fn brute_max(p: &DecohesiveParams, s: Sym2) -> (f64, f64) {
    let n = 36000;
    let mut best = (f64::NEG_INFINITY, 0.0);
    for i in 0..n {
        let a = -FRAC_PI_2 + (i as f64 + 0.5) * PI / n as f64;
        let v = failure::f_n(p, s, a, 1.0);
        if v > best.0 {
            best = (v, a);
        }
    }
    let h = PI / n as f64;
    let (mut lo, mut hi) = (best.1 - h, best.1 + h);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let x1 = hi - gr * (hi - lo);
        let x2 = lo + gr * (hi - lo);
        if failure::f_n(p, s, x1, 1.0) >= failure::f_n(p, s, x2, 1.0) {
            hi = x2
        } else {
            lo = x1
        }
    }
    let a = 0.5 * (lo + hi);
    let v = failure::f_n(p, s, a, 1.0);
    if v >= best.0 { (v, a) } else { best }
}

/// Failure stress along the stress ray `l * dir` (l in [0, 2 f'_c]) by bisection of [`brute_max`].
pub fn brute_strength(p: &DecohesiveParams, dir: Sym2) -> f64 {
    let (mut lo, mut hi) = (0.0, 2.0 * p.fc);
    for _ in 0..45 {
        let m = 0.5 * (lo + hi);
        if brute_max(p, dir * m).0 < 0.0 {
            lo = m
        } else {
            hi = m
        }
    }
    0.5 * (lo + hi)
}
