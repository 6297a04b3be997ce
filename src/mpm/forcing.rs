//! External terms of the momentum balance (seed eq 1) and their integration on the nodes.
//!
//! Per unit area of ice (N/m2):
//! - wind stress (seed eqs 2-3) `t_a = c_a rho_a |v_a| R_a v_a`, `R_a` the rotation by the air
//!   turning angle `alpha`; constant in time, so it is evaluated once;
//! - water drag `t_w = c_w rho_w (v_w - v)` (linear, the seed's choice after Schulkes et al. 1998)
//!   or `t_w = c_w rho_w |v_w - v| R_w (v_w - v)` (quadratic; `c_w` then dimensionless). The sign
//!   OPPOSES the ice's motion relative to the ocean: the seed's eq 4 prints `(v - v_w)`, a typo that
//!   would accelerate the ice;
//! - Coriolis `-rho h f k x v` (f in 1/s);
//! - sea-surface tilt `-rho h g grad(H)` (g in m/s2, grad(H) dimensionless).
//!
//! A surface traction `t` acts on a point's area: its force is `t A_p`, on node `i` `t a_i` with
//! `a_i = sum_p N_ip A_p`. The drag and Coriolis terms are integrated implicitly on each node
//! (a 2x2 solve per node, [`Forcing::solve_node`]), so neither limits the explicit step; wind, tilt
//! and the internal force are explicit. A term that is off costs nothing but a branch per node.

use serde::Serialize;

/// Water-drag law.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "law", rename_all = "lowercase")]
pub enum WaterDrag {
    /// `t_w = k (v_w - v)`, `k = c_w rho_w` (kg m-2 s-1).
    Linear { k: f64 },
    /// `t_w = k |v_w - v| R_w (v_w - v)`, `k = c_w rho_w` (kg/m3), `R_w` by `turning` (rad).
    Quadratic { k: f64, turning: f64 },
}

/// The external terms of a scene, validated.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Forcing {
    /// Wind stress `t_a` (N/m2), zero if no wind.
    pub wind_stress: [f64; 2],
    /// Water drag, if any.
    pub water: Option<WaterDrag>,
    /// Ocean current `v_w` (m/s).
    pub current: [f64; 2],
    /// Coriolis parameter `f` (1/s), 0 = off.
    pub coriolis: f64,
    /// Tilt acceleration `-g grad(H)` (m/s2), zero = off.
    pub tilt_accel: [f64; 2],
}

impl Forcing {
    /// No external terms.
    pub const NONE: Forcing = Forcing {
        wind_stress: [0.0; 2],
        water: None,
        current: [0.0; 2],
        coriolis: 0.0,
        tilt_accel: [0.0; 2],
    };

    /// Seed eqs 2-3: `t_a = c_a rho_a |v_a| R_a v_a` (N/m2) for air density `rho_a` (kg/m3), drag
    /// coefficient `c_a` (-), wind `v_a` (m/s) and turning angle `alpha` (rad).
    /// ([`super::surface_stress::air_stress`], the same law at a point.)
    pub fn wind_stress(c_a: f64, rho_a: f64, v_a: [f64; 2], alpha: f64) -> [f64; 2] {
        super::surface_stress::air_stress(rho_a, c_a, v_a, alpha)
    }

    /// Terminal free-drift velocity with linear drag, no Coriolis: `v = v_w + t_a / (c_w rho_w)` (m/s).
    pub fn free_drift_linear(&self) -> Option<[f64; 2]> {
        match self.water {
            Some(WaterDrag::Linear { k })
                if self.coriolis == 0.0 && self.tilt_accel == [0.0; 2] =>
            {
                Some([
                    self.current[0] + self.wind_stress[0] / k,
                    self.current[1] + self.wind_stress[1] / k,
                ])
            }
            _ => None,
        }
    }

    /// Advances one node over `dt` (s): mass `m` (kg), area `a` (m2), velocity `v` (m/s) at the
    /// start of the step and explicit force `f` (N: internal force, wind `t_a a`, tilt `m g grad H`
    /// added here). With `D = k a` (linear) or `k a |v_w - v^n|` (quadratic, lagged magnitude),
    /// solves `(m/dt)(v' - v) = f + t_a a - m g grad H + D R_w (v_w - v') - m f_c k x v'`, i.e.
    /// `[[m/dt + D c, -(D s + m f_c)], [D s + m f_c, m/dt + D c]] v' = (m/dt) v + F + D R_w v_w`.
    /// `fixed` zeroes a component and solves the other row alone.
    #[inline(always)]
    pub fn solve_node(
        &self,
        m: f64,
        a: f64,
        v: [f64; 2],
        f: [f64; 2],
        dt: f64,
        fixed: (bool, bool),
    ) -> [f64; 2] {
        let (alpha, beta, rx, ry) = self.node_system(m, a, v, f, dt);
        match fixed {
            (false, false) => {
                let det = alpha * alpha + beta * beta;
                [
                    (alpha * rx + beta * ry) / det,
                    (alpha * ry - beta * rx) / det,
                ]
            }
            (true, false) => [0.0, ry / alpha],
            (false, true) => [rx / alpha, 0.0],
            (true, true) => [0.0, 0.0],
        }
    }

