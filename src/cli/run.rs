//! `seaice run [SCENE] [--set KEY=VALUE ...] [--out DIR] [--threads N] [--quiet]`.

use anyhow::Context;
use seaice::mpm::run::{RunOptions, run};
use seaice::scene::{CALC2_SCENE, CALC2_SCENE_NAME, load_scene, load_scene_text};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Default)]
pub struct RunArgs {
    /// Scene TOML file (default: the embedded seed calculation 2, mpm/schulkes-calc2.toml).
    pub scene: Option<PathBuf>,
    /// Override a scene key: dotted path = TOML value, e.g. `--set grid.cell=1250 --set time.cfl=0.4`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory (default: out/<scene name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads (0 = automatic); overrides solver.threads.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no summary on stdout.
    #[arg(long)]
    pub quiet: bool,
}

pub fn main(a: RunArgs) -> anyhow::Result<()> {
    let scene = match &a.scene {
        Some(p) => load_scene(p, &a.set)?,
        None => load_scene_text(CALC2_SCENE, std::path::Path::new(CALC2_SCENE_NAME), &a.set)?,
    };
    let out_dir = a.out.clone().unwrap_or_else(|| scene.default_out_dir());
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        progress: !a.quiet,
        write: true,
        threads: a.threads,
    };
    let (_, s) = run(&scene, &opts)
        .with_context(|| format!("run of scene {} ({})", scene.name, scene.file))?;
    if !a.quiet {
        println!(
            "{}: {} points, {} steps (dt {:.3}..{:.3} s, mean {:.3} s), {:.0} s simulated in {:.3} s wall ({:.3e} particle-steps/s on {} thread(s)); max |v| {:.3e} m/s; outputs in {}",
            s.scene,
            s.particles,
            s.steps,
            s.dt_min,
            s.dt_max,
            s.dt_mean,
            s.simulated_time,
            s.wall_seconds,
            s.particle_steps_per_second,
            s.threads,
            s.max_speed,
            out_dir.display()
        );
    }
    Ok(())
}
