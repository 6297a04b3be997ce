//! 2D material-point method (Sulsky et al. 1995, 2005; the seed's "The material-point method").
//!
//! - [`grid`]: regular square background grid, nodal accumulators, boundary conditions;
//! - [`shape`]: linear (the seed's) and quadratic B-spline shape functions;
//! - [`particles`]: material points, struct-of-arrays;
//! - [`forcing`]: wind, water drag, Coriolis, tilt, ocean current; implicit nodal integration;
//! - [`solver`]: the step (USL / USF / MUSL), CFL step, parallel deterministic P2G;
//! - [`checkpoint`]: checkpoint files (bitwise resume);
//! - [`energy`]: the kinetic-energy guard of a run (work of the forcing);
//! - [`run`]: time loop, snapshots, checkpoints, summary.

pub mod checkpoint;
pub mod energy;
pub mod forcing;
pub mod grid;
pub mod leads;
pub mod particles;
pub mod run;
pub mod shape;
pub mod snapshot;
pub mod solver;
pub mod team;

pub use forcing::{Forcing, WaterDrag};
pub use grid::{Boundary, Grid, Node, Sides};
pub use particles::{NewPoint, Particles};
pub use shape::ShapeKind;
pub use solver::{ExitPolicy, Mpm, MpmError, Simd, SolverConfig, UpdateOrder, simd_level};
