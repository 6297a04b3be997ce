//! Instructions per constitutive update, for `valgrind --tool=callgrind` (repeatable on a loaded
//! machine): runs the update of one of the five criterion cases (`benches/material.rs`, the same
//! prepared states) `count` times, each on a fresh copy of the state. The instructions of one
//! update are the difference of two counted runs over the difference of their counts:
//!
//! ```text
//! cargo build --release --example update_cost
//! for n in 0 100000; do valgrind --tool=callgrind --callgrind-out-file=/tmp/uc.$n \
//!   target/release/examples/update_cost update_existing_crack_opening $n; done
//! ```
//!
//! (`I refs` of the two runs, subtracted, over 100,000.) Without arguments it lists the cases.
use std::hint::black_box;

#[path = "../benches/common/update_states.rs"]
mod update_states;
use update_states::L;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (m, cases) = update_states::cases();
    let Some(name) = args.first() else {
        for (name, _, _) in &cases {
            println!("{name}");
        }
        return;
    };
    let Some(&(_, st0, de)) = cases.iter().find(|(n, _, _)| n == name) else {
        eprintln!("error: no case {name:?}; run without arguments for the list");
        std::process::exit(2);
    };
    let count: u64 = match args.get(1).map(|s| s.parse()) {
        Some(Ok(n)) => n,
        None => 100_000,
        Some(Err(_)) => {
            eprintln!("error: count {:?}: must be a whole number", args[1]);
            std::process::exit(2);
        }
    };
    let mut acc = 0.0;
    for _ in 0..count {
        let mut s = black_box(st0);
        m.update(&mut s, black_box(de), black_box(1.0), black_box(L))
            .expect("the prepared update succeeds");
        acc += s.stress.xx;
    }
    println!("{name}: {count} updates (sum of sigma_xx {acc:e})");
}
