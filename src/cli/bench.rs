//! `seaice bench`: MPM throughput on the scene of the C reference loop (`shared/anchors/mpm2d.c`):
//! an elastic block of 2b x b cells with 4 points per cell (N = 8 b^2) in a box of 2.5 b cells,
//! slip walls, a uniform body load (as wind stress) and linear drag, bilinear shape functions (or
//! `--shape`), USL, FLIP/PIC 0.95, CFL 0.3. Timing: warm-up steps, then `repeats` blocks of `steps`;
//! the median block rate is reported, in particle-steps per second. Several sizes (`--particles
//! 204800,3276800`) or shapes (`--shape linear,gimp,bspline2`) take their blocks in turn and are
//! reported against the first, round by round: a ratio that the machine's drift (2-3x through a day
//! here) moves far less than two separate runs.
//!
//! `--model cracked`: the block in a calc-2-like cracked state (see [`crack_block`]), resting on the
//! bottom wall so that its weight keeps loading the cracks, timed in turn with the elastic block
//! on the same wall (the same points, shape functions, grid and steps), and reported with the
//! ratio to it.

use anyhow::{Result, bail};
use seaice::material::PointState;
use seaice::mpm::run::build;
use seaice::mpm::solver::{Mpm, Stepper};
use seaice::scene::load_scene_text;
use seaice::tensor::Sym2;
use std::path::Path;
use std::time::Instant;

const BLOCK: &str = include_str!("../../mpm/bench-block.toml");

/// Options of one benchmark.
pub struct BenchArgs {
    /// One or more block sizes. With several, their timed blocks take turns (block k of every
    /// size before block k + 1 of any), so that all sizes see the machine's drift alike, and each
    /// is also reported as a ratio to the first, round by round.
    pub particles: Vec<usize>,
    pub steps: Option<u64>,
    pub threads: usize,
    pub model: String,
    /// One or more shape functions; with several, every size runs with each, their blocks in
    /// turn, reported against the first case.
    pub shape: Vec<String>,
    pub repeats: usize,
    pub warmup: u64,
    pub json: bool,
}

/// One block size and shape: its model, steps per block and timed blocks (wall seconds,
/// particle-steps/s).
struct Case {
    /// The model the block runs (`elastic-floor`: the cracked block's elastic twin).
    model: &'static str,
    shape: String,
    mpm: Mpm,
    steps: u64,
    walls: Vec<f64>,
    rates: Vec<f64>,
}

pub fn main(a: BenchArgs) -> Result<()> {
    if a.particles.is_empty() {
        bail!("--particles: give at least one size");
    }
    if a.shape.is_empty() {
        bail!("--shape: give at least one shape function");
    }
    if a.repeats == 0 {
        bail!("--repeats 0: need at least one timed block");
    }
    super::run::warn_more_threads_than_cores(a.threads);
    let models: &[&'static str] = match a.model.as_str() {
        "elastic" => &["elastic"],
        "decohesive" => &["decohesive"],
        "cracked" => &["elastic-floor", "cracked"],
        m => bail!("--model {m:?}: allowed: elastic, decohesive, cracked"),
    };
    let mut cases = Vec::with_capacity(a.particles.len() * a.shape.len() * models.len());
    for &n in &a.particles {
        for shape in &a.shape {
            for &model in models {
                cases.push(Case {
                    model,
                    shape: shape.clone(),
                    mpm: block(n, shape, &a, model)?,
                    steps: a.steps.unwrap_or_else(|| (3e7 / n as f64).max(10.0) as u64),
                    walls: Vec::new(),
                    rates: Vec::new(),
                });
            }
        }
    }
    time_blocks(&mut cases, a.repeats, a.warmup)?;
    let mut json = Vec::new();
    if models.len() == 2 {
        // each cracked block against its elastic twin, round by round
        for pair in cases.chunks(2) {
            let ratios: Vec<f64> = pair[1]
                .rates
                .iter()
                .zip(&pair[0].rates)
                .map(|(r, e)| r / e)
                .collect();
            json.push(report(&a, &pair[0], None)?);
            json.push(report(&a, &pair[1], Some((&ratios[..], "elastic block")))?);
        }
    } else {
        let first: Vec<f64> = cases[0].rates.clone();
        for (k, c) in cases.iter().enumerate() {
            // the ratio to the first case, block by block (blocks of one round ran back to back)
            let ratios: Vec<f64> = c.rates.iter().zip(&first).map(|(r, f)| r / f).collect();
            json.push(report(
                &a,
                c,
                (k > 0).then_some((&ratios[..], "first case")),
            )?);
        }
    }
    if a.json {
        let v = if json.len() == 1 {
            json.pop().expect("one case")
        } else {
            serde_json::Value::Array(json)
        };
        println!("{}", serde_json::to_string_pretty(&v)?);
    }
    Ok(())
}

