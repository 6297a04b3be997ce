//! Solver settings and errors: the validated objects a scene hands to [`super::Mpm::new`].

use super::shape::ShapeKind;
use crate::material::MaterialError;
use serde::Serialize;

/// Order of the stress update in the step.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdateOrder {
    /// Update stress last (the seed's cycle: stress from the nodal velocity after the momentum solve).
    Usl,
    /// Update stress first (from the velocity of the mapped momentum, before the forces).
    Usf,
    /// Modified USL: stress from the nodal velocity of the re-mapped, updated point momentum.
    Musl,
}

impl UpdateOrder {
    pub const NAMES: &'static [&'static str] = &["usl", "usf", "musl"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "usl" => Some(UpdateOrder::Usl),
            "usf" => Some(UpdateOrder::Usf),
            "musl" => Some(UpdateOrder::Musl),
            _ => None,
        }
    }
}

/// What happens to a point that leaves the grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExitPolicy {
    /// Stop with an error naming the point, its position and the step.
    Error,
    /// Remove it and count it.
    Remove,
}

/// How the points' thickness `h` and concentration `A` change (`solver.ice_state`).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum IceStateMode {
    /// `h` and `A` fixed at their initial values.
    #[default]
    Constant,
    /// After each step, per point ([`super::ice_state`]): Hibler's continuity for viscous-plastic
    /// points, the open-leads law for decohesive and elastic ones; the ice volume `h A a_p` kept.
    Evolve,
}

impl IceStateMode {
    pub const NAMES: &'static [&'static str] = &["constant", "evolve"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "constant" => Some(IceStateMode::Constant),
            "evolve" => Some(IceStateMode::Evolve),
            _ => None,
        }
    }
}

/// The area the air and water stresses act on (`forcing.stress_weight`): the node area
/// `a_i = sum_p N_ip a_p` or the ice-covered `sum_p N_ip A_p a_p`.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StressWeight {
    /// The points' areas `a_p`.
    #[default]
    None,
    /// The ice-covered areas `A_p a_p` (neXtSIM-DG, ClimaSeaIce).
    Concentration,
}

impl StressWeight {
    pub const NAMES: &'static [&'static str] = &["none", "concentration"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "none" => Some(StressWeight::None),
            "concentration" => Some(StressWeight::Concentration),
            _ => None,
        }
    }
}

/// Solver settings (validated).
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct SolverConfig {
    pub shape: ShapeKind,
    pub order: UpdateOrder,
    /// FLIP fraction of the velocity update, in [0, 1] (1 = pure FLIP, 0 = PIC).
    pub flip: f64,
    /// Courant factor: `dt = cfl dx / (c + max|v_p|)`, `c` the largest plane-stress wave speed.
    pub cfl: f64,
    /// Upper bound of dt (s), if any.
    pub dt_max: Option<f64>,
    /// Nodes with `m_i <= mass_guard * min_p m_p` get no internal force. Scene default: 0.5 for the
    /// linear shapes (whose gradient does not vanish with the weight), 0 for GIMP and the B-spline
    /// (C1: theirs does; a guard there only leaves the nodes beyond a free edge without their
    /// restoring force, driven by the wind alone).
    pub mass_guard: f64,
    /// Rotate the state by the spin increment before the constitutive update.
    pub objective: bool,
    /// 0 = automatic (all cores for the steps that gain from them: [`AUTO_PARALLEL_SECONDS`](super::solver::AUTO_PARALLEL_SECONDS)),
    /// 1 = serial, n = n threads.
    pub threads: usize,
    pub on_exit: ExitPolicy,
    /// Whether `h` and `A` follow the motion.
    pub ice_state: IceStateMode,
    /// The area of the surface stresses (P2G's node area `a_i`).
    pub stress_weight: StressWeight,
}

impl Default for SolverConfig {
    fn default() -> Self {
        SolverConfig {
            shape: ShapeKind::Linear,
            order: UpdateOrder::Usl,
            flip: 1.0,
            cfl: 0.5,
            dt_max: None,
            mass_guard: 0.5,
            objective: true,
            threads: 0,
            on_exit: ExitPolicy::Error,
            ice_state: IceStateMode::Constant,
            stress_weight: StressWeight::None,
        }
    }
}

/// A run that cannot continue.
#[derive(Debug, Clone, thiserror::Error)]
pub enum MpmError {
    #[error(
        "material point {id} left the grid at step {step} (t = {time:.6e} s): position ({x:.6e}, {y:.6e}) m outside [{gx0}, {gx1}] x [{gy0}, {gy1}] m (enlarge the grid or set solver.on_exit = \"remove\")"
    )]
    LeftGrid {
        id: u32,
        x: f64,
        y: f64,
        step: u64,
        time: f64,
        gx0: f64,
        gx1: f64,
        gy0: f64,
        gy1: f64,
    },
    #[error("non-finite {quantity} of material point {id} at step {step} (t = {time:.6e} s)")]
    NonFinite {
        id: u32,
        quantity: &'static str,
        step: u64,
        time: f64,
    },
    #[error(
        "constitutive update of material point {id} failed at step {step} (t = {time:.6e} s): {source}"
    )]
    Material {
        id: u32,
        step: u64,
        time: f64,
        #[source]
        source: MaterialError,
    },
    #[error("invalid setup: {0}")]
    Setup(String),
}
