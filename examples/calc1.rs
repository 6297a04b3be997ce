//! Verification of calc 1 (writes validation/calc1_*.svg and prints the tables of validation/calc1.md).
//! `cargo run --release --example calc1`
use seaice::material::Elastic;
use seaice::mpm::run::{RunOptions, run};
use seaice::plot::{Chart, Series};
use seaice::reference::{rel_l2, sigma_yy_1d, static_fe::StaticFe};
use seaice::scene::load_scene;
use std::path::Path;

/// Relative L2 of the cell means (points grouped by their initial 2.5 km cell).
fn cell_mean_err(
    init: &seaice::mpm::Particles,
    p: &seaice::mpm::Particles,
    num: &[f64],
    refs: &[f64],
) -> f64 {
    let mut acc: std::collections::BTreeMap<(i64, i64), (f64, f64, f64)> = Default::default();
    for k in 0..p.len() {
        let i = p.id[k] as usize;
        let key = (
            (init.x[i] / 2500.0).floor() as i64,
            (init.y[i] / 2500.0).floor() as i64,
        );
        let e = acc.entry(key).or_default();
        e.0 += num[k];
        e.1 += refs[k];
        e.2 += 1.0;
    }
    let a: Vec<f64> = acc.values().map(|v| v.0 / v.2).collect();
    let b: Vec<f64> = acc.values().map(|v| v.1 / v.2).collect();
    rel_l2(&a, &b)
}

fn main() -> anyhow::Result<()> {
    let ta = 0.0012 * 1.2 * 5.98 * 5.98;
    let by = -ta / 2.0;
    let t = std::time::Instant::now();
    let fe = StaticFe::solve(25e3, 50e3, 160, 320, Elastic::seed(), [0.0, by])
        .map_err(anyhow::Error::msg)?;
    eprintln!("FE 160x320 in {:.1} s", t.elapsed().as_secs_f64());
    let opts = RunOptions {
        out_dir: "/tmp/calc1v".into(),
        progress: false,
        write: false,
        threads: Some(1),
    };
    // distance of the FE reference from the 1D solution at the calc-1 points
    let sc = load_scene(Path::new("mpm/schulkes-calc1.toml"), &[])?;
    let fe_pts: Vec<f64> = (0..sc.particles.len())
        .map(|k| fe.stress_recovered(sc.particles.x[k], sc.particles.y[k]).yy)
        .collect();
    let d1: Vec<f64> = (0..sc.particles.len())
        .map(|k| sigma_yy_1d(sc.particles.y[k], 50e3, by))
        .collect();
    println!(
        "FE reference vs 1D at the calc-1 points (initial positions): rel L2 = {:.4}",
        rel_l2(&fe_pts, &d1)
    );
    println!();
    println!(
        "| shape | update | cfl | steps | dt mean (s) | (a) nu=0 vs exact 1D, points | (a) cell means | (b) seed vs FE, points | (b) cell means | seed vs 1D, points | max abs v (m/s) | wall (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut profile = Vec::new();
    for (shape, order, cfl) in [
        ("linear", "usl", 0.5),
        ("linear", "usf", 0.5),
        ("linear", "musl", 0.5),
        ("gimp", "usl", 0.5),
        ("gimp", "musl", 0.5),
        ("bspline2", "usl", 0.5),
        ("bspline2", "usf", 0.5),
        ("bspline2", "musl", 0.5),
        ("linear", "usl", 0.25),
        ("gimp", "usl", 0.25),
    ] {
        let sets = vec![
            format!("solver.shape=\"{shape}\""),
            format!("solver.update=\"{order}\""),
            format!("time.cfl={cfl}"),
        ];
        let s0 = load_scene(Path::new("mpm/schulkes-calc1-nu0.toml"), &sets)?;
        let (m0, _) = run(&s0, &opts)?;
        let p = &m0.particles();
        let num: Vec<f64> = p.stress.iter().map(|s| s.yy).collect();
        // reference at the material (initial) positions: ids index the seeding order
        let refs: Vec<f64> = (0..p.len())
            .map(|k| sigma_yy_1d(s0.particles.y[p.id[k] as usize], 50e3, by))
            .collect();
        let e0 = rel_l2(&num, &refs);
        let c0 = cell_mean_err(&s0.particles, p, &num, &refs);
        let s1 = load_scene(Path::new("mpm/schulkes-calc1.toml"), &sets)?;
        let (m1, sum1) = run(&s1, &opts)?;
        let p = &m1.particles();
        let num: Vec<f64> = p.stress.iter().map(|s| s.yy).collect();
        let refs: Vec<f64> = (0..p.len())
            .map(|k| {
                let i = p.id[k] as usize;
                fe.stress_recovered(s1.particles.x[i], s1.particles.y[i]).yy
            })
            .collect();
        let r1d: Vec<f64> = (0..p.len())
            .map(|k| sigma_yy_1d(s1.particles.y[p.id[k] as usize], 50e3, by))
            .collect();
        let e1 = rel_l2(&num, &refs);
        let c1 = cell_mean_err(&s1.particles, p, &num, &refs);
        let e1d = rel_l2(&num, &r1d);
        println!(
            "| {shape} | {order} | {cfl} | {} | {:.2} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2e} | {:.3} |",
            sum1.steps, sum1.dt_mean, e0, c0, e1, c1, e1d, sum1.max_speed, sum1.wall_seconds
        );
        if order == "usl" && cfl == 0.5 {
            // sigma_yy(y) of the column of points nearest x = 12.5 km
            let mut pts: Vec<(f64, f64)> = (0..p.len())
                .filter(|&k| (s1.particles.x[p.id[k] as usize] - 11875.0).abs() < 1.0)
                .map(|k| (p.y[k] / 1e3, p.stress[k].yy))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            profile.push(Series::points(
                format!("MPM {shape} USL (x = 11.9 km)"),
                pts,
            ));
        }
    }
    let ys: Vec<f64> = (0..=200).map(|k| k as f64 * 250.0).collect();
    let mut c = Chart::new(
        "Calc 1 at 3 days: sigma_yy(y), nu = 0.36",
        "y (km)",
        "sigma_yy (Pa)",
    );
    c.series.push(Series::line(
        "static FE reference (x = 11.9 km)",
        ys.iter()
            .map(|&y| (y / 1e3, fe.stress_recovered(11875.0, y).yy))
            .collect(),
    ));
    c.series.push(Series::dashed(
        "1D approximation (|t_a|/h)(y - 50 km)",
        ys.iter()
            .map(|&y| (y / 1e3, sigma_yy_1d(y, 50e3, by)))
            .collect(),
    ));
    c.series.extend(profile);
    c.save(Path::new("validation/calc1_syy_profile.svg"))?;
    Ok(())
}
