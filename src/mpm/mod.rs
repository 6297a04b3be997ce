//! 2D material-point method (Sulsky et al. 1995, 2005; the seed's "The material-point method").
//!
//! The model and its step:
//! - [`solver`]: the facade: [`Mpm::new`], [`Mpm::step`], [`Stepper`], accessors, checkpoint state;
//! - [`config`]: solver settings and errors;
//! - `schemes`: USL, USF and MUSL as orderings of the phases;
//! - the phases: `p2g` (particle to grid), `grid_update` (momentum solve, boundary conditions),
//!   `g2p` (grid to particle with the constitutive update), `velocity_field` (USF's and MUSL's
//!   second nodal velocity field);
//! - `constitutive`: a point's constitutive step inside the MPM;
//! - `bands`: the sort into bands, the coloured and the piecewise parallel passes;
//! - `points`: the points as the kernels see them, their checks;
//! - `simd`: the lane types the kernels are generic over, and the one place that picks the vector
//!   level ([`Simd`]);
//! - `reference`: the plain reference step, the tests' oracle ([`Mpm::reference_step`]);
//! - [`team`]: the threads of a step.
//!
//! The modules of the step are private to the crate; `ARCHITECTURE.md` maps them, and
//! `cargo doc --document-private-items` renders their documentation.
//!
//! The state: [`grid`] (regular square background grid, nodes, boundary conditions), [`shape`]
//! (linear, GIMP and quadratic B-spline shape functions), [`particles`] (material points,
//! struct-of-arrays), [`forcing`] (wind, water drag, Coriolis, tilt, ocean current).
//!
//! Around the step: [`run`] (time loop, snapshots, checkpoints, summary), [`snapshot`],
//! [`checkpoint`] (bitwise resume), [`leads`] (lead statistics).

mod bands;
pub mod checkpoint;
pub mod config;
mod constitutive;
pub mod forcing;
mod g2p;
pub mod grid;
mod grid_update;
pub mod leads;
mod p2g;
pub mod particles;
mod points;
mod reference;
pub mod run;
mod schemes;
pub mod shape;
mod simd;
pub mod snapshot;
pub mod solver;
pub mod team;
#[cfg(test)]
mod tests;
mod velocity_field;

pub use forcing::{Forcing, WaterDrag};
pub use grid::{Boundary, Grid, Node, Sides};
pub use particles::{NewPoint, Particles};
pub use shape::ShapeKind;
pub use solver::{ExitPolicy, Mpm, MpmError, Simd, SolverConfig, Stepper, UpdateOrder, simd_level};
