"""seaice.Material and seaice.State: presets, keys, files; strengths and envelopes against the
CLI's files; one constitutive update against Hooke's law and the failure surface."""

import math

import numpy as np
import pytest
import seaice
from conftest import read_csv, same


@pytest.fixture(scope="module")
def cli_envelope(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("envelope")
    cli("envelope", "--material", "table3", "--directions", 360, "--out", out)
    return out


def test_table3_strengths_equal_the_cli_strengths_csv(cli_envelope):
    csv = read_csv(cli_envelope / "strengths.csv")
    s = seaice.Material.preset("table3").strengths()
    for k in ["uniaxial_tension", "uniaxial_compression", "pure_shear", "equibiaxial_tension"]:
        assert s[k] == csv[k][0], k
    assert seaice.ellipse()["uniaxial_compression"] == csv["ellipse_uniaxial_compression"][0]
    # the physics: equibiaxial tension fails at tau_nf (every plane has tau_n = T, tau_t = 0,
    # sigma_tt = T >= 0, so F_n = exp(kappa (T/tau_nf - 1)) - 1); the others are stated in the
    # README from an independent bisection
    assert s["equibiaxial_tension"] == pytest.approx(300.0, rel=1e-12)
    assert s["uniaxial_tension"] == pytest.approx(253.39, abs=0.005)
    assert s["pure_shear"] == pytest.approx(172.03, abs=0.005)
    assert s["uniaxial_compression"] == pytest.approx(456.65, abs=0.005)


def test_envelope_and_ellipse_equal_the_cli_files(cli_envelope):
    e = seaice.envelope("table3", directions=360)
    csv = read_csv(cli_envelope / "envelope.csv")
    for k in csv:
        assert same(e[k], csv[k]), k
    assert e["in_range"].dtype == bool and e["in_range"].all()
    el = seaice.ellipse(directions=360)
    csv = read_csv(cli_envelope / "ellipse.csv")
    assert same(el["sigma1"], csv["sigma1"]) and same(el["sigma2"], csv["sigma2"])
    # every traced point lies on F = 0: a state at 0.999 r inside is elastic, at 1.001 r it fails
    m = seaice.Material.preset("table3")
    for k in range(0, 360, 37):
        s1, s2 = e["sigma1"][k], e["sigma2"][k]
        assert m.failure(seaice.State(stress=[0.999 * s1, 0.999 * s2, 0.0])) < 0
        assert m.failure(seaice.State(stress=[1.001 * s1, 1.001 * s2, 0.0])) > 0


def test_presets_keys_and_files_agree(tmp_path):
    m = seaice.Material.preset("table3")
    assert m.model == "decohesive" and "table3" in seaice.Material.PRESETS
    assert seaice.Material(preset="table3") == m
    assert seaice.Material.from_toml('preset = "table3"') == m
    # the keys reproduce the material exactly, as text, as a dict and as a file
    assert seaice.Material.from_toml(m.to_toml()) == m
    assert seaice.Material(**m.to_dict()) == m
    f = tmp_path / "weak.toml"
    f.write_text('preset = "table3"\ntau_nf = 250.0\nflow = "dissipative"\n')
    w = seaice.Material.from_toml(f)
    assert w == seaice.Material.from_toml(str(f)) == seaice.Material(
        preset="table3", tau_nf=250.0, flow="dissipative")
    assert w != m and w.to_dict()["tau_nf"] == 250.0
    assert seaice.Material.preset("hibler").model == "viscous-plastic"
    import copy
    import pickle

    assert pickle.loads(pickle.dumps(w)) == w and copy.deepcopy(w) == w


def test_update_is_hookes_law_below_the_surface_and_returns_to_it_beyond():
    m = seaice.Material.preset("table3")
    keys = m.to_dict()
    e, nu = keys["youngs_modulus"], keys["poisson_ratio"]
    d = e / (1 - nu * nu)
    s0 = seaice.State()
    de = np.array([1e-4, -2e-5, 3e-5])
    s = m.update(s0, de, 625.0)
    want = [d * (de[0] + nu * de[1]), d * (nu * de[0] + de[1]), e / (1 + nu) * de[2]]
    assert np.allclose(s.stress, want, rtol=1e-14, atol=0)
    assert s.n_cracks == 0 and s0.stress.tolist() == [0, 0, 0]  # the old state is unchanged
    # uniaxial strain far beyond the surface: a crack forms and the state returns to F <= 0
    s = seaice.State()
    for _ in range(40):
        s = m.update(s, [2e-5, 0.0, 0.0], 625.0)
        assert m.failure(s) <= 1e-9
    assert s.n_cracks >= 1 and s.dissipation >= 0
    import pickle

    s2 = pickle.loads(pickle.dumps(s))
    assert s2.stress.tolist() == s.stress.tolist() and s2.cracks == s.cracks
    c = s.cracks[0]
    assert set(c) == {"angle_deg", "un", "ut", "uc", "broken", "dissipation"} and c["un"] > 0


def test_bad_materials_and_updates_raise_with_the_cli_message(cli_error, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('preset = "table3"\ntau_nf = -3.0\n')
    with pytest.raises(seaice.InputError) as ex:
        seaice.Material.from_toml(bad)
    assert str(ex.value) == cli_error("envelope", "--material", bad, "--out", tmp_path / "o")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('preset = "table3"\ntau_nff = 3.0\n')
    with pytest.raises(seaice.InputError) as ex:
        seaice.Material.from_toml(unknown)
    assert str(ex.value) == cli_error("envelope", "--material", unknown, "--out", tmp_path / "o")
    with pytest.raises(seaice.InputError, match=r"cannot read .*missing.toml"):
        seaice.Material.from_toml(tmp_path / "missing.toml")
    with pytest.raises(seaice.InputError, match=r"key `tau_nf` = -3: must be finite and > 0"):
        seaice.Material(preset="table3", tau_nf=-3)
    with pytest.raises(seaice.InputError, match=r"table9.*table2"):
        seaice.Material.preset("table9")
    with pytest.raises(ValueError, match="elastic material has no failure surface"):
        seaice.Material.preset("elastic").strengths()
    m = seaice.Material.preset("table3")
    with pytest.raises(seaice.InputError, match=r"regularisation length L = -1 m"):
        m.update(None, [1e-3, 0, 0], -1.0)
    with pytest.raises(seaice.InputError, match=r"dstrain.*finite"):
        m.update(None, [math.nan, 0, 0], 625.0)
    with pytest.raises(seaice.InputError, match=r"three tensor components"):
        m.update(None, [1e-3, 0], 625.0)
    with pytest.raises(seaice.InputError, match=r"viscous-plastic model needs the time step"):
        seaice.Material.preset("hibler").update(None, [1e-3, 0, 0], 625.0)
    with pytest.raises(seaice.InputError, match=r"compactness = 0"):
        seaice.State(compactness=0.0)
