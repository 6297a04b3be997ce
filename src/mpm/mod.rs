//! 2D material-point method (Sulsky et al. 1995, 2005; the seed's "The material-point method").
//!
//! - [`grid`]: regular square background grid, nodal accumulators, boundary conditions;
//! - [`shape`]: linear (the seed's), GIMP (each point's half-width) and quadratic B-spline
//!   (boundary-modified at the grid sides) shape functions;
//! - [`particles`]: material points, struct-of-arrays;
//! - [`forcing`]: wind, water drag, Coriolis, tilt, ocean current; implicit nodal integration;
//! - [`solver`]: the step (USL / USF / MUSL), CFL step, parallel deterministic P2G;
//! - [`recovery`]: the points' stresses smoothed through the grid, for output and comparison;
//! - [`checkpoint`]: checkpoint files (bitwise resume);
//! - [`run`]: time loop, snapshots, checkpoints, summary.

pub mod checkpoint;
pub mod forcing;
pub mod grid;
pub mod leads;
pub mod particles;
pub mod recovery;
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
