"""The aircraft's geometry comes through the scenario TOML (MODEL.md 2, 3; host/FORMATS.md
`[aircraft]`): parcels leave their nozzles' tips in the documented order, `to_toml` round-trips
the table, the built-in drone has its boom, and a bad nozzle raises the CLI's message."""

import json

import pytest

import cropdust

from conftest import read_csv

BOOM = """parcel_budget = 60
[aircraft]
body = [[0.0, 0.0, 0.0], [-1.0, 0.0, -0.5], [1.0, 0.0, -0.5]]
lines = [[1, 2]]

[[aircraft.nozzle]]
root = [-0.5, 0.0, -0.5]
tip = [-0.5, 0.0, -0.6]

[[aircraft.nozzle]]
root = [0.0, 0.0, -0.5]
tip = [0.0, 0.0, -0.6]
spray = false

[[aircraft.nozzle]]
root = [0.5, 0.0, -0.5]
tip = [0.5, 0.0, -0.6]
share = 2
"""

# The seed's best design (the GA's result on the seed, MODEL.md 6).
BEST_BY_NAME = {
    "v_plane": 151.2445526123047,
    "omega_x": -0.5175546407699585,
    "omega_y": -0.2527734041213989,
    "omega_z": -0.5527640581130981,
    "r_x": 99.88851928710938,
    "r_y": -28.58159637451172,
    "r_z": 203.21641540527344,
    "R": 0.14494073390960693,
    "A": 0.28421464562416077,
    "T_i": 0.17405717074871063,
    "T_f": 0.8648556470870972,
    "zeta": 27.961061477661133,
    "v_drop": 238.57725524902344,
}


def test_boom_nozzles_release_from_their_tips(tmp_path, cli):
    s = cropdust.Scenario.from_toml(BOOM, "boom.toml")
    d = s.default_design()
    d.update({"omega_x": 0.0, "omega_y": 0.0, "omega_z": 0.0})
    # The package's scenario, written back as TOML, is what the CLI simulates: its landings
    # show each parcel's nozzle and release point.
    f = tmp_path / "boom.toml"
    f.write_text(s.to_toml())
    dj = tmp_path / "d.json"
    dj.write_text(json.dumps(d))
    out = tmp_path / "land.csv"
    cli.ok("simulate", "--scenario", f, "--design", dj, "--landings", out, "--f64")
    rows = read_csv(out)
    n = len(rows)
    assert n == 60 == cropdust.evaluate(s, d, precision="f64")["simulated"]
    # Shares 1 (off) 2: smooth weighted round robin over 3 parcels gives 2, 0, 2.
    cycle = [2, 0, 2]
    assert [int(r["nozzle"]) for r in rows] == [cycle[k % 3] for k in range(n)]
    tip_x = {0: -0.5, 2: 0.5}
    for r in rows:
        t = float(r["release_time_s"])
        assert float(r["release_x_m"]) == pytest.approx(d["r_x"] + tip_x[int(r["nozzle"])], abs=1e-9)
        assert float(r["release_y_m"]) == pytest.approx(d["r_y"] + d["v_plane"] * t, abs=1e-9)
        assert float(r["release_z_m"]) == pytest.approx(d["r_z"] - 0.6, abs=1e-9)
    # The geometry changes the package's own evaluation: on the seed's best design the seed's
    # aircraft releases from its centre nozzle 2 m down, the boom from its two tips (another
    # Pi), and the package agrees with the CLI on the boom.
    best = {k: BEST_BY_NAME[k] for k in d}
    seed = cropdust.Scenario.from_toml("parcel_budget = 60\n", "seed.toml")
    pi_boom = cropdust.evaluate(s, best, precision="f64")["pi"]
    pi_seed = cropdust.evaluate(seed, best, precision="f64")["pi"]
    assert pi_seed < 1.0 and pi_boom != pi_seed, (pi_boom, pi_seed)
    bj = tmp_path / "best.json"
    bj.write_text(json.dumps(best))
    got = cli.json("simulate", "--scenario", f, "--design", bj, "--f64", "--json")
    assert got["outcome"]["pi"] == pi_boom


def test_aircraft_table_round_trips_and_drone_has_its_boom(cli):
    s = cropdust.Scenario.from_toml(BOOM, "boom.toml")
    text = s.to_toml()
    assert "[[aircraft.nozzle]]" in text and "share = 2" in text
    again = cropdust.Scenario.from_toml(text, "again.toml")
    assert again.to_toml().splitlines()[1:] == text.splitlines()[1:]
    drone = cropdust.Scenario("drone").to_toml()
    shown = cli.ok("scenario", "show", "drone")
    assert drone.count("[[aircraft.nozzle]]") == 4 == shown.count("[[aircraft.nozzle]]")
    part = lambda t: t[t.index("[aircraft]") : t.index("[physics]")]
    assert part(drone) == part(shown)


def test_bad_nozzle_raises_the_clis_message(tmp_path, cli):
    bad = BOOM.replace("tip = [0.5, 0.0, -0.6]", "tip = [0.5, 0.0, -0.5]")
    p = tmp_path / "bad.toml"
    p.write_text(bad)
    with pytest.raises(cropdust.Error) as e:
        cropdust.Scenario.from_file(p)
    msg = str(e.value)
    assert "aircraft.nozzle[2].tip must be at least 0.001 m from the root" in msg
    assert "\n" not in msg
    assert msg == cli.error("scenario", "show", p)
