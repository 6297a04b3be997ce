//! The analytic steady free drift: ice without internal stress, driven by a steady, uniform air
//! stress over a uniform ocean current, with water drag (linear or quadratic) and Coriolis. The
//! oracle of the free-drift MPM test (a strengthless ice block in a small box must drift at it).
//!
//! **Equation.** Per unit area (N/m2), with the velocity relative to the ocean `w = u - u_o`:
//!
//! `0 = c tau_a + c tau_w(w) - m f k x (u - u_ref)`,
//!
//! `tau_w = -D |w| R(beta) w` (quadratic, `D = rho_w C_w`, kg/m3) or `-k w` (linear, `k = c_w rho_w`,
//! kg m-2 s-1), `m = rho h` (kg/m2), `c` the factor on the surface stresses (1, or the concentration
//! A where the stresses act on the ice-covered fraction, as in neXtSIM-DG and ClimaSeaIce.jl; then
//! `m = rho h A` for ClimaSeaIce's `h`), and `u_ref = 0` (no tilt) or `u_o` (geostrophic tilt,
//! [`super::surface_stress::coriolis_force`]). With complex numbers (`k x w = i w`), `M = m f`:
//!
//! `(c D |w| e^{i beta} + i M) w = T`, `T = c tau_a - i M (u_o - u_ref)`.
//!
//! Taking the modulus gives one real equation for the drift speed `s = |w|`:
//!
//! `g(s) = s^2 (c^2 D^2 s^2 + 2 c D M s sin(beta) + M^2) - |T|^2 = 0`.
//!
//! For `beta = 0` it is a quadratic in `s^2`: `s^2 = 2 |T|^2 / (M^2 + sqrt(M^4 + 4 c^2 D^2 |T|^2))`
//! (the form without cancellation). For `beta != 0`, `g` is increasing on `s >= 0` when
//! `sin^2(beta) < 8/9` (|beta| < 70.5 deg: `g'(s)/s = 4 c^2 D^2 s^2 + 6 c D M s sin(beta) + 2 M^2` has
//! no positive root); it is solved by bisection on `[0, s_hi]`, `s_hi = (|T|^2 / ((1 - |sin beta|)
//! c^2 D^2))^(1/4)` (where `g >= 0`), polished by Newton steps; turning angles beyond 60 deg are
//! refused. Then `w = T / (c D s e^{i beta} + i M)`, `u = u_o + w`. Linear drag: `w = T / (c k + i M)`.
//!
//! **Approach to it.** Linearised about the steady state the relative velocity relaxes on
//! `t_r = m / (c D s)` (quadratic; the radial part twice as fast) or `m / (c k)` (linear), while
//! turning at `f` (inertial oscillation, period `2 pi / f`) ([`FreeDrift::relaxation_time`]):
//! a run of ten `t_r` is within `e^-10` of the drift. Box test numbers: `m = 900 x 0.3 = 270` kg/m2,
//! `D = 5.643` kg/m3, wind 11 m/s (`tau_a = 0.19` N/m2): `s = 0.18` m/s, `t_r = 265` s.

use super::forcing::WaterDrag;

/// A steady free-drift problem (SI).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FreeDrift {
    /// Air stress `tau_a` (N/m2).
    pub air_stress: [f64; 2],
    /// Water drag law (`k = rho_w c_w`).
    pub water: WaterDrag,
    /// Ocean current `u_o` (m/s).
    pub current: [f64; 2],
    /// Ice mass per unit area `m` (kg/m2).
    pub mass_per_area: f64,
    /// Coriolis parameter `f` (1/s).
    pub coriolis: f64,
    /// Coriolis relative to the current (the geostrophic tilt), else relative to the ground.
    pub tilt: bool,
    /// Factor `c` on the air and water stresses (1, or the concentration A).
    pub stress_factor: f64,
}

/// Why no steady drift exists or can be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FreeDriftError {
    #[error("no steady free drift: no water drag and no Coriolis force balance a non-zero forcing")]
    Unbalanced,
    #[error("water turning angle {deg} deg: the steady drift is solved for |beta| <= 60 deg")]
    Turning { deg: f64 },
    #[error("non-finite or negative input to the free drift ({what})")]
    Input { what: &'static str },
}

