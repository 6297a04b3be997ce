//! Constitutive models. Plain-data state ([`PointState`], `Copy` + serde) and pure update functions,
//! shared unchanged by the single-point driver (`crate::driver`) and the MPM (`crate::mpm`).

pub mod decohesive;
pub mod elastic;
pub mod failure;
pub mod spec;
pub mod substep;
pub mod viscous_plastic;

pub use decohesive::{Crack, DecohesiveParams};
pub use elastic::Elastic;
pub use spec::{MaterialSpec, resolve_material};
pub use viscous_plastic::ViscousPlastic;

use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

/// Maximum number of cracks a material point can carry.
pub const MAX_CRACKS: usize = 2;

/// State of one material point: Cauchy stress (Pa), its cracks, and the ice compactness and
/// thickness the viscous-plastic strength depends on (constant so far: no model here evolves
/// them; the elastic and decohesive models ignore them).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointState {
    /// Cauchy stress (Pa).
    pub stress: Sym2,
    /// Number of active cracks (0..=MAX_CRACKS); `cracks[..n_cracks]` are live.
    pub n_cracks: u8,
    pub cracks: [Crack; MAX_CRACKS],
    /// Ice compactness A (-), in (0, 1]; default 1.
    #[serde(default = "one")]
    pub compactness: f64,
    /// Ice thickness h (m); default 1.
    #[serde(default = "one")]
    pub thickness: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for PointState {
    fn default() -> Self {
        PointState {
            stress: Sym2::ZERO,
            n_cracks: 0,
            cracks: [Crack::default(); MAX_CRACKS],
            compactness: 1.0,
            thickness: 1.0,
        }
    }
}

impl PointState {
    /// Total energy density dissipated by the cracks of the point (J/m3 = Pa).
    pub fn dissipation(&self) -> f64 {
        self.cracks[..(self.n_cracks as usize).min(MAX_CRACKS)]
            .iter()
            .map(|c| c.dissipation)
            .sum()
    }

    /// The live cracks.
    pub fn live_cracks(&self) -> &[Crack] {
        &self.cracks[..(self.n_cracks as usize).min(MAX_CRACKS)]
    }

    /// Rotates the state by a rigid rotation `dtheta` (rad, counter-clockwise): stress `R s R^T`,
    /// crack normals turned by `dtheta`, jumps unchanged (they are in the crack's own frame).
    /// The exact rotation of the spin increment (objective; a zero increment is skipped), with
    /// `sin`, `cos` from [`crate::tensor::small_sin_cos`] (trig-free for small increments, exact to
    /// round-off).
    #[inline]
    pub fn rotate(&mut self, dtheta: f64) {
        if dtheta == 0.0 {
            return;
        }
        let (s, c) = crate::tensor::small_sin_cos(dtheta);
        self.stress = self.stress.rotated_sc(s, c);
        for c in &mut self.cracks[..self.n_cracks as usize] {
            c.angle = crate::tensor::wrap_line_angle(c.angle + dtheta);
        }
    }
}

/// Errors of a constitutive update.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    #[error(
        "return mapping did not converge in {iterations} iterations (|F| = {residual:e}, tolerance {tol:e})"
    )]
    NoConvergence {
        iterations: usize,
        residual: f64,
        tol: f64,
    },
    #[error("non-finite {what} in the constitutive update")]
    NonFinite { what: &'static str },
    #[error("regularisation length L = {length} m: must be finite and > 0")]
    InvalidLength { length: f64 },
    #[error(
        "time step dt = {dt} s: must be finite and > 0 (the viscous-plastic model needs the strain rate de/dt)"
    )]
    InvalidTimeStep { dt: f64 },
    #[error("compactness A = {a}: must lie in (0, 1]")]
    InvalidCompactness { a: f64 },
}

/// A constitutive model, validated and ready to run.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "lowercase")]
pub enum Material {
    /// Linear elastic, never fails.
    Elastic { elastic: Elastic },
    /// Elastic-decohesive (seed eqs 5-9).
    Decohesive {
        elastic: Elastic,
        params: DecohesiveParams,
    },
    /// Hibler's viscous-plastic law with the EVP scheme of [`ViscousPlastic`]; `elastic` is the
    /// linear part of its artificial elasticity ([`ViscousPlastic::linear_elastic`]), kept so that
    /// [`Material::elastic`] answers for every model.
    #[serde(rename = "viscous-plastic")]
    ViscousPlastic {
        vp: ViscousPlastic,
        elastic: Elastic,
    },
}

