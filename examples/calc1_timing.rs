//! Wall time of calc 1 with the shipped material (table2: the decohesive check runs every step) and
//! with a purely elastic material, alternated in one process so that the machine's load cancels.
//! `cargo run --release --example calc1_timing`
use seaice::mpm::run::{RunOptions, run};
use seaice::scene::{DEFAULT_SCENE, load_scene_text};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let opts = RunOptions {
        out_dir: "/tmp/unused".into(),
        progress: false,
        write: false,
        threads: Some(1),
    };
    let mut best = [f64::INFINITY; 2];
    for _ in 0..5 {
        for (k, m) in ["\"table2\"", "\"elastic\""].iter().enumerate() {
            let s = load_scene_text(
                DEFAULT_SCENE,
                Path::new("calc1"),
                &[format!("ice.0.material={m}")],
            )?;
            let (_, sum) = run(&s, &opts)?;
            best[k] = best[k].min(sum.wall_seconds);
        }
    }
    println!(
        "calc 1 best of 5: table2 {:.3} s, elastic {:.3} s (ratio {:.2})",
        best[0],
        best[1],
        best[0] / best[1]
    );
    Ok(())
}
