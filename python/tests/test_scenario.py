"""Scenarios: built-ins, TOML files and text read by the CLI's parser, to_toml, targets."""

import pytest

import cropdust

from conftest import read_csv_text


def test_builtins_match_the_cli(cli):
    listed = [line.split()[0] for line in cli.ok("scenario", "list").splitlines()]
    assert list(cropdust.Scenario.builtins()) == listed
    for name in listed:
        s = cropdust.Scenario(name)
        assert s.source == name
        assert s.to_toml() == cli.ok("scenario", "show", name)
        assert cropdust.Scenario.load(name).to_toml() == s.to_toml()


def test_default_is_seed():
    assert cropdust.Scenario().to_toml() == cropdust.Scenario("seed").to_toml()


def test_toml_round_trip(tmp_path, cli):
    text = "base = \"script\"\nbeta = 10\nparcel_budget = 123\n[wind]\nx = 1.5\n"
    s = cropdust.Scenario.from_toml(text)
    again = cropdust.Scenario.from_toml(s.to_toml())
    assert again.to_toml().splitlines()[1:] == s.to_toml().splitlines()[1:]
    p = tmp_path / "my.toml"
    p.write_text(text)
    f = cropdust.Scenario.from_file(p)
    assert f.source == str(p)
    assert f.to_toml() == cli.ok("scenario", "show", p)
    assert cropdust.Scenario.load(str(p)).to_toml() == f.to_toml()


def test_explicit_points_and_targets(tmp_path, cli):
    p = tmp_path / "pts.toml"
    p.write_text("[targets]\npoints = [[1.0, 2.0], [3.5, -4.25], [0.1, 0.2]]\n")
    s = cropdust.Scenario.from_file(p)
    t = s.targets()
    rows = read_csv_text(cli.ok("scenario", "targets", "--scenario", p))
    assert t["x_m"].dtype.name == "float64" and t["x_m"].shape == (3,)
    assert [float(r["x_m"]) for r in rows] == t["x_m"].tolist()
    assert [float(r["y_m"]) for r in rows] == t["y_m"].tolist()


@pytest.mark.parametrize("name", ["seed", "drone"])
def test_builtin_targets_equal_the_cli(cli, name):
    """The seed's disk and the drone's plant grid (MODEL.md 8), as the CLI lays them out."""
    t = cropdust.Scenario(name).targets()
    rows = read_csv_text(cli.ok("scenario", "targets", "--scenario", name))
    assert len(rows) == len(t["x_m"]) > 0
    assert [float(r["x_m"]) for r in rows] == t["x_m"].tolist()
    assert [float(r["y_m"]) for r in rows] == t["y_m"].tolist()
    t64 = cropdust.Scenario(name).targets(precision="f64")
    assert len(t64["x_m"]) == len(t["x_m"])


def test_bounds_and_default_design(cli):
    s = cropdust.Scenario()
    b = s.bounds()
    assert list(b) == list(cropdust.VAR_NAMES)
    d = s.default_design()
    for n in cropdust.VAR_NAMES:
        lo, hi = b[n]
        assert d[n] == pytest.approx((lo + hi) / 2)
    out = cli.json("simulate", "--json")
    assert out["design"] == d
    assert s.t_total == 2.5


BAD_FILES = [
    "bta = 3.0\n",
    "[physics]\nmu_f = -1.0\n",
    "beta = nan\n",
    "[scheme]\nkind = \"rk4\"\n",
    "[scheme]\nkind = \"dp54\"\ndt = 0.1\n",
    "noise = \"gaussian\"\n",
    "[targets]\nkind = \"points\"\npoints = []\n",
    "base = \"nope\"\n",
    "w1 = 1e308\nw2 = 1e308\n",
    "[targets]\ncount = 0\n",
    "[targets]\ncount = 1000000\n",
    "[wind.log_law]\nu_star = 0.3\nz0 = 0.0\ndirection = 0.0\n",
    "T = \"long\"\n",
    "[targets]\nfile = \"missing.csv\"\n",
    "not toml at all [",
]


@pytest.mark.parametrize("text", BAD_FILES)
def test_errors_are_the_cli_line(tmp_path, cli, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    expected = cli.error("simulate", "--json", "--scenario", p, cwd=tmp_path)
    with pytest.raises(cropdust.Error) as e:
        cropdust.Scenario.from_file(p)
    assert str(e.value) == expected
    assert isinstance(e.value, ValueError)
    with pytest.raises(cropdust.Error) as e:
        cropdust.Scenario.from_toml(text, source=str(p))
    assert str(e.value) == expected


def test_missing_file_and_unknown_builtin(tmp_path, cli):
    p = tmp_path / "nope.toml"
    expected = cli.error("scenario", "show", p)
    with pytest.raises(cropdust.Error) as e:
        cropdust.Scenario.load(p)
    assert str(e.value) == expected
    with pytest.raises(cropdust.Error, match="not a built-in scenario"):
        cropdust.Scenario("nope")