impl Material {
    /// The elastic part.
    #[inline]
    pub fn elastic(&self) -> &Elastic {
        match self {
            Material::Elastic { elastic }
            | Material::Decohesive { elastic, .. }
            | Material::ViscousPlastic { elastic, .. } => elastic,
        }
    }

    /// The viscous-plastic model from its parameters (derives the linear elastic part).
    pub fn viscous_plastic(vp: ViscousPlastic) -> Material {
        Material::ViscousPlastic {
            vp,
            elastic: vp.linear_elastic(),
        }
    }

    /// Largest plane-wave speed (m/s) at density `rho` (kg/m3): the plane-stress
    /// `sqrt(E/((1-nu^2) rho))` of the elasticity, or for the viscous-plastic model the EVP speed
    /// [`ViscousPlastic::wave_speed`].
    pub fn wave_speed(&self, rho: f64) -> f64 {
        match self {
            Material::ViscousPlastic { vp, .. } => vp.wave_speed(rho),
            m => m.elastic().wave_speed(rho),
        }
    }

    /// Speed of the MPM's CFL condition (m/s) at density `rho` (kg/m3): P- and S-wave speeds
    /// combined, [`Elastic::cfl_speed`] `sqrt((D + G)/rho)`, or [`ViscousPlastic::cfl_speed`].
    pub fn cfl_speed(&self, rho: f64) -> f64 {
        match self {
            Material::ViscousPlastic { vp, .. } => vp.cfl_speed(rho),
            m => m.elastic().cfl_speed(rho),
        }
    }

    /// Does the update need the time step (rate-dependent model)?
    pub fn is_rate_dependent(&self) -> bool {
        matches!(self, Material::ViscousPlastic { .. })
    }

    /// Named presets: `table2` (seed Table 1 elasticity + Table 2 strengths, calc 1),
    /// `table3` (Table 1 + Table 3, calc 2), `elastic` (Table 1 elasticity, never fails),
    /// `elastic-nu0` (E = 1e6 Pa, nu = 0: the variant for which the 1D calc-1 solution is exact),
    /// `hibler` (Hibler's viscous-plastic law, [`ViscousPlastic::hibler`]).
    pub fn preset(name: &str) -> Option<Material> {
        Some(match name {
            "table2" => Material::Decohesive {
                elastic: Elastic::seed(),
                params: DecohesiveParams::table2(),
            },
            "table3" => Material::Decohesive {
                elastic: Elastic::seed(),
                params: DecohesiveParams::table3(),
            },
            "elastic" => Material::Elastic {
                elastic: Elastic::seed(),
            },
            "elastic-nu0" => Material::Elastic {
                elastic: Elastic::new(1.0e6, 0.0),
            },
            "hibler" => Material::viscous_plastic(ViscousPlastic::hibler()),
            _ => return None,
        })
    }

    /// Names accepted by [`Material::preset`].
    pub const PRESETS: &'static [&'static str] =
        &["table2", "table3", "elastic", "elastic-nu0", "hibler"];

    /// Advances `state` by the strain increment `de` (tensor components) taken over the time step
    /// `dt` (s) at a point whose regularisation length is `length` (m): elastic trial stress, then
    /// for the decohesive model the return mapping of [`decohesive::update`] (crack creation, flow
    /// rule, closing model); for the viscous-plastic model the EVP step of
    /// [`ViscousPlastic::update`] at strain rate `de/dt`. The elastic and decohesive models are
    /// rate-independent and ignore `dt`. Allocation-free. On error the state is left unchanged.
    #[inline]
    pub fn update(
        &self,
        state: &mut PointState,
        de: Sym2,
        dt: f64,
        length: f64,
    ) -> Result<(), MaterialError> {
        match self {
            Material::Elastic { elastic } => {
                state.stress += elastic.stress(de);
                Ok(())
            }
            Material::Decohesive { elastic, params } => {
                decohesive::update(elastic, params, state, de, length)
            }
            Material::ViscousPlastic { vp, .. } => vp.update(state, de, dt),
        }
    }
}
