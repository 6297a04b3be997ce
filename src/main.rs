//! `seaice` command line.

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "seaice", version, about = "Elastic-decohesive sea ice: single-point driver and MPM runs (SI units)")]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {}

fn main() {
    let cli = Cli::parse();
    let res: anyhow::Result<()> = match cli.cmd {
        None => Ok(()),
    };
    if let Err(e) = res {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
