//! Constitutive update benchmarks (issue 2 targets: elastic-region update <= 50 ns, update with an
//! existing crack <= 100 ns, update that searches a new orientation <= 3 us). Table 3, L = 625 m.
//! Each iteration copies a prepared state (about 100 bytes) and runs one `Material::update`; the
//! states are those of `common/update_states.rs` (also counted by `examples/update_cost.rs`).
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "common/update_states.rs"]
mod update_states;
use update_states::L;

fn bench(c: &mut Criterion) {
    let (m, cases) = update_states::cases();
    for (name, st0, de) in cases {
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut s = st0;
                m.update(&mut s, black_box(de), black_box(1.0), black_box(L))
                    .unwrap();
                s
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
