"""cropdust: plans aerial releases of water and agricultural chemicals (MODEL.md).

Scenarios (``Scenario``), one evaluation (``evaluate``, ``landings``), many in parallel
(``evaluate_many``), the genetic algorithm (``optimize``) and the on-board planner of MODEL.md 11
(``release_timing``, ``replay``, ``Planner``), with the bits of the ``cropdust`` command. Invalid input raises ``cropdust.Error`` with the CLI's message.
"""

import os
from typing import (
    Any,
    Callable,
    Final,
    Literal,
    Mapping,
    Optional,
    Sequence,
    TypedDict,
    Union,
    overload,
)

import numpy as np
import numpy.typing as npt

__version__: Final[str]

VAR_NAMES: Final[tuple[str, ...]]
"""The 13 design variables of MODEL.md 5, in array-column order: v_plane, omega_x, omega_y,
omega_z, r_x, r_y, r_z, R, A, T_i, T_f, zeta, v_drop."""

OUTCOME_FIELDS: Final[tuple[str, ...]]
"""The first keys of an outcome (``evaluate``) and of ``evaluate_many``'s arrays: the
``outcome`` object of ``cropdust simulate --json`` (the outcome columns of ``cropdust batch``)."""

SPRAY_FIELDS: Final[tuple[str, ...]]
"""The keys that follow ``OUTCOME_FIELDS`` in an outcome and in ``evaluate_many``'s arrays: the
``spray`` object of ``cropdust simulate --json`` (MODEL.md 10): volume_released_m3,
volume_on_target_m3, volume_off_target_m3, volume_lost_m3, fraction_on_target,
fraction_off_target, fraction_lost, dv01_m, dv05_m, dv09_m."""

LANDING_COLUMNS: Final[tuple[str, ...]]
"""The keys of ``landings``' arrays (the columns of ``cropdust simulate --landings``)."""

FATES: Final[tuple[str, ...]]
"""How a parcel's flight ends: "landed", "lost", "truncated", "step_limited"."""

LOG_COLUMNS: Final[tuple[str, ...]]
"""The columns of a flight log (``replay``; host/FORMATS.md): timestamp_us, n, e, d, vn, ve,
vd, heading_deg, p, q, r, wind_n, wind_e, wind_d."""

TICK_COLUMNS: Final[tuple[str, ...]]
"""The keys of ``replay``'s arrays (the columns of ``cropdust replay``'s ticks.csv)."""

Precision = Literal["f32", "f64"]
"""``"f32"``: the production precision; ``"f64"``: the cross-check precision."""

Design = Mapping[str, float]
"""A design: variables by name (``VAR_NAMES``, MODEL.md 5); variables left out take the values of
``Scenario.default_design()``. A mapping with a ``design`` key holding such a mapping (the JSON
of ``cropdust simulate --json`` or ``best.json``) is read from that key."""

class Error(ValueError):
    """Invalid input (a scenario, design, setting or file). The message is the one line the
    ``cropdust`` command prints for the same input."""

class StopOptimization(Exception):
    """Raise from an ``optimize`` callback to end the run after the current generation:
    ``optimize`` then returns the result so far instead of raising."""

class Outcome(TypedDict):
    """One evaluation's outcome (MODEL.md 4, 10): the ``outcome`` object of
    ``cropdust simulate --json`` (``OUTCOME_FIELDS``), then its ``spray`` object
    (``SPRAY_FIELDS``): volumes in m^3, fractions of the released volume, diameters in m."""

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
    volume_released_m3: float
    volume_on_target_m3: float
    volume_off_target_m3: float
    volume_lost_m3: float
    fraction_on_target: float
    fraction_off_target: float
    fraction_lost: float
    dv01_m: float
    dv05_m: float
    dv09_m: float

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
    volume_released_m3: npt.NDArray[np.float64]
    volume_on_target_m3: npt.NDArray[np.float64]
    volume_off_target_m3: npt.NDArray[np.float64]
    volume_lost_m3: npt.NDArray[np.float64]
    fraction_on_target: npt.NDArray[np.float64]
    fraction_off_target: npt.NDArray[np.float64]
    fraction_lost: npt.NDArray[np.float64]
    dv01_m: npt.NDArray[np.float64]
    dv05_m: npt.NDArray[np.float64]
    dv09_m: npt.NDArray[np.float64]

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
    radius_m: npt.NDArray[np.float64]
    """The parcel's radius ``R_k`` (MODEL.md 10; the design's ``R`` for ``mono``)."""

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

class Work(TypedDict):
    """A decision's worst-case work, known before its search starts: the ``work`` object of
    ``cropdust release-timing --json``."""

    units: int
    windows: int
    parcels: int
    parcels_integrated: int
    hit_tests: int
    parcel_steps_bound: int

