//! The box test's measures of gridded fields (`src/lkf.rs`): for each `fields_t...s.csv` given,
//! one JSON line with the top-10 % shear share, the number and lengths of the connected features
//! with total deformation above the threshold, mean and max speed, mean thickness.
//!
//! `cargo run --release --example lkf_measures -- [--threshold PER_DAY] FILE.csv [FILE.csv ...]`
//! (threshold in 1/day, default 0.1).
use seaice::lkf::{measures, read_fields_csv};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut per_day = 0.1;
    if let Some(i) = args.iter().position(|a| a == "--threshold") {
        let v = args
            .get(i + 1)
            .ok_or_else(|| anyhow::anyhow!("--threshold needs a value (1/day)"))?;
        per_day = v
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| anyhow::anyhow!("--threshold {v:?}: a number > 0 (1/day)"))?;
        args.drain(i..i + 2);
    }
    if args.is_empty() {
        anyhow::bail!("usage: lkf_measures [--threshold PER_DAY] FILE.csv [FILE.csv ...]");
    }
    for f in &args {
        let g = read_fields_csv(Path::new(f))?;
        let m = measures(&g, per_day / 86_400.0);
        println!(
            "{{\"file\": {:?}, \"measures\": {}}}",
            f,
            serde_json::to_string(&m)?
        );
    }
    Ok(())
}
