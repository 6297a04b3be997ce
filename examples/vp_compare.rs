//! Hibler's viscous-plastic rectangle (mpm/schulkes-vp.toml) against the elastic-decohesive calc 2
//! (mpm/schulkes-calc2.toml: 1.25 km cells, material "table3"), side by side (issue 6).
//!
//! `cargo run --release --example vp_compare [-- OUT_DIR [--reuse]]` (default OUT_DIR out/vp-compare)
//! runs both scenes (or, with `--reuse`, reads their earlier outputs), then writes
//! - `validation/figures/vp_vs_calc2.svg`: velocity (colour = speed, arrows) at days 1, 2, 3 for
//!   both runs, and the free-edge displacement profiles (right edge u_x(y0), top edge u_y(x0));
//! - `OUT_DIR/vp_compare.json`: the numbers quoted in validation/vp.md (max speeds, edge
//!   displacements, shear zone location and width, areal strain, cost).
//!
//! Both runs use USL, CFL 0.5 and one thread, so their wall times compare; shape functions: bilinear
//! for the VP scene, uniform GIMP for calc 2 (its scene's default).

use anyhow::{Context, Result, bail};
use seaice::material::Material;
use seaice::mpm::run::{RunOptions, run};
use seaice::plot::{CellField, Chart, FieldMap, Series};
use seaice::scene::{Scene, load_scene};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

const TIMES: [f64; 3] = [86400.0, 172800.0, 259200.0];

/// Points of one snapshot, indexed by id.
struct Snap {
    x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    area: Vec<f64>,
    /// Largest crack opening / |tangential jump| of the point (m), 0 without cracks.
    un: Vec<f64>,
    ut: Vec<f64>,
}

