"""Measures the planner's Python layer (MODEL.md 11): `release_timing` against the search time
the CLI reports for the same state (`cropdust release-timing --json`'s `seconds`, the search
alone), `replay` of the example logs, and the per-call cost of `Planner.step`.

    target/python-venv/bin/python python/bench/planner.py [--rounds 7]

Prints medians over the rounds with their range (timings on a shared machine are noisy).
"""

import argparse
import json
import math
import statistics
import subprocess
import time
from pathlib import Path

import cropdust

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "host" / "examples"
CLI = REPO / "target" / "release" / "cropdust"

PSI = math.radians(-20.0)
CASES = {
    "shortcut (crosswind crab)": (
        {"heading_deg": -4.0856, "wind_speed": 5.0, "wind_from_deg": 270.0, "delay_on": 0.2},
        ["--heading=-4.0856", "--wind-speed=5", "--wind-from=270", "--delay-on=0.2"],
    ),
    "full (turning, 96 parcels)": (
        {
            "position_ned": (-110.0, 165.0, -150.0),
            "velocity_ned": (70.0 * math.cos(PSI), 70.0 * math.sin(PSI), 0.0),
            "heading_deg": -20.0,
            "rates_frd": (0.0, 0.0, 0.12),
        },
        [
            "--ned-position=-110,165,-150",
            f"--ned-velocity={70.0 * math.cos(PSI)!r},{70.0 * math.sin(PSI)!r},0",
            "--heading=-20",
            "--rates=0,0,0.12",
        ],
    ),
}


def timed(f, k=1):
    t = time.perf_counter()
    for _ in range(k):
        f()
    return (time.perf_counter() - t) / k


def show(label, xs, unit=1e3, suffix="ms"):
    m, lo, hi = statistics.median(xs), min(xs), max(xs)
    print(f"  {label}: {m * unit:.3f} {suffix} (range {lo * unit:.3f} to {hi * unit:.3f})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    for name, (kw, flags) in CASES.items():
        py, cli = [], []
        for _ in range(a.rounds):
            py.append(timed(lambda: cropdust.release_timing(**kw)))
            out = subprocess.run(
                [CLI, "release-timing", "--json", *flags], capture_output=True, check=True
            )
            cli.append(json.loads(out.stdout)["seconds"])
        units = cropdust.release_timing(**kw)["evaluations"]
        print(f"release_timing, {name}, {units} units:")
        show("Python call (set-up, search, dict)", py)
        show("CLI search alone (its `seconds`)", cli)
        show("difference per call", [p - c for p, c in zip(py, cli)])
    for log in ["straight_crosswind.csv", "turning.csv"]:
        xs = [timed(lambda: cropdust.replay(EXAMPLES / log)) for _ in range(a.rounds)]
        print(f"replay {log} (40 rows, 10 units per tick):")
        show("whole log", xs)
        show("per row", [x / 40 for x in xs], unit=1e6, suffix="us")
    # Planner.step(1) on the shortcut pass: the call's cost over the unit's (a hit test per parcel).
    kw = CASES["shortcut (crosswind crab)"][0]
    valve = {"delay_on": kw["delay_on"]}
    state = {k: v for k, v in kw.items() if k != "delay_on"}
    ones, whole = [], []
    for _ in range(a.rounds):
        p = cropdust.Planner(**valve)

        def by_ones():
            p.start(state, warm=False)
            while not p.step(1):
                pass

        def at_once():
            p.start(state, warm=False)
            p.step(1_000_000)

        ones.append(timed(by_ones, 20))
        whole.append(timed(at_once, 20))
    units = cropdust.release_timing(**kw)["evaluations"]
    print(f"Planner, shortcut pass ({units} units):")
    show("start + step(1) until done", ones)
    show("start + one step", whole)
    show("cost per step call", [(o - w) / (units - 1) for o, w in zip(ones, whole)], 1e6, "us")


if __name__ == "__main__":
    main()
