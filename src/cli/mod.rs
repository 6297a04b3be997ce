//! Command-line glue, one module per subcommand group (anyhow here; the library uses typed errors).

pub mod bench;
pub mod envelope;
pub mod point;
pub mod run;
