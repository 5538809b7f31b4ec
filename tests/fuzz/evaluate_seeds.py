#!/usr/bin/env python3
"""Writes the seed corpus of the `evaluate` fuzz target (tests/fuzz/corpus/evaluate/seed-*.bin).

The target reads its input as a sequence of choices (tests/fuzz/lib.rs, `core_scenario`,
`core_design`, `evaluate`); this script writes the bytes for named cases in the same order: a
choice in 0..n is one byte (b % n), a raw value is tag 15 and 8 little-endian bytes of an f64, and
a choice left out is 0, the default (so the empty file is the seed scenario with the design at the
centre of the seed bounds). Run it from anywhere; it overwrites only seed-*.bin files.
"""
import math
import os
import struct

SPECIAL = ["nan", "inf", "-inf", 0.0, -0.0, -1.0, 1.0, 1e-30, -1e-30, 1e30, -1e30, "max", "min",
           "min_positive", 5e-324, 3.4e38, 3.5e38, 1.2e-38, 1e-45, "-nan"]


class Enc:
    def __init__(self):
        self.b = bytearray()

    def pick(self, v):
        self.b.append(v)

    def u32(self, v):
        self.b += struct.pack("<I", v)

    def u64(self, v):
        self.b += struct.pack("<Q", v)

    def real(self, v):
        if v is None:
            self.pick(0)  # the default
        elif isinstance(v, str) or (isinstance(v, float) and v != v):
            self.pick(12)
            self.pick(SPECIAL.index(v))
        else:
            self.pick(15)
            self.b += struct.pack("<d", float(v))


DESIGN = ["v_plane", "omega_x", "omega_y", "omega_z", "r_x", "r_y", "r_z", "R", "A", "T_i", "T_f",
          "zeta", "v_drop"]


def encode(mode=0, g=None, rho_a=None, rho_p=None, mu_f=None, wind=(None, None, None),
           log_law=None, count=None, centre=(None, None), radius=None, tseed=None,
           target_radius=None, beta=None, w1=None, w2=None, T=None, octant=False, all_nozzles=False,
           coordinated=False, horizon=None, scheme=None, noise_seed=None, budget=None, steps=None,
           points=None, trace=None, **design):
    e = Enc()
    e.pick(mode)  # mode % 3: both / f32 / f64; (mode / 3) % 2: the tiny evaluator
    for v in (g, rho_a, rho_p, mu_f, *wind):
        e.real(v)
    if log_law is None:
        e.pick(0)
    else:
        e.pick(1)
        for v in log_law:
            e.real(v)
    if count is None:
        e.pick(0)  # 1000
    elif count == 0:
        e.pick(5)
    else:
        e.pick(7)
        e.u32(count)
    for v in (*centre, radius):
        e.real(v)
    if tseed is None:
        e.pick(0)
    else:
        e.pick(3)
        e.u64(tseed)
    for v in (target_radius, beta, w1, w2, T):
        e.real(v)
    e.pick(int(octant))
    e.pick(int(all_nozzles))
    e.pick(int(coordinated))
    if horizon is None:
        e.pick(0)
    elif horizon == "truncate":
        e.pick(2)
    else:
        e.pick(1)
        e.real(horizon)
    if scheme is None:
        e.pick(0)
    elif scheme[0] in ("euler", "rk4"):
        e.pick(1 if scheme[0] == "euler" else 2)
        e.real(scheme[1])
    else:
        e.pick(3)
        for v in scheme[1:]:
            e.real(v)
    if noise_seed is None:
        e.pick(0)
    else:
        e.pick(3)
        e.u64(noise_seed)
    if budget is None:
        e.pick(0)  # Some(8)
    elif budget == "none":
        e.pick(4)
    elif budget == 0:
        e.pick(3)
    else:
        e.pick(5)
        e.u32(budget)
    if steps is None:
        e.pick(0)  # MAX_STEPS
    elif steps == 0:
        e.pick(3)
    else:
        e.pick(1)
        e.u32(steps - 1)
    if points is None:
        e.pick(0)
    else:
        e.pick(3)
        if len(points) == 0:
            e.pick(0)
        elif len(points) == 1025:
            e.pick(1)
        else:
            assert 1 <= len(points) <= 40
            e.pick(2)
            e.pick(len(points) - 1)
        for p in points:
            e.real(p[0])
            e.real(p[1])
    for name in DESIGN:
        e.real(design.get(name))
    if trace is None:
        e.pick(0)
    elif trace == "max":
        e.pick(3)
    else:
        e.pick(1)
        e.pick(trace)
    return bytes(e.b)


