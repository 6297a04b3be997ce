//! `seaice point PATH.toml [--out DIR]`: the single-point driver.

use anyhow::{Context, Result};
use seaice::driver::{self, PointPath};
use std::io::Write;
use std::path::{Path, PathBuf};

pub fn point(path: &Path, out: Option<PathBuf>) -> Result<()> {
    let p = PointPath::load(path)?;
    if let Ok(text) = std::fs::read_to_string(path) {
        for w in seaice::plausible::path_warnings(&text, path) {
            eprintln!("warning: {w}");
        }
    }
    let t0 = std::time::Instant::now();
    let hist = driver::run(&p).with_context(|| format!("running {}", path.display()))?;
    let dt = t0.elapsed();
    let dir = out.unwrap_or_else(|| PathBuf::from("out/point").join(&p.name));
    driver::write_outputs(&p, &hist, &dir)
        .with_context(|| format!("key `--out` = {}: writing the outputs", dir.display()))?;
    // a closed stdout (e.g. piped into `head`) is not an error of the run
    let mut out = std::io::stdout().lock();
    let last = hist.last().expect("the history holds the initial state");
    let peak = hist
        .iter()
        .map(|r| r.state.stress.principal().s1)
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(
        out,
        "{}: {} increments in {:.1} ms; end: stress ({:.4}, {:.4}, {:.4}) Pa, {} crack(s), dissipation {:.6e} J/m3; largest s1 {:.4} Pa",
        p.name,
        hist.len() - 1,
        dt.as_secs_f64() * 1e3,
        last.state.stress.xx,
        last.state.stress.yy,
        last.state.stress.xy,
        last.state.n_cracks,
        last.state.dissipation() + 0.0, // (+ 0.0: no "-0")
        peak
    );
    for (i, c) in last.state.live_cracks().iter().enumerate() {
        let _ = writeln!(
            out,
            "  crack {}: normal {:.3} deg, u_n = {:.6e} m, u_t = {:.6e} m{}",
            i + 1,
            c.angle.to_degrees(),
            c.un,
            c.ut,
            if c.broken { ", fully open" } else { "" }
        );
    }
    let _ = writeln!(
        out,
        "wrote {}/history.csv, stress-strain.svg, jumps.svg, failure.svg",
        dir.display()
    );
    Ok(())
}
