#!/usr/bin/env bash
# Throughput beside the C yardstick (/work/shared/anchors/mpm2d.c), interleaved to share the machine's
# drift: C median vs `seaice run mpm/bench-block.toml --threads 1` (same scene: linear, USL, elastic,
# FLIP/PIC 0.95, cfl 0.3, 204,800 points). Prints both rates and their ratio (ours / C).
set -euo pipefail
cd "$(dirname "$0")/.."
C_SRC=${C_SRC:-/work/shared/anchors/mpm2d.c}
gcc -O3 -march=native -o /tmp/mpm2d "$C_SRC" -lm
cargo build --release -q
for i in 1 2 3; do
  c=$(/tmp/mpm2d 204800 | awk '/^RESULT/ {for (k = 1; k <= NF; k++) if ($k ~ /^median=/) {sub("median=", "", $k); print $k}}')
  ./target/release/seaice run mpm/bench-block.toml --threads 1 --quiet --out /tmp/seaice-bench-block
  r=$(python3 -c "import json; print(json.load(open('/tmp/seaice-bench-block/summary.json'))['particle_steps_per_second'])")
  python3 -c "print(f'C {float($c):.4e}  seaice {float($r):.4e}  ratio {float($r)/float($c):.3f}')"
done
