"""cropdust: plans aerial releases of water and agricultural chemicals (MODEL.md).

Scenarios (``Scenario``), one evaluation (``evaluate``, ``landings``), many in parallel
(``evaluate_many``) and the genetic algorithm (``optimize``), with the bits of the ``cropdust``
command. Invalid input raises ``cropdust.Error`` with the CLI's message.
"""

import os
from typing import Any, Callable, Final, Literal, Mapping, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: Final[str]

VAR_NAMES: Final[tuple[str, ...]]
"""The 13 design variables of MODEL.md 4, in array-column order: v_plane, omega_x, omega_y,
omega_z, r_x, r_y, r_z, R, A, T_i, T_f, zeta, v_drop."""

OUTCOME_FIELDS: Final[tuple[str, ...]]
"""The keys of an outcome (``evaluate``) and of ``evaluate_many``'s arrays."""

LANDING_COLUMNS: Final[tuple[str, ...]]
"""The keys of ``landings``' arrays (the columns of ``cropdust simulate --landings``)."""

FATES: Final[tuple[str, ...]]
"""How a parcel's flight ends: "landed", "lost", "truncated", "step_limited"."""

Precision = Literal["f32", "f64"]
"""``"f32"``: the production precision; ``"f64"``: the cross-check precision."""

Design = Mapping[str, float]
"""A design: variables by name (``VAR_NAMES``); variables left out take the values of
``Scenario.default_design()``. A mapping with a ``design`` key holding such a mapping (the JSON
of ``cropdust simulate --json`` or ``best.json``) is read from that key."""

class Error(ValueError):
    """Invalid input (a scenario, design, setting or file). The message is the one line the
    ``cropdust`` command prints for the same input."""

class StopOptimization(Exception):
    """Raise from an ``optimize`` callback to end the run after the current generation:
    ``optimize`` then returns the result so far instead of raising."""

class Outcome(TypedDict):
    """One evaluation's outcome (MODEL.md 5, 7): the ``outcome`` object of
    ``cropdust simulate --json``."""

    n_physical: int
    simulated: int
    weighted: bool
    landed: int
    lost: int
    truncated: int
    step_limited: int
    targets_total: int
    targets_hit: int
    parcels_hit: int
    pi1: float
    pi2: float
    pi: float
    steps: int

class Outcomes(TypedDict):
    """Many evaluations' outcomes, one array element per design."""

    n_physical: npt.NDArray[np.uint64]
    simulated: npt.NDArray[np.uint32]
    weighted: npt.NDArray[np.bool_]
    landed: npt.NDArray[np.uint32]
    lost: npt.NDArray[np.uint32]
    truncated: npt.NDArray[np.uint32]
    step_limited: npt.NDArray[np.uint32]
    targets_total: npt.NDArray[np.uint32]
    targets_hit: npt.NDArray[np.uint32]
    parcels_hit: npt.NDArray[np.uint32]
    pi1: npt.NDArray[np.float64]
    pi2: npt.NDArray[np.float64]
    pi: npt.NDArray[np.float64]
    steps: npt.NDArray[np.uint64]

class Landings(TypedDict):
    """One row per computational parcel, in index order (host/FORMATS.md, landing table)."""

    index: npt.NDArray[np.uint32]
    nozzle: npt.NDArray[np.uint8]
    release_time_s: npt.NDArray[np.float64]
    release_x_m: npt.NDArray[np.float64]
    release_y_m: npt.NDArray[np.float64]
    release_z_m: npt.NDArray[np.float64]
    release_vx_mps: npt.NDArray[np.float64]
    release_vy_mps: npt.NDArray[np.float64]
    release_vz_mps: npt.NDArray[np.float64]
    landing_x_m: npt.NDArray[np.float64]
    landing_y_m: npt.NDArray[np.float64]
    flight_time_s: npt.NDArray[np.float64]
    fate: npt.NDArray[np.str_]
    hit: npt.NDArray[np.bool_]

class Targets(TypedDict):
    """Target points, m."""

    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]

class GenerationRecord(TypedDict):
    """What an ``optimize`` callback receives after each generation."""

    generation: int
    generations: int
    evaluations: int
    best: float
    mean: float
    best_design: dict[str, float]

class OptimizeResult(TypedDict):
    """What ``optimize`` returns."""

    history: dict[str, npt.NDArray[Any]]
    """Arrays per generation keyed by the columns of ``history.csv``: ``generation`` (uint32),
    ``evaluations`` (uint64), ``best``, ``mean``, ``best_<var>``, ``lower_<var>``,
    ``upper_<var>`` (float64)."""
    best: dict[str, float]
    cost: float
    outcome: Outcome
    settings: dict[str, Any]
    evaluations: int
    threads: int
    stopped_early: bool

