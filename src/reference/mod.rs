//! References independent of the MPM.
//!
//! - [`static_fe`]: static plane-stress finite-element solution of the rectangle test;
//! - [`sigma_yy_1d`]: the seed's approximate 1D solution of calculation 1.

pub mod static_fe;

/// The seed's approximate 1D solution of calc 1 (exact for nu = 0): with a body force `b_y` (N/m3,
/// `t_a,y / h`) and a free top at `y = top` (m), `d sigma_yy / dy + b_y = 0`, `sigma_yy(top) = 0`, so
/// `sigma_yy(y) = b_y (top - y)` (Pa); for the seed's wind (`b_y = -|t_a|/h`) this is
/// `(|t_a|/h)(y - top)`, -1287 Pa at the shore for `|t_a| = 0.0515 Pa`, `h = 2 m`, top 50 km.
pub fn sigma_yy_1d(y: f64, top: f64, body_y: f64) -> f64 {
    body_y * (top - y)
}

/// Relative L2 difference `sqrt(sum (a - b)^2 / sum b^2)` of two equally long samples.
pub fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}
