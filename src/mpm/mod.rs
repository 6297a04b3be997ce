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
//! (linear, GIMP with each point's half-width, and the quadratic B-spline, boundary-modified at
//! the grid sides), [`particles`] (material points,
//! struct-of-arrays), [`forcing`] (wind, water drag, Coriolis, tilt, ocean current; implicit nodal
//! integration), [`node_data`] (per-node boundary conditions and forcing: coasts, forcing files),
//! [`mask`] (coastlines from a land mask), [`forcing_fields`] (wind and currents from files),
//! [`surface_stress`] (the air, water and Coriolis stresses at a point), [`free_drift`] (the
//! analytic steady free drift), [`ice_state`] (how a point's thickness and concentration follow
//! its area change and leads).
//!
//! Around the step: [`run`] (time loop, snapshots, checkpoints, summary), [`snapshot`], [`fields`]
//! (gridded fields: cell means, divergence and shear), [`energy`] (the kinetic-energy guard: the
//! work of the forcing), [`nc_output`] (CF netCDF), [`paraview`]
//! (VTK XML points and `.pvd` series), [`checkpoint`] (bitwise resume), [`leads`] (lead
//! statistics), [`recovery`] (the points' stresses smoothed through the grid, for output and
//! comparison).

mod bands;
pub mod checkpoint;
pub mod config;
mod constitutive;
pub mod dist;
#[cfg(feature = "mpi")]
pub mod dist_mpi;
pub mod energy;
pub mod fields;
pub mod forcing;
pub mod forcing_fields;
pub mod free_drift;
mod g2p;
pub mod grid;
mod grid_update;
pub mod ice_state;
pub mod leads;
pub mod mask;
pub mod nc_output;
pub mod node_data;
mod p2g;
pub mod paraview;
pub mod particles;
mod points;
pub mod recovery;
mod reference;
pub mod run;
pub mod run_report;
mod schemes;
pub mod shape;
mod simd;
pub mod snapshot;
pub mod solver;
pub mod surface_stress;
pub mod team;
#[cfg(test)]
mod tests;
mod velocity_field;

pub use forcing::{Forcing, WaterDrag};
pub use grid::{Boundary, Grid, Node, Sides};
pub use particles::{NewPoint, Particles};
pub use shape::ShapeKind;
pub use solver::{
    ExitPolicy, IceStateMode, Mpm, MpmError, Simd, SolverConfig, Stepper, StressWeight,
    UpdateOrder, simd_level,
};
