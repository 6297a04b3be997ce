//! Files in the formats of the field: netCDF (CF conventions) in and out, CF time, fields on
//! regular grids read from files.
//!
//! - [`cf_time`]: calendar dates and the units of time coordinates;
//! - [`nc`]: netCDF datasets written (netCDF-3, pure Rust) and read (netCDF-3; netCDF-4 with the
//!   `netcdf4` feature);
//! - [`grid_file`]: validated fields on a regular grid (forcing, masks, initial ice), interpolated.

pub mod cf_time;
pub mod grid_file;
pub mod nc;
#[cfg(feature = "netcdf4")]
mod nc4;
