//! `seaice` command line.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "seaice",
    version,
    about = "Elastic-decohesive sea ice: single-point driver and MPM runs (SI units)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run an MPM scene (TOML); with no scene, the embedded seed calculation 1.
    Run(cli::run::RunArgs),
}

fn main() {
    let cli = Cli::parse();
    let res: anyhow::Result<()> = match cli.cmd {
        None => Ok(()),
        Some(Cmd::Run(a)) => cli::run::main(a),
    };
    if let Err(e) = res {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
