//! Where calc 1's error sits: sigma_yy by row of points (initial y) against the exact nu = 0
//! solutions, and the relative L2 errors overall, inside the ice and per column.
//!
//! `cargo run --release --example calc1_rows -- SHAPE PPC CELL [KEY=VALUE ...]`, e.g.
//! `cargo run --release --example calc1_rows -- bspline2 4 2500` (validation/calc1.md, "The
//! B-spline at the shores"); extra arguments are `--set` overrides of mpm/schulkes-calc1-nu0.toml.
use seaice::mpm::run::build;
use seaice::reference::{rel_l2, sigma_yy_1d, sigma_yy_1d_finite};
use seaice::scene::load_scene;
use std::collections::BTreeMap;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, d: &str| a.get(k).cloned().unwrap_or_else(|| d.to_string());
    let (shape, ppc, cell) = (arg(0, "bspline2"), arg(1, "4"), arg(2, "2500"));
    let mut sets = vec![
        format!("grid.cell={cell}"),
        format!("ice.0.points_per_cell={ppc}"),
        format!("solver.shape=\"{shape}\""),
        "output.times=[]".into(),
    ];
    sets.extend(a.iter().skip(3).cloned());
    let sc = load_scene(Path::new("mpm/schulkes-calc1-nu0.toml"), &sets)?;
    let by = -0.0012 * 1.2 * 5.98 * 5.98 / 2.0;
    let mut m = build(&sc, Some(1))?;
    m.stepper().run_to(sc.end)?;
    let p = m.particles();
    let (mut num, mut lin, mut fin) = (vec![], vec![], vec![]);
    let (mut inner_n, mut inner_r) = (vec![], vec![]);
    // per initial row: (sum of sigma_yy, sum of the exact (small strain), count)
    let mut rows: BTreeMap<i64, (f64, f64, f64)> = BTreeMap::new();
    let mut cols: BTreeMap<i64, (f64, f64)> = BTreeMap::new();
    for k in 0..p.len() {
        let i = p.id[k] as usize;
        let (x0, y0) = (sc.particles.x[i], sc.particles.y[i]);
        let s = p.stress[k].yy;
        let (r, f) = (
            sigma_yy_1d(y0, 50e3, by),
            sigma_yy_1d_finite(y0, 50e3, by, 1e6),
        );
        num.push(s);
        lin.push(r);
        fin.push(f);
        if (5e3..=45e3).contains(&y0) {
            inner_n.push(s);
            inner_r.push(f);
        }
        let e = rows.entry((y0 * 1e3).round() as i64).or_default();
        e.0 += s;
        e.1 += r;
        e.2 += 1.0;
        let c = cols.entry((x0 * 1e3).round() as i64).or_default();
        c.0 += (s - f).powi(2);
        c.1 += f * f;
    }
    println!(
        "{shape}, {ppc} ppc, {cell} m cells, {} steps, max |v| {:.2e} m/s",
        m.counters.steps,
        m.max_speed()
    );
    println!(
        "rel L2 vs the 1D solution {:.5}, vs the finite-strain column {:.5} (the two differ by {:.5}); 5 to 45 km from the shore vs finite strain {:.6}",
        rel_l2(&num, &lin),
        rel_l2(&num, &fin),
        rel_l2(&fin, &lin),
        rel_l2(&inner_n, &inner_r)
    );
    let worst = cols
        .values()
        .map(|c| (c.0 / c.1).sqrt())
        .fold(0.0, f64::max);
    let best = cols
        .values()
        .map(|c| (c.0 / c.1).sqrt())
        .fold(f64::INFINITY, f64::min);
    println!("per column (vs finite strain): {best:.5} to {worst:.5}");
    println!("| y0 (m) | mean sigma_yy (Pa) | 1D (Pa) | difference (Pa) |\n|---|---|---|---|");
    for (y, e) in &rows {
        println!(
            "| {:.1} | {:.3} | {:.3} | {:.3} |",
            *y as f64 / 1e3,
            e.0 / e.2,
            e.1 / e.2,
            (e.0 - e.1) / e.2
        );
    }
    Ok(())
}