class Scenario:
    """A scenario: the physics, wind, target field, cost weights, integrator and horizon that
    designs are evaluated on (MODEL.md 1-7; TOML keys in host/FORMATS.md).

    ``Scenario()`` is the built-in ``seed``; ``Scenario("script")`` another built-in (see
    ``Scenario.builtins()``); ``Scenario.from_file(path)`` and ``Scenario.from_toml(text)`` read
    the CLI's TOML format with the CLI's own parser; ``Scenario.load(name_or_path)`` does what
    ``--scenario`` does. Immutable; safe to share between threads.
    """

    def __init__(self, name: str = "seed") -> None:
        """The built-in scenario ``name`` (see ``Scenario.builtins()``)."""
    @staticmethod
    def load(name_or_path: Union[str, os.PathLike[str]]) -> "Scenario":
        """What ``--scenario NAME|FILE`` selects: a built-in name that is not an existing file,
        or a TOML file."""
    @staticmethod
    def from_file(path: Union[str, os.PathLike[str]]) -> "Scenario":
        """Reads a scenario TOML file; a relative ``targets.file`` is read from its folder."""
    @staticmethod
    def from_toml(text: str, source: str = "<string>") -> "Scenario":
        """Parses scenario TOML text; ``source`` names it in messages (and anchors a relative
        ``targets.file``)."""
    @staticmethod
    def builtins() -> dict[str, str]:
        """The built-in scenarios: name -> one-line description."""
    def to_toml(self) -> str:
        """Complete, commented TOML (``cropdust scenario show``); ``from_toml`` reads it back to
        the same scenario."""
    @property
    def source(self) -> str:
        """A built-in name, a file name or ``from_toml``'s source."""
    @property
    def t_total(self) -> float:
        """The duration of the pass ``T``, s."""
    def bounds(self) -> dict[str, tuple[float, float]]:
        """The seed bounds of MODEL.md 4 for this scenario's ``T``: variable -> (lower, upper)."""
    def default_design(self) -> dict[str, float]:
        """The centre of the seed bounds: the CLI's design without ``--design``."""
    def targets(self, *, precision: Precision = "f32") -> Targets:
        """The target field as the evaluator lays it out (``cropdust scenario targets``)."""

def evaluate(
    scenario: Scenario,
    design: Optional[Design] = None,
    /,
    *,
    precision: Precision = "f32",
    **variables: float,
) -> Outcome:
    """Evaluates one design (a mapping and/or keyword arguments; keywords win) and returns its
    outcome. Raises ``Error`` on an invalid design."""

def landings(
    scenario: Scenario,
    design: Optional[Design] = None,
    /,
    *,
    precision: Precision = "f32",
    **variables: float,
) -> Landings:
    """Evaluates one design and returns per-parcel arrays, the values of
    ``cropdust simulate --landings``."""

def evaluate_many(
    scenario: Scenario,
    designs: Union[npt.ArrayLike, Sequence[Design]],
    /,
    *,
    precision: Precision = "f32",
    threads: Optional[int] = None,
    progress: bool = False,
) -> Outcomes:
    """Evaluates an ``(n, 13)`` array (columns in ``VAR_NAMES`` order) or a sequence of design
    mappings in parallel, the interpreter detached; the bits of ``cropdust batch`` for any
    ``threads`` (default: one per core)."""

def optimize(
    scenario: Scenario,
    /,
    *,
    generations: int = 400,
    population: int = 50,
    parents: int = 10,
    children: int = 10,
    new_genes: int = 30,
    readapt_every: int = 20,
    bounds: Optional[Mapping[str, tuple[float, float]]] = None,
    seed: int = 1,
    t_total: Optional[float] = None,
    w1: Optional[float] = None,
    w2: Optional[float] = None,
    parcel_budget: Optional[int] = None,
    threads: int = 0,
    batch_loop: Literal["auto", "baseline", "avx2", "avx512"] = "auto",
    callback: Optional[Callable[[GenerationRecord], object]] = None,
) -> OptimizeResult:
    """Runs the genetic algorithm of MODEL.md 6 (``cropdust optimize`` with the same options;
    the same bits for any ``threads``, 0: one per core). ``callback`` runs after each
    generation; an exception it raises stops the run and propagates, except
    ``StopOptimization``, which returns the result so far."""
