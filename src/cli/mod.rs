//! Command-line glue, one module per subcommand group.
pub mod envelope;
pub mod point;