class Plan(TypedDict):
    """A finished search's valve commands and prediction (MODEL.md 11): the ``plan`` object of
    ``cropdust release-timing --json``. Times in microseconds on the flight stack's clock,
    ``T_i``/``T_f`` in seconds after ``t0_us``, positions NED (m)."""

    t0_us: int
    open_us: int
    close_us: int
    T_i: float
    T_f: float
    start_distance_m: float
    end_distance_m: float
    start_ned: list[float]
    end_ned: list[float]
    pi: float
    pi_bits: str
    targets_hit: int
    parcels_on_target: int
    parcels_released: int
    method: Literal["shortcut", "interpolated", "full"]
    evaluations: int
    steps: int

class ReleaseTiming(Plan):
    """What ``release_timing`` returns: the plan and the search's worst-case work."""

    work: Work

class Ticks(TypedDict):
    """One row per log row: the columns of ``cropdust replay``'s ticks.csv. The plan columns
    are the commands in force; before the first search finishes ``method`` is ``""``, the
    integers 0 and the reals NaN."""

    timestamp_us: npt.NDArray[np.uint64]
    started: npt.NDArray[np.bool_]
    done: npt.NDArray[np.bool_]
    evaluations: npt.NDArray[np.uint32]
    method: npt.NDArray[np.str_]
    open_us: npt.NDArray[np.uint64]
    close_us: npt.NDArray[np.uint64]
    T_i: npt.NDArray[np.float64]
    T_f: npt.NDArray[np.float64]
    pi: npt.NDArray[np.float64]
    targets_hit: npt.NDArray[np.uint32]
    start_n: npt.NDArray[np.float64]
    start_e: npt.NDArray[np.float64]
    end_n: npt.NDArray[np.float64]
    end_e: npt.NDArray[np.float64]

Vec3 = Union[Sequence[float], npt.NDArray[np.floating[Any]]]
"""Three numbers: a tuple, list or NumPy array."""

class FlightState(TypedDict, total=False):
    """A flight-stack state (MODEL.md 11), as ``Planner.start`` takes it; ``release_timing``'s
    keywords of the same names. Defaults: the built-in pass flown north."""

    timestamp_us: int
    position_ned: Vec3
    velocity_ned: Vec3
    heading_deg: float
    rates_frd: Vec3
    wind_ned: Vec3
    wind_speed: float
    wind_from_deg: float