    /// [`Forcing::solve_node`] restricted to the direction of the unit vector `t` (a coast along
    /// `t`, its normal `n` fixed): `v' = s t` with the reaction along `n` unknown, and `t` of
    /// `[[alpha, -beta], [beta, alpha]] s t = r + lambda n` gives `s = (t . r) / alpha`. For
    /// `t = (0, 1)` this is the `fixed = (true, false)` solve.
    #[inline]
    pub fn solve_node_along(
        &self,
        m: f64,
        a: f64,
        v: [f64; 2],
        f: [f64; 2],
        dt: f64,
        t: [f64; 2],
    ) -> [f64; 2] {
        let (alpha, _, rx, ry) = self.node_system(m, a, v, f, dt);
        let s = (t[0] * rx + t[1] * ry) / alpha;
        [s * t[0], s * t[1]]
    }

    /// The nodal system of [`Forcing::solve_node`]: `(alpha, beta, rx, ry)` of
    /// `[[alpha, -beta], [beta, alpha]] v' = r`.
    #[inline(always)]
    fn node_system(
        &self,
        m: f64,
        a: f64,
        v: [f64; 2],
        f: [f64; 2],
        dt: f64,
    ) -> (f64, f64, f64, f64) {
        let mdt = m / dt;
        let mut rx = mdt * v[0] + f[0] + self.wind_stress[0] * a + m * self.tilt_accel[0];
        let mut ry = mdt * v[1] + f[1] + self.wind_stress[1] * a + m * self.tilt_accel[1];
        let mut alpha = mdt;
        let mut beta = m * self.coriolis;
        match self.water {
            None => {}
            Some(WaterDrag::Linear { k }) => {
                let d = k * a;
                alpha += d;
                rx += d * self.current[0];
                ry += d * self.current[1];
            }
            Some(WaterDrag::Quadratic { k, turning }) => {
                let rel = (self.current[0] - v[0]).hypot(self.current[1] - v[1]);
                let d = k * a * rel;
                let (s, c) = turning.sin_cos();
                alpha += d * c;
                beta += d * s;
                rx += d * (c * self.current[0] - s * self.current[1]);
                ry += d * (s * self.current[0] + c * self.current[1]);
            }
        }
        (alpha, beta, rx, ry)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_wind_stress() {
        // c_a rho_a |v_a|^2 = 0.0012 * 1.2 * 5.98^2 = 0.0515 Pa, pointing along -y
        let t = Forcing::wind_stress(0.0012, 1.2, [0.0, -5.98], 0.0);
        assert!(t[0].abs() < 1e-15 && (t[1] + 0.0012 * 1.2 * 5.98 * 5.98).abs() < 1e-15);
        // turning by +90 degrees rotates it counter-clockwise
        let t = Forcing::wind_stress(1.0, 1.0, [1.0, 0.0], std::f64::consts::FRAC_PI_2);
        assert!(t[0].abs() < 1e-15 && (t[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn implicit_node_reaches_the_drag_balance_and_rotates_under_coriolis() {
        let f = Forcing {
            wind_stress: [0.0, -0.05],
            water: Some(WaterDrag::Linear { k: 5.5 }),
            ..Forcing::NONE
        };
        // huge step: the implicit drag lands on the balance t_a = k v
        let v = f.solve_node(1834.0, 1.0, [0.0, 0.0], [0.0, 0.0], 1e12, (false, false));
        assert!((v[1] + 0.05 / 5.5).abs() < 1e-8 * 0.05 / 5.5 && v[0].abs() < 1e-15);
        // pure Coriolis: |v| decays only by the implicit (A-stable) factor, direction turns clockwise for f > 0
        let c = Forcing {
            coriolis: 1.46e-4,
            ..Forcing::NONE
        };
        let v = c.solve_node(1.0, 1.0, [1.0, 0.0], [0.0, 0.0], 10.0, (false, false));
        let th = 1.46e-3;
        assert!(
            (v[0] - 1.0 / (1.0 + th * th)).abs() < 1e-15
                && (v[1] + th / (1.0 + th * th)).abs() < 1e-15
        );
    }
}
