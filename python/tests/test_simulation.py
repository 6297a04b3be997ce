"""seaice.Simulation and seaice.run against `seaice run`: a coarse calc 2 stepped from Python
equals the CLI's run bit for bit; fields, errors, Ctrl-C."""

import os
import signal
import threading

import numpy as np
import pytest
import seaice
from conftest import read_csv, same

# the seed's calc 2 (embedded), coarse: 5 km cells (200 points), 12 hours; most points crack
COARSE = {"grid.cell": 5000.0, "time.end": 43200.0, "output.times": [21600.0, 43200.0]}
COARSE_SET = ["grid.cell=5000", "time.end=43200", "output.times=[21600.0, 43200.0]"]
# the same with a spin-up and a wind reversal: the run lands steps on 10000 s and 30000 s
WINDY = {**COARSE, "forcing.wind.ramp": 7200.0, "forcing.wind.reverse_at": 30000.0}
WINDY_SET = COARSE_SET + ["forcing.wind.ramp=7200.0", "forcing.wind.reverse_at=30000.0"]


def cli_run(cli, out, sets):
    args = ["run"]
    for s in sets:
        args += ["--set", s]
    cli(*args, "--out", out, "--quiet")
    return out


def assert_points_equal(points, csv_file):
    want = read_csv(csv_file)
    for k in want:
        assert same(points[k], want[k]), k


@pytest.mark.parametrize("case", ["coarse", "windy"])
def test_stepped_from_python_equals_the_cli_bit_for_bit(case, cli, tmp_path):
    over, sets = (COARSE, COARSE_SET) if case == "coarse" else (WINDY, WINDY_SET)
    out = cli_run(cli, tmp_path, sets)
    summary = __import__("json").loads((out / "summary.json").read_text())
    # run_to the output times
    sim = seaice.Simulation(overrides=over)
    for t in [21600.0, 43200.0]:
        sim.run_to(t)
        assert sim.time == t
        assert_points_equal(sim.points, out / f"particles_t{t:010.0f}s.csv")
    assert sim.steps == summary["steps"]
    assert sim.points["n_cracks"].astype(bool).mean() > 0.5  # the decohesive update ran
    # one step at a time lands on the same times
    sim = seaice.Simulation(overrides=list(sets))
    while sim.time < 21600.0:
        sim.step()
    assert sim.time == 21600.0
    assert_points_equal(sim.points, out / "particles_t0000021600s.csv")
    sim.step(0)  # no step
    assert sim.time == 21600.0


def test_run_writes_what_the_cli_writes(cli, tmp_path):
    out = cli_run(cli, tmp_path / "cli", COARSE_SET)
    res = seaice.run(overrides=COARSE, out=tmp_path / "py", progress=False)
    assert res.out == tmp_path / "py"
    names = sorted(p.name for p in out.iterdir())
    assert sorted(p.name for p in res.out.iterdir()) == names
    for n in names:
        if n.endswith((".csv", ".vtk")):
            assert (out / n).read_bytes() == (res.out / n).read_bytes(), n
    assert res.summary["steps"] > 0 and len(res.snapshots) == 2
    assert same(res.points(-1, as_frame=False)["syy"],
                read_csv(out / "particles_t0000043200s.csv")["syy"])
    with pytest.raises(FileNotFoundError, match="output.netcdf"):
        res.to_xarray()


def test_to_xarray_holds_the_csv_snapshots(tmp_path):
    xr = pytest.importorskip("xarray")
    res = seaice.run(overrides={**COARSE, "output.netcdf": True}, out=tmp_path, progress=False)
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["u"].dims == ("time", "y", "x") and ds.sizes["time"] == 2
    # the last snapshot's gridded fields equal the CSV's, cell by cell
    csv = {k: np.array(v) for k, v in read_csv(tmp_path / "fields_t0000043200s.csv").items()}
    ix = np.searchsorted(ds["x"].values, csv["x"])
    iy = np.searchsorted(ds["y"].values, csv["y"])
    for k in ("u", "v", "h", "A", "div", "shear"):
        assert same(ds[k].isel(time=-1).values[iy, ix], csv[k]), k
    # the trajectories at the last time equal the point snapshot, point by point (by id)
    pts = res.to_xarray("particles")
    assert pts.attrs.get("featureType") == "trajectory"
    last = res.points(-1, as_frame=False)
    row = {int(t): k for k, t in enumerate(pts["trajectory"].values)}
    pick = [row[int(i)] for i in last["id"]]
    for k in ("x", "y"):
        assert same(pts[k].isel(time=-1).values[pick], last[k]), k
    with pytest.raises(ValueError, match="kind"):
        res.to_xarray("grid")


