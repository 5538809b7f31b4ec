"""Measures the Python layer: the per-call overhead of `evaluate` against the same evaluation in
Rust, and `evaluate_many` throughput against `cropdust batch`, in one run, interleaved.

    target/python-venv/bin/python python/bench/overhead.py [--rounds 7]

"The same evaluation in Rust" is the per-design time of `evaluate_many(threads=1)` over many
copies of the design (the batch path: Rust evaluates back to back, the Python cost is paid once
per call); `evaluate`'s overhead is its time per call minus that. Throughput: `evaluate_many`
and `cropdust batch` (a process reading a CSV and writing one, from the shell) on the same
random designs and threads. Prints medians over the rounds; timings on a shared machine are
noisy, so every figure comes with its rounds' range.
"""

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import cropdust

REPO = Path(__file__).resolve().parents[2]


def median_range(xs):
    return statistics.median(xs), min(xs), max(xs)


def per_call(f, k):
    t = time.perf_counter()
    for _ in range(k):
        f()
    return (time.perf_counter() - t) / k


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--cli", default=str(REPO / "target" / "release" / "cropdust"))
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    cases = {
        "tiny (parcel_budget = 1)": (cropdust.Scenario.from_toml("parcel_budget = 1\n"), 2000),
        "seed, default design": (cropdust.Scenario(), 40),
    }
    for name, (s, k) in cases.items():
        d = s.default_design()
        x = np.tile(np.array([d[v] for v in cropdust.VAR_NAMES]), (k, 1))
        py, rust = [], []
        cropdust.evaluate(s, d)
        for _ in range(a.rounds):
            py.append(per_call(lambda: cropdust.evaluate(s, d), k))
            t = time.perf_counter()
            cropdust.evaluate_many(s, x, threads=1)
            rust.append((time.perf_counter() - t) / k)
        (pm, plo, phi), (rm, rlo, rhi) = median_range(py), median_range(rust)
        print(f"{name}: evaluate {pm * 1e6:.2f} us/call ({plo * 1e6:.2f}-{phi * 1e6:.2f}), "
              f"Rust batch path {rm * 1e6:.2f} us/design ({rlo * 1e6:.2f}-{rhi * 1e6:.2f}), "
              f"overhead {(pm - rm) * 1e6:.2f} us/call, ratio {pm / rm:.3f}")

    s = cropdust.Scenario.from_toml("parcel_budget = 2000\n")
    scn = tmp / "budget.toml"
    scn.write_text("parcel_budget = 2000\n")
    rng = np.random.default_rng(1)
    b = s.bounds()
    lo = np.array([b[v][0] for v in cropdust.VAR_NAMES])
    hi = np.array([b[v][1] for v in cropdust.VAR_NAMES])
    x = lo + (hi - lo) * rng.random((400, 13))
    csv = tmp / "designs.csv"
    with open(csv, "w") as f:
        f.write(",".join(cropdust.VAR_NAMES) + "\n")
        for r in x:
            f.write(",".join(repr(float(v)) for v in r) + "\n")
    for threads in (1, 2):
        py, cli = [], []
        for _ in range(a.rounds):
            t = time.perf_counter()
            out = cropdust.evaluate_many(s, x, threads=threads)
            py.append(time.perf_counter() - t)
            t = time.perf_counter()
            subprocess.run([a.cli, "batch", csv, "--scenario", scn, "--threads", str(threads),
                            "-o", tmp / "out.csv"], check=True)
            cli.append(time.perf_counter() - t)
        got = out["pi"].tolist()
        want = [float(np.float32(line.split(",")[-2]))
                for line in (tmp / "out.csv").read_text().splitlines()[1:]]
        assert got == want, "evaluate_many and batch disagree"
        (pm, plo, phi), (cm, clo, chi) = median_range(py), median_range(cli)
        print(f"400 random designs (parcel_budget 2000), {threads} thread(s): evaluate_many "
              f"{len(x) / pm:.0f} designs/s ({pm:.3f} s, {plo:.3f}-{phi:.3f}), cropdust batch "
              f"{len(x) / cm:.0f} designs/s ({cm:.3f} s, {clo:.3f}-{chi:.3f}), "
              f"ratio {cm / pm:.3f} (same Pi bits)")


if __name__ == "__main__":
    main()