impl FreeDrift {
    /// The steady velocity `u` (m/s).
    pub fn steady_velocity(&self) -> Result<[f64; 2], FreeDriftError> {
        let c = self.stress_factor;
        let mf = self.mass_per_area * self.coriolis;
        let all = [
            self.air_stress[0],
            self.air_stress[1],
            self.current[0],
            self.current[1],
            self.mass_per_area,
            self.coriolis,
            c,
        ];
        if all.iter().any(|v| !v.is_finite()) || self.mass_per_area < 0.0 || c < 0.0 {
            return Err(FreeDriftError::Input {
                what: "stress, current, mass, f or factor",
            });
        }
        // T = c tau_a - i M (u_o - u_ref), i (a, b) = (-b, a)
        let d = if self.tilt { [0.0; 2] } else { self.current };
        let t = [
            c * self.air_stress[0] + mf * d[1],
            c * self.air_stress[1] - mf * d[0],
        ];
        let tt = t[0].hypot(t[1]);
        // (alpha + i beta_im) w = T
        let (alpha, beta_im) = match self.water {
            WaterDrag::Linear { k } => {
                if !(k.is_finite() && k >= 0.0) {
                    return Err(FreeDriftError::Input { what: "drag" });
                }
                (c * k, mf)
            }
            WaterDrag::Quadratic { k, turning } => {
                if !(k.is_finite() && k >= 0.0 && turning.is_finite()) {
                    return Err(FreeDriftError::Input { what: "drag" });
                }
                if turning.abs() > 60f64.to_radians() {
                    return Err(FreeDriftError::Turning {
                        deg: turning.to_degrees(),
                    });
                }
                let s = drift_speed(c * k, mf, turning, tt)?;
                let (sn, cs) = turning.sin_cos();
                (c * k * s * cs, c * k * s * sn + mf)
            }
        };
        if tt == 0.0 {
            return Ok(self.current);
        }
        let den = alpha * alpha + beta_im * beta_im;
        if den == 0.0 {
            return Err(FreeDriftError::Unbalanced);
        }
        // w = T / (alpha + i beta) = T (alpha - i beta) / den
        let w = [
            (t[0] * alpha + t[1] * beta_im) / den,
            (t[1] * alpha - t[0] * beta_im) / den,
        ];
        Ok([self.current[0] + w[0], self.current[1] + w[1]])
    }

    /// Relaxation time (s) of the velocity relative to the ocean near the steady drift:
    /// `m / (c D s)` (quadratic) or `m / (c k)` (linear); infinite without drag.
    pub fn relaxation_time(&self) -> Result<f64, FreeDriftError> {
        let u = self.steady_velocity()?;
        let s = (u[0] - self.current[0]).hypot(u[1] - self.current[1]);
        let rate = match self.water {
            WaterDrag::Linear { k } => self.stress_factor * k,
            WaterDrag::Quadratic { k, .. } => self.stress_factor * k * s,
        };
        Ok(self.mass_per_area / rate)
    }
}