/// The benchmark's block of `n` points with shape functions `shape` running `model` (`elastic`,
/// `decohesive`, `cracked`, or `elastic-floor`: the elastic block on the bottom wall, the cracked
/// block's twin) as a model ready to step.
fn block(n: usize, shape: &str, a: &BenchArgs, model: &str) -> Result<Mpm> {
    let b = ((n as f64) / 8.0).sqrt().round() as usize;
    if b < 2 || 8 * b * b != n || !b.is_multiple_of(2) {
        bail!(
            "--particles {n}: must be 8 b^2 with b even (e.g. 3200, 51200, 204800, 819200, 3276800), as the C reference loop requires"
        );
    }
    let cells = 5 * b / 2;
    let mut sets = vec![
        format!("grid.cell={:e}", 1.0 / cells as f64),
        format!("solver.shape=\"{shape}\""),
        format!("solver.threads={}", a.threads),
        "time.end=1e30".to_string(),
    ];
    match model {
        "elastic" => {}
        // intact decohesive ice: strengths far above the block's stresses (~10 Pa), so every point
        // takes the elastic check and none cracks
        "decohesive" => sets.push(
            "ice.0.material={ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = 1.0e3, tau_sf = 6.0e2, u0 = 1.0, s_m = 4.0, fc = 5.0e3 }"
                .to_string(),
        ),
        "elastic-floor" | "cracked" => {
            sets.push(format!("ice.0.y0={FLOOR_Y0}"));
            sets.push(format!("ice.0.y1={}", FLOOR_Y0 + BLOCK_HEIGHT));
            if model == "cracked" {
                // seed Table 3 scaled to the block (module doc of crack_block); u_0 / L = 0.16
                // as in calc 2 (100 m over 625 m)
                let len = 0.5 / cells as f64;
                sets.push(format!(
                    "ice.0.material={{ model = \"decohesive\", youngs_modulus = 1.0e4, poisson_ratio = 0.3, tau_nf = {:e}, tau_sf = {:e}, u0 = {:e}, s_m = 4.0, fc = {:e} }}",
                    TAU_NF,
                    0.6 * TAU_NF,
                    0.16 * len,
                    5.0 * TAU_NF
                ));
            }
        }
        m => bail!("internal: no bench model {m:?}"),
    }
    let scene = load_scene_text(BLOCK, Path::new("mpm/bench-block.toml"), &sets)?;
    let mut mpm = build(&scene, Some(a.threads))?;
    if model == "cracked" {
        crack_block(&mut mpm)?;
    }
    if mpm.particles().len() != n {
        bail!(
            "internal: the block has {} points, expected {n}",
            mpm.particles().len()
        );
    }
    Ok(mpm)
}

/// Bottom of the blocks on the wall (m): the bottom wall is the grid's first node row, the slip
/// boundary holds the row of nodes at y = 0.
const FLOOR_Y0: f64 = 0.0;
/// Height of the block (m), as in `mpm/bench-block.toml`.
const BLOCK_HEIGHT: f64 = 0.4;
/// Tensile strength of the cracked block (Pa).
const TAU_NF: f64 = 0.8;

