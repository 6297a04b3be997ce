//! `seaice run [SCENE] [--set KEY=VALUE ...] [--out DIR] [--threads N] [--quiet]
//! [--checkpoint-every N] [--resume DIR]`.
//!
//! Ctrl-C (SIGINT) or SIGTERM during a run writes a checkpoint into the output directory and exits
//! with status 130 and a one-line message; `seaice run --resume DIR` continues it.

use anyhow::Context;
use seaice::mpm::checkpoint::{self, Checkpoint, SceneSource};
use seaice::mpm::run::{Ranks, RunControl, RunOptions, run_on};
use seaice::scene::{MAIN_SCENE, MAIN_SCENE_NAME, load_scene_text};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(clap::Args, Debug, Default)]
pub struct RunArgs {
    /// Scene TOML file (default: the embedded main job, the seed's calculation 2 with L = 5 km,
    /// mpm/schulkes-calc2-L5km.toml).
    pub scene: Option<PathBuf>,
    /// Override a scene key: dotted path = TOML value, e.g. `--set grid.cell=1250 --set time.cfl=0.4`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory (default: out/<scene name>; with --resume, the resumed directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads (0 = automatic, at most 1024); overrides solver.threads.
    #[arg(long, value_parser = crate::parse_threads)]
    pub threads: Option<usize>,
    /// No progress bar and no summary on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Write a checkpoint (checkpoint.bin, atomically) into the output directory every N steps.
    #[arg(long, value_name = "N")]
    pub checkpoint_every: Option<u64>,
    /// Continue the run whose checkpoint.bin is in DIR (scene and overrides come from the checkpoint).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "set"])]
    pub resume: Option<PathBuf>,
    /// Run a CFL factor above the measured stability limit (time.cfl > 0.9) all the same.
    #[arg(long)]
    pub force: bool,
}

/// Set by SIGINT / SIGTERM.
static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

fn install_handlers() {
    let h = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic (async-signal-safe).
    unsafe {
        libc::signal(libc::SIGINT, h);
        libc::signal(libc::SIGTERM, h);
    }
}

/// The MPI world when `seaice run` was started by `mpirun -np N` with N > 1 (feature `mpi`);
/// `None` for a plain `seaice run`, which does not initialise MPI.
#[cfg(feature = "mpi")]
fn mpi_world() -> anyhow::Result<Option<std::sync::Arc<dyn seaice::mpm::dist::Comm>>> {
    use seaice::mpm::dist_mpi::{MpiComm, launched_by_mpirun};
    if !launched_by_mpirun() {
        return Ok(None);
    }
    let c = MpiComm::init().ok_or_else(|| anyhow::anyhow!("MPI: initialised twice"))?;
    if seaice::mpm::dist::Comm::size(&c) == 1 {
        return Ok(None);
    }
    Ok(Some(std::sync::Arc::new(c)))
}

/// Without the `mpi` feature: a run under `mpirun -np N` (N > 1) would be N copies of one run
/// writing the same files, so it is refused.
#[cfg(not(feature = "mpi"))]
fn mpi_world() -> anyhow::Result<Option<std::sync::Arc<dyn seaice::mpm::dist::Comm>>> {
    let n = std::env::var("OMPI_COMM_WORLD_SIZE")
        .or_else(|_| std::env::var("PMI_SIZE"))
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(1);
    if n > 1 {
        anyhow::bail!(
            "started by mpirun on {n} ranks, but this seaice was built without MPI: build it with `cargo build --release --features mpi` (needs libopenmpi-dev)"
        );
    }
    Ok(None)
}

pub fn main(a: RunArgs) -> anyhow::Result<()> {
    // a decomposed run that fails on one rank ends every rank: the error is printed and the
    // process exits without MPI's finalize (which would wait for the others), so mpirun ends the
    // job instead of leaving ranks waiting in a collective
    // (the world is held here, so that it outlives every other use of it)
    install_handlers();
    let comm = mpi_world()?;
    match main_inner(a, comm.clone()) {
        Err(e) if comm.is_some() => {
            eprintln!("error: {}", seaice::error::chain_message(e.as_ref()));
            std::process::exit(1);
        }
        r => r,
    }
}

