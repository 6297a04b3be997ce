//! References independent of the MPM.
//!
//! - [`static_fe`]: static plane-stress finite-element solution of the rectangle test;
//! - [`sigma_yy_1d`]: the seed's approximate 1D solution of calculation 1;
//! - [`sigma_yy_1d_finite`]: the same column at finite strain, the exact solution of the model the
//!   MPM integrates.

pub mod static_fe;

/// The seed's approximate 1D solution of calc 1 (exact for nu = 0): with a body force `b_y` (N/m3,
/// `t_a,y / h`) and a free top at `y = top` (m), `d sigma_yy / dy + b_y = 0`, `sigma_yy(top) = 0`, so
/// `sigma_yy(y) = b_y (top - y)` (Pa); for the seed's wind (`b_y = -|t_a|/h`) this is
/// `(|t_a|/h)(y - top)`, -1287 Pa at the shore for `|t_a| = 0.0515 Pa`, `h = 2 m`, top 50 km.
pub fn sigma_yy_1d(y: f64, top: f64, body_y: f64) -> f64 {
    body_y * (top - y)
}

/// The 1D column of [`sigma_yy_1d`] at finite strain, as the MPM models it: Cauchy stress, the
/// hypoelastic update `d sigma = E d(ln lambda)` (plane stress with nu = 0: `D = E`; no spin in the
/// column), the wind stress acting on the current area of the ice and a constant thickness. In
/// the current configuration `d sigma / dy = -b_y` still holds, so with the stretch
/// `lambda = dy/dY = exp(sigma / E)` the stress as a function of the material (initial) position `Y`
/// solves `d sigma / dY = -b_y exp(sigma / E)`, `sigma(top) = 0`:
/// `sigma_yy(Y) = -E ln(1 - b_y (top - Y) / E)` (Pa). It differs from the small-strain solution by
/// the factor `ln(1 + s)/s`, `s = |sigma_1d| / E`: 0.064% at the calc-1 shore (E = 1 MPa,
/// -1287.6 Pa), 0.050% in the relative L2 norm over the calc-1 points.
pub fn sigma_yy_1d_finite(y: f64, top: f64, body_y: f64, e: f64) -> f64 {
    // ln(1 - x) as ln_1p(-x): exact to round-off for a stiff material (x -> 0)
    -e * (-(body_y * (top - y) / e)).ln_1p()
}

/// Relative L2 difference `sqrt(sum (a - b)^2 / sum b^2)` of two equally long samples.
pub fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_finite_strain_column_tends_to_the_small_strain_one() {
        let by = -0.0515 / 2.0;
        for y in [0.0, 10e3, 49e3] {
            let lin = sigma_yy_1d(y, 50e3, by);
            // stiff material: the strains vanish and the two agree
            assert!(
                (sigma_yy_1d_finite(y, 50e3, by, 1e12) - lin).abs() < 1e-6 * lin.abs().max(1.0)
            );
            // E = 1 MPa: less compressive by about |sigma| / (2 E) relative
            let fin = sigma_yy_1d_finite(y, 50e3, by, 1e6);
            let rel = (fin - lin) / lin.abs();
            assert!(
                (rel - lin.abs() / 2e6).abs() < 0.02 * lin.abs() / 2e6,
                "{y}: {rel}"
            );
        }
        // the equilibrium in the current configuration: d sigma / dY = -b_y exp(sigma / E)
        let (y, h) = (20e3, 1.0);
        let d = (sigma_yy_1d_finite(y + h, 50e3, by, 1e6)
            - sigma_yy_1d_finite(y - h, 50e3, by, 1e6))
            / (2.0 * h);
        let s = sigma_yy_1d_finite(y, 50e3, by, 1e6);
        assert!((d + by * (s / 1e6).exp()).abs() < 1e-9, "{d}");
    }
}