/// Brings the cracked block into a calc-2-like state: every point loaded from zero to its share of
/// the block's weight, `sigma_yy = -t (y_1 - y) / h` (the body load `t` = 9.8 Pa of the scene over
/// the thickness h = 1 m), by [`Material::update`] in eight equal increments of the elastic strain:
/// the points that fail form their cracks and return to their surface, as the ice pushed onto a
/// shore by the wind in calc 2. The strengths are seed Table 3's ratios (tau_sf = 0.6 tau_nf,
/// f'_c = 5 tau_nf, s_m = 4) with tau_nf = 0.8 Pa, so that the compression at the bottom (3.9 Pa)
/// stays below f'_c (as calc 2's stays below its 1.5 kPa) and about nine points in ten fail, most
/// of them with two conjugate cracks; the warm-up steps then let the failed block settle and flow,
/// reloading its cracks every step (at 51,200 points 90 % of the points end with two cracks, and
/// the updates meet both, one or none of their cracks loaded in about the proportions of calc 2).
fn crack_block(mpm: &mut Mpm) -> Result<()> {
    let mat = mpm.materials()[0];
    let el = *mat.elastic();
    let y1 = FLOOR_Y0 + BLOCK_HEIGHT;
    let p = mpm.particles_mut();
    for i in 0..p.len() {
        let target = Sym2::new(0.0, -9.8 * (y1 - p.y[i]) / p.thick[i], 0.0);
        let de = el.strain(target * (1.0 / 8.0));
        let mut st = PointState {
            stress: Sym2::ZERO,
            ..Default::default()
        };
        for _ in 0..8 {
            mat.update(&mut st, de, 1.0, p.len[i])
                .map_err(|e| anyhow::anyhow!("internal: cracking the bench block: {e}"))?;
        }
        p.stress[i] = st.stress;
        p.n_cracks[i] = st.n_cracks;
        p.cracks[i] = st.cracks;
    }
    Ok(())
}

/// Warm-up steps, then `repeats` timed blocks of every case in turn, as `seaice run` steps: one
/// after another through a [`Stepper`], the points unchanged between them.
fn time_blocks(cases: &mut [Case], repeats: usize, warmup: u64) -> Result<()> {
    let steps: Vec<u64> = cases.iter().map(|c| c.steps).collect();
    let mut timed = vec![Vec::with_capacity(repeats); cases.len()];
    {
        let mut steppers: Vec<Stepper> = cases.iter_mut().map(|c| c.mpm.stepper()).collect();
        for st in &mut steppers {
            for _ in 0..warmup {
                let dt = st.stable_dt();
                st.step(dt)?;
            }
        }
        for _ in 0..repeats {
            for (k, st) in steppers.iter_mut().enumerate() {
                let t0 = Instant::now();
                for _ in 0..steps[k] {
                    let dt = st.stable_dt();
                    st.step(dt)?;
                }
                timed[k].push(t0.elapsed().as_secs_f64());
            }
        }
    }
    for (c, walls) in cases.iter_mut().zip(timed) {
        let n = c.mpm.particles().len() as f64;
        c.rates = walls.iter().map(|w| n * c.steps as f64 / w).collect();
        c.walls = walls;
    }
    Ok(())
}

