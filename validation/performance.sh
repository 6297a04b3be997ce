#!/usr/bin/env bash
# Regenerates validation/performance.md: `seaice bench` beside the C reference loop
# (shared/anchors/mpm2d.c) built and run in the same session, at 3,200 / 204,800 / 819,200 / 3,276,800
# particles, 1 and 2 threads, elastic and decohesive (intact ice). Each C run is followed at once by
# the seaice runs of the same size, so both see the machine's drift alike. Medians of 3 timed blocks.
# The table is regenerated; the analysis below it (from the first "## " heading) is kept.
set -euo pipefail
cd "$(dirname "$0")/.."
C_SRC=${C_SRC:-../shared/anchors/mpm2d.c}
SIZES=${SIZES:-"3200 204800 819200 3276800"}
gcc -O3 -march=native -o /tmp/mpm2d "$C_SRC" -lm
cargo build --release -q
out=$(mktemp)
for n in $SIZES; do
  c=$(/tmp/mpm2d "$n" | awk '/^RESULT/ {for (k = 1; k <= NF; k++) if ($k ~ /^median=/) {sub("median=", "", $k); print $k}}')
  echo "c $n 1 c $c" >> "$out"
  for model in elastic decohesive; do
    for t in 1 2; do
      r=$(./target/release/seaice bench --particles "$n" --threads "$t" --model "$model" --json |
        python3 -c "import json,sys; d=json.load(sys.stdin); print(d['particle_steps_per_s'], d['bytes_per_particle'], d['simd'])")
      echo "seaice $n $t $model $r" >> "$out"
    done
  done
done
# the 3.3 M target as a ratio measured in one run: both sizes' blocks in turn, 15 rounds
RATIO_SIZES=${RATIO_SIZES:-"204800,3276800"}
for t in 1 2; do
  ./target/release/seaice bench --particles "$RATIO_SIZES" --threads "$t" --repeats 15 --json |
    python3 -c "import json,sys; d=json.load(sys.stdin); a,b=d[0],d[-1]; r=b['ratio_to_first_blocks']; print('ratio', a['particles'], b['particles'], $t, b['ratio_to_first_median'], min(r), max(r), a['particle_steps_per_s'], b['particle_steps_per_s'])" >> "$out"
done
# the memory floor of the same ratio: the points' 129 bytes per step streamed with next to no
# arithmetic (validation/stream_floor.c), the two sizes in turn as above
gcc -O3 -march=native -o /tmp/stream_floor validation/stream_floor.c
/tmp/stream_floor "${RATIO_SIZES%%,*}" "${RATIO_SIZES##*,}" 15 |
  awk '/^RESULT/ {for (k = 1; k <= NF; k++) {split($k, kv, "="); v[kv[1]] = kv[2]}; print "floor", v["A"], v["B"], v["ratio_median"], v["median_A"], v["median_B"]}' >> "$out"
python3 - "$out" > validation/performance.md.tmp <<'PY'
import sys, subprocess, datetime
rows = [l.split() for l in open(sys.argv[1])]
c = {int(r[1]): float(r[4]) for r in rows if r[0] == 'c'}
s = [r for r in rows if r[0] == 'seaice']
el = {(int(r[1]), int(r[2])): float(r[4]) for r in s if r[3] == 'elastic'}
print("# Performance: `seaice bench` beside the C reference loop\n")
try:
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip() or "?"
except OSError:
    rev = "?"
simd = sorted({r[6] for r in s})
print(f"Measured {datetime.datetime.utcnow():%Y-%m-%d} on a 2-core machine by `bash validation/performance.sh`")
print(f"(build {rev}, vector level {', '.join(simd)}: `SEAICE_SIMD=off|avx2` caps it).")
print("(C loop built with `gcc -O3 -march=native`, run in the same session, just before the seaice rows of the same size).")
print("Scene: the C loop's elastic block of 2b x b cells, 4 points per cell, in a box of 2.5b cells; bilinear")
print("shape functions, USL, FLIP/PIC 0.95, CFL 0.3; decohesive = intact ice (every point takes the elastic check).")
print("Medians of 3 timed blocks of max(10, 3e7/N) steps after 20 warm-up steps, in particle-steps per second.\n")
print("| particles | threads | model | seaice (particle-steps/s) | C loop, 1 thread | seaice / C | decohesive / elastic | bytes per particle | command |")
print("|---|---|---|---|---|---|---|---|---|")
for r in s:
    n, t, m, v, b = int(r[1]), int(r[2]), r[3], float(r[4]), r[5]
    ratio_el = f"{v / el[(n, t)]:.2f}" if m == 'decohesive' else "-"
    print(f"| {n:,} | {t} | {m} | {v:.3e} | {c[n]:.3e} | {v / c[n]:.2f} | {ratio_el} | {b} | `seaice bench --particles {n} --threads {t} --model {m}` |")
ratios = [r for r in rows if r[0] == 'ratio']
if ratios:
    print("\nThe large-size target as one run's ratio: the two sizes' timed blocks in turn (15 rounds, each")
    print("round a block of each size back to back, so both see the machine's drift alike); the median")
    print("of the 15 per-round ratios, their range, and each size's median rate (elastic):\n")
    print("| threads | sizes | ratio (median of rounds) | range of rounds | rates (particle-steps/s) | command |")
    print("|---|---|---|---|---|---|")
    for r in ratios:
        a, b, t = int(r[1]), int(r[2]), int(r[3])
        med, lo, hi, ra, rb = map(float, r[4:9])
        print(f"| {t} | {b:,} / {a:,} | {med:.3f} | {lo:.2f}-{hi:.2f} | {rb:.3e} / {ra:.3e} | `seaice bench --particles {a},{b} --threads {t} --repeats 15` |")
    for r in rows:
        if r[0] == 'floor':
            a, b = int(r[1]), int(r[2])
            med, ra, rb = map(float, r[3:6])
            print(f"| memory floor, 1 thread | {b:,} / {a:,} | {med:.3f} | - | {rb:.3e} / {ra:.3e} points/s | `gcc -O3 -march=native -o /tmp/stream_floor validation/stream_floor.c && /tmp/stream_floor {a} {b} 15` |")
    print("\nThe memory floor: the points' 129 bytes per step (x, y, vx, vy, area, stress read and written, crack")
    print("count read) streamed with next to no arithmetic, the two sizes in turn (`validation/stream_floor.c`):")
    print("the ratio the memory hierarchy alone gives between the two sizes, for a loop that is nothing but")
    print("the points' traffic.")
PY
# keep the hand-written analysis (everything from the first "## " heading) of the previous file
if [ -f validation/performance.md ]; then
  awk 'f || /^## / {f = 1; print}' validation/performance.md > "$out.notes"
  if [ -s "$out.notes" ]; then
    echo >> validation/performance.md.tmp
    cat "$out.notes" >> validation/performance.md.tmp
  fi
  rm -f "$out.notes"
fi
mv validation/performance.md.tmp validation/performance.md
rm -f "$out"
cat validation/performance.md
