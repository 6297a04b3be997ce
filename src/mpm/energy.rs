//! The kinetic-energy guard of a run: the ice cannot hold more kinetic energy than it started with
//! plus the work the external forcing has done on it (the water drag, the decohesion and the shores
//! only take energy out). A run whose kinetic energy grows past a multiple of that bound is
//! unstable (a CFL factor above the stability limit, a model creating energy) and is stopped.
//!
//! The bound at time `t` is
//! `K(t) <= ratio (E_0 + W(t)) + M v_floor^2 / 2`, with `E_0` the kinetic + elastic energy at the
//! start (J), `W(t)` the work of the forcing so far (J, trapezoidal in time over the steps, from
//! [`forcing_power`]) and `M` the ice's mass (kg); the floor `v_floor` = [`FLOOR_SPEED`] keeps a
//! scene with no energy at all from stopping on round-off.

use super::forcing::{Forcing, WaterDrag};
use super::particles::Particles;
use super::solver::Mpm;

/// Speed of the floor of the bound (m/s).
pub const FLOOR_SPEED: f64 = 1e-3;

/// Default of `solver.energy_limit`: the kinetic energy may reach 10 times the energy the ice
/// was given. Stable runs stay below 1: calc 1 (CFL 0.5 and 0.9) and calc 2 with L = 5 km reach
/// 0.85-0.95 in their first steps, when the wind's work has all gone into motion, and fall to
/// 1e-3 and below once the drag balances the wind; unstable ones pass 10 within a few hundred
/// steps (calc 1 at CFL 1.0 at step 44, at 0.95 at step 169).
pub const DEFAULT_RATIO: f64 = 10.0;

/// Power (W) the external forcing feeds the points with: the wind stress `t_a . v A`, the tilt
/// `m a_tilt . v` and the ocean current's share of the water drag `D R_w v_w . v` (`D = k A` for the
/// linear law, `k A |v_w - v|` for the quadratic one). The drag's `-D |v|^2` (dissipation) and
/// Coriolis (no work) are left out, so the integral of this bounds the work of the forcing from
/// above.
pub fn forcing_power(f: &Forcing, p: &Particles) -> f64 {
    (0..p.len()).map(|k| point_power(f, p, k)).sum()
}

/// [`forcing_power`] of a model: with forcing from files ([`super::node_data`]) each point takes
/// the wind stress and current of its nearest node.
/// In a decomposed run (`mpm::dist`) the sum over all ranks' points (a collective call).
pub fn model_power(m: &Mpm) -> f64 {
    let nd = m.node_data();
    let w = if !nd.has_forcing() {
        forcing_power(&m.forcing, &m.particles)
    } else {
        let (g, p) = (m.grid(), &m.particles);
        (0..p.len())
            .map(|k| point_power(&nd.forcing_near(g, &m.forcing, p.x[k], p.y[k]), p, k))
            .sum()
    };
    over_ranks(m, [w])[0]
}

/// The sums `v` of this model's points over all ranks of a decomposed run (a collective call;
/// added in rank order, so every rank gets the same values); `v` itself for a whole model or
/// before the points were split (every rank holds all).
fn over_ranks<const N: usize>(m: &Mpm, v: [f64; N]) -> [f64; N] {
    match m.dist() {
        Some(d) if d.started => {
            let all = d.comm.exchange(&vec![v.to_vec(); d.size()]);
            let mut s = [0.0; N];
            for r in &all {
                for (a, b) in s.iter_mut().zip(r) {
                    *a += b;
                }
            }
            s
        }
        _ => v,
    }
}

/// The kinetic energy of the points `p` (J).
fn kinetic_of(p: &Particles) -> f64 {
    (0..p.len())
        .map(|k| 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]))
        .sum()
}

/// Point `k`'s share of [`forcing_power`] (W).
fn point_power(f: &Forcing, p: &Particles, k: usize) -> f64 {
    let [tx, ty] = f.wind_stress;
    let [gx, gy] = f.tilt_accel;
    let [cx, cy] = f.current;
    let (vx, vy, a) = (p.vx[k], p.vy[k], p.area[k]);
    let mut w = (tx * vx + ty * vy) * a + p.mass[k] * (gx * vx + gy * vy);
    match f.water {
        None => {}
        Some(WaterDrag::Linear { k: kw }) => w += kw * a * (cx * vx + cy * vy),
        Some(WaterDrag::Quadratic { k: kw, turning }) => {
            let d = kw * a * (cx - vx).hypot(cy - vy);
            let (s, c) = turning.sin_cos();
            w += d * ((c * cx - s * cy) * vx + (s * cx + c * cy) * vy);
        }
    }
    w
}

/// The fastest point: `(index, speed)` (m/s), `None` without points.
pub fn fastest(p: &Particles) -> Option<(usize, f64)> {
    (0..p.len())
        .map(|k| (k, p.vx[k].hypot(p.vy[k])))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// The guard's running state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EnergyGuard {
    /// Multiple of the given energy the kinetic energy may reach (0: off).
    pub ratio: f64,
    /// Kinetic + elastic energy at the start (J).
    pub start: f64,
    /// Work of the forcing so far (J).
    pub work: f64,
    /// `M v_floor^2 / 2` (J).
    pub floor: f64,
    /// Forcing power at the end of the last step (W).
    power: f64,
}

/// A run past the bound.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Exceeded {
    pub kinetic: f64,
    pub bound: f64,
}

