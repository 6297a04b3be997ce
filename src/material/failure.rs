//! TEMPORARY stand-in (dense scan) until the material branch lands its failure.rs.
use super::DecohesiveParams;
use crate::tensor::{Sym2, unit};

pub fn f_n(p: &DecohesiveParams, s: Sym2, angle: f64, fn_soft: f64) -> f64 {
    let n = unit(angle);
    let t = [-n[1], n[0]];
    let tn = s.contract(n, n);
    let tt = s.contract(t, n);
    let stt = s.contract(t, t);
    let br = (-stt).max(0.0);
    let b = tn / p.tau_nf - fn_soft * (1.0 - br * br / (p.fc * p.fc));
    (tt / (p.s_m * p.tau_sf)).powi(2) + (p.kappa * b).exp() - 1.0
}

pub fn max_over_directions(p: &DecohesiveParams, s: Sym2, fn_soft: f64) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, 0.0);
    let n = 720;
    for i in 0..n {
        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / n as f64;
        let f = f_n(p, s, a, fn_soft);
        if f > best.0 {
            best = (f, a);
        }
    }
    // golden refinement
    let h = std::f64::consts::PI / n as f64;
    let (mut a, mut b) = (best.1 - h, best.1 + h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f_n(p, s, c, fn_soft) > f_n(p, s, d, fn_soft) {
            b = d
        } else {
            a = c
        }
    }
    let m = 0.5 * (a + b);
    let fm = f_n(p, s, m, fn_soft);
    if fm > best.0 { (fm, m) } else { best }
}
