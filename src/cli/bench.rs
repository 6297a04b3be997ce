//! `seaice bench`: MPM throughput on the scene of the C reference loop (`shared/anchors/mpm2d.c`):
//! an elastic block of 2b x b cells with 4 points per cell (N = 8 b^2) in a box of 2.5 b cells,
//! slip walls, a uniform body load (as wind stress) and linear drag, bilinear shape functions, USL,
//! FLIP/PIC 0.95, CFL 0.3. Timing: warm-up steps, then `repeats` blocks of `steps`; the median block
//! rate is reported, in particle-steps per second.

use anyhow::{Result, bail};
use seaice::mpm::run::build;
use seaice::scene::load_scene_text;
use std::path::Path;
use std::time::Instant;

const BLOCK: &str = include_str!("../../mpm/bench-block.toml");

/// Options of one benchmark.
pub struct BenchArgs {
    pub particles: usize,
    pub steps: Option<u64>,
    pub threads: usize,
    pub model: String,
    pub shape: String,
    pub repeats: usize,
    pub warmup: u64,
    pub json: bool,
}

pub fn main(a: BenchArgs) -> Result<()> {
    let b = ((a.particles as f64) / 8.0).sqrt().round() as usize;
    if b < 2 || 8 * b * b != a.particles || !b.is_multiple_of(2) {
        bail!(
            "--particles {}: must be 8 b^2 with b even (e.g. 3200, 51200, 204800, 819200, 3276800), as the C reference loop requires",
            a.particles
        );
    }
    if a.repeats == 0 {
        bail!("--repeats 0: need at least one timed block");
    }
    let cells = 5 * b / 2;
    let mut sets = vec![
        format!("grid.cell={:e}", 1.0 / cells as f64),
        format!("solver.shape=\"{}\"", a.shape),
        format!("solver.threads={}", a.threads),
        "time.end=1e30".to_string(),
    ];
    match a.model.as_str() {
        "elastic" => {}
        // intact decohesive ice: strengths far above the block's stresses (~10 Pa), so every point
        // takes the elastic check and none cracks
        "decohesive" => sets.push(
            "ice.0.material={ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = 1.0e3, tau_sf = 6.0e2, u0 = 1.0, s_m = 4.0, fc = 5.0e3 }"
                .to_string(),
        ),
        m => bail!("--model {m:?}: allowed: elastic, decohesive"),
    }
    super::run::warn_more_threads_than_cores(a.threads);
    let scene = load_scene_text(BLOCK, Path::new("mpm/bench-block.toml"), &sets)?;
    let mut mpm = build(&scene, Some(a.threads))?;
    let n = mpm.particles.len();
    if n != a.particles {
        bail!(
            "internal: the block has {n} points, expected {}",
            a.particles
        );
    }
    let steps = a.steps.unwrap_or_else(|| (3e7 / n as f64).max(10.0) as u64);
    // the steps as `seaice run` takes them: one after another, the points unchanged between
    // them (fused where they can be, `Stepper`)
    let mut st = mpm.stepper();
    for _ in 0..a.warmup {
        let dt = st.stable_dt();
        st.step(dt)?;
    }
    let mut rates = Vec::with_capacity(a.repeats);
    let mut walls = Vec::with_capacity(a.repeats);
    for _ in 0..a.repeats {
        let t0 = Instant::now();
        for _ in 0..steps {
            let dt = st.stable_dt();
            st.step(dt)?;
        }
        let el = t0.elapsed().as_secs_f64();
        walls.push(el);
        rates.push(n as f64 * steps as f64 / el);
    }
    drop(st);
    let mut sorted = rates.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let p = &mpm.particles;
    let bytes_per_particle = 8 * 8 // x y vx vy mass area thick len
        + std::mem::size_of_val(&p.stress[0])
        + 1
        + std::mem::size_of_val(&p.cracks[0])
        + 2
        + 4;
    // the grid and the fused steps' second grid
    let grid_bytes = mpm.grid_bytes();
    let bad = (0..n)
        .filter(|&i| !(p.x[i].is_finite() && p.vy[i].is_finite() && p.stress[i].is_finite()))
        .count();
    if bad > 0 {
        bail!("{bad} points hold non-finite values after the benchmark: the result is void");
    }
    let threads = mpm.threads();
    let simd = format!("{:?}", mpm.simd()).to_lowercase();
    if a.json {
        let v = serde_json::json!({
            "code": "seaice",
            "model": a.model,
            "shape": a.shape,
            "particles": n,
            "grid_nodes": mpm.nodes.len(),
            "steps_per_block": steps,
            "repeats": a.repeats,
            "threads": threads,
            "simd": simd,
            "wall_seconds": walls,
            "particle_steps_per_s": median,
            "particle_steps_per_s_blocks": rates,
            "bytes_per_particle": bytes_per_particle,
            "grid_bytes": grid_bytes,
            // over every step, the warm-up included
            "steps_with_warmup": mpm.counters.steps,
            "fused_steps_with_warmup": mpm.fused_steps(),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "seaice bench: {} block, {} shape functions, USL",
            a.model, a.shape
        );
        println!("  particles             {n}");
        println!(
            "  grid nodes            {} ({} bytes, with the fused steps' second grid if used)",
            mpm.nodes.len(),
            grid_bytes
        );
        println!("  threads               {threads}");
        println!("  vector level          {simd} (SEAICE_SIMD=off|avx2 caps it)");
        println!(
            "  steps per block       {steps} (x {} blocks, {} warm-up)",
            a.repeats, a.warmup
        );
        for (k, (w, r)) in walls.iter().zip(&rates).enumerate() {
            println!("  block {k}: {w:.3} s -> {r:.4e} particle-steps/s");
        }
        println!("  particle_steps_per_s  {median:.4e} (median)");
        let c = &mpm.counters;
        let tot = c.sort_seconds + c.p2g_seconds + c.grid_seconds + c.g2p_seconds;
        if tot > 0.0 {
            println!(
                "  phases (all steps)    sort {:.1} %, P2G {:.1} %, grid {:.1} %, G2P + update {:.1} %; {} sorts in {} steps, {} fused (P2G summed in the G2P before)",
                100.0 * c.sort_seconds / tot,
                100.0 * c.p2g_seconds / tot,
                100.0 * c.grid_seconds / tot,
                100.0 * c.g2p_seconds / tot,
                c.sorts,
                c.steps,
                mpm.fused_steps()
            );
        }
        println!("  memory per particle   {bytes_per_particle} bytes");
        println!(
            "RESULT code=seaice model={} shape={} threads={threads} N={n} median={median:.4e} min={:.4e} max={:.4e}",
            a.model,
            a.shape,
            sorted[0],
            sorted[sorted.len() - 1]
        );
    }
    Ok(())
}