CASES = {
    "seed": {},
    "seed-f32-tiny-evaluator": dict(mode=4),
    "seed-f64": dict(mode=2, trace=5),
    "script-octant-truncate": dict(octant=True, horizon="truncate", trace="max"),
    "all-nozzles-coordinated-wind": dict(all_nozzles=True, coordinated=True, wind=(8.0, -3.0, 0.5),
                                         omega_z=1.5),
    "log-law": dict(log_law=(0.4, 0.02, 1.0), r_z=120.0),
    "euler": dict(scheme=("euler", 1e-3), budget=8),
    "rk4-unstable-tiny-droplets": dict(scheme=("rk4", 0.5), R=1e-4),
    "dp54-tiny-tolerance": dict(scheme=("dp54", 1e-12, 1e-12, 1e-6, 0.5), budget=4, steps=500),
    "points": dict(points=[(120.0, 130.0), (125.5, 118.25), (-300.0, 100.0)]),
    "points-empty": dict(points=[]),
    "points-nan": dict(points=[("nan", 1.0)]),
    "points-over-capacity": dict(points=[(0.0, 0.0)] * 1025),
    "targets-zero": dict(count=0),
    "targets-over-capacity": dict(count=1025),
    "targets-f32-overflow": dict(centre=(3.0e38, 3.0e38), radius=3.0e38, count=5),
    "no-budget-small": dict(budget="none", zeta=1e-3, R=0.2),
    "no-budget-huge": dict(budget="none", R=1e-3),
    "budget-zero": dict(budget=0),
    "steps-zero": dict(steps=0),
    "steps-one": dict(steps=1),
    "design-nan": dict(v_drop="nan"),
    "design-inf-radius": dict(R="inf"),
    "design-negative-radius": dict(R=-0.1),
    "design-negative-amplitude": dict(A=-0.1),
    "design-inverted-window": dict(T_i=1.5, T_f=0.3),
    "design-below-ground": dict(r_z=-10.0),
    "design-huge": dict(v_plane=1e300, v_drop=1e300, zeta=1e300),
    "design-f32-overflow": dict(mode=1, v_plane=3.5e38, r_x=-3.5e38),
    "design-tiny-radius": dict(R=5e-324),
    "weights-f32-overflow": dict(mode=1, w1=3.0e38, w2=3.0e38),
    "weights-huge": dict(mode=2, w1=1e308, w2=1e308),
    "physics-nan": dict(mu_f="nan"),
    "physics-zero-gravity": dict(g=0.0, horizon=5.0),
    "physics-huge-gravity": dict(g=1e30),
    "updraft": dict(wind=(0.0, 0.0, 1e6), budget=4),
    "horizon-beyond-limit": dict(horizon=1e7),
    "horizon-limit-tiny-step": dict(horizon=1e6, scheme=("euler", 1e-300), steps=50),
    "T-zero": dict(T=0.0),
    "T-huge": dict(T=1e300),
}

if __name__ == "__main__":
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "evaluate")
    os.makedirs(out, exist_ok=True)
    for name, kw in CASES.items():
        with open(os.path.join(out, f"seed-{name}.bin"), "wb") as f:
            f.write(encode(**kw))
    print(f"{len(CASES)} seeds in {out}")