class Scenario:
    """A scenario: the physics, wind, target field, cost weights, integrator and horizon that
    designs are evaluated on (MODEL.md 1-7; TOML keys in host/FORMATS.md).

    ``Scenario()`` is the built-in ``seed``; ``Scenario("script")`` another built-in (see
    ``Scenario.builtins()``); ``Scenario.from_file(path)`` and ``Scenario.from_toml(text)`` read
    the CLI's TOML format with the CLI's own parser; ``Scenario.load(name_or_path)`` does what
    ``--scenario`` does. Immutable; safe to share between threads.
    """

    def __init__(self, name: str = "seed") -> None:
        """The built-in scenario ``name`` (see ``Scenario.builtins()``), with its target points
        where it lists them (the ``drone``'s plant grid), as ``--scenario NAME``."""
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
    @property
    def spectrum(self) -> str:
        """The radius spectrum's name (MODEL.md 10), ``cropdust simulate --json``'s
        ``spectrum``: ``"mono"``, ``"lognormal (gsd 1.5)"``, ``"table (N classes)"``."""
    def bounds(self) -> dict[str, tuple[float, float]]:
        """The design bounds, variable -> (lower, upper): the drone's (MODEL.md 8) for the
        built-in ``drone``, the seed bounds of MODEL.md 5 for this scenario's ``T`` otherwise
        (what ``cropdust optimize`` searches without ``--bound``)."""
    def default_design(self) -> dict[str, float]:
        """The centre of ``bounds()``: ``cropdust simulate``'s design without ``--design``."""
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
    outcome: ``cropdust simulate --json``'s ``outcome`` and ``spray`` objects in one dict.
    Raises ``Error`` on an invalid design."""

@overload
def landings(
    scenario: Scenario,
    design: Optional[Design] = None,
    /,
    *,
    precision: Precision = "f32",
    structured: Literal[False] = False,
    **variables: float,
) -> Landings:
    """Evaluates one design and returns per-parcel arrays (``LANDING_COLUMNS``, the parcel's
    radius included), the values of ``cropdust simulate --landings``."""
@overload
def landings(
    scenario: Scenario,
    design: Optional[Design] = None,
    /,
    *,
    precision: Precision = "f32",
    structured: Literal[True],
    **variables: float,
) -> npt.NDArray[np.void]:
    """The same columns as one structured array (fields ``LANDING_COLUMNS``)."""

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
    mappings in parallel, the interpreter detached; arrays keyed by ``OUTCOME_FIELDS`` and
    ``SPRAY_FIELDS`` with ``evaluate``'s values, the bits of ``cropdust batch`` for any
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

def release_timing(
    scenario: Optional[Scenario] = None,
    /,
    *,
    timestamp_us: int = 0,
    position_ned: Vec3 = (-40.0, 125.0, -150.0),
    velocity_ned: Vec3 = (70.0, 0.0, 0.0),
    heading_deg: float = 0.0,
    rates_frd: Vec3 = (0.0, 0.0, 0.0),
    wind_ned: Optional[Vec3] = None,
    wind_speed: Optional[float] = None,
    wind_from_deg: Optional[float] = None,
    delay_on: float = 0.0,
    delay_off: float = 0.0,
    ground_down: float = 0.0,
    budget: Optional[int] = None,
    R: float = 0.1,
    A: float = 0.25,
    zeta: float = 35.0,
    v_drop: float = 250.0,
) -> ReleaseTiming:
    """The on-board release-window decision from a flight-stack state (MODEL.md 11): the
    ``plan`` and ``work`` of ``cropdust release-timing --json`` with the same options, the same
    bits. The wind is ``wind_ned`` (blowing to) or ``wind_speed`` with ``wind_from_deg`` (a
    meteorological report). ``budget``: the parcel budget (default: the scenario's, else 96).
    The sprayer (MODEL.md 3): ``R`` (parcel radius, m, > 0), ``A`` (amplitude, >= 0), ``zeta``
    (drop rate, m^3/s, >= 0), ``v_drop`` (drop velocity, m/s, >= 0): the CLI's ``--radius``,
    ``--amplitude``, ``--zeta``, ``--v-drop``, in ``f32``. Raises ``Error`` naming the argument
    (not finite, below the ground, delays longer than the pass, a sprayer value out of range,
    wrong shapes)."""

def replay(
    log: Union[str, os.PathLike[str], npt.ArrayLike, Mapping[str, npt.ArrayLike]],
    evals_per_tick: int = 10,
    *,
    scenario: Optional[Scenario] = None,
    delay_on: float = 0.0,
    delay_off: float = 0.0,
    ground_down: float = 0.0,
) -> Ticks:
    """Re-plans a flight log tick by tick (``cropdust replay``, the same bits): a CSV path, an
    ``(n, 14)`` array or rows in ``LOG_COLUMNS`` order, or a mapping of those columns (or a
    structured array with those fields). At most ``evals_per_tick`` units of work per row. A
    row's state is checked only when a search starts from it (rows that arrive while a search
    runs are not used), as in ``cropdust replay``."""

class Planner:
    """The on-board planner as a bounded-step search (MODEL.md 11): ``start(state)``, then
    ``step(n)`` until it returns ``True``; ``plan`` is the last finished plan. Any split of the
    steps gives ``release_timing``'s plan; ``warm=True`` starts from the last plan's window
    shifted by the elapsed time, as ``cropdust replay`` re-plans."""

    def __init__(
        self,
        scenario: Optional[Scenario] = None,
        /,
        *,
        delay_on: float = 0.0,
        delay_off: float = 0.0,
        ground_down: float = 0.0,
        budget: Optional[int] = None,
        R: float = 0.1,
        A: float = 0.25,
        zeta: float = 35.0,
        v_drop: float = 250.0,
    ) -> None:
        """A planner for the built-in pass (or ``scenario``'s) with the valve, ground, budget
        and sprayer given, as for ``release_timing``; no search yet."""
    def start(
        self,
        state: Optional[FlightState] = None,
        /,
        *,
        warm: bool = True,
        **fields: Any,
    ) -> Work:
        """Starts a new search from a state (a mapping and/or keywords; keywords win),
        dropping one in progress. Returns its worst-case work."""
    def step(self, max_evaluations: int) -> bool:
        """At most ``max_evaluations`` (>= 1) units of work; ``True`` when the search is done."""
    @property
    def plan(self) -> Optional[Plan]:
        """The last finished plan, or ``None``."""
    @property
    def done(self) -> bool:
        """``True`` when a search was started and is done."""
    @property
    def evaluations(self) -> int:
        """Units of work the current search has done."""
    @property
    def best(self) -> Optional[dict[str, float]]:
        """The current search's best window so far: ``T_i``, ``T_f``, ``pi``."""
    @property
    def work(self) -> Optional[Work]:
        """The current search's worst-case work."""
