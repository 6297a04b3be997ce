//! Command-line glue (anyhow here; the library uses typed errors).

pub mod run;
