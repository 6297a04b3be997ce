"""seaice.point against the CLI's history.csv; inputs as file, TOML text and dict; errors."""

import pytest
import seaice
from conftest import read_csv, same


@pytest.mark.parametrize("name", ["uniaxial-tension", "closing", "pure-shear"])
def test_point_path_equals_the_cli_history_csv(name, repo, cli, tmp_path):
    path = repo / "material-tests" / f"{name}.toml"
    cli("point", path, "--out", tmp_path)
    want = read_csv(tmp_path / "history.csv")
    h = seaice.point(path, as_frame=False)
    assert list(h) == list(want)
    for k in want:
        assert same(h[k], want[k]), k
    assert len(h["time"]) > 1000 and h["F"].max() <= 1e-9


def test_point_from_text_and_dict_and_frame(repo, tmp_path):
    path = repo / "material-tests" / "uniaxial-tension.toml"
    ref = seaice.point(path, as_frame=False)
    text = path.read_text()
    d = {
        "material": seaice.Material.preset("table3"),
        "length": 625.0,
        "leg": [
            {"duration": 1.0, "steps": 500, "strain": {"xx": 5e-4},
             "stress": {"yy": 0.0, "xy": 0.0}},
            {"duration": 1.0, "steps": 1000, "strain": {"xx": 0.2},
             "stress": {"yy": 0.0, "xy": 0.0}},
        ],
    }
    for h in [seaice.point(text, as_frame=False), seaice.point(d, as_frame=False)]:
        assert all(same(h[k], ref[k]) for k in ref)
    pd = pytest.importorskip("pandas")
    df = seaice.point(d, out=tmp_path)
    assert isinstance(df, pd.DataFrame) and df.attrs["length"] == 625.0
    assert same(df["s1"], ref["s1"])
    assert same(read_csv(tmp_path / "history.csv")["sxx"], ref["sxx"])
    assert (tmp_path / "stress-strain.svg").exists()


BAD = {
    "steps0": 'material = "table3"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = 0\n'
              'strain = { xx = 1e-3 }\n',
    "both": 'material = "table3"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = 10\n'
            'strain = { xx = 1e-3 }\nstress = { xx = 0.0 }\n',
    "unknown-key": 'material = "table3"\nlenght = 625.0\n[[leg]]\nduration = 1.0\nsteps = 10\n',
    "syntax": 'material = "table3"\nlength = 625.0\n[[leg]\n',
    "material": 'material = "table9"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = 10\n',
    # a stress target beyond the strength: the mixed control cannot reach it
    "beyond": 'material = "table3"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = 10\n'
              'stress = { xx = 400.0, yy = 0.0, xy = 0.0 }\n',
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_paths_raise_with_the_cli_message(case, cli_error, tmp_path):
    f = tmp_path / f"{case}.toml"
    f.write_text(BAD[case])
    want = cli_error("point", f, "--out", tmp_path / "out")
    err = seaice.RunError if case == "beyond" else seaice.InputError
    with pytest.raises(err) as ex:
        seaice.point(f)
    assert str(ex.value) == want
    # the same text given as a string names `<string>` in place of the file
    with pytest.raises(err) as ex:
        seaice.point(BAD[case])
    assert str(ex.value) == want.replace(str(f), "<string>")


def test_missing_file_raises_the_cli_message(cli_error, tmp_path):
    f = tmp_path / "nope.toml"
    with pytest.raises(seaice.InputError) as ex:
        seaice.point(f)
    assert str(ex.value) == cli_error("point", f)
    with pytest.raises(seaice.InputError, match=r"key `leg.0.steps`"):
        seaice.point({"material": "table3", "length": 625.0,
                      "leg": [{"duration": 1.0, "steps": None}]})
