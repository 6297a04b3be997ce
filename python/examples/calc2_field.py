"""The seed's calculation 2 (leads in the Schulkes rectangle, Table 3 ice, 3 days) stepped from
Python, and its fields plotted: sigma_yy at the points (seed Figure 2 style), the speed of the ice
on the grid with its velocity arrows (Figure 4 style), and the kinetic energy and the share of
cracked points over time, recorded while stepping.

    python calc2_field.py [--cell M] [--days D] [OUT.png]     (default: the seed's 1.25 km, 3 d)
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaice  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cell", type=float, default=1250.0, help="grid cell (m), default 1250")
    ap.add_argument("--days", type=float, default=3.0, help="simulated days, default 3")
    ap.add_argument("out", nargs="?", type=Path,
                    default=Path(__file__).parent / "out" / "calc2_field.png")
    a = ap.parse_args()
    end = a.days * 86400.0
    sim = seaice.Simulation(overrides={"grid.cell": a.cell, "time.end": end,
                                       "output.times": [end]})
    hist = {"t": [], "ke": [], "cracked": []}
    t0 = time.perf_counter()
    while True:
        p = sim.points
        hist["t"].append(sim.time / 86400.0)
        hist["ke"].append(sim.kinetic_energy)
        hist["cracked"].append(np.mean(p["n_cracks"] > 0))
        if sim.time >= end:
            break
        # hour by hour (each landing adds a short step to those of `seaice run`)
        sim.run_to(min(sim.time + 3600.0, end))
    wall = time.perf_counter() - t0
    p, g = sim.points, sim.grid
    print(f"{sim.name}: {len(p['x'])} points, {sim.steps} steps to t = {sim.time:.0f} s "
          f"in {wall:.1f} s ({1e3 * wall / sim.steps:.3f} ms per step)")

    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(16, 6.5), constrained_layout=True,
                                        gridspec_kw={"width_ratios": [1, 1, 1.15]})
    km = 1e-3
    lim = np.percentile(np.abs(p["syy"]), 99)
    sc = ax1.scatter(p["x"] * km, p["y"] * km, c=p["syy"], s=6, cmap="RdBu_r", vmin=-lim,
                     vmax=lim)
    fig.colorbar(sc, ax=ax1, label="σ_yy (Pa)", shrink=0.8)
    ax1.set(title=f"σ_yy at the points, t = {sim.time / 86400:.2f} d", xlabel="x (km)",
            ylabel="y (km)", xlim=(g["x"][0] * km, 30), ylim=(g["y"][0] * km, 55))
    ax1.set_aspect("equal")

    ice = g["mass"] > 0.05 * g["mass"].max()
    speed = np.where(ice, np.hypot(g["vx"], g["vy"]), np.nan)
    X, Y = np.meshgrid(g["x"] * km, g["y"] * km)
    pc = ax2.pcolormesh(X, Y, 100 * speed, shading="nearest", cmap="viridis")
    fig.colorbar(pc, ax=ax2, label="nodal speed (cm/s)", shrink=0.8)
    step = max(1, int(round(2500.0 / a.cell)))
    q = (slice(None, None, step), slice(None, None, step))
    ax2.quiver(X[q][ice[q]], Y[q][ice[q]], g["vx"][q][ice[q]], g["vy"][q][ice[q]], color="w",
               scale_units="xy", angles="xy", scale=np.nanmax(speed) / 2.5 if ice.any() else 1)
    ax2.set(title="ice velocity on the grid (shores left and bottom)", xlabel="x (km)",
            ylabel="y (km)", xlim=(g["x"][0] * km, 30), ylim=(g["y"][0] * km, 55))
    ax2.set_aspect("equal")

    ax3.plot(hist["t"], np.array(hist["ke"]) * 1e-6, "C0-", label="kinetic energy (MJ)")
    ax3.set(xlabel="time (days)", ylabel="kinetic energy (MJ)",
            title="kinetic energy and cracked points")
    ax3.grid(alpha=0.3)
    tw = ax3.twinx()
    tw.plot(hist["t"], 100 * np.array(hist["cracked"]), "C3-", label="points with a crack (%)")
    tw.set(ylabel="points with a crack (%)", ylim=(0, 105))
    h1, l1 = ax3.get_legend_handles_labels()
    h2, l2 = tw.get_legend_handles_labels()
    ax3.legend(h1 + h2, l1 + l2, loc="center right")
    fig.suptitle(f"Seed calculation 2 from Python: {a.cell / 1000:g} km cells, "
                 f"{len(p['x'])} points, {sim.steps} steps")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
