//! MPM throughput.
//!
//! - `calc1/as_shipped`: the seed's calculation 1 as shipped (mpm/schulkes-calc1.toml, 800 points,
//!   ~7,340 steps), no outputs; target <= 0.3 s wall.
//! - `block/204800`: the C yardstick's scene (mpm/bench-block.toml: linear, USL, elastic, 204,800
//!   points, 1 thread), 20 steps per iteration; throughput in particle-steps/s (elements/s).
//!
//! `cargo bench --bench mpm`; compare with the C loop with `benches/compare_c.sh`.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use seaice::mpm::run::{RunOptions, build, run};
use seaice::scene::{DEFAULT_SCENE, load_scene, load_scene_text};
use std::path::Path;

fn calc1(c: &mut Criterion) {
    let s = load_scene_text(DEFAULT_SCENE, Path::new("calc1"), &[]).unwrap();
    let opts = RunOptions {
        out_dir: "/tmp/unused".into(),
        progress: false,
        write: false,
        threads: Some(1),
    };
    let (_, sum) = run(&s, &opts).unwrap();
    let mut g = c.benchmark_group("calc1");
    g.sample_size(10);
    g.throughput(Throughput::Elements(sum.steps * sum.particles as u64));
    g.bench_function("as_shipped", |b| b.iter(|| run(&s, &opts).unwrap().1.steps));
    g.finish();
}

fn block(c: &mut Criterion) {
    let s = load_scene(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/mpm/bench-block.toml")),
        &[],
    )
    .unwrap();
    let mut m = build(&s, Some(1)).unwrap();
    // warm-up (and the first sort)
    for _ in 0..20 {
        let dt = m.stable_dt();
        m.step(dt).unwrap();
    }
    let steps = 20u64;
    let mut g = c.benchmark_group("block");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps * m.particles().len() as u64));
    g.bench_function("204800", |b| {
        b.iter(|| {
            for _ in 0..steps {
                let dt = m.stable_dt();
                m.step(dt).unwrap();
            }
        })
    });
    g.finish();
}

criterion_group!(benches, calc1, block);
criterion_main!(benches);