fn read_snap(path: &Path, n: usize) -> Result<Snap> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().context("empty csv")?.split(',').collect();
    let col = |name: &str| -> Result<usize> {
        head.iter()
            .position(|h| *h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
    };
    let (ci, cx, cy, cvx, cvy, ca) = (
        col("id")?,
        col("x")?,
        col("y")?,
        col("vx")?,
        col("vy")?,
        col("area")?,
    );
    let (u1, t1, u2, t2) = (
        col("crack1_un")?,
        col("crack1_ut")?,
        col("crack2_un")?,
        col("crack2_ut")?,
    );
    let nan = vec![f64::NAN; n];
    let mut s = Snap {
        x: nan.clone(),
        y: nan.clone(),
        vx: nan.clone(),
        vy: nan.clone(),
        area: nan.clone(),
        un: vec![0.0; n],
        ut: vec![0.0; n],
    };
    for (ln, l) in lines.enumerate() {
        let v: Vec<f64> = l
            .split(',')
            .map(|t| t.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{} line {}", path.display(), ln + 2))?;
        let id = v[ci] as usize;
        if id >= n {
            bail!("{}: id {id} >= {n}", path.display());
        }
        s.x[id] = v[cx];
        s.y[id] = v[cy];
        s.vx[id] = v[cvx];
        s.vy[id] = v[cvy];
        s.area[id] = v[ca];
        s.un[id] = v[u1].max(v[u2]);
        s.ut[id] = v[t1].abs().max(v[t2].abs());
    }
    Ok(s)
}

#[derive(Serialize, Deserialize, Clone, Debug)]
struct Cost {
    steps: u64,
    dt_mean: f64,
    wall_seconds: f64,
    step_seconds: f64,
    /// EVP stress subcycles per MPM step (0 = exact integration; not applicable to calc 2).
    subcycles: Option<u32>,
}

#[derive(Serialize, Debug)]
struct RunNumbers {
    name: String,
    cost: Cost,
    /// Max point speed at days 1, 2, 3 (m/s).
    max_speed: [f64; 3],
    /// Mean and 99th-percentile speed at days 1, 2, 3 (m/s).
    mean_speed: [f64; 3],
    p99_speed: [f64; 3],
    /// Right edge x-displacement at day 3 (m): min, mean, max, and at the bottom and top rows.
    right_ux: [f64; 5],
    /// Top edge y-displacement at day 3 (m): min, mean, max, and at the left and right ends.
    top_uy: [f64; 5],
    /// Edge of the slow lower-left ice: speed (mean of days 1-3) transects. Rows (kind 0, at
    /// initial y) and columns (kind 1, at initial x): [kind, y0 or x0 (m), corner speed, peak speed
    /// (m/s, 90th percentile along the transect), position of the half-way rise (m, x0 or y0),
    /// 25-75% rise width (m)].
    shear_rows: Vec<[f64; 6]>,
    /// Largest accumulated max-shear strain at day 3 (interior points) and its initial position (m).
    shear_max: [f64; 3],
    /// Bottom shear layer: largest row-mean of the max-shear strain (-) and the initial y (m) where
    /// the row mean first drops below half of it.
    shear_layer: [f64; 2],
    /// Areal strain A/A0 - 1 at day 3: max, its initial position, and the fraction of points
    /// with more than 5% (opening).
    areal: [f64; 4],
    /// Largest crack opening and tangential jump (m) and their positions (calc 2 only).
    cracks: [f64; 6],
}

fn lattice(scene: &Scene) -> (usize, usize, f64) {
    let p = &scene.particles;
    let sp = p.area[0].sqrt();
    // points are seeded row by row: the first row has the points with the first y
    let npx =
        p.y.iter()
            .take_while(|&&y| (y - p.y[0]).abs() < 1e-6)
            .count();
    (npx, p.len() / npx, sp)
}

fn numbers(scene: &Scene, snaps: &[Snap], cost: Cost) -> RunNumbers {
    let p0 = &scene.particles;
    let n = p0.len();
    let (npx, npy, sp) = lattice(scene);
    let idx = |i: usize, j: usize| j * npx + i;
    let speed = |s: &Snap, k: usize| s.vx[k].hypot(s.vy[k]);
    let mut max_speed = [0.0; 3];
    let mut mean_speed = [0.0; 3];
    let mut p99_speed = [0.0; 3];
    for (t, s) in snaps.iter().enumerate() {
        let mut v: Vec<f64> = (0..n).map(|k| speed(s, k)).collect();
        v.sort_by(f64::total_cmp);
        p99_speed[t] = v[(0.99 * (n - 1) as f64) as usize];
        max_speed[t] = (0..n).map(|k| speed(s, k)).fold(0.0, f64::max);
        mean_speed[t] = (0..n).map(|k| speed(s, k)).sum::<f64>() / n as f64;
    }
    let s = &snaps[2];
    let stats = |v: &[f64]| {
        let mn = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let mx = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (mn, v.iter().sum::<f64>() / v.len() as f64, mx)
    };
    let right: Vec<f64> = (0..npy)
        .map(|j| s.x[idx(npx - 1, j)] - p0.x[idx(npx - 1, j)])
        .collect();
    let top: Vec<f64> = (0..npx)
        .map(|i| s.y[idx(i, npy - 1)] - p0.y[idx(i, npy - 1)])
        .collect();
    let (a, b, c) = stats(&right);
    let right_ux = [a, b, c, right[0], right[npy - 1]];
    let (a, b, c) = stats(&top);
    let top_uy = [a, b, c, top[0], top[npx - 1]];
    let gam = shear_strain(scene, s);
    let kmax = (0..n)
        .filter(|&k| gam[k].is_finite())
        .max_by(|&a, &b| gam[a].total_cmp(&gam[b]))
        .unwrap_or(0);
    let shear_max = [gam[kmax], p0.x[kmax], p0.y[kmax]];
    // shear strain of the bottom shear layer: mean over x of each row, its half-width in y
    let row_mean: Vec<f64> = (1..npy - 1)
        .map(|j| {
            let v: Vec<f64> = (1..npx - 1).map(|i| gam[idx(i, j)]).collect();
            v.iter().sum::<f64>() / v.len() as f64
        })
        .collect();
    let rm = row_mean.iter().cloned().fold(0.0, f64::max);
    let half = row_mean
        .iter()
        .position(|&g| g < 0.5 * rm)
        .map(|j| p0.y[idx(0, j + 1)])
        .unwrap_or(f64::NAN);
    // the slow lower-left corner: speed transects at day 3 (time-averaged over days 1-3)
    let mean_speed_at = |k: usize| snaps.iter().map(|s| speed(s, k)).sum::<f64>() / 3.0;
    let transect = |ks: Vec<usize>, coord: &dyn Fn(usize) -> f64| -> [f64; 4] {
        let v: Vec<f64> = ks.iter().map(|&k| mean_speed_at(k)).collect();
        // corner speed at the shore; main-flow speed: the 90th percentile along the transect (a
        // few edge points move much faster)
        let mut srt = v.clone();
        srt.sort_by(f64::total_cmp);
        let (lo, hi) = (v[0], srt[(0.9 * (srt.len() - 1) as f64) as usize]);
        let cross = |f: f64| {
            let lev = lo + f * (hi - lo);
            (1..v.len())
                .find(|&m| v[m] >= lev)
                .map(|m| {
                    let (a, b) = (v[m - 1], v[m]);
                    let w = if b > a { (lev - a) / (b - a) } else { 0.0 };
                    coord(ks[m - 1]) + w * (coord(ks[m]) - coord(ks[m - 1]))
                })
                .unwrap_or(f64::NAN)
        };
        [lo, hi, cross(0.5), cross(0.75) - cross(0.25)]
    };
    let mut shear_rows = Vec::new();
    for yk in [1.5625, 3.125, 6.25, 9.375, 12.5] {
        let j = ((yk * 1000.0 / sp) as usize).min(npy - 1);
        let t = transect((0..npx).map(|i| idx(i, j)).collect(), &|k| p0.x[k]);
        shear_rows.push([0.0, p0.y[idx(0, j)], t[0], t[1], t[2], t[3]]);
    }
    for xk in [1.5625, 3.125, 6.25, 9.375] {
        let i = ((xk * 1000.0 / sp) as usize).min(npx - 1);
        let t = transect((0..npy / 2).map(|j| idx(i, j)).collect(), &|k| p0.y[k]);
        shear_rows.push([1.0, p0.x[idx(i, 0)], t[0], t[1], t[2], t[3]]);
    }
    let ar: Vec<f64> = (0..n).map(|k| s.area[k] / p0.area[k] - 1.0).collect();
    let ka = (0..n).max_by(|&a, &b| ar[a].total_cmp(&ar[b])).unwrap_or(0);
    let open = ar.iter().filter(|&&a| a > 0.05).count() as f64 / n as f64;
    let ku = (0..n)
        .max_by(|&a, &b| s.un[a].total_cmp(&s.un[b]))
        .unwrap_or(0);
    let kt = (0..n)
        .max_by(|&a, &b| s.ut[a].total_cmp(&s.ut[b]))
        .unwrap_or(0);
    RunNumbers {
        name: scene.name.clone(),
        cost,
        max_speed,
        mean_speed,
        p99_speed,
        right_ux,
        top_uy,
        shear_rows,
        shear_max,
        shear_layer: [rm, half],
        areal: [ar[ka], p0.x[ka], p0.y[ka], open],
        cracks: [s.un[ku], p0.x[ku], p0.y[ku], s.ut[kt], p0.x[kt], p0.y[kt]],
    }
}

/// Accumulated max-shear strain `sqrt((e_xx - e_yy)^2 + 4 e_xy^2)` (-) of the displacement
/// field on the initial lattice, central differences; NaN on the outermost rows and columns.
fn shear_strain(scene: &Scene, s: &Snap) -> Vec<f64> {
    let (npx, npy, sp) = lattice(scene);
    let idx = |i: usize, j: usize| j * npx + i;
    let mut gam = vec![f64::NAN; scene.particles.len()];
    for j in 1..npy - 1 {
        for i in 1..npx - 1 {
            let h = 2.0 * sp;
            let exx = (s.x[idx(i + 1, j)] - s.x[idx(i - 1, j)]) / h - 1.0;
            let eyy = (s.y[idx(i, j + 1)] - s.y[idx(i, j - 1)]) / h - 1.0;
            let exy = 0.5
                * ((s.x[idx(i, j + 1)] - s.x[idx(i, j - 1)]) / h
                    + (s.y[idx(i + 1, j)] - s.y[idx(i - 1, j)]) / h);
            gam[idx(i, j)] = ((exx - eyy).powi(2) + 4.0 * exy * exy).sqrt();
        }
    }
    gam
}

/// Places SVG panels (rendered documents) on a grid of `cols` columns, row heights and column
/// widths from the largest panel of each.
fn compose(panels: &[String], cols: usize, title: &str) -> String {
    let dim = |svg: &str, key: &str| -> f64 {
        let head = &svg[..svg.find('>').unwrap_or(svg.len())];
        head.find(&format!("{key}=\""))
            .and_then(|i| {
                let r = &head[i + key.len() + 2..];
                r[..r.find('"')?].parse().ok()
            })
            .unwrap_or(400.0)
    };
    let rows = panels.len().div_ceil(cols);
    let mut cw = vec![0.0f64; cols];
    let mut rh = vec![0.0f64; rows];
    for (k, p) in panels.iter().enumerate() {
        cw[k % cols] = cw[k % cols].max(dim(p, "width"));
        rh[k / cols] = rh[k / cols].max(dim(p, "height"));
    }
    let top = 30.0;
    let w: f64 = cw.iter().sum();
    let h: f64 = rh.iter().sum::<f64>() + top;
    let mut out = format!(
        "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" xmlns=\"http://www.w3.org/2000/svg\">\n<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#FFFFFF\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"16\">{title}</text>\n",
        w / 2.0
    );
    for (k, p) in panels.iter().enumerate() {
        let x: f64 = cw[..k % cols].iter().sum();
        let y: f64 = top + rh[..k / cols].iter().sum::<f64>();
        let body = p.trim_start_matches(|c| c != '<');
        out.push_str(&body.replacen("<svg ", &format!("<svg x=\"{x}\" y=\"{y}\" "), 1));
        out.push('\n');
    }
    out.push_str("</svg>\n");
    out
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reuse = args.iter().any(|a| a == "--reuse");
    let out = PathBuf::from(
        args.iter()
            .find(|a| !a.starts_with("--"))
            .cloned()
            .unwrap_or_else(|| "out/vp-compare".into()),
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let vp_scene = load_scene(&root.join("mpm/schulkes-vp.toml"), &[])?;
    let c2_scene = load_scene(&root.join("mpm/schulkes-calc2.toml"), &[])?;
    let subcycles = match vp_scene.materials[0] {
        Material::ViscousPlastic { vp, .. } => vp.subcycles,
        _ => bail!("mpm/schulkes-vp.toml: material is not viscous-plastic"),
    };
    let mut all = Vec::new();
    for (scene, sub) in [(&vp_scene, Some(subcycles)), (&c2_scene, None)] {
        let dir = out.join(&scene.name);
        let cost_file = dir.join("cost.json");
        let cost = if reuse && cost_file.exists() {
            serde_json::from_str(&std::fs::read_to_string(&cost_file)?)?
        } else {
            eprintln!("running {} ...", scene.name);
            let opts = RunOptions {
                out_dir: dir.clone(),
                progress: false,
                write: true,
                threads: Some(1),
            };
            let (_, s) = run(scene, &opts).with_context(|| format!("run of {}", scene.name))?;
            let c = Cost {
                steps: s.steps,
                dt_mean: s.dt_mean,
                wall_seconds: s.wall_seconds,
                step_seconds: s.step_seconds,
                subcycles: sub,
            };
            seaice::output::write_atomic(&cost_file, serde_json::to_string_pretty(&c)?.as_bytes())?;
            c
        };
        let n = scene.particles.len();
        let snaps: Vec<Snap> = TIMES
            .iter()
            .map(|t| read_snap(&dir.join(format!("particles_t{t:010.0}s.csv")), n))
            .collect::<Result<_>>()?;
        let nums = numbers(scene, &snaps, cost);
        all.push((scene, snaps, nums));
    }

    // figure: rows = days, columns = VP | calc 2; then the edge profiles
    let view = (0.0, 40000.0, 0.0, 55000.0);
    let mut panels = Vec::new();
    for t in 0..3 {
        // colour range: the 99.5th percentile over both runs (a few edge points move faster)
        let mut sp: Vec<f64> = all
            .iter()
            .flat_map(|(_, snaps, _)| {
                let s = &snaps[t];
                (0..s.x.len()).map(move |k| s.vx[k].hypot(s.vy[k]))
            })
            .collect();
        sp.sort_by(f64::total_cmp);
        let vmax = sp[(0.995 * sp.len() as f64) as usize];
        for (scene, snaps, nm) in &all {
            let s = &snaps[t];
            let (npx, npy, _) = lattice(scene);
            let mut m = FieldMap::new(format!(
                "{}: velocity at day {} (max {:.3} m/s)",
                scene.name,
                t + 1,
                nm.max_speed[t]
            ));
            let n = s.x.len();
            let pts: Vec<_> = (0..n)
                .map(|k| (s.x[k], s.y[k], s.vx[k].hypot(s.vy[k]), 1.0))
                .collect();
            m.field = Some(cells(scene, &pts));
            m.value_label = "speed (m/s)".into();
            m.range = Some((0.0, vmax));
            m.arrows = (0..npy)
                .step_by(4)
                .flat_map(|j| (0..npx).step_by(4).map(move |i| j * npx + i))
                .map(|k| (s.x[k], s.y[k], s.vx[k], s.vy[k]))
                .collect();
            m.arrow_unit = "m/s".into();
            m.view = Some(view);
            panels.push(m.render()?);
        }
    }
    // accumulated max-shear strain and areal strain at day 3
    for (scene, snaps, _) in &all {
        let s = &snaps[2];
        let gam = shear_strain(scene, s);
        let mut m = FieldMap::new(format!(
            "{}: accumulated max-shear strain, day 3",
            scene.name
        ));
        let pts: Vec<_> = (0..s.x.len())
            .filter(|&k| gam[k].is_finite())
            .map(|k| (s.x[k], s.y[k], gam[k], 1.0))
            .collect();
        m.field = Some(cells(scene, &pts));
        m.value_label = "max-shear strain (-)".into();
        m.range = Some((0.0, 0.25));
        m.view = Some(view);
        panels.push(m.render()?);
    }
    for (scene, snaps, _) in &all {
        let s = &snaps[2];
        let p0 = &scene.particles;
        let mut m = FieldMap::new(format!(
            "{}: areal strain A/A0 - 1, day 3 (clipped at 0.25)",
            scene.name
        ));
        let pts: Vec<_> = (0..s.x.len())
            .map(|k| {
                (
                    s.x[k],
                    s.y[k],
                    (s.area[k] / p0.area[k] - 1.0).min(0.25),
                    1.0,
                )
            })
            .collect();
        m.field = Some(cells(scene, &pts));
        m.value_label = "areal strain (-)".into();
        m.range = Some((-0.05, 0.25));
        m.view = Some(view);
        panels.push(m.render()?);
    }
    let mut right = Chart::new(
        "right edge: x-displacement (m) vs initial y",
        "initial y (km)",
        "u_x (m)",
    );
    let mut top = Chart::new(
        "top edge: y-displacement (m) vs initial x",
        "initial x (km)",
        "u_y (m)",
    );
    for (scene, snaps, _) in &all {
        let (npx, npy, _) = lattice(scene);
        let p0 = &scene.particles;
        for (t, s) in snaps.iter().enumerate() {
            let lab = format!("{} day {}", scene.name, t + 1);
            let rp: Vec<(f64, f64)> = (0..npy)
                .map(|j| j * npx + npx - 1)
                .map(|k| (p0.y[k] * 1e-3, s.x[k] - p0.x[k]))
                .collect();
            let tp: Vec<(f64, f64)> = (0..npx)
                .map(|i| (npy - 1) * npx + i)
                .map(|k| (p0.x[k] * 1e-3, s.y[k] - p0.y[k]))
                .collect();
            if scene.name == "schulkes-vp" {
                right.series.push(Series::line(lab.clone(), rp));
                top.series.push(Series::line(lab, tp));
            } else {
                right.series.push(Series::dashed(lab.clone(), rp));
                top.series.push(Series::dashed(lab, tp));
            }
        }
    }
    right.size = (560, 420);
    top.size = (560, 420);
    panels.push(right.render()?);
    panels.push(top.render()?);
    let fig = compose(
        &panels,
        2,
        "Hibler VP (left, A = 0.9, P* = 5 kPa) vs elastic-decohesive calc 2 (right, Table 3), 1.25 km cells",
    );
    let fig_path = root.join("validation/figures/vp_vs_calc2.svg");
    seaice::output::write_atomic(&fig_path, fig.as_bytes())?;

    let nums: HashMap<String, &RunNumbers> =
        all.iter().map(|(s, _, n)| (s.name.clone(), n)).collect();
    let js = serde_json::to_string_pretty(&nums)?;
    seaice::output::write_atomic(&out.join("vp_compare.json"), js.as_bytes())?;
    println!("{js}");
    eprintln!("figure: {}", fig_path.display());
    Ok(())
}

/// A filled field of `(x, y, value, weight)` on the points' cells (half a grid cell: 4 points per
/// cell).
fn cells(scene: &seaice::scene::Scene, pts: &[(f64, f64, f64, f64)]) -> CellField {
    let g = &scene.grid;
    CellField::from_points(pts, (g.x0, g.y0), 0.5 * g.dx)
}
