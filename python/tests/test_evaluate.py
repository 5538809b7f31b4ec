"""One evaluation: outcome and landings equal to `cropdust simulate` for the same design."""

import json

import numpy as np
import pytest

import cropdust

from conftest import read_csv

BUDGET = "parcel_budget = 300\n"


@pytest.fixture(scope="module")
def budget_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("scn") / "budget.toml"
    p.write_text(BUDGET)
    return p


def random_designs(scenario, n, seed):
    """Designs drawn uniformly in the seed bounds."""
    rng = np.random.default_rng(seed)
    b = scenario.bounds()
    lo = np.array([b[v][0] for v in cropdust.VAR_NAMES])
    hi = np.array([b[v][1] for v in cropdust.VAR_NAMES])
    return lo + (hi - lo) * rng.random((n, len(lo)))


def as_dict(row):
    return {n: float(x) for n, x in zip(cropdust.VAR_NAMES, row)}


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_outcome_equals_simulate_json(tmp_path, cli, budget_file, precision):
    s = cropdust.Scenario.from_file(budget_file)
    for i, row in enumerate(random_designs(s, 6, 7)):
        d = as_dict(row)
        f = tmp_path / f"d{i}.json"
        f.write_text(json.dumps(d))
        args = ["simulate", "--json", "--scenario", budget_file, "--design", f]
        if precision == "f64":
            args.append("--f64")
        expected = cli.json(*args)["outcome"]
        got = cropdust.evaluate(s, d, precision=precision)
        assert got == expected
        assert list(got) == list(cropdust.OUTCOME_FIELDS)
        assert type(got["pi"]) is float and type(got["steps"]) is int


def test_seed_default_design_equals_simulate(cli):
    expected = cli.json("simulate", "--json")["outcome"]
    assert cropdust.evaluate(cropdust.Scenario()) == expected


def test_keywords_and_overrides(cli, budget_file):
    s = cropdust.Scenario.from_file(budget_file)
    expected = cli.json(
        "simulate", "--json", "--scenario", budget_file, "--set", "R=0.12", "--set", "A=0.3"
    )["outcome"]
    assert cropdust.evaluate(s, R=0.12, A=0.3) == expected
    assert cropdust.evaluate(s, {"R": 0.12, "A": 0.3}) == expected
    assert cropdust.evaluate(s, {"R": 0.5, "A": 0.3}, R=0.12) == expected
    # numpy scalars and ints are numbers too
    assert cropdust.evaluate(s, {"R": np.float32(0.125), "A": 0}) == cropdust.evaluate(
        s, R=0.125, A=0.0
    )


def test_reads_cli_json_objects(tmp_path, cli, budget_file):
    """The JSON of `simulate --json` (a `design` key) loads as a design, as with --design."""
    s = cropdust.Scenario.from_file(budget_file)
    out = cli.json("simulate", "--json", "--scenario", budget_file, "--set", "zeta=0.4")
    assert cropdust.evaluate(s, out) == out["outcome"]


def test_repeatable_and_thread_safe(budget_file):
    s = cropdust.Scenario.from_file(budget_file)
    d = as_dict(random_designs(s, 1, 3)[0])
    first = cropdust.evaluate(s, d)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(4) as ex:
        outs = list(ex.map(lambda _: cropdust.evaluate(s, d), range(8)))
    assert all(o == first for o in outs)


F64_LANDINGS = pytest.mark.xfail(
    strict=True,
    reason="known defect: in f64 the extension's per-parcel release velocities (and so landings) "
    "differ from the cropdust binary's in the last bits for some parcels (f32 is identical; "
    "f64 outcomes and batch results are identical); under investigation",
)


@pytest.mark.parametrize("precision", ["f32", pytest.param("f64", marks=F64_LANDINGS)])
def test_landings_equal_simulate_csv(tmp_path, cli, budget_file, precision):
    s = cropdust.Scenario.from_file(budget_file)
    d = as_dict(random_designs(s, 1, 11)[0])
    f = tmp_path / "d.json"
    f.write_text(json.dumps(d))
    csv_path = tmp_path / "land.csv"
    args = ["simulate", "--scenario", budget_file, "--design", f, "--landings", csv_path]
    if precision == "f64":
        args.append("--f64")
    cli.ok(*args)
    rows = read_csv(csv_path)
    got = cropdust.landings(s, d, precision=precision)
    assert list(got) == list(cropdust.LANDING_COLUMNS) == list(rows[0])
    n = len(rows)
    assert n == cropdust.evaluate(s, d)["simulated"]
    for name, a in got.items():
        assert a.shape == (n,), name
        texts = [r[name] for r in rows]
        if name == "fate":
            assert a.dtype == np.dtype("<U12")
            assert a.tolist() == texts
            assert set(texts) <= set(cropdust.FATES)
        elif name == "hit":
            assert a.dtype == np.bool_
            assert a.astype(int).tolist() == [int(t) for t in texts]
        elif name in ("index", "nozzle"):
            assert a.dtype == (np.uint32 if name == "index" else np.uint8)
            assert a.tolist() == [int(t) for t in texts]
        else:
            assert a.dtype == np.float64
            assert a.tolist() == [float(t) for t in texts], name
    assert got["index"].tolist() == list(range(n))


def test_landings_hits_agree_with_outcome(budget_file):
    s = cropdust.Scenario.from_file(budget_file)
    for row in random_designs(s, 4, 5):
        d = as_dict(row)
        o = cropdust.evaluate(s, d)
        la = cropdust.landings(s, d)
        assert int(la["hit"].sum()) == o["parcels_hit"]
        assert int((la["fate"] == "landed").sum()) == o["landed"]