def test_fields_are_read_only_shared_and_of_their_time():
    # bilinear shapes: a point in the domain spreads its mass over the grid's own nodes only
    sim = seaice.Simulation(overrides={**COARSE, "solver.shape": "linear"})
    sim.run_to(3600.0)
    p, g = sim.points, sim.grid
    assert not p["x"].flags.writeable and not g["mass"].flags.writeable
    with pytest.raises(ValueError):
        p["x"][0] = 0.0
    # no copy per read: a second read returns the same memory
    assert np.shares_memory(p["syy"], sim.points["syy"])
    assert np.shares_memory(g["vx"], sim.grid["vx"])
    n = len(p["x"])
    assert p["id"].tolist() == list(range(n))  # id order
    # the grid's nodal masses are the points' mass spread by a partition of unity
    assert g["mass"].sum() == pytest.approx(p["mass"].sum(), rel=1e-14)
    assert g["mass"].shape == (len(g["y"]), len(g["x"]))
    # the nodal velocity of the solve: the ice moves south, except on the shores (slip: no
    # normal velocity on the bottom row and the left column)
    heavy = g["mass"] > 0.5 * g["mass"].max()
    assert (g["vy"][1:][heavy[1:]] < 0).all()
    assert (g["vy"][0] == 0).all() and (g["vx"][:, 0] == 0).all()
    old = p["y"].copy()
    sim.step(20)
    assert np.array_equal(p["y"], old)  # arrays read earlier keep their own time
    assert not np.shares_memory(p["y"], sim.points["y"])
    assert (sim.points["y"] < old).mean() > 0.9  # the ice moved south
    assert sim.kinetic_energy > 0 and sim.max_speed > 0 and sim.materials[0].model == "decohesive"


def test_bad_scenes_raise_with_the_cli_message(cli_error, repo, tmp_path):
    for sets in [["grid.cell=-5"], ["time.cfl=2.5"], ["solver.shape=\"cubic\""],
                 ["ice.0.thickness=0.0"], ["grid.cel=5"]]:
        args = ["run"]
        for s in sets:
            args += ["--set", s]
        want = cli_error(*args, "--out", tmp_path / "o")
        with pytest.raises(seaice.InputError) as ex:
            seaice.Simulation(overrides=sets)
        assert str(ex.value) == want, sets
        with pytest.raises(seaice.InputError) as ex:
            seaice.run(overrides=sets, out=tmp_path / "p")
        assert str(ex.value) == want, sets
    # a scene file, and the same scene as text and as a dict
    text = (repo / "mpm" / "schulkes-calc2.toml").read_text().replace("cell = 1250.0",
                                                                       "cell = -1250.0")
    f = tmp_path / "bad.toml"
    f.write_text(text)
    want = cli_error("run", f, "--out", tmp_path / "o")
    with pytest.raises(seaice.InputError) as ex:
        seaice.Simulation(f)
    assert str(ex.value) == want
    with pytest.raises(seaice.InputError) as ex:
        seaice.Simulation(text)
    assert str(ex.value) == want.replace(str(f), "<string>")
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    with pytest.raises(seaice.InputError) as ex:
        seaice.Simulation(tomllib.loads(text))
    assert str(ex.value) == want.replace(str(f), "<dict>")
    with pytest.raises(seaice.InputError) as ex:
        seaice.Simulation(tmp_path / "missing.toml")
    assert str(ex.value) == cli_error("run", tmp_path / "missing.toml")
    sim = seaice.Simulation(overrides=COARSE)
    with pytest.raises(seaice.InputError, match="not before the current time"):
        sim.run_to(-1.0)
    with pytest.raises(seaice.InputError, match="threads = 2000"):
        seaice.Simulation(overrides=COARSE, threads=2000)
    with pytest.raises(seaice.InputError, match=r"key `grid.cell` = None"):
        seaice.Simulation(overrides={"grid.cell": None})


def _interrupt_after(seconds):
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_ctrl_c_stops_between_steps_and_a_run_resumes(tmp_path):
    over = {"grid.cell": 2500.0, "time.end": 20 * 86400.0, "output.times": [20 * 86400.0]}
    sim = seaice.Simulation(overrides=over)
    t = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        sim.step(10**9)
    t.join()
    assert 0 < sim.time < 20 * 86400.0
    before = sim.steps
    sim.step(2)  # the model is whole and goes on
    assert sim.steps == before + 2
    out = tmp_path / "run"
    t = _interrupt_after(0.5)
    with pytest.raises(seaice.Interrupted, match=r"checkpoint written to .*resume"):
        seaice.run(overrides=over, out=out, progress=False)
    t.join()
    assert (out / "checkpoint.bin").exists()
