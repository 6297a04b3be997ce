//! The closing model of a fully open crack (`Crack::broken`; choices the paper leaves open, module
//! doc of [`super`]): a free surface while its gap is open (`u_n > 0`), `u_n` never below 0, and
//! once closed, compression transmitted with the tangential jump adjusted so that `F_n <= 0` with
//! `f_n = 0`.

use super::return_mapping::{Correction, Frame};
use super::{DecohesiveParams, TOL_F};
use crate::elementary;
use crate::material::failure::Traction;

/// The correction a fully open crack needs at tractions `tr` (Pa) with normal jump `un` (m), or
/// `None` if it is admissible: free surface while the gap is open, `u_n` never below 0, sliding
/// limit `|tau_t| <= s_m tau_sf sqrt(1 - exp(kappa tau_n / tau_nf))` once closed.
#[inline(never)]
pub(super) fn correction(
    p: &DecohesiveParams,
    fr: &Frame,
    tr: Traction,
    un: f64,
) -> Option<Correction> {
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
        let cap = a
            * (1.0 - elementary::exp(p.kappa * tn / p.tau_nf))
                .max(0.0)
                .sqrt();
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
    let e = elementary::exp(p.kappa * tn / p.tau_nf);
    let f = (tr.tt / a) * (tr.tt / a) + e - 1.0;
    if f <= TOL_F {
        return None;
    }
    let cap = a * (1.0 - e).max(0.0).sqrt();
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