fn main_inner(
    a: RunArgs,
    comm: Option<std::sync::Arc<dyn seaice::mpm::dist::Comm>>,
) -> anyhow::Result<()> {
    if a.checkpoint_every == Some(0) {
        anyhow::bail!("--checkpoint-every = 0: must be >= 1 step");
    }
    let root = comm.as_ref().is_none_or(|c| c.rank() == 0);
    let distributed = comm.is_some();
    let mut ranks = comm.map(|comm| Ranks {
        comm,
        resume_ranges: None,
    });
    let (source, resume) = match &a.resume {
        Some(dir) => {
            let file = match &mut ranks {
                // a decomposed run: this rank's file, and the slabs
                Some(rk) => {
                    let f = dir.join(checkpoint::RANKS_FILE);
                    let text = seaice::error::read_text(&f)?;
                    let (n, _, ranges) = checkpoint::parse_ranks(&text, &f.display().to_string())
                        .map_err(|e| anyhow::anyhow!(e))?;
                    if n != rk.comm.size() {
                        anyhow::bail!(
                            "--resume {}: the run was written by {n} ranks, this one has {}: resume it with `mpirun -np {n}`",
                            dir.display(),
                            rk.comm.size()
                        );
                    }
                    rk.resume_ranges = Some(ranges);
                    checkpoint::rank_file_name(rk.comm.rank())
                }
                None => checkpoint::FILE_NAME.to_string(),
            };
            let ck = Checkpoint::read(&dir.join(file))?;
            (ck.scene.clone(), Some(ck))
        }
        None => match &a.scene {
            Some(p) => (
                SceneSource {
                    file: p.display().to_string(),
                    text: seaice::error::read_text(p)?,
                    overrides: a.set.clone(),
                },
                None,
            ),
            None => (
                SceneSource {
                    file: MAIN_SCENE_NAME.to_string(),
                    text: MAIN_SCENE.to_string(),
                    overrides: a.set.clone(),
                },
                None,
            ),
        },
    };
    let scene = load_scene_text(&source.text, Path::new(&source.file), &source.overrides)?;
    if resume.is_none() {
        let cfl = scene.solver.cfl;
        if cfl > seaice::plausible::CFL_STABLE_MAX && !a.force {
            anyhow::bail!(
                "{}: key `time.cfl` = {cfl}: above the measured stability limit {} of the scheme (validation/report: calc 1 stable up to 0.9, unstable at 1.0); give --force to run it anyway",
                source.file,
                seaice::plausible::CFL_STABLE_MAX
            );
        }
        for w in seaice::plausible::scene_warnings(
            &source.text,
            Path::new(&source.file),
            &source.overrides,
        ) {
            eprintln!("warning: {w}");
        }
        for n in &scene.notes {
            eprintln!("note: {n}");
        }
    }
    let out_dir = a
        .out
        .clone()
        .or_else(|| a.resume.clone())
        .unwrap_or_else(|| scene.default_out_dir());
    // an output directory that cannot be created or written fails before any step is taken
    // (on rank 0 alone: the ranks would race on the one probe file)
    if root {
        seaice::output::ensure_writable_dir(&out_dir)
            .map_err(|e| anyhow::anyhow!("key `--out` = {}: {e}", out_dir.display()))?;
    }
    // ranks share the machine's cores: one thread each unless told (the same results)
    let threads = match distributed {
        true => Some(a.threads.unwrap_or(1)),
        false => a.threads,
    };
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        progress: !a.quiet,
        write: true,
        threads,
    };
    if root {
        warn_more_threads_than_cores(threads.unwrap_or(scene.solver.threads));
    }
    let ctl = RunControl {
        source: Some(source),
        checkpoint_every: a.checkpoint_every,
        resume,
        stop: Some(&STOP),
    };
    let (_, s) = match run_on(&scene, &opts, &ctl, ranks) {
        Ok(r) => r,
        Err(e @ seaice::mpm::run::RunError::Interrupted { .. }) => {
            eprintln!("error: run of scene {} ({}) {e}", scene.name, scene.file);
            std::process::exit(130);
        }
        Err(e) => {
            return Err(e).with_context(|| format!("run of scene {} ({})", scene.name, scene.file));
        }
    };
    if !a.quiet && root {
        println!(
            "{}: {} points, {} steps (dt {:.3}..{:.3} s, mean {:.3} s), {:.0} s simulated in {:.3} s wall ({:.3e} particle-steps/s; {} rank(s), {} thread(s), {} of the steps in parallel); max |v| {:.3e} m/s; outputs in {}",
            s.scene,
            s.particles,
            s.steps,
            s.dt_min,
            s.dt_max,
            s.dt_mean,
            s.simulated_time,
            s.wall_seconds,
            s.particle_steps_per_second,
            s.ranks,
            s.threads,
            s.parallel_steps,
            s.max_speed,
            out_dir.display()
        );
    }
    Ok(())
}

/// A warning on stderr when `threads` exceeds the machine's cores: the MPM's team of threads
/// waits for its phases spinning, which more threads than cores turn into lost time (the results
/// are the same).
pub fn warn_more_threads_than_cores(threads: usize) {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    if threads > cores {
        eprintln!(
            "warning: {threads} threads on {cores} cores: the MPM runs slower than with {cores} (the same results); use at most {cores}, or 0 (automatic)"
        );
    }
}