/// The median of `v` (the upper one of an even count).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// Prints one case (unless `a.json`) and returns it as JSON; `ratios`: its rates block by block
/// (round by round) over those of the case named (the first size or shape, or the cracked block's elastic
/// twin).
fn report(a: &BenchArgs, c: &Case, ratios: Option<(&[f64], &str)>) -> Result<serde_json::Value> {
    let mpm = &c.mpm;
    let n = mpm.particles().len();
    let (steps, walls, rates) = (c.steps, &c.walls, &c.rates);
    let med = median(rates);
    let (lo, hi) = rates
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    let p = mpm.particles();
    let bytes_per_particle = 8 * 8 // x y vx vy mass area thick len
        + std::mem::size_of_val(&p.stress[0])
        + 1
        + std::mem::size_of_val(&p.cracks[0])
        + 2
        + 4;
    let grid_bytes = mpm.grid_bytes();
    let bad = (0..n)
        .filter(|&i| !(p.x[i].is_finite() && p.vy[i].is_finite() && p.stress[i].is_finite()))
        .count();
    if bad > 0 {
        bail!("{bad} of {n} points hold non-finite values after the benchmark: the result is void");
    }
    let threads = mpm.threads();
    let simd = format!("{:?}", mpm.simd()).to_lowercase();
    // points with no, one and two cracks at the end
    let mut census = [0usize; 3];
    for &k in &p.n_cracks {
        census[(k as usize).min(2)] += 1;
    }
    let mut v = serde_json::json!({
        "code": "seaice",
        "model": c.model,
        "shape": c.shape,
        "particles": n,
        "grid_nodes": mpm.nodes().len(),
        "steps_per_block": steps,
        "repeats": a.repeats,
        "threads": threads,
        "simd": simd,
        "wall_seconds": walls,
        "particle_steps_per_s": med,
        "particle_steps_per_s_blocks": rates,
        "bytes_per_particle": bytes_per_particle,
        "grid_bytes": grid_bytes,
        // over every step, the warm-up included
        "steps_with_warmup": mpm.counters.steps,
        "points_with_cracks": [census[0], census[1], census[2]],
    });
    let key = |what: &str| match ratios {
        Some((_, "elastic block")) => format!("ratio_to_elastic_{what}"),
        _ => format!("ratio_to_first_{what}"),
    };
    if let Some((r, _)) = ratios {
        v[key("blocks")] = serde_json::json!(r);
        v[key("median")] = serde_json::json!(median(r));
    }
    if a.json {
        return Ok(v);
    }
    println!(
        "seaice bench: {} block, {} shape functions, USL",
        c.model, c.shape
    );
    println!("  particles             {n}");
    if census[0] < n {
        println!(
            "  cracks at the end     {} points intact, {} with one crack, {} with two",
            census[0], census[1], census[2]
        );
    }
    println!(
        "  grid nodes            {} ({} bytes)",
        mpm.nodes().len(),
        grid_bytes
    );
    println!("  threads               {threads}");
    println!("  vector level          {simd} (SEAICE_SIMD=off|avx2 caps it)");
    println!(
        "  steps per block       {steps} (x {} blocks, {} warm-up)",
        a.repeats, a.warmup
    );
    for (k, (w, r)) in walls.iter().zip(rates).enumerate() {
        println!("  block {k}: {w:.3} s -> {r:.4e} particle-steps/s");
    }
    println!("  particle_steps_per_s  {med:.4e} (median)");
    let cn = &mpm.counters;
    let tot = cn.sort_seconds + cn.p2g_seconds + cn.grid_seconds + cn.g2p_seconds;
    if tot > 0.0 {
        println!(
            "  phases (all steps)    sort {:.1} %, P2G {:.1} %, grid {:.1} %, G2P + update {:.1} %; {} sorts in {} steps",
            100.0 * cn.sort_seconds / tot,
            100.0 * cn.p2g_seconds / tot,
            100.0 * cn.grid_seconds / tot,
            100.0 * cn.g2p_seconds / tot,
            cn.sorts,
            cn.steps,
        );
    }
    println!("  memory per particle   {bytes_per_particle} bytes");
    if let Some((r, what)) = ratios {
        let list: Vec<String> = r.iter().map(|x| format!("{x:.3}")).collect();
        println!(
            "  to the {what:<14} {} per round ({} rounds, blocks back to back), median {:.3}",
            list.join(" "),
            r.len(),
            median(r)
        );
    }
    let ratio = ratios.map_or(String::new(), |(r, what)| {
        let tag = if what == "elastic block" {
            "ratio_to_elastic"
        } else {
            "ratio_to_first"
        };
        format!(" {tag}={:.4}", median(r))
    });
    println!(
        "RESULT code=seaice model={} shape={} threads={threads} N={n} median={med:.4e} min={lo:.4e} max={hi:.4e}{ratio}",
        c.model, c.shape
    );
    Ok(v)
}
