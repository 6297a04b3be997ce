//! Tracing the failure envelope: 360 directions (issue: well under a second).
use criterion::{Criterion, criterion_group, criterion_main};
use seaice::envelope::{default_r_max, trace};
use seaice::material::DecohesiveParams;

fn bench(c: &mut Criterion) {
    let p = DecohesiveParams::table3();
    let r = default_r_max(&p);
    c.bench_function("envelope_trace_360_table3", |b| {
        b.iter(|| trace(std::hint::black_box(&p), 360, r))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
