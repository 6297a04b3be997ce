"""seaice.calibrate against the CLI's fitted.toml; recovering known strengths; errors."""

import numpy as np
import pytest
import seaice
from conftest import read_csv


def test_ellipse_fit_equals_the_cli(cli, tmp_path):
    cli("calibrate", "ellipse", "--out", tmp_path)
    fitted = seaice.Material.from_toml(tmp_path / "fitted.toml").to_dict()
    res = seaice.calibrate("ellipse")
    assert res["converged"] and res["fitted"] == ["tau_nf", "tau_sf", "fc"]
    for k in ["tau_nf", "tau_sf", "fc", "s_m"]:
        assert res["params"][k] == fitted[k], k
    assert res["material"].to_dict()["tau_nf"] == fitted["tau_nf"]
    csv = read_csv(tmp_path / "residuals.csv")
    assert np.array_equal(res["residual"], csv["residual"])
    # validation/calibration.md: 534 / 232 / 717 Pa, rms radial misfit 7.8 %
    assert res["rms"] == pytest.approx(0.078, abs=0.001)
    start = seaice.calibrate("ellipse", fit=["tau_nf"], material=res["material"])
    assert start["rms"] <= res["rms"] * (1 + 1e-9)  # the fit is a minimum along tau_nf


def test_strengths_of_a_known_material_give_back_its_parameters():
    known = seaice.Material(preset="table3", tau_nf=400.0, tau_sf=200.0, fc=1200.0)
    s = known.strengths()
    res = seaice.calibrate("strengths", uniaxial_tension=s["uniaxial_tension"],
                           uniaxial_compression=s["uniaxial_compression"],
                           pure_shear=s["pure_shear"])
    assert res["converged"]
    for k, v in [("tau_nf", 400.0), ("tau_sf", 200.0), ("fc", 1200.0)]:
        assert res["params"][k] == pytest.approx(v, rel=1e-6), k


def test_array_and_csv_targets_agree(tmp_path):
    pts = np.array([[-100.0, -900.0, 1.0], [-400.0, -700.0, 2.0], [-600.0, -600.0, 1.0],
                    [150.0, -300.0, 1.0]])
    f = tmp_path / "targets.csv"
    f.write_text("sigma1,sigma2,weight\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in pts))
    a, b = seaice.calibrate(pts), seaice.calibrate(f)
    assert a["params"] == b["params"] and np.array_equal(a["residual"], b["residual"])
    assert np.array_equal(a["weight"], pts[:, 2])


def test_bad_targets_raise_with_the_cli_message(cli_error, tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("sigma1,sigma2\n-100,-900\n-400,abc\n")
    with pytest.raises(seaice.InputError) as ex:
        seaice.calibrate(f)
    assert str(ex.value) == cli_error("calibrate", f, "--out", tmp_path / "o")
    f.write_text("sigma1,sigma2\n-100,-900\n0,0\n")
    with pytest.raises(seaice.InputError) as ex:
        seaice.calibrate(f)
    assert str(ex.value) == cli_error("calibrate", f, "--out", tmp_path / "o")
    with pytest.raises(seaice.InputError, match="no strengths given"):
        seaice.calibrate("strengths")
    with pytest.raises(seaice.InputError, match=r"fit: unknown parameter \"tau\""):
        seaice.calibrate("ellipse", fit="tau")
    with pytest.raises(seaice.InputError, match=r"ellipse: e = -1|eccentric|e "):
        seaice.calibrate("ellipse", ellipse={"e": -1.0})
    with pytest.raises(seaice.InputError, match=r"shape \(N, 2\) or \(N, 3\)"):
        seaice.calibrate(np.zeros((3, 4)))