/// The root `s >= 0` of `s^2 (D^2 s^2 + 2 D M s sin(beta) + M^2) = T^2` (module docs).
fn drift_speed(d: f64, m: f64, beta: f64, t: f64) -> Result<f64, FreeDriftError> {
    if t == 0.0 {
        return Ok(0.0);
    }
    if d == 0.0 && m == 0.0 {
        return Err(FreeDriftError::Unbalanced);
    }
    let (m2, t2) = (m * m, t * t);
    if beta == 0.0 {
        let s2 = 2.0 * t2 / (m2 + (m2 * m2 + 4.0 * d * d * t2).sqrt());
        return Ok(s2.sqrt());
    }
    let sb = beta.sin();
    let g = |s: f64| s * s * (d * d * s * s + 2.0 * d * m * s * sb + m2) - t2;
    let dg = |s: f64| 4.0 * d * d * s * s * s + 6.0 * d * m * s * s * sb + 2.0 * m2 * s;
    // an upper bound where g >= 0: from D^2 s^4 (1 - |sin b|) >= T^2, or from M^2 s^2 (1 - |sin b|)
    let lo_coef = 1.0 - sb.abs();
    let mut hi = f64::INFINITY;
    if d > 0.0 {
        hi = hi.min((t2 / (lo_coef * d * d)).sqrt().sqrt());
    }
    if m != 0.0 {
        hi = hi.min((t2 / (lo_coef * m2)).sqrt());
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    let mut s = 0.5 * (lo + hi);
    for _ in 0..3 {
        let ds = dg(s);
        if ds > 0.0 {
            s -= g(s) / ds;
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::surface_stress::{coriolis_force, water_stress_linear, water_stress_quadratic};

    /// The force balance at `u` (N/m2), from the stress formulas.
    fn residual(p: &FreeDrift, u: [f64; 2]) -> [f64; 2] {
        let tw = match p.water {
            WaterDrag::Linear { k } => water_stress_linear(k, p.current, u),
            WaterDrag::Quadratic { k, turning } => {
                water_stress_quadratic(k, 1.0, p.current, u, turning)
            }
        };
        let uref = if p.tilt { p.current } else { [0.0; 2] };
        let cf = coriolis_force(p.mass_per_area, p.coriolis, u, uref);
        let c = p.stress_factor;
        [
            c * (p.air_stress[0] + tw[0]) + cf[0],
            c * (p.air_stress[1] + tw[1]) + cf[1],
        ]
    }

    fn box_test() -> FreeDrift {
        FreeDrift {
            air_stress: [0.12, -0.15],
            water: WaterDrag::Quadratic {
                k: 1026.0 * 5.5e-3,
                turning: 0.0,
            },
            current: [0.01, -0.004],
            mass_per_area: 900.0 * 0.3,
            coriolis: 1.46e-4,
            tilt: false,
            stress_factor: 1.0,
        }
    }

    #[test]
    fn steady_drift_balances_the_forces() {
        let base = box_test();
        let mut cases = vec![base];
        for turning in [-0.4, 0.3, 0.7, 1.0] {
            cases.push(FreeDrift {
                water: WaterDrag::Quadratic { k: 5.643, turning },
                ..base
            });
        }
        cases.push(FreeDrift { tilt: true, ..base });
        cases.push(FreeDrift {
            stress_factor: 0.7,
            ..base
        });
        cases.push(FreeDrift {
            coriolis: 0.0,
            ..base
        });
        cases.push(FreeDrift {
            coriolis: -1.3e-4,
            mass_per_area: 2000.0,
            ..base
        });
        cases.push(FreeDrift {
            water: WaterDrag::Linear { k: 5.5 },
            ..base
        });
        cases.push(FreeDrift {
            water: WaterDrag::Linear { k: 0.0 },
            ..base
        });
        for p in &cases {
            let u = p.steady_velocity().unwrap();
            let r = residual(p, u);
            let scale = p.air_stress[0].hypot(p.air_stress[1]);
            assert!(r[0].hypot(r[1]) < 1e-12 * scale, "{p:?}: {u:?} {r:?}");
        }
        // no Coriolis: |w| = sqrt(|tau_a| / D) along tau_a
        let p = FreeDrift {
            coriolis: 0.0,
            ..base
        };
        let u = p.steady_velocity().unwrap();
        let (w0, w1) = (u[0] - 0.01, u[1] + 0.004);
        let s = (0.12f64.hypot(0.15) / 5.643).sqrt();
        assert!((w0.hypot(w1) - s).abs() < 1e-14 && (w0 * -0.15 - w1 * 0.12).abs() < 1e-15);
        // Coriolis turns the drift to the right of the stress (f > 0)
        let w = FreeDrift {
            current: [0.0; 2],
            ..base
        }
        .steady_velocity()
        .unwrap();
        assert!(0.12 * w[1] - -0.15 * w[0] < 0.0);
        let u = base.steady_velocity().unwrap();
        // the turning-angle solve agrees with the closed form as beta -> 0
        let b = FreeDrift {
            water: WaterDrag::Quadratic {
                k: 1026.0 * 5.5e-3,
                turning: 1e-9,
            },
            ..base
        }
        .steady_velocity()
        .unwrap();
        assert!((b[0] - u[0]).abs() < 1e-9 && (b[1] - u[1]).abs() < 1e-9);
    }

    #[test]
    fn integrating_the_ode_reaches_the_steady_drift() {
        // m du/dt = balance(u), RK4 with dt << relaxation time: an independent oracle
        for p in [
            box_test(),
            FreeDrift {
                water: WaterDrag::Quadratic {
                    k: 5.643,
                    turning: 0.4,
                },
                tilt: true,
                ..box_test()
            },
        ] {
            let tr = p.relaxation_time().unwrap();
            assert!(tr > 100.0 && tr < 1000.0, "{tr}");
            let f = |u: [f64; 2]| {
                let r = residual(&p, u);
                [r[0] / p.mass_per_area, r[1] / p.mass_per_area]
            };
            let (mut u, dt) = ([0.0, 0.0], tr / 50.0);
            for _ in 0..(40.0 * tr / dt) as usize {
                let k1 = f(u);
                let k2 = f([u[0] + 0.5 * dt * k1[0], u[1] + 0.5 * dt * k1[1]]);
                let k3 = f([u[0] + 0.5 * dt * k2[0], u[1] + 0.5 * dt * k2[1]]);
                let k4 = f([u[0] + dt * k3[0], u[1] + dt * k3[1]]);
                for k in 0..2 {
                    u[k] += dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
                }
            }
            let want = p.steady_velocity().unwrap();
            assert!(
                (u[0] - want[0]).hypot(u[1] - want[1]) < 1e-9,
                "{u:?} {want:?}"
            );
        }
    }

    #[test]
    fn degenerate_and_bad_problems() {
        let base = box_test();
        // no forcing: the ice moves with the ocean (no tilt: the Coriolis force on u_o needs a balance)
        let p = FreeDrift {
            air_stress: [0.0; 2],
            tilt: true,
            ..base
        };
        assert_eq!(p.steady_velocity().unwrap(), base.current);
        // no drag and no Coriolis: nothing balances the wind
        let p = FreeDrift {
            water: WaterDrag::Linear { k: 0.0 },
            coriolis: 0.0,
            ..base
        };
        assert_eq!(p.steady_velocity(), Err(FreeDriftError::Unbalanced));
        let p = FreeDrift {
            water: WaterDrag::Quadratic {
                k: 5.6,
                turning: 1.2,
            },
            ..base
        };
        assert!(matches!(
            p.steady_velocity(),
            Err(FreeDriftError::Turning { .. })
        ));
        let p = FreeDrift {
            mass_per_area: f64::NAN,
            ..base
        };
        assert!(matches!(
            p.steady_velocity(),
            Err(FreeDriftError::Input { .. })
        ));
    }
}
