//! Constitutive models. Plain-data state ([`PointState`], `Copy` + serde) and pure update functions,
//! shared unchanged by the single-point driver (`crate::driver`) and the MPM (`crate::mpm`).

pub mod decohesive;
pub mod elastic;
pub mod failure;
pub mod spec;
pub mod viscous_plastic;

pub use decohesive::{Crack, DecohesiveParams};
pub use elastic::Elastic;
pub use spec::{MaterialSpec, resolve_material};

use crate::tensor::Sym2;
use serde::{Deserialize, Serialize};

/// Maximum number of cracks a material point can carry.
pub const MAX_CRACKS: usize = 2;

/// State of one material point: Cauchy stress (Pa) and its cracks.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointState {
    /// Cauchy stress (Pa).
    pub stress: Sym2,
    /// Number of active cracks (0..=MAX_CRACKS); `cracks[..n_cracks]` are live.
    pub n_cracks: u8,
    pub cracks: [Crack; MAX_CRACKS],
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
    #[inline]
    pub fn rotate(&mut self, dtheta: f64) {
        if dtheta == 0.0 {
            return;
        }
        self.stress = self.stress.rotated(dtheta);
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
}

impl Material {
    /// The elastic part.
    #[inline]
    pub fn elastic(&self) -> &Elastic {
        match self {
            Material::Elastic { elastic } | Material::Decohesive { elastic, .. } => elastic,
        }
    }

    /// Named presets: `table2` (seed Table 1 elasticity + Table 2 strengths, calc 1),
    /// `table3` (Table 1 + Table 3, calc 2), `elastic` (Table 1 elasticity, never fails),
    /// `elastic-nu0` (E = 1e6 Pa, nu = 0: the variant for which the 1D calc-1 solution is exact).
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
            _ => return None,
        })
    }

    /// Names accepted by [`Material::preset`].
    pub const PRESETS: &'static [&'static str] = &["table2", "table3", "elastic", "elastic-nu0"];

    /// Advances `state` by the strain increment `de` (tensor components) at a point whose
    /// regularisation length is `length` (m): elastic trial stress, then for the decohesive model the
    /// return mapping of [`decohesive::update`] (crack creation, flow rule, closing model).
    /// Allocation-free. On error the state is left unchanged.
    #[inline]
    pub fn update(
        &self,
        state: &mut PointState,
        de: Sym2,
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
        }
    }
}
