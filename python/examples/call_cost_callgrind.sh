#!/usr/bin/env bash
# The cost of a call through Python in instructions (valgrind's callgrind: repeatable on a loaded
# machine, unlike wall times). Each figure is the difference of two whole runs that differ only in
# the number of calls, so start-up, imports and outputs cancel:
#   - one constitutive update: 11,000 and 1,000 calls of Material.update from a Python loop,
#     against the same updates in a Rust loop (seaice._seaice._update_seconds);
#   - a step of calc 2 (1.25 km, threads = 1): runs to t = 6150 s and 1540 s (401 and 101 steps)
#     of the `seaice run` binary, of Simulation.step(1) called once per step, and of run_to.
# Usage: bash python/examples/call_cost_callgrind.sh [PYTHON] [SEAICE]   (about 15 min)
set -euo pipefail
# fixed string hashing: the dict lookups of the interpreter, and so its counts, repeat exactly
export PYTHONHASHSEED=0
PY=${1:-python3}
B=${2:-$(dirname "$0")/../../target/release/seaice}
W=$(mktemp -d)
cat > "$W/update.py" <<'PYEOF'
import sys, numpy as np, seaice
from seaice._seaice import _update_seconds
case, mode, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
t3 = seaice.Material.preset("table3")
if case == "intact":
    m, s, de = t3, seaice.State(), np.array([1e-6, 0.0, 0.0])
elif case == "cracked":
    s = seaice.State()
    while s.n_cracks == 0:
        s = t3.update(s, [2e-5, 0.0, 0.0], 625.0)
    m, s, de = t3, t3.update(s, [2e-5, 0.0, 0.0], 625.0), np.array([2e-5, 0.0, 0.0])
else:
    m, s, de = seaice.Material.preset("elastic"), seaice.State(), np.array([1e-6, 0.0, 0.0])
if mode == "python":
    u = m.update
    for _ in range(n):
        u(s, de, 625.0)
else:
    _update_seconds(m, s, de, 625.0, n)
PYEOF
cat > "$W/steps.py" <<'PYEOF'
import sys, seaice
T, mode = float(sys.argv[1]), sys.argv[2]
sim = seaice.Simulation(overrides={"time.end": T, "output.times": [T]}, threads=1)
if mode == "step1":
    while sim.time < T:
        sim.step()
else:
    sim.run_to(T)
print(sim.steps)
PYEOF
ir() { valgrind --tool=callgrind --callgrind-out-file="$W/cg.out" "$@" > /dev/null 2>&1
       callgrind_annotate "$W/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ && !n {gsub(",", "", $1); print $1; n = 1}'; }
echo "one constitutive update (instructions per call)"
for c in intact cracked elastic; do
  for mode in python rust; do
    a=$(ir "$PY" "$W/update.py" $c $mode 1000); b=$(ir "$PY" "$W/update.py" $c $mode 11000)
    echo "  $c $mode $(( (b - a) / 10000 ))"
  done
done
echo "a step of calc 2 (instructions per step, steps 101 to 401)"
a=$(ir "$B" run --set time.end=1540 --set "output.times=[1540.0]" --threads 1 --quiet --out "$W/o1")
b=$(ir "$B" run --set time.end=6150 --set "output.times=[6150.0]" --threads 1 --quiet --out "$W/o2")
echo "  seaice run (binary) $(( (b - a) / 300 ))"
for mode in step1 run_to; do
  a=$(ir "$PY" "$W/steps.py" 1540 $mode); b=$(ir "$PY" "$W/steps.py" 6150 $mode)
  echo "  Simulation $mode $(( (b - a) / 300 ))"
done
rm -rf "$W"
