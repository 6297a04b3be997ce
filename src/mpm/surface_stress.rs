//! The stresses the air and the ocean put on the ice, and the Coriolis force, at one point: pure
//! functions of the local velocities (SI: stresses in N/m2, velocities in m/s). The nodal
//! integration of [`super::forcing::Forcing::solve_node`] uses the same laws with constant wind
//! and current; these are their forms for fields of space and time ([`crate::field::VectorField`]),
//! evaluated where the ice is.
//!
//! - air (seed eqs 2-3; Mehlmann et al. 2021): `tau_a = rho_a C_a |u_a| R_a u_a`;
//! - water, quadratic (Mehlmann et al. 2021, no turning angle): `tau_w = rho_w C_w |u_o - u|
//!   R_w (u_o - u)`; linear (the seed's): `tau_w = k (u_o - u)`, `k = c_w rho_w`;
//! - Coriolis: `-m f k x (u - u_ref)` per unit area, `m = rho h` (kg/m2; times A where the
//!   stresses are weighted by the concentration, see `validation/box-test` notes), `u_ref = 0`
//!   (no sea-surface tilt, the choice and ClimaSeaIce.jl's) or `u_ref = u_o` (the tilt of
//!   a geostrophic ocean, `-m g grad H = m f k x u_o`, as neXtSIM-DG's benchmark momentum
//!   equation has it).
//!
//! `R` is the counter-clockwise rotation by the turning angle (rad).

/// `R(theta) v`.
#[inline]
fn rotate(theta: f64, v: [f64; 2]) -> [f64; 2] {
    if theta == 0.0 {
        return v;
    }
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Air stress `rho_a C_a |u_a| R(alpha) u_a` (N/m2): air density `rho_a` (kg/m3), drag `c_a` (-),
/// wind `u_a` (m/s), turning angle `alpha` (rad).
#[inline]
pub fn air_stress(rho_a: f64, c_a: f64, u_a: [f64; 2], alpha: f64) -> [f64; 2] {
    let s = rho_a * c_a * u_a[0].hypot(u_a[1]);
    let r = rotate(alpha, u_a);
    [s * r[0], s * r[1]]
}

/// Quadratic water stress `rho_w C_w |u_o - u| R(beta) (u_o - u)` (N/m2) on ice moving at `u`
/// over an ocean moving at `u_o` (m/s): it opposes the motion relative to the ocean.
#[inline]
pub fn water_stress_quadratic(
    rho_w: f64,
    c_w: f64,
    u_o: [f64; 2],
    u: [f64; 2],
    beta: f64,
) -> [f64; 2] {
    let d = [u_o[0] - u[0], u_o[1] - u[1]];
    let s = rho_w * c_w * d[0].hypot(d[1]);
    let r = rotate(beta, d);
    [s * r[0], s * r[1]]
}

/// Linear water stress `k (u_o - u)` (N/m2), `k = c_w rho_w` (kg m-2 s-1).
#[inline]
pub fn water_stress_linear(k: f64, u_o: [f64; 2], u: [f64; 2]) -> [f64; 2] {
    [k * (u_o[0] - u[0]), k * (u_o[1] - u[1])]
}

/// Coriolis force per unit area `-m f k x (u - u_ref)` (N/m2): mass per area `m` (kg/m2),
/// parameter `f` (1/s), `u_ref` = 0 or the ocean current (module docs). `k x (a, b) = (-b, a)`.
#[inline]
pub fn coriolis_force(m: f64, f: f64, u: [f64; 2], u_ref: [f64; 2]) -> [f64; 2] {
    let w = [u[0] - u_ref[0], u[1] - u_ref[1]];
    [m * f * w[1], -m * f * w[0]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::VectorField;

    #[test]
    fn mehlmann_stresses_at_chosen_points_and_times() {
        // the constants
        let (rho_a, c_a, rho_w, c_w) = (1.3, 1.2e-3, 1026.0, 5.5e-3);
        let wind = VectorField::mehlmann2021_wind();
        let ocean = VectorField::mehlmann2021_ocean();
        let e = std::f64::consts::E;
        for &(x, y, t) in &[
            (356e3f64, 256e3f64, 0.0f64),
            (120e3, 300e3, 43200.0),
            (400e3, 450e3, 172800.0),
            (10e3, 500e3, 86400.0),
        ] {
            // wind and its stress, written out from the formulas
            let c = 256e3 + 51.2e3 * t / 86400.0;
            let r = ((x - c).powi(2) + (y - c).powi(2)).sqrt();
            let s = e / 100.0 * (-r / 100e3).exp() * 1e-3;
            let va = 30.0 / e;
            let a = 72f64.to_radians();
            let ua = -s * va * (a.cos() * (x - c) + a.sin() * (y - c));
            let vaa = -s * va * (-a.sin() * (x - c) + a.cos() * (y - c));
            let mag = (ua * ua + vaa * vaa).sqrt();
            let want = [rho_a * c_a * mag * ua, rho_a * c_a * mag * vaa];
            let got = air_stress(rho_a, c_a, wind.at(x, y, t), 0.0);
            for k in 0..2 {
                assert!((got[k] - want[k]).abs() < 1e-12 * (1.0 + want[k].abs()));
            }
            // water stress on ice drifting at 0.1 m/s east
            let (uo, vo) = (
                0.01 * (2.0 * y / 512e3 - 1.0),
                0.01 * (1.0 - 2.0 * x / 512e3),
            );
            let (u, v) = (0.1, 0.0);
            let rel = ((uo - u).powi(2) + (vo - v).powi(2)).sqrt();
            let want = [rho_w * c_w * rel * (uo - u), rho_w * c_w * rel * (vo - v)];
            let got = water_stress_quadratic(rho_w, c_w, ocean.at(x, y, t), [u, v], 0.0);
            for k in 0..2 {
                assert!((got[k] - want[k]).abs() < 1e-14);
            }
            // it decelerates the ice relative to the ocean
            assert!(got[0] * (u - uo) + got[1] * (v - vo) < 0.0);
        }
        // the peak wind stress: 1.3 * 1.2e-3 * (30/e)^2 = 0.190 N/m2
        let t = 0.0;
        let p = air_stress(rho_a, c_a, wind.at(356e3, 256e3, t), 0.0);
        assert!((p[0].hypot(p[1]) - 1.56e-3 * (30.0 / e).powi(2)).abs() < 1e-14);
    }

    #[test]
    fn turning_linear_drag_and_coriolis() {
        // a +90 deg turning rotates counter-clockwise
        let t = air_stress(1.0, 1.0, [2.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!(t[0].abs() < 1e-15 && (t[1] - 4.0).abs() < 1e-15);
        assert_eq!(
            water_stress_linear(5.5, [0.1, 0.0], [0.0, 0.2]),
            [0.55, -1.1]
        );
        // Coriolis deflects to the right of the motion for f > 0 and does no work
        let c = coriolis_force(270.0, 1.46e-4, [1.0, 0.0], [0.0, 0.0]);
        assert!(c[0] == 0.0 && c[1] < 0.0 && (c[1] + 270.0 * 1.46e-4).abs() < 1e-15);
        let u = [0.3, -0.2];
        let c = coriolis_force(270.0, 1.46e-4, u, [0.0; 2]);
        assert!((c[0] * u[0] + c[1] * u[1]).abs() < 1e-18);
        // relative to a current it vanishes for ice moving with the ocean
        assert_eq!(coriolis_force(270.0, 1.46e-4, u, u), [0.0, 0.0]);
    }
}
