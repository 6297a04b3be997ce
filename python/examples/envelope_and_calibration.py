"""The seed's Figure 3 and a calibration, from Python.

Left: the decohesive failure surface F = 0 of Table 3 (weakened ice, f_n = 1) beside Hibler's
viscous-plastic ellipse (P* = 5 kPa, K = 15, A = 0.9, e = 2, per unit thickness as the seed's
eq 11), in principal stress space, in the seed's window (sigma_1 from -1500 to 0 Pa). Right: the
strengths tau_nf, tau_sf, f'_c fitted to the ellipse over the compressive quadrant (Levenberg-
Marquardt on the relative radial misfit), the fitted surface beside the start and the targets.

    python envelope_and_calibration.py [OUT.png]    (default out/envelope_and_calibration.png)
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaice  # noqa: E402


def closed(e):
    """The traced points of an envelope as a closed curve (rays that reach F = 0)."""
    s1, s2 = e["sigma1"][e["in_range"]], e["sigma2"][e["in_range"]]
    return np.append(s1, s1[0]), np.append(s2, s2[0])


def main(out: Path):
    table3 = seaice.Material.preset("table3")
    env = seaice.envelope(table3, directions=720)
    ell = seaice.ellipse(directions=720)
    st = table3.strengths()
    fit = seaice.calibrate("ellipse", fit=["tau_nf", "tau_sf", "fc"], material=table3)
    fitted_env = seaice.envelope(fit["material"], directions=720)

    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 6.2), constrained_layout=True)
    # the seed's Figure 3
    a.plot(*closed(env), "k-", lw=2, label="decohesive F = 0 (Table 3)")
    a.plot(ell["sigma1"], ell["sigma2"], "k--", lw=1.5, label="viscous-plastic ellipse (Hibler)")
    ucs = st["uniaxial_compression"]
    a.plot([0], [-ucs], "o", color="C3", clip_on=False, zorder=5,
           label=f"uniaxial compression {ucs:.1f} Pa (decohesive)")
    a.plot([0], [-ell["uniaxial_compression"]], "s", color="C0", mfc="none", ms=9, clip_on=False,
           zorder=5, label=f"uniaxial compression 2P/(1+e²) = {ell['uniaxial_compression']:.1f} Pa"
           " (ellipse)")
    a.set(xlim=(-1500, 0), ylim=(-1500, 200), xlabel="σ₁ (Pa)", ylabel="σ₂ (Pa)",
          title="Failure surfaces in principal stress space (seed Figure 3)")
    a.set_aspect("equal")
    a.grid(alpha=0.3)
    a.legend(loc="lower left", fontsize=9)
    # the calibration
    p, p0 = fit["params"], fit["start"]
    b.plot(*closed(fitted_env), "C3-", lw=2,
           label=f"fitted: τ_nf {p['tau_nf']:.0f}, τ_sf {p['tau_sf']:.0f}, f'c {p['fc']:.0f} Pa")
    b.plot(*closed(env), "k-", lw=1, alpha=0.6,
           label=f"start (Table 3): {p0['tau_nf']:.0f}, {p0['tau_sf']:.0f}, {p0['fc']:.0f} Pa")
    b.plot(ell["sigma1"], ell["sigma2"], "k--", lw=1.5, label="ellipse")
    b.plot(fit["sigma1"], fit["sigma2"], "o", color="C0", ms=4,
           label=f"{len(fit['sigma1'])} targets on the ellipse (180-270 deg)")
    b.set(xlim=(-1500, 600), ylim=(-1500, 600), xlabel="σ₁ (Pa)", ylabel="σ₂ (Pa)",
          title=f"Calibration to the ellipse: rms radial misfit {100 * fit['rms']:.1f} %")
    b.set_aspect("equal")
    b.grid(alpha=0.3)
    b.legend(loc="upper left", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"Table 3 strengths (Pa): " + ", ".join(f"{k} {v:.2f}" for k, v in st.items()))
    print(f"ellipse uniaxial compression {ell['uniaxial_compression']:.2f} Pa")
    print(f"fitted tau_nf {p['tau_nf']:.2f} Pa, tau_sf {p['tau_sf']:.2f} Pa, fc {p['fc']:.2f} Pa "
          f"(rms misfit {fit['rms']:.4f}, converged {fit['converged']})")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "out" /
         "envelope_and_calibration.png")