impl EnergyGuard {
    /// A guard from the points `p` with the forcing power `power` (W, [`forcing_power`],
    /// [`model_power`]) and their kinetic + elastic energy `energy` (J).
    pub fn new(ratio: f64, energy: f64, power: f64, p: &Particles) -> Self {
        let mass: f64 = p.mass.iter().sum();
        EnergyGuard {
            ratio,
            start: energy,
            work: 0.0,
            floor: 0.5 * mass * FLOOR_SPEED * FLOOR_SPEED,
            power,
        }
    }

    /// The guard of a model's current state.
    /// The guard of a model's current state (in a decomposed run over all ranks' points: a
    /// collective call).
    pub fn of_model(ratio: f64, m: &Mpm) -> Self {
        let power = model_power(m);
        let mass: f64 = m.particles.mass.iter().sum();
        let [energy, mass] = over_ranks(m, [m.kinetic_energy() + m.elastic_energy(), mass]);
        EnergyGuard {
            ratio,
            start: energy,
            work: 0.0,
            floor: 0.5 * mass * FLOOR_SPEED * FLOOR_SPEED,
            power,
        }
    }

    /// The bound on the kinetic energy now (J).
    pub fn bound(&self) -> f64 {
        self.ratio * (self.start + self.work) + self.floor
    }

    /// After a step of `dt` (s) that ended with the points `p` and the forcing power `p1` (W) of
    /// the step's forcing (before any change of it): adds the step's work and checks the kinetic
    /// energy.
    pub fn after_step(&mut self, dt: f64, p1: f64, p: &Particles) -> Result<(), Exceeded> {
        self.after_step_of(dt, p1, kinetic_of(p))
    }

    /// [`EnergyGuard::after_step`] with the points' kinetic energy `kinetic` (J).
    fn after_step_of(&mut self, dt: f64, p1: f64, kinetic: f64) -> Result<(), Exceeded> {
        if self.ratio <= 0.0 {
            return Ok(());
        }
        self.work += 0.5 * (self.power + p1) * dt;
        self.power = p1;
        let bound = self.bound();
        if kinetic > bound || !kinetic.is_finite() {
            return Err(Exceeded { kinetic, bound });
        }
        Ok(())
    }

    /// [`EnergyGuard::after_step`] of a model's step (in a decomposed run over all ranks'
    /// points: a collective call, the same answer on every rank).
    pub fn after_model_step(&mut self, dt: f64, m: &Mpm) -> Result<(), Exceeded> {
        if self.ratio <= 0.0 {
            return Ok(());
        }
        let p1 = model_power(m);
        let kinetic = over_ranks(m, [kinetic_of(&m.particles)])[0];
        self.after_step_of(dt, p1, kinetic)
    }

    /// The forcing changed (wind schedule, spin-up, forcing files): the power at its start is
    /// taken anew (W).
    pub fn forcing_changed(&mut self, power: f64) {
        self.power = power;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_point(v: [f64; 2]) -> Particles {
        let mut p = Particles::default();
        p.push(crate::mpm::NewPoint {
            x: 0.0,
            y: 0.0,
            area: 2.0,
            thick: 1.0,
            compactness: 1.0,
            density: 900.0,
            mat: 0,
        });
        p.vx[0] = v[0];
        p.vy[0] = v[1];
        p
    }

    /// The power of each term: wind t.v A, tilt m a.v, linear current drag k A v_w.v.
    #[test]
    fn power_of_each_forcing_term() {
        let p = one_point([0.5, -1.0]);
        let f = Forcing {
            wind_stress: [0.1, 0.2],
            ..Forcing::NONE
        };
        assert!((forcing_power(&f, &p) - (0.05 - 0.2) * 2.0).abs() < 1e-15);
        let f = Forcing {
            tilt_accel: [0.0, -1e-3],
            ..Forcing::NONE
        };
        assert!((forcing_power(&f, &p) - 1800.0 * 1e-3).abs() < 1e-12);
        let f = Forcing {
            water: Some(WaterDrag::Linear { k: 5.5 }),
            current: [0.2, 0.0],
            ..Forcing::NONE
        };
        assert!((forcing_power(&f, &p) - 5.5 * 2.0 * 0.1).abs() < 1e-12);
    }

    /// A point accelerated by the wind without drag: K = W exactly in the continuum; the guard
    /// passes it at ratio 1.1 and stops a point that gains speed from nothing.
    #[test]
    fn guard_passes_work_and_stops_energy_from_nothing() {
        let f = Forcing {
            wind_stress: [0.0, 0.1],
            ..Forcing::NONE
        };
        let mut p = one_point([0.0, 0.0]);
        let mut g = EnergyGuard::new(1.1, 0.0, forcing_power(&f, &p), &p);
        let (m, a, dt) = (p.mass[0], p.area[0], 10.0);
        for _ in 0..100 {
            p.vy[0] += 0.1 * a / m * dt;
            g.after_step(dt, forcing_power(&f, &p), &p).unwrap();
        }
        assert!(g.work > 0.0);
        let mut q = one_point([0.0, 0.0]);
        let mut g = EnergyGuard::new(10.0, 0.0, 0.0, &q);
        q.vx[0] = 1.0; // 900 J from nothing, the floor is 9e-4 J
        let e = g
            .after_step(1.0, forcing_power(&Forcing::NONE, &q), &q)
            .unwrap_err();
        assert!(e.kinetic > e.bound && e.bound < 1e-3);
        assert_eq!(fastest(&q), Some((0, 1.0)));
    }
}
