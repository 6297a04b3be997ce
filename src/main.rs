//! `seaice` command line. Library errors are typed (thiserror); here they are reported with anyhow.

mod cli;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "seaice",
    version,
    about = "Elastic-decohesive sea ice: single-point driver, failure envelopes and MPM runs (SI units)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the verification and speed-vs-error studies; writes report.md, figures and tables.
    Validate {
        /// Reduced studies (coarse cells, 1 day), as the test suite runs them.
        #[arg(long)]
        quick: bool,
        /// Output directory (default validation/report, or validation/report-quick with --quick;
        /// with --hard validation/hard-cases, or validation/hard-cases/quick with --quick).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The hard-case study instead (src/hard_cases.rs): strong wind, wind reversal, 30 days,
        /// CFL 0.9, lone points and tiny nodal masses, 0.3125 km cells, both shores, 45-degree leads.
        #[arg(long)]
        hard: bool,
    },
    /// Drive one material point along a path of legs with mixed strain/stress control
    /// (path-file keys: material-tests/README.md); writes history.csv and SVG figures.
    Point {
        /// The path file (TOML).
        path: PathBuf,
        /// Output directory (default out/point/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// MPM throughput on the C reference loop's scene (elastic block, 4 points per cell, in a box).
    Bench {
        /// Number of material points: 8 b^2 with b even (3200, 51200, 204800, 819200, 3276800);
        /// several, comma-separated, take their timed blocks in turn and are reported against
        /// the first.
        #[arg(long, default_value = "204800", value_delimiter = ',', num_args = 1)]
        particles: Vec<usize>,
        /// Steps per timed block (default max(10, 3e7 / N)), at least 1.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        steps: Option<u64>,
        /// Threads (1 = serial, 0 = automatic), at most 1024.
        #[arg(long, default_value_t = 1, value_parser = parse_threads)]
        threads: usize,
        /// `elastic`, `decohesive` (intact ice: every point takes the elastic check) or `cracked` (the block
        /// on the bottom wall in a calc-2-like cracked state, timed in turn with the elastic block there).
        #[arg(long, default_value = "elastic")]
        model: String,
        /// Shape functions: linear, gimp, bspline2; several, comma-separated, take their timed
        /// blocks in turn (with every size) and are reported against the first.
        #[arg(long, default_value = "linear", value_delimiter = ',', num_args = 1)]
        shape: Vec<String>,
        /// Timed blocks (the median is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Warm-up steps before timing.
        #[arg(long, default_value_t = 20)]
        warmup: u64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run an MPM scene (TOML); with no scene, the embedded main job (seed calculation 2, L = 5 km).
    Run(cli::run::RunArgs),
    /// Trace the decohesive failure surface F = 0 (f_n = 1) and Hibler's ellipse in principal stress space.
    Envelope {
        /// Material: a preset (table2, table3), a material TOML file, or an inline table
        /// '{ preset = "table3", tau_nf = 400.0 }'.
        #[arg(long, default_value = "table3")]
        material: String,
        /// Ellipse parameters KEY=VALUE,... (p_star N/m2 [5e3], k [15], a [0.9], e [2], keep_a [false]).
        #[arg(long)]
        ellipse: Option<String>,
        /// Number of loading directions over the full circle.
        #[arg(long, default_value_t = 720)]
        directions: usize,
        /// Output directory (default out/envelope/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fit tau_nf, tau_sf, f'_c (and s_m) to the ellipse, a CSV of failure stresses, or named strengths.
    Calibrate {
        /// `ellipse`, `strengths`, or the path of a CSV with columns sigma1,sigma2[,weight] (Pa).
        target: String,
        /// Parameters to fit, comma separated: tau_nf, tau_sf, fc, sm.
        #[arg(long, default_value = "tau_nf,tau_sf,fc")]
        fit: String,
        /// Starting material (preset, file or inline table); parameters not fitted keep its values.
        #[arg(long, default_value = "table3")]
        material: String,
        /// Ellipse parameters for the `ellipse` target (as for `envelope`).
        #[arg(long)]
        ellipse: Option<String>,
        /// Arc of loading directions FROM:TO (deg) for the `ellipse` target; default the compressive quadrant.
        #[arg(long, default_value = "180:270", allow_hyphen_values = true)]
        arc: String,
        /// Number of sample directions on the arc.
        #[arg(long, default_value_t = 46)]
        samples: usize,
        /// Target uniaxial tensile strength (Pa, > 0), for the `strengths` target.
        #[arg(long, allow_negative_numbers = true)]
        uniaxial_tension: Option<f64>,
        /// Target uniaxial compressive strength (Pa; its magnitude: -600 and 600 are the same).
        #[arg(long, allow_negative_numbers = true)]
        uniaxial_compression: Option<f64>,
        /// Target pure-shear strength (Pa; its magnitude).
        #[arg(long, allow_negative_numbers = true)]
        pure_shear: Option<f64>,
        /// Target equibiaxial tensile strength (Pa, > 0).
        #[arg(long, allow_negative_numbers = true)]
        equibiaxial_tension: Option<f64>,
        /// Output directory (default out/calibrate).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn validate(quick: bool, out: Option<PathBuf>) -> anyhow::Result<()> {
    let out_dir = out.unwrap_or_else(|| {
        PathBuf::from(if quick {
            "validation/report-quick"
        } else {
            "validation/report"
        })
    });
    let rep = seaice::validate::validate(&seaice::validate::ValidateOptions {
        quick,
        out_dir: out_dir.clone(),
        verbose: true,
    })?;
    for (what, ok) in &rep.checks {
        println!("[{}] {what}", if *ok { "pass" } else { "FAIL" });
    }
    println!(
        "report: {} ({:.1} s)",
        out_dir.join("report.md").display(),
        rep.wall
    );
    if rep.checks.iter().any(|c| !c.1) {
        anyhow::bail!("some validation checks failed (see the report)");
    }
    Ok(())
}

fn validate_hard(quick: bool, out: Option<PathBuf>) -> anyhow::Result<()> {
    let out_dir = out.unwrap_or_else(|| {
        PathBuf::from(if quick {
            "validation/hard-cases/quick"
        } else {
            "validation/hard-cases"
        })
    });
    let rs = seaice::hard_cases::hard_cases(&seaice::hard_cases::HardOptions {
        reduced: quick,
        out_dir: Some(out_dir.clone()),
        verbose: true,
    })?;
    println!("report: {}", out_dir.join("report.md").display());
    let bad: Vec<&str> = rs
        .iter()
        .filter(|r| !r.ok())
        .map(|r| r.name.as_str())
        .collect();
    if !bad.is_empty() {
        anyhow::bail!("hard cases failed: {} (see the report)", bad.join(", "));
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let res: anyhow::Result<()> = match cli.cmd {
        // no command: the main job, the seed's calculation 2 (embedded scene)
        None => {
            println!(
                "seaice: running the seed's calculation 2 with L = 5 km, where its principal lead opens (embedded mpm/schulkes-calc2-L5km.toml; L = the point size: mpm/schulkes-calc2.toml); `seaice help` lists the commands"
            );
            cli::run::main(cli::run::RunArgs::default())
        }
        Some(Cmd::Point { path, out }) => cli::point::point(&path, out),
        Some(Cmd::Bench {
            particles,
            steps,
            threads,
            model,
            shape,
            repeats,
            warmup,
            json,
        }) => cli::bench::main(cli::bench::BenchArgs {
            particles,
            steps,
            threads,
            model,
            shape,
            repeats,
            warmup,
            json,
        }),
        Some(Cmd::Run(a)) => cli::run::main(a),
        Some(Cmd::Validate { quick, out, hard }) => {
            if hard {
                validate_hard(quick, out)
            } else {
                validate(quick, out)
            }
        }
        Some(Cmd::Envelope {
            material,
            ellipse,
            directions,
            out,
        }) => cli::envelope::envelope(&material, ellipse.as_deref(), directions, out),
        Some(Cmd::Calibrate {
            target,
            fit,
            material,
            ellipse,
            arc,
            samples,
            uniaxial_tension,
            uniaxial_compression,
            pure_shear,
            equibiaxial_tension,
            out,
        }) => cli::envelope::calibrate_cmd(
            &target,
            &fit,
            &material,
            ellipse.as_deref(),
            &arc,
            samples,
            [
                uniaxial_tension,
                uniaxial_compression,
                pure_shear,
                equibiaxial_tension,
            ],
            out,
        ),
    };
    if let Err(e) = res {
        // the chain of causes once each (the Python bindings raise the same message)
        eprintln!("error: {}", seaice::error::chain_message(e.as_ref()));
        std::process::exit(1);
    }
}

/// `--threads`: 0 (automatic) to 1024, as the scene key `solver.threads`.
pub fn parse_threads(v: &str) -> Result<usize, String> {
    match v.parse::<usize>() {
        Ok(t) if t <= 1024 => Ok(t),
        _ => Err(format!("{v:?}: a thread count from 0 (automatic) to 1024")),
    }
}
