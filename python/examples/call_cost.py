"""The cost of a call through Python, measured in one run:

1. one constitutive update, ``Material.update`` from Python, against the same update in a Rust
   loop (``seaice._seaice._update_seconds``): an intact point (the elastic check), a cracked point
   (the return mapping), the elastic model;
2. a step of the seed's calc 2 (1.25 km cells, the first ``--end`` seconds of the run), rounds
   interleaved: the ``seaice run`` binary (its ``summary.json`` ``step_seconds / steps``),
   ``seaice.run`` (the same loop in this process), ``Simulation.step(1)`` called once per step
   from a Python loop, and one ``Simulation.step(n)`` call.

    python call_cost.py [--end S] [--rounds R] [--threads T] [--seaice PATH]
"""

import argparse
import json
import statistics
import subprocess
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
import seaice
from seaice._seaice import _update_seconds

REPO = Path(__file__).resolve().parents[2]


def update_cases():
    t3 = seaice.Material.preset("table3")
    cracked = seaice.State()
    while cracked.n_cracks == 0:
        cracked = t3.update(cracked, [2e-5, 0.0, 0.0], 625.0)
    cracked = t3.update(cracked, [2e-5, 0.0, 0.0], 625.0)
    return [
        ("table3, intact (elastic check)", t3, seaice.State(), np.array([1e-6, 0.0, 0.0])),
        ("table3, one crack (return mapping)", t3, cracked, np.array([2e-5, 0.0, 0.0])),
        ("elastic", seaice.Material.preset("elastic"), seaice.State(), np.array([1e-6, 0, 0])),
    ]


def time_updates(rounds):
    print("one constitutive update (median of rounds, us per call)")
    print(f"  {'case':<36} {'Python':>9} {'Rust loop':>10} {'ratio':>7} {'overhead':>9}")
    for name, m, s, de in update_cases():
        n = 20000
        py, rs = [], []
        for _ in range(rounds):
            py.append(timeit.timeit(lambda: m.update(s, de, 625.0), number=n) / n)
            rs.append(_update_seconds(m, s, de, 625.0, n))
        p, r = statistics.median(py), statistics.median(rs)
        print(f"  {name:<36} {1e6 * p:9.3f} {1e6 * r:10.3f} {p / r:7.2f} {1e6 * (p - r):9.3f}")


def time_steps(end, rounds, threads, exe):
    over = {"time.end": end, "output.times": [end]}
    sets = [f"{k}={json.dumps(v)}" for k, v in over.items()]
    rows = {"seaice run (binary)": [], "seaice.run": [], "Simulation.step(1) loop": [],
            "Simulation.step(n)": []}
    steps = None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            out = Path(tmp) / "cli"
            args = [str(exe), "run", "--quiet", "--threads", str(threads), "--out", str(out)]
            for s in sets:
                args += ["--set", s]
            subprocess.run(args, check=True)
            s = json.loads((out / "summary.json").read_text())
            rows["seaice run (binary)"].append(s["step_seconds"] / s["steps"])
            steps = s["steps"]
            r = seaice.run(overrides=over, out=Path(tmp) / "py", threads=threads, progress=False)
            rows["seaice.run"].append(r.summary["step_seconds"] / r.summary["steps"])
            sim = seaice.Simulation(overrides=over, threads=threads)
            t0 = time.perf_counter()
            while sim.time < end:
                sim.step()
            rows["Simulation.step(1) loop"].append((time.perf_counter() - t0) / sim.steps)
            assert sim.steps == steps
            sim = seaice.Simulation(overrides=over, threads=threads)
            t0 = time.perf_counter()
            sim.step(steps)
            rows["Simulation.step(n)"].append((time.perf_counter() - t0) / sim.steps)
    print(f"a step of calc 2 (1.25 km, 3200 points, {steps} steps to t = {end:g} s, "
          f"threads = {threads}; median of {rounds} interleaved rounds, ms per step)")
    base = statistics.median(rows["seaice run (binary)"])
    for k, v in rows.items():
        m = statistics.median(v)
        print(f"  {k:<26} {1e3 * m:8.4f}  ratio {m / base:6.3f}  "
              f"(rounds {', '.join(f'{1e3 * x:.4f}' for x in v)})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--end", type=float, default=30000.0, help="simulated seconds (30000)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1, help="1 serial (default), 0 automatic")
    ap.add_argument("--seaice", type=Path, default=REPO / "target" / "release" / "seaice")
    a = ap.parse_args()
    time_updates(max(a.rounds, 5))
    time_steps(a.end, a.rounds, a.threads, a.seaice)


if __name__ == "__main__":
    main()
