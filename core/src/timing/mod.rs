//! On-board release-timing optimisation (MODEL.md 5 and 11): given the aircraft's state, the sprayer's
//! settings, the wind and the target field, choose the release window `(T_i, T_f)` that
//! minimises `Pi` over the pass, with the core's compact GA ([`crate::ga`]) and evaluator and a
//! fixed parcel budget ([`Scenario::parcel_budget`]). The same code runs on the host
//! (`cropdust release-timing`) and on the Cortex-M firmware (`firmware-sim/`).
//!
//! One decision, all at once (the firmware's reference decision; for bounded steps per
//! control-loop tick see [`tick`] and the crate docs' "Planning on a flight computer"):
//!
//! ```
//! use cropdust_core::timing::{Method, Onboard, Pass, onboard_decision};
//!
//! let pass = Pass::<f32>::builtin(); // straight and level over the seed field, no wind
//! let mut planner = Box::new(Onboard::EMPTY);
//! planner.init(&pass)?;
//! let d = onboard_decision(&mut planner, &pass)?;
//! assert_eq!(d.method, Method::Shortcut); // exact here: see "The fan shortcut" below
//! assert!(0.0 <= d.t_i && d.t_i <= d.t_f && d.t_f <= pass.scenario.t_total);
//! assert!(d.pi < 2.0);
//! # Ok::<(), cropdust_core::Error>(())
//! ```
//!
//! # The problem
//!
//! A [`Pass`] is a scenario plus a [`State`] at the start of the pass (time 0: position,
//! velocity, angular velocity) and a [`Sprayer`] (`R`, `A`, `zeta`, `v_drop`). It becomes the
//! design of MODEL.md 5 with `T_i` and `T_f` free, both searched in `[delay_on, T]` (`T` the
//! scenario's pass duration, `delay_on` the [`Valve`]'s opening delay, 0 for the built-in pass). A gene's two times in increasing order are the window, so a gene and its
//! mirror image mean the same window and no part of the box is wasted on empty ones. The rate
//! `zeta` is not searched: under a parcel budget `M < N` the scores count `M` weighted parcels,
//! so `Pi` does not depend on `zeta`, and with every parcel simulated a higher rate only adds
//! parcels to the same landing distribution (`T_h` can only grow, `P_h / P_tot` stays put).
//!
//! # The fan shortcut, and when it is exact
//!
//! The claim: parcel `j`'s landing point *relative to where it was released* does not depend
//! on its release time `t` whenever (a) every parcel leaves from the same height with the same
//! velocity whatever `t`, (b) the wind depends on height alone, and (c) every parcel is followed
//! until it lands.
//!
//! Proof. The motion of MODEL.md 1 is `dv/dt = g + D(v_f(z) - v)`, `dr/dt = v`, with `D` the
//! drag (a function of the relative velocity only) and `v_f` the wind. Under (b) the right-hand
//! side depends on `v` and `z` only, never on `x`, `y` or the absolute time: the system is
//! autonomous and invariant under horizontal translation. A uniform wind and MODEL.md 1's
//! log-law boundary layer `v_f(z) = c + (u_star / 0.41) ln(max(z, z0) / z0) e` both are
//! (`crate::wind`: `v_f` a function of `z` alone). So `(v(s), z(s))` over the flight time `s`
//! solves an initial-value problem fixed by `(v(0), z(0))`, and `x(s) - x(0)` (the integral of
//! `v_x`), likewise `y`, depends only on `(v(0), z(0))`. Under (a) those are the same for every
//! release time; the landing time (the first `s` with `z(s) = 0`) is therefore the same, and so
//! is the displacement at landing. (c) is needed because the `Truncate` horizon stops parcel
//! `j` at `T - t_j`, which depends on the window. (a) holds in straight, level flight
//! (`omega = 0`: the body does not turn; the centre moves at the constant
//! `v_c = (v_side, v_plane, 0)`, a crab allowed, no climb): every parcel leaves the same nozzle
//! offset at the same height in the same nozzle direction, with velocity `v_c + v_drop n_j`,
//! where `n_j` depends only on the parcel's index `j` (its noise draw, MODEL.md 7). Then parcel
//! `j` released at `t` lands at `L_j + v_c t` (horizontal part), `L_j` the same for every
//! window.
//!
//! So a decision simulates one fan of parcels ([`Planner::simulate_fan`]: the window `[0, T]`
//! under the budget, indices `0..M`; a window inside `[0, T]` never holds more parcels, so its
//! parcels are a prefix of these), stores `L_j`, and then scores each candidate window with one
//! hit test per parcel and no integration. This is exact in exact arithmetic.
//!
//! In floating point it holds to the rounding of the horizontal coordinates. The integrator
//! never reads `x` or `y`: its stages, its step-size control (the error estimate is built from
//! stage velocities times the step, never from positions) and the ground event use `v` and `z`
//! only, and `z(0)` and `v(0)` have the same bits for every release time (the centre's height
//! `r_z + 0 t` is exactly `r_z`). So the step sequence, `z(s)` and `v(s)` are bit for bit the
//! same for every release time, in a uniform and in a log-law wind alike; the only difference
//! from a full evaluation is that the evaluator adds the same increments to a different
//! starting point `x(0)`, `y(0)`, which rounds differently: about one ulp of the coordinates
//! per step (1e-5 m in `f32` at 100 m, a few 1e-5 m over a flight). That can flip a hit only
//! for a parcel that close to the edge of a hit circle; the tests
//! `shortcut_matches_full_evaluation` (uniform wind, one and three nozzles) and
//! `shortcut_is_exact_in_a_log_law_wind` find the two equal on every window of a sweep.
//!
//! # Turning and climbing flight: the interpolated method
//!
//! When the release state changes with the release time (a rotating body or a climb) the
//! shortcut does not apply, but parcel `j`'s landing point is still a smooth function
//! `L_j(t)` of its release time alone: its noise draw, nozzle and radius depend on `j` only
//! (MODEL.md 7 and 10), its release position and velocity are the rigid motion of MODEL.md 2
//! at `t`, and under the `Follow` horizon its flight does not depend on the window. The
//! [`Method::Interpolated`] scoring samples `L_j` at `K` = [`FastPath::knots`] release times
//! `tau_k = delay_on + k h`, `h = (T - delay_on) / (K - 1)` (one *knot fan* per knot: all `M`
//! parcels released within `h / 64` after `tau_k`, parcel `j` at `tau_k + delta_j`,
//! `delta_j = j h / (64 M)`, integrated once by the evaluator), and scores a candidate window
//! by evaluating, for each of its parcels, the cubic Lagrange interpolant of its own four
//! nearest samples (spaced by `h`, shifted by `delta_j`) at its release time `t_j`, then one
//! hit test. No integration per candidate. Under a parcel budget a window is scored with up to
//! [`RELEASE_SAMPLES`]` M` release times rather than `M` (see "Quality under the parcel
//! budget" below): sample `i` at the window's `i`-th release time is knot-fan parcel
//! `i mod M`, interpolated the same way.
//!
//! The error of a cubic interpolant is at most `max |d^4 L_j / dt^4| h^4 / 24` (times `9/16`
//! on inner intervals). `L_j` is dominated by the centre's motion (linear in straight flight,
//! a circular arc of speed `v` in a coordinated turn, whose fourth derivative is
//! `v omega^3`) and the turning of the release velocity; for the default of [`ONBOARD_KNOTS`]
//! knots over the 2.5 s pass and `|omega| <= 0.3 rad/s` at 70 m/s that is centimetres.
//! Measured against full evaluation (test `interpolated_landings_are_within_the_bound`: every
//! parcel of a sweep of windows, for turning, rolling and climbing passes, with and without
//! wind), the landing points agree within [`INTERPOLATION_BOUND`] metres. A window's `Pi` can
//! then differ from the full method's only by parcels within that distance of the edge of a
//! hit circle (radius `beta R + R_t`, 5 m for the built-in pass). A parcel that does not land
//! (lost, step-limited) at one of its four samples is scored as a miss. The `Truncate` horizon
//! (a parcel's flight depends on the window) and `knots = 0` fall back to full evaluation
//! ([`Method::Full`]: all `M` parcels integrated per candidate).
//!
//! Cost: `K` knot fans (`K M` parcels integrated; each knot fan counts as [`KNOT_UNITS`] units
//! of bounded work, [`search`]) and per candidate up to [`RELEASE_SAMPLES`]` M` interpolations
//! and hit tests, against `M` parcels integrated per candidate by the full method.
//!
//! # Quality under the parcel budget (MODEL.md 4, 7 and 11)
//!
//! The quality goal compares the on-board window's every-parcel `Pi` with the best window a
//! large-budget host search finds (`release-timing --quality`, test
//! `turning_and_climbing_passes_meet_the_0_02_bar` in tests/timing_quality.rs: the median gap
//! over GA seeds 1..=20 within 0.02). With `M` = 96 parcels per window, scored by the full or the
//! interpolated method alike, three of the five turning and climbing passes missed it. What
//! limits it is the budget, not the search: `Pi` under a budget counts `T_h` (MODEL.md 4) from
//! `M` landing points, and 96 discs of radius `beta R + R_t` cover much less of the field than
//! the thousands of physical parcels of the same window, so the budgeted cost is a biased
//! estimate whose minimum lies elsewhere (on the coordinated -0.3 rad/s turn: a 0.08 s window).
//! Measured on the host (the GA on the budgeted interpolated cost; every window then
//! evaluated with every parcel; gap to the reference, median over the 20 seeds):
//!
//! | pass | 88 windows | 172 | 340 | best of a 0.02 s grid of all windows |
//! |---|---|---|---|---|
//! | omega_z -0.3, coordinated | 0.0821 | 0.0932 | 0.0853 | 0.0909 |
//! | omega (0.1, -0.1, 0.3) | 0.0435 | 0.0286 | 0.0350 | 0.0194 |
//! | climb 2 m/s | 0.0209 | 0.0183 | 0.0196 | 0.0125 |
//!
//! The GA finds the budgeted optimum (its budgeted cost 0.004 to 0.008 above the grid's best
//! in the median), and four times the windows, or the exhaustive grid, does not close the gap: no
//! local refinement after the GA could, and the warm start only seeds one gene. More parcels
//! do (with 512 parcels per window every median is within 0.012), but by the full method or
//! by knot fans of 512 parcels that is five times the integration, and a knot fan of 512
//! parcels is about 6 M instructions on the Cortex-M4F, beyond one 5 Hz tick.
//!
//! The interpolated method gets the coverage without the integration: `L_j(t)` is known for
//! every release time, so a window is scored with [`RELEASE_SAMPLES`]` M` release times (its
//! physical parcels when it has fewer), the `i`-th released at `T_i + i (T_f - T_i) / (4 M)`
//! and landing where knot-fan parcel `i mod M` (its noise draw and nozzle, MODEL.md 7 and 10:
//! common random numbers still) lands when released then. Each sample is within the
//! interpolation bound of a real parcel's landing; the cost is `4 M` interpolations and hit
//! tests per window, the knot fans unchanged (`M` = 96 parcels each). Measured (same check,
//! 88 windows; gap median / max / seeds within 0.02, before and after):
//!
//! | pass | `M` release times | `4 M` release times |
//! |---|---|---|
//! | omega_z 0.05 | 0.0117 / 0.1712 / 17 | 0.0125 / 0.0182 / 20 |
//! | omega_z 0.3 | 0.0162 / 0.1289 / 11 | 0.0076 / 0.0279 / 18 |
//! | omega_z -0.3, coordinated | 0.0821 / 0.1935 / 0 | 0.0074 / 0.0155 / 20 |
//! | omega (0.1, -0.1, 0.3) | 0.0435 / 0.1442 / 1 | 0.0138 / 0.0371 / 15 |
//! | climb 2 m/s | 0.0209 / 0.1700 / 10 | 0.0076 / 0.0199 / 20 |
//!
//! With 256 release times (2.7 `M`) the (0.1, -0.1, 0.3) pass stayed at 0.0201; 512 (5.3 `M`)
//! was no better than 384 (medians 0.0075 to 0.0157) for a third more work; knot fans of 128
//! parcels did not help either; 172 windows with `4 M` release times lowered the worst gaps (at
//! most 0.031) for twice the work, which the goal does not need. The shortcut (straight flight) keeps `M` release times: its decision is unchanged bit
//! for bit (its gap 0.008 already meets the goal), and the full method integrates what it
//! scores, so it stays at `M`.
//!
//! # Small rates: the dead-band
//!
//! A flight computer never reports rates of exactly zero: a gyro in level flight reads a few
//! mrad/s. With [`FastPath::rate_dead_band`] (rad/s) and [`FastPath::climb_dead_band`] (m/s),
//! each component of `omega` whose magnitude is at most the rate dead-band, and a vertical
//! velocity whose magnitude is at most the climb dead-band, count as zero ([`Pass::snapped`]):
//! the search plans the snapped pass, so that straight flight with gyro noise takes the exact
//! shortcut. The price is the landing error of ignoring the rate, measured against full
//! evaluation of the unsnapped pass (test `dead_band_landing_error`: the built-in pass, every
//! parcel of the whole pass, the worst landing point):
//!
//! | snapped | worst landing error |
//! |---|---|
//! | yaw rate 1e-4 / 1e-3 / 1e-2 rad/s | 0.0016 / 0.015 / 0.15 m |
//! | roll rate 1e-4 / 1e-3 rad/s | 0.044 / 0.44 m |
//! | pitch rate 1e-4 / 1e-3 rad/s | 0.047 / 0.47 m |
//! | climb 0.01 / 0.1 m/s | 0.014 / 0.14 m |
//!
//! The error grows linearly with the rate; roll and pitch cost 30 times more than yaw (they
//! tilt the nozzle, and with it the 250 m/s drop velocity). The defaults
//! ([`FastPath::onboard`]): a rate dead-band of `1e-4` rad/s and a climb dead-band of `0.01`
//! m/s, the largest round values whose error stays within [`INTERPOLATION_BOUND`] (1 % of the
//! built-in pass's 5 m hit radius, the interpolated method's own bound). Rates above the band
//! take the interpolated method, which costs a few knot fans more than the shortcut, so a
//! wider band would buy little speed for its error.
//!
//! # Memory
//!
//! A [`Planner`] holds only the target field (`32 C` targets, `G` grid cells); it is a constant
//! ([`Planner::EMPTY`]) filled in place ([`Planner::init`]), so firmware keeps it in static
//! memory. A decision adds, on the stack, an evaluator of `B` lanes with a one-target field of
//! its own (the planner scores every parcel against its own field, so the evaluator's is never
//! used) and the GA; the fan is the caller's buffer of one `[R; 2]` per parcel. No heap, no
//! panics: every failure is an [`Error`].
//!
//! # Flight stacks, valves and bounded work (MODEL.md 11)
//!
//! [`state`]: the flight stack's NED state ([`FlightState`]) and the one conversion into the
//! model frame ([`FlightState::to_model`], [`Pass::at`]); landings are turned into the field
//! frame for their hit tests, so the field is laid out once for every heading.
//! [`search`]: the decision as a resumable search ([`SearchState`], [`Search`]) that does at
//! most a given number of evaluations per call, warm-starts from the previous [`Plan`], and
//! returns valve commands as timestamps ([`Plan`]); [`work`] is the worst case before it
//! starts; [`tick`] is the per-state re-planning loop the host's `replay` and the firmware
//! share. [`Planner::decide`] is the same search in one call.

use crate::error::{Error, finite, non_negative, positive};
use crate::eval::{Evaluator, Fate, ParcelRecord};
use crate::ga::Settings;
use crate::real::{Real, k};
use crate::release::parcel_count;
use crate::scenario::{Design, Horizon, Scenario};
use crate::targets::TargetField;

#[cfg(feature = "fixed")]
pub mod fx;
pub mod search;
pub mod state;
#[cfg(feature = "fixed")]
pub use fx::{OnboardFx, onboard_decision_fx};
pub use search::{Plan, Progress, Search, SearchState, Tick, Ticker, Window, Work, tick, work};
pub use state::{FlightState, Frame, ModelState, Yaw, wind_from_meteorological};

/// The aircraft's state at the start of the pass (the decision's time 0), in the model frame
/// (a flight stack's [`FlightState`] converts to it). Built with [`State::new`]; fields may be
/// added in a minor release (`#[non_exhaustive]`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct State<R> {
    /// Position of the aircraft's centre (x, y, z), m.
    pub position: [R; 3],
    /// Velocity of the centre (x, y, z), m/s: the model frame's, the nose along +y
    /// (MODEL.md 2, 11): `(v_side, v_plane, v_climb)` with `v_plane >= 0`; a crab gives an x
    /// component, a climb a z component ([`FlightState::to_model`] converts a ground velocity).
    pub velocity: [R; 3],
    /// Angular velocity `omega` (x, y, z), rad/s.
    pub omega: [R; 3],
}

/// The sprayer's settings (MODEL.md 3). Built with [`Sprayer::new`]; fields may be added in a
/// minor release (`#[non_exhaustive]`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Sprayer<R> {
    /// Parcel radius `R`, m.
    pub radius: R,
    /// Sprayer amplitude `A`.
    pub amplitude: R,
    /// Volumetric drop rate `zeta`, m^3/s.
    pub zeta: R,
    /// Drop velocity `v_drop`, m/s.
    pub v_drop: R,
}

/// The valve (MODEL.md 11): opening takes `delay_on` and closing `delay_off` seconds from
/// command to flow. Built with [`Valve::new`] (or [`Valve::IDEAL`]); fields may be added in a
/// minor release (`#[non_exhaustive]`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Valve<R> {
    /// Seconds from the open command to flow.
    pub delay_on: R,
    /// Seconds from the close command to no flow.
    pub delay_off: R,
}

impl<R> State<R> {
    /// The state at `position` (m), moving at `velocity` (m/s, model frame) and turning at
    /// `omega` (rad/s), each (x, y, z).
    pub const fn new(position: [R; 3], velocity: [R; 3], omega: [R; 3]) -> Self {
        State {
            position,
            velocity,
            omega,
        }
    }
}

impl<R> Sprayer<R> {
    /// The sprayer with parcel radius `radius` (m), amplitude `amplitude`, volumetric drop rate
    /// `zeta` (m^3/s) and drop velocity `v_drop` (m/s).
    pub const fn new(radius: R, amplitude: R, zeta: R, v_drop: R) -> Self {
        Sprayer {
            radius,
            amplitude,
            zeta,
            v_drop,
        }
    }
}

impl<R> Valve<R> {
    /// The valve that starts flowing `delay_on` s after the open command and stops `delay_off`
    /// s after the close command.
    pub const fn new(delay_on: R, delay_off: R) -> Self {
        Valve {
            delay_on,
            delay_off,
        }
    }
}

impl<R: Real> Valve<R> {
    /// An ideal valve (no delays): the built-in pass's.
    pub const IDEAL: Self = Valve::new(R::ZERO, R::ZERO);
}

/// One release-timing problem: scenario (wind, field, physics, numerics, parcel budget), state,
/// sprayer, valve, frame and the GA's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Pass<R> {
    /// Everything about the simulation except the design; its `parcel_budget` is the decision's
    /// budget `M` and its `t_total` the pass duration `T`.
    pub scenario: Scenario<R>,
    /// The aircraft at time 0.
    pub state: State<R>,
    /// The sprayer.
    pub sprayer: Sprayer<R>,
    /// The GA over `(T_i, T_f)`.
    pub search: Settings,
    /// The valve's delays: the search keeps `T_i >= delay_on` and `T_f >= delay_off` (a
    /// window ending earlier ends at `delay_off`).
    pub valve: Valve<R>,
    /// The frame the state is given in (its heading and ground, MODEL.md 11): landings are
    /// turned from the model frame into the field frame by it. [`Frame::NORTH`] for a pass
    /// given directly in the model frame.
    pub frame: Frame<R>,
    /// How the planner may score candidates fast (the dead-bands and the interpolated
    /// method's knots; see the module docs).
    pub fast: FastPath<R>,
}

/// The planner's fast-path settings (see the module docs): the dead-bands below which rates and
/// climb count as zero, and the knots of the interpolated method.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct FastPath<R> {
    /// Each component of `omega` with magnitude at most this counts as zero, rad/s (finite,
    /// `>= 0`).
    pub rate_dead_band: R,
    /// A vertical velocity with magnitude at most this counts as zero, m/s (finite, `>= 0`).
    pub climb_dead_band: R,
    /// Release-time knots of the interpolated method: 0 (never interpolate: the full method
    /// when the shortcut is not exact) or 4 to [`MAX_KNOTS`].
    pub knots: u32,
}

/// The interpolated method's default knot count: with it the interpolated landings stay within
/// [`INTERPOLATION_BOUND`] of full evaluation for the passes of the module docs.
pub const ONBOARD_KNOTS: u32 = 5;

/// The most knots [`FastPath::knots`] may ask for.
pub const MAX_KNOTS: u32 = 8;

/// Units of bounded work one knot fan counts for ([`search`]): it integrates `M` parcels,
/// on the Cortex-M4F about as much work as scoring four to eight candidate windows by
/// interpolation ([`RELEASE_SAMPLES`]` M` release times each; measured: 1.2 M instructions
/// against 150 k to 290 k per window): a conservative count.
pub const KNOT_UNITS: u32 = 10;

/// The parts a fan is integrated in by the resumable search when the wind has a log-law
/// profile ([`Pass::fan_parts`]), each counted as [`KNOT_UNITS`] units. Measured on the
/// Cortex-M4F (the firmware's figures): the built-in pass's fan of 96 parcels takes 685
/// integration steps in a uniform wind and 2300 in MODEL.md 1's log-law profile (`u_star` 0.3
/// m/s, `z0` 0.02 m: the shear near the ground shortens the steps), about 4.6 M instructions
/// in one piece, beyond a 5 Hz tick's 3.4 M; in two parts of 48 parcels each stays within it.
pub const LOG_LAW_FAN_PARTS: u32 = 2;

/// The parcels of part `part` of `parts` of a fan of `m`: `[m part / parts, m (part + 1) /
/// parts)` (all of them for part 0 of 1).
fn part_range(m: u32, part: u32, parts: u32) -> core::ops::Range<u32> {
    let at = |p: u32| {
        let x = u64::from(m) * u64::from(p) / u64::from(parts.max(1));
        u32::try_from(x).unwrap_or(m)
    };
    at(part)..at(part.saturating_add(1))
}

/// Release times the interpolated method scores per knot-fan parcel: a window is scored with
/// up to `RELEASE_SAMPLES M` release times (every physical parcel when it has fewer), sample `i`
/// parcel `i mod M`'s landing interpolated at its own release time. Measured choice (module
/// docs, "Quality under the parcel budget").
pub const RELEASE_SAMPLES: u32 = 4;

/// The tested bound of the interpolated method's landing error, m, with [`ONBOARD_KNOTS`]
/// knots, for the passes of the module docs (test `interpolated_landings_are_within_the_bound`).
pub const INTERPOLATION_BOUND: f32 = 0.05;

impl<R: Real> FastPath<R> {
    /// The defaults (see the module docs for the measurements they come from): rate dead-band
    /// `1e-4` rad/s, climb dead-band `0.01` m/s, [`ONBOARD_KNOTS`] knots.
    pub fn onboard() -> Self {
        FastPath {
            rate_dead_band: k!(1.0e-4),
            climb_dead_band: k!(0.01),
            knots: ONBOARD_KNOTS,
        }
    }

    /// No dead-band and no interpolation: the shortcut only where it is exact, else full
    /// evaluation (the host's reference search).
    pub const EXACT: Self = FastPath {
        rate_dead_band: R::ZERO,
        climb_dead_band: R::ZERO,
        knots: 0,
    };

    /// Checks the settings: `NonFinite`/`Negative("fast.rate_dead_band")`, likewise
    /// `"fast.climb_dead_band"`, `OutOfRange("fast.knots")` unless 0 or 4 to [`MAX_KNOTS`].
    pub fn validate(&self) -> Result<(), Error> {
        non_negative(self.rate_dead_band, "fast.rate_dead_band")?;
        non_negative(self.climb_dead_band, "fast.climb_dead_band")?;
        if self.knots != 0 && !(4..=MAX_KNOTS).contains(&self.knots) {
            return Err(Error::OutOfRange("fast.knots"));
        }
        Ok(())
    }
}

/// The GA settings of the on-board decision ([`Pass::builtin`]): 16 genes (4 parents, 4
/// children, 8 new), 7 generations, re-adaptation every 4: `16 + 6 * 12 = 88` windows scored.
/// Chosen on the built-in pass from a sweep of GA shapes with 20 GA seeds each
/// (`cropdust release-timing --quality --seeds 20` reports the spread), at the largest
/// evaluation count that keeps the Cortex-M4F decision within its instruction budget.
pub const ONBOARD_SEARCH: Settings = Settings {
    population: 16,
    parents: 4,
    children: 4,
    new_genes: 8,
    generations: 7,
    readapt_every: 4,
    seed: 1,
};

/// The largest forward or sideways speed a pass may have, m/s (model frame, [`Pass::validate`]):
/// above MODEL.md 5's `v_plane` bound (1000 km/h, 277.8 m/s). A flight stack's state beyond it
/// is a sensor fault, not a pass to plan: a typed error instead of a search that integrates
/// parcels released at absurd speeds.
pub const MAX_SPEED: f32 = 300.0;

/// The largest climb or descent rate a pass may have, m/s ([`Pass::validate`]): well above what
/// a spraying aircraft does on a pass (a few m/s), below what would be a dive or a fault.
pub const MAX_CLIMB: f32 = 50.0;

/// The parcel budget `M` of the on-board decision ([`Pass::builtin`]): with [`ONBOARD_SEARCH`]
/// the largest that keeps the Cortex-M4F decision within 8.4 M instructions (128 parcels take
/// 10.3 M).
pub const ONBOARD_BUDGET: u32 = 96;

impl<R: Real> Pass<R> {
    /// The firmware's built-in pass, on the seed scenario (field, physics, isotropic noise,
    /// centre nozzle, `Follow` horizon, adaptive scheme, no wind) with a parcel budget of
    /// [`ONBOARD_BUDGET`]: the aircraft at `(125, -40, 150)` m, straight and level at 70 m/s
    /// along +y, so that it crosses the field (the disk of radius 65 m about (125, 125)) along
    /// its centre line during the 2.5 s pass; parcels of `R = 0.1` m, `A = 0.25`,
    /// `zeta = 35` m^3/s, `v_drop = 250` m/s; GA settings [`ONBOARD_SEARCH`].
    pub fn builtin() -> Self {
        Pass {
            scenario: Scenario {
                parcel_budget: Some(ONBOARD_BUDGET),
                ..Scenario::seed()
            },
            state: State {
                position: [k!(125.0), k!(-40.0), k!(150.0)],
                velocity: [R::ZERO, k!(70.0), R::ZERO],
                omega: [R::ZERO; 3],
            },
            sprayer: Sprayer {
                radius: k!(0.1),
                amplitude: k!(0.25),
                zeta: k!(35.0),
                v_drop: k!(250.0),
            },
            search: ONBOARD_SEARCH,
            valve: Valve::IDEAL,
            frame: Frame::NORTH,
            fast: FastPath::onboard(),
        }
    }

    /// The design (MODEL.md 5) of the window `(t_i, t_f)`.
    pub fn design(&self, t_i: R, t_f: R) -> Design<R> {
        Design {
            v_plane: self.state.velocity[1],
            v_side: self.state.velocity[0],
            v_climb: self.state.velocity[2],
            omega: self.state.omega,
            r0: self.state.position,
            radius: self.sprayer.radius,
            amplitude: self.sprayer.amplitude,
            t_i,
            t_f,
            zeta: self.sprayer.zeta,
            v_drop: self.sprayer.v_drop,
        }
    }

    /// The search box of `(T_i, T_f)`: `[delay_on, T]` each (`[0, T]` with an ideal valve).
    pub fn bounds(&self) -> [(R, R); 2] {
        [(self.valve.delay_on, self.scenario.t_total); 2]
    }

    /// Checks the pass: the scenario, the state (finite; forward speed `0 <= velocity[1] <=`
    /// [`MAX_SPEED`], sideways `|velocity[0]| <= MAX_SPEED`, vertical `|velocity[2]| <=`
    /// [`MAX_CLIMB`], else `OutOfRange("state.velocity")`), the sprayer (`R > 0`; `A`, `zeta`, `v_drop >= 0`), the
    /// valve (delays finite and `>= 0`; `OutOfRange("valve.delay_on")` unless
    /// `delay_on < T`, `OutOfRange("valve.delay_off")` unless `delay_off <= T`: delays longer
    /// than the pass), the frame (`NonFinite("heading")`, `NonFinite("ground_down")`) and the GA
    /// settings against the population capacity `capacity` (named `"search.population"`,
    /// `"search.parents"`, `"search.children"`, `"search.generations"`).
    pub fn validate(&self, capacity: usize) -> Result<(), Error> {
        self.scenario.validate()?;
        let s = &self.state;
        let names = [
            ["state.x", "state.y", "state.z"],
            ["state.vx", "state.vy", "state.vz"],
            ["state.omega_x", "state.omega_y", "state.omega_z"],
        ];
        for (v, n) in [s.position, s.velocity, s.omega].iter().zip(names) {
            for (x, name) in v.iter().zip(n) {
                finite(*x, name)?;
            }
        }
        if s.velocity[1] < R::ZERO
            || s.velocity[1] > R::lit(MAX_SPEED, MAX_SPEED as f64)
            || s.velocity[0].abs() > R::lit(MAX_SPEED, MAX_SPEED as f64)
            || s.velocity[2].abs() > R::lit(MAX_CLIMB, MAX_CLIMB as f64)
        {
            return Err(Error::OutOfRange("state.velocity"));
        }
        let t = self.scenario.t_total;
        if non_negative(self.valve.delay_on, "valve.delay_on")? >= t {
            return Err(Error::OutOfRange("valve.delay_on"));
        }
        if non_negative(self.valve.delay_off, "valve.delay_off")? > t {
            return Err(Error::OutOfRange("valve.delay_off"));
        }
        finite(self.frame.heading, "heading")?;
        finite(self.frame.ground_down, "ground_down")?;
        positive(self.sprayer.radius, "R")?;
        non_negative(self.sprayer.amplitude, "A")?;
        non_negative(self.sprayer.zeta, "zeta")?;
        non_negative(self.sprayer.v_drop, "v_drop")?;
        self.fast.validate()?;
        self.search.check(capacity).map_err(crate::error::in_search)
    }

    /// `true` when the fan shortcut is exact (see the module docs): no rotation, level flight
    /// (no climb), a wind that depends on height alone (uniform, or with a log-law profile:
    /// every wind the scenario can describe), and the `Follow` horizon. The dead-bands are not
    /// applied here ([`Pass::method`] applies them).
    pub fn shortcut_exact(&self) -> bool {
        let straight =
            self.state.omega.iter().all(|w| *w == R::ZERO) && self.state.velocity[2] == R::ZERO;
        // The scenario's wind (crate::scenario::Wind) is a constant vector plus an optional
        // log-law profile: a function of height alone, whatever its settings.
        let follow = matches!(self.scenario.horizon, Horizon::Follow { .. });
        straight && follow
    }

    /// This pass with the dead-bands applied ([`FastPath`]): each component of `omega` with
    /// `|omega_i| <= rate_dead_band` and a vertical velocity with `|v_z| <= climb_dead_band`
    /// set to zero. The same bits when nothing is inside a band.
    pub fn snapped(&self) -> Self {
        let mut p = *self;
        let band = self.fast.rate_dead_band;
        for w in p.state.omega.iter_mut() {
            if *w != R::ZERO && w.abs() <= band {
                *w = R::ZERO;
            }
        }
        let v = &mut p.state.velocity[2];
        if *v != R::ZERO && v.abs() <= self.fast.climb_dead_band {
            *v = R::ZERO;
        }
        p
    }

    /// The method a decision for this pass uses: [`Method::Shortcut`] when it is exact for
    /// the snapped pass ([`Pass::snapped`]), else [`Method::Interpolated`] under the `Follow`
    /// horizon with `fast.knots > 0`, else [`Method::Full`].
    pub fn method(&self) -> Method {
        let p = self.snapped();
        if p.shortcut_exact() {
            Method::Shortcut
        } else if p.fast.knots >= 4 && matches!(p.scenario.horizon, Horizon::Follow { .. }) {
            Method::Interpolated
        } else {
            Method::Full
        }
    }

    /// The parts each fan (the shortcut's, and each knot fan) is integrated in by the
    /// resumable search ([`search`]): 1 in a uniform wind, [`LOG_LAW_FAN_PARTS`] with a log-law
    /// profile (its fans take several times the integration steps).
    pub fn fan_parts(&self) -> u32 {
        if self.scenario.wind.log_law.is_some() {
            LOG_LAW_FAN_PARTS
        } else {
            1
        }
    }

    /// The interpolated method's knots: their count `K`, the first release time `tau_0 =
    /// delay_on`, the spacing `h` and the knot fans' window `w = h / 64`.
    fn knot_times(&self) -> (u32, R, R, R) {
        let n = self.fast.knots.max(2);
        let lo = self.valve.delay_on;
        let h = (self.scenario.t_total - lo) / R::from_u32(n - 1);
        (n, lo, h, h / k!(64.0))
    }
}

/// How the candidates of a decision were scored. Exhaustive on purpose, like [`Fate`]: flight
/// software maps each method to its own report (the C interface's enum, a log code), and a new
/// method should stop that build rather than fall into a catch-all arm.
///
/// [`Fate`]: crate::Fate
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Method {
    /// One simulated fan, then a hit test per parcel per candidate (exact, see the module docs).
    Shortcut,
    /// A full evaluation (all `M` parcels integrated) per candidate.
    Full,
    /// Knot fans at a few release times across the pass, then per candidate, for each of up to
    /// [`RELEASE_SAMPLES`]` M` release times, a knot-fan parcel's landing interpolated at it and
    /// a hit test (turning or climbing flight; error bound and quality in the module docs).
    Interpolated,
}

impl Method {
    /// The method's name in reports and files: `shortcut`, `full` or `interpolated`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Shortcut => "shortcut",
            Method::Full => "full",
            Method::Interpolated => "interpolated",
        }
    }
}

/// The decision.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Decision<R> {
    /// Release start `T_i`, s (from the state's time 0).
    pub t_i: R,
    /// Release end `T_f`, s.
    pub t_f: R,
    /// `Pi` of the window under the parcel budget (the cost the search minimised).
    pub pi: R,
    /// How candidates were scored.
    pub method: Method,
    /// Candidate windows scored.
    pub evaluations: u64,
    /// Parcels in the fan (shortcut) or at most per candidate (full): `min(M, N(0, T))`.
    pub parcels: u32,
    /// Integration step attempts made, all candidates (or the fan) together.
    pub steps: u64,
}

/// One window's score under the parcel budget.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Score<R> {
    /// `Pi`.
    pub pi: R,
    /// Targets hit, `T_h`.
    pub targets_hit: u32,
    /// Computational parcels on a target, `P_h`.
    pub parcels_hit: u32,
    /// Computational parcels simulated.
    pub simulated: u32,
    /// Physical parcels `N` of the window.
    pub physical: u64,
    /// Integration step attempts (0 for the shortcut).
    pub steps: u64,
}

/// The evaluator a decision integrates with: `B` lanes and a dummy one-target field (the
/// planner scores against its own field).
type Integrator<R, const B: usize> = Evaluator<R, B, 1, 1>;

/// The release-timing planner: `B` evaluator lanes, a field of `32 C` targets with `G` grid
/// cells, a GA population capacity of `S`.
#[derive(Clone, Debug)]
pub struct Planner<R, const B: usize, const C: usize, const G: usize, const S: usize> {
    field: TargetField<R, C, G>,
    /// The field is indexed for its `hit_distance` (no re-index while it stays the same).
    indexed: bool,
}

/// The firmware's planner: 8 lanes, 1024 targets, 4096 grid cells (the finest grid the field's
/// index builds for the built-in pass: fewer candidates per hit test), 16 genes (about 27 KB).
pub type Onboard = Planner<f32, 8, 32, 4096, 16>;

impl<R: Real, const B: usize, const C: usize, const G: usize, const S: usize>
    Planner<R, B, C, G, S>
{
    /// A planner with no targets (a constant, for static memory): [`init`](Self::init) it.
    pub const EMPTY: Self = Planner {
        field: TargetField::EMPTY,
        indexed: false,
    };

    /// A planner for `pass` (validated), its targets laid out by `pass.scenario.targets`.
    pub fn new(pass: &Pass<R>) -> Result<Self, Error> {
        let mut p = Self::EMPTY;
        p.init(pass)?;
        Ok(p)
    }

    /// [`new`](Self::new) in place: validates `pass` and lays out its disk field (in the field
    /// frame, see [`state`]).
    pub fn init(&mut self, pass: &Pass<R>) -> Result<(), Error> {
        pass.validate(S)?;
        self.indexed = false;
        self.field.fill_disk(&pass.scenario.targets)
    }

    /// In place, a planner for `pass` with explicit target points (x, y) of the field frame
    /// (x east, y north; [`Frame::target_to_field`] converts NED targets) instead of the disk.
    pub fn init_with_targets(&mut self, pass: &Pass<R>, points: &[[R; 2]]) -> Result<(), Error> {
        pass.validate(S)?;
        self.indexed = false;
        self.field.fill_points(points)
    }

    /// The target field (its hit flags are those of the last candidate scored). The planner
    /// scores every pass against this field: give it passes whose scenario has the targets it
    /// was initialised with.
    pub fn field(&self) -> &TargetField<R, C, G> {
        &self.field
    }

    /// Validates `pass`, checks the field is laid out, indexes it for the hit distance
    /// `beta R + R_t` (unless it already is) and makes the integrator.
    fn start(&mut self, pass: &Pass<R>) -> Result<Integrator<R, B>, Error> {
        pass.validate(S)?;
        if self.field.is_empty() {
            return Err(Error::EmptyField);
        }
        let s = &pass.scenario;
        let h = s.beta * pass.sprayer.radius + s.target_radius;
        if !(self.indexed && self.field.hit_distance() == h) {
            self.field.index(h);
            self.indexed = true;
        }
        Integrator::with_targets(s, &[[R::ZERO; 2]])
    }

    /// The score from the field's hit flags and `P_h` of `simulated` parcels (the evaluator's
    /// formula for `Pi`).
    fn score(&self, s: &Scenario<R>, parcels_hit: u32, simulated: u32) -> Score<R> {
        let t_tot = R::from_u32(u32::try_from(self.field.len()).unwrap_or(u32::MAX));
        let targets_hit = self.field.hit_count();
        let pi1 = R::ONE - R::from_u32(targets_hit) / t_tot;
        let pi2 = if simulated == 0 {
            R::ONE
        } else {
            R::ONE - R::from_u32(parcels_hit) / R::from_u32(simulated)
        };
        Score {
            pi: s.w1 * pi1 + s.w2 * pi2,
            targets_hit,
            parcels_hit,
            simulated,
            physical: 0,
            steps: 0,
        }
    }

    /// The centre's horizontal velocity in the field frame.
    fn field_velocity(pass: &Pass<R>) -> [R; 2] {
        let v = pass.state.velocity;
        pass.frame.model_to_field(v[0], v[1])
    }

    /// Simulates the fan of `pass` (the window `[0, T]` under the budget) into `fan`: `fan[j]`
    /// is parcel `j`'s landing point in the field frame minus the centre's displacement
    /// `v_c t_j` (field frame), infinite for a parcel that never lands (lost or step-limited).
    /// Returns the number of parcels and the step attempts.
    /// Errors: `Capacity { what: "fan parcels" }` when `fan` is too short.
    pub fn simulate_fan(
        &mut self,
        pass: &Pass<R>,
        fan: &mut [[R; 2]],
    ) -> Result<(u32, u64), Error> {
        let mut ev = self.start(pass)?;
        Self::fan(&mut ev, pass, fan, 0, 1)
    }

    /// Part `part` of `parts` of the fan (all of it for `0` of `1`; the fan is filled with
    /// "never lands" by part 0): the parcels [`part_range`] gives.
    fn fan(
        ev: &mut Integrator<R, B>,
        pass: &Pass<R>,
        fan: &mut [[R; 2]],
        part: u32,
        parts: u32,
    ) -> Result<(u32, u64), Error> {
        let design = pass.design(R::ZERO, pass.scenario.t_total);
        let m = parcel_count(&design, &pass.scenario)?.simulated;
        let cap = u32::try_from(fan.len()).unwrap_or(u32::MAX);
        if m > cap {
            return Err(Error::Capacity {
                what: "fan parcels",
                needed: m,
                capacity: cap,
            });
        }
        // Infinite: the hit test misses a non-finite point.
        let never = R::ONE / R::ZERO;
        let v = Self::field_velocity(pass);
        let frame = pass.frame;
        if part == 0 {
            fan.fill([never; 2]);
        }
        let out = Self::fan_into(ev, &design, frame, v, fan, part_range(m, part, parts))?;
        Ok((m, out.steps))
    }

    /// Evaluates `design`, storing parcel `j`'s landing point (field frame) minus `v t_j` in
    /// `slot[j]` (landed parcels only). The one sink of the shortcut's fan and the knot fans
    /// (`v = 0`: `f - 0 t` is `f` exactly), so that the evaluator is compiled once for both.
    fn fan_into(
        ev: &mut Integrator<R, B>,
        design: &Design<R>,
        frame: Frame<R>,
        v: [R; 2],
        slot: &mut [[R; 2]],
        parcels: core::ops::Range<u32>,
    ) -> Result<crate::eval::Outcome<R>, Error> {
        ev.evaluate_parcels(design, parcels, &mut |rec: &ParcelRecord<R>| {
            if rec.fate == Fate::Landed
                && let Some(l) = slot.get_mut(rec.index as usize)
            {
                let f = frame.model_to_field(rec.landing[0], rec.landing[1]);
                let t = rec.release_time;
                *l = [f[0] - v[0] * t, f[1] - v[1] * t];
            }
        })
    }

    /// `Pi` of `(t_i, t_f)` by the shortcut from a fan made by
    /// [`simulate_fan`](Self::simulate_fan) for the same pass (`fan` at least the parcel count
    /// that call returned). Errors: `OutOfRange("shortcut")` when the pass is not one it is exact for.
    pub fn score_shortcut(
        &mut self,
        pass: &Pass<R>,
        fan: &[[R; 2]],
        t_i: R,
        t_f: R,
    ) -> Result<R, Error> {
        if !pass.shortcut_exact() {
            return Err(Error::OutOfRange("shortcut"));
        }
        self.start(pass)?;
        Ok(self.shortcut(pass, fan, t_i, t_f)?.pi)
    }

    /// The shortcut's score; the field is indexed for the pass.
    fn shortcut(
        &mut self,
        pass: &Pass<R>,
        fan: &[[R; 2]],
        t_i: R,
        t_f: R,
    ) -> Result<Score<R>, Error> {
        let count = parcel_count(&pass.design(t_i, t_f), &pass.scenario)?;
        let n = count.simulated;
        let lands = fan.get(..n as usize).ok_or(Error::Capacity {
            what: "fan parcels",
            needed: n,
            capacity: u32::try_from(fan.len()).unwrap_or(u32::MAX),
        })?;
        self.field.clear_hits();
        let v = Self::field_velocity(pass);
        let mut parcels_hit = 0u32;
        for (j, l) in lands.iter().enumerate() {
            let t = count.time(j as u32);
            parcels_hit += u32::from(self.field.hit(l[0] + v[0] * t, l[1] + v[1] * t));
        }
        Ok(Score {
            physical: count.physical,
            ..self.score(&pass.scenario, parcels_hit, n)
        })
    }

    /// Simulates the interpolated method's knot fans of `pass` (see the module docs) into
    /// `fan`: `fan[k M + j]` is parcel `j`'s landing point (field frame) released at
    /// `tau_k + delta_j`, infinite for a parcel that never lands. `M = min(budget, N(0, T))`.
    /// Returns `M` and the step attempts. The knots are `pass.fast.knots` (at least 2 here; the
    /// method itself needs 4). Errors: `Capacity { what: "fan parcels" }` when `fan` holds
    /// fewer than `K M` entries.
    pub fn simulate_knots(
        &mut self,
        pass: &Pass<R>,
        fan: &mut [[R; 2]],
    ) -> Result<(u32, u64), Error> {
        self.start(pass)?;
        let m = Self::fan_parcels(pass)?;
        let (n, _, _, _) = pass.knot_times();
        Self::check_fan(fan, n, m)?;
        let mut steps = 0;
        for k in 0..n {
            steps += Self::knot(pass, fan, k, m, 0, 1)?;
        }
        Ok((m, steps))
    }

    /// `M = min(budget, N(0, T))`: the parcels of the whole pass under the budget.
    fn fan_parcels(pass: &Pass<R>) -> Result<u32, Error> {
        Ok(parcel_count(&pass.design(R::ZERO, pass.scenario.t_total), &pass.scenario)?.simulated)
    }

    /// `fan` holds `n` knot fans of `m` parcels.
    fn check_fan(fan: &[[R; 2]], n: u32, m: u32) -> Result<(), Error> {
        let need = u64::from(n) * u64::from(m);
        if (fan.len() as u64) < need {
            return Err(Error::Capacity {
                what: "fan parcels",
                needed: u32::try_from(need).unwrap_or(u32::MAX),
                capacity: u32::try_from(fan.len()).unwrap_or(u32::MAX),
            });
        }
        Ok(())
    }

    /// Knot fan `k` of `pass` (`m` parcels) into `fan[k m..(k + 1) m]`; returns its step
    /// attempts. The knot's design releases the window `[tau_k, tau_k + w]` with the drop rate
    /// scaled by `2 T / w` (so that it holds at least the `m` parcels of the whole pass: the
    /// rate changes how many parcels a window holds, never a trajectory) under a budget of `m`.
    /// Part `part` of `parts` of it ([`part_range`]; part 0 fills the slot with "never lands").
    fn knot(
        pass: &Pass<R>,
        fan: &mut [[R; 2]],
        k: u32,
        m: u32,
        part: u32,
        parts: u32,
    ) -> Result<u64, Error> {
        let lo = (k as usize) * (m as usize);
        let Some(slot) = fan.get_mut(lo..lo + m as usize) else {
            return Err(Error::Capacity {
                what: "fan parcels",
                needed: u32::try_from(lo + m as usize).unwrap_or(u32::MAX),
                capacity: u32::try_from(fan.len()).unwrap_or(u32::MAX),
            });
        };
        let never = R::ONE / R::ZERO;
        if part == 0 {
            slot.fill([never; 2]);
        }
        if m == 0 {
            return Ok(0);
        }
        let (_, first, h, w) = pass.knot_times();
        let tau = first + R::from_u32(k) * h;
        let mut design = pass.design(tau, tau + w);
        design.zeta = pass.sprayer.zeta * (k!(2.0) * pass.scenario.t_total / w);
        let mut scenario = pass.scenario;
        scenario.parcel_budget = Some(m);
        let mut ev = Integrator::<R, B>::with_targets(&scenario, &[[R::ZERO; 2]])?;
        // The scaled rate gives at least twice the pass's parcels: all `m` are simulated.
        let out = Self::fan_into(
            &mut ev,
            &design,
            pass.frame,
            [R::ZERO; 2],
            slot,
            part_range(m, part, parts),
        )?;
        Ok(out.steps)
    }

    /// Parcel `j`'s landing point (field frame) released at `t`, interpolated from the knot
    /// fans in `fan` (`n` knots of `m` parcels; see the module docs); infinite (a miss) when
    /// the parcel does not land at one of the four samples used.
    fn interpolate(knots: (u32, R, R, R), fan: &[[R; 2]], m: u32, j: u32, t: R) -> [R; 2] {
        let (n, first, h, w) = knots;
        let never = R::ONE / R::ZERO;
        let delta = R::from_u32(j) * w / R::from_u32(m.max(1));
        let u = (t - first - delta) / h;
        // The four samples i..i+3 around u (the middle interval when there is one).
        let top = n.saturating_sub(4);
        let below = u.floor_i32() - 1;
        let i = if below <= 0 {
            0
        } else {
            (below as u32).min(top)
        };
        let x = u - R::from_u32(i);
        let (x1, x2, x3) = (x - R::ONE, x - k!(2.0), x - k!(3.0));
        let sixth = R::ONE / k!(6.0);
        let half = k!(0.5);
        let l = [
            R::ZERO - x1 * x2 * x3 * sixth,
            x * x2 * x3 * half,
            R::ZERO - x * x1 * x3 * half,
            x * x1 * x2 * sixth,
        ];
        let mut p = [R::ZERO; 2];
        for (q, lq) in l.iter().enumerate() {
            let idx = (i as usize + q) * m as usize + j as usize;
            let Some(s) = fan.get(idx) else {
                return [never; 2];
            };
            if s[0] == never || s[1] == never {
                return [never; 2];
            }
            p[0] += *lq * s[0];
            p[1] += *lq * s[1];
        }
        p
    }

    /// Parcel `j`'s landing point (field frame) released at `t` by the interpolated method,
    /// from knot fans made by [`simulate_knots`](Self::simulate_knots) for the same pass
    /// (`m` their parcel count); infinite when it does not land at a sample used.
    pub fn interpolated_landing(pass: &Pass<R>, fan: &[[R; 2]], m: u32, j: u32, t: R) -> [R; 2] {
        Self::interpolate(pass.knot_times(), fan, m, j, t)
    }

    /// `Pi` of `(t_i, t_f)` by the interpolated method from knot fans made by
    /// [`simulate_knots`](Self::simulate_knots) for the same pass: up to [`RELEASE_SAMPLES`]
    /// `M` release times, sample `i` knot-fan parcel `i mod M` (the module docs). Errors:
    /// `OutOfRange("interpolated")` when the pass's `fast.knots` is below 4 or its horizon is
    /// `Truncate`; `Capacity` when `fan` is too short.
    pub fn score_interpolated(
        &mut self,
        pass: &Pass<R>,
        fan: &[[R; 2]],
        t_i: R,
        t_f: R,
    ) -> Result<R, Error> {
        if pass.fast.knots < 4 || !matches!(pass.scenario.horizon, Horizon::Follow { .. }) {
            return Err(Error::OutOfRange("interpolated"));
        }
        self.start(pass)?;
        let m = Self::fan_parcels(pass)?;
        Ok(self.interpolated(pass, fan, m, t_i, t_f)?.pi)
    }

    /// The interpolated method's score (`m` parcels per knot fan); the field is indexed.
    fn interpolated(
        &mut self,
        pass: &Pass<R>,
        fan: &[[R; 2]],
        m: u32,
        t_i: R,
        t_f: R,
    ) -> Result<Score<R>, Error> {
        let knots = pass.knot_times();
        Self::check_fan(fan, knots.0, m)?;
        // Up to `RELEASE_SAMPLES m` release times (every physical parcel when the window has
        // fewer), sample `i` the landing of knot-fan parcel `i mod m` (its noise draw and
        // nozzle) released at its own time: see the module docs.
        let mut scenario = pass.scenario;
        scenario.parcel_budget = Some(m.saturating_mul(RELEASE_SAMPLES));
        let count = parcel_count(&pass.design(t_i, t_f), &scenario)?;
        let n = count.simulated;
        let m1 = m.max(1);
        self.field.clear_hits();
        let mut parcels_hit = 0u32;
        for i in 0..n {
            let l = Self::interpolate(knots, fan, m, i % m1, count.time(i));
            parcels_hit += u32::from(self.field.hit(l[0], l[1]));
        }
        Ok(Score {
            physical: count.physical,
            ..self.score(&pass.scenario, parcels_hit, n)
        })
    }

    /// `Pi` of `(t_i, t_f)` by a full evaluation under the pass's budget: every computational
    /// parcel integrated and scored against the planner's field exactly as
    /// [`Evaluator::evaluate`] scores (same hit test, same formula; landings turned into the
    /// field frame). Also returns the step attempts.
    pub fn score_full(&mut self, pass: &Pass<R>, t_i: R, t_f: R) -> Result<(R, u64), Error> {
        let mut ev = self.start(pass)?;
        let s = self.full(&mut ev, pass, t_i, t_f)?;
        Ok((s.pi, s.steps))
    }

    fn full(
        &mut self,
        ev: &mut Integrator<R, B>,
        pass: &Pass<R>,
        t_i: R,
        t_f: R,
    ) -> Result<Score<R>, Error> {
        self.field.clear_hits();
        let mut parcels_hit = 0u32;
        let field = &mut self.field;
        let frame = pass.frame;
        let out = ev.evaluate(&pass.design(t_i, t_f), &mut |rec: &ParcelRecord<R>| {
            let scored = matches!(rec.fate, Fate::Landed | Fate::Truncated);
            let l = frame.model_to_field(rec.landing[0], rec.landing[1]);
            parcels_hit += u32::from(scored && field.hit(l[0], l[1]));
        })?;
        Ok(Score {
            physical: out.n_physical,
            steps: out.steps,
            ..self.score(&pass.scenario, parcels_hit, out.simulated)
        })
    }

    /// Chooses the release window for `pass` (see the module docs) in one call: the whole
    /// resumable search ([`search`]) run to the end, without the final re-scoring of a
    /// [`Plan`]. `fan` is the shortcut's buffer, one entry per parcel of the budget
    /// (`M = min(budget, N(0, T))` entries), or the interpolated method's (`K M` entries for
    /// `K` knots); unused, so it may be empty, by the full method ([`Pass::method`]).
    pub fn decide(&mut self, pass: &Pass<R>, fan: &mut [[R; 2]]) -> Result<Decision<R>, Error> {
        let mut st = SearchState::<R, S>::new(pass, 0, None)?;
        while !st.searched() {
            self.advance(&mut st, fan, u32::MAX, false)?;
        }
        st.decision()
    }
}

/// The parcel budget of the host's reference search in the quality check (the quality goal: "the best
/// window the host finds with a large budget").
pub const REFERENCE_BUDGET: u32 = 8192;

/// The GA of the host's reference search: the seed assignment's shape (S = 50, K = 10, 10
/// children, 30 new genes, re-adaptation every 10) for 60 generations, `50 + 59 * 40 = 2410`
/// windows.
pub const REFERENCE_SEARCH: Settings = Settings {
    population: 50,
    parents: 10,
    children: 10,
    new_genes: 30,
    generations: 60,
    readapt_every: 10,
    seed: 1,
};

/// The pass with another parcel budget (`None`: every parcel) and GA settings.
impl<R: Real> Pass<R> {
    /// This pass with parcel budget `budget` (`None`: every parcel simulated) and GA `search`.
    pub fn with_search(&self, budget: Option<u32>, search: Settings) -> Self {
        let mut p = *self;
        p.scenario.parcel_budget = budget;
        p.search = search;
        p
    }
}

/// The quality check of the on-board decision: a decision's window and a reference window, both evaluated
/// with every parcel (no budget). Unstable internals (feature `internals`): the host's
/// `release-timing --quality` and the tests.
#[cfg(any(test, feature = "internals"))]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Quality<R> {
    /// `Pi` of the decision's window with every parcel.
    pub decision_pi: R,
    /// The reference decision (large budget, large search).
    pub reference: Decision<R>,
    /// `Pi` of the reference window with every parcel.
    pub reference_pi: R,
    /// `decision_pi - reference_pi` (the quality goal is at most 0.02).
    pub gap: R,
}

#[cfg(any(test, feature = "internals"))]
impl<R: Real, const B: usize, const C: usize, const G: usize, const S: usize>
    Planner<R, B, C, G, S>
{
    /// The quality check of `decision` (made for `pass`): the reference decision for `pass` with
    /// budget `budget` and GA `search` (its fan in `fan`, `min(budget, N(0, T))` entries), then
    /// both windows evaluated with every parcel.
    pub fn quality(
        &mut self,
        pass: &Pass<R>,
        decision: &Decision<R>,
        budget: u32,
        search: Settings,
        fan: &mut [[R; 2]],
    ) -> Result<Quality<R>, Error> {
        // The reference plans the pass as given (no dead-band) and never interpolates.
        let mut exact = pass.with_search(Some(budget), search);
        exact.fast = FastPath::EXACT;
        let reference = self.decide(&exact, fan)?;
        let every = pass.with_search(None, search);
        let (decision_pi, _) = self.score_full(&every, decision.t_i, decision.t_f)?;
        let (reference_pi, _) = self.score_full(&every, reference.t_i, reference.t_f)?;
        Ok(Quality {
            decision_pi,
            reference,
            reference_pi,
            gap: decision_pi - reference_pi,
        })
    }
}

/// The window of a gene: its two times in increasing order. Both genes are searched in
/// `[0, T]`, and a gene and its mirror image mean the same window, so no part of the search box
/// is wasted on empty windows (`T_f < T_i`).
///
/// With a valve whose closing takes `delay_off`, the release cannot end before `delay_off`
/// (the close command cannot be given before `t0`): an earlier end is moved to `delay_off`.
/// With an ideal valve that never applies (the genes are `>= 0`).
fn window<R: Real>(g: &[R; 2], delay_off: R) -> (R, R) {
    let (a, b) = if g[1] < g[0] {
        (g[1], g[0])
    } else {
        (g[0], g[1])
    };
    (a, if b < delay_off { delay_off } else { b })
}

/// The fan buffer size of the on-board decision: [`ONBOARD_KNOTS`] knot fans of
/// [`ONBOARD_BUDGET`] parcels (the interpolated method's; the shortcut uses the first
/// [`ONBOARD_BUDGET`] entries).
pub const ONBOARD_FAN: usize = (ONBOARD_KNOTS * ONBOARD_BUDGET) as usize;

/// The on-board decision with an initialised [`Onboard`] planner, exactly as the firmware makes
/// it (fan of [`ONBOARD_FAN`] entries on the stack). The host calls the same function to check
/// the firmware bit for bit.
pub fn onboard_decision(planner: &mut Onboard, pass: &Pass<f32>) -> Result<Decision<f32>, Error> {
    let mut fan = [[0.0_f32; 2]; ONBOARD_FAN];
    planner.decide(pass, &mut fan)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{NoSink, SeedEvaluator};

    type Host = Planner<f32, 16, 32, 4096, 16>;

    fn onboard(p: &Pass<f32>) -> Decision<f32> {
        let mut pl = Onboard::new(p).unwrap();
        onboard_decision(&mut pl, p).unwrap()
    }

    #[test]
    fn builtin_pass_is_valid_and_shortcut_applies() {
        let p = Pass::<f32>::builtin();
        p.validate(16).unwrap();
        assert!(p.shortcut_exact());
        let mut q = p;
        q.state.omega[2] = 0.1;
        assert!(!q.shortcut_exact());
        let mut q = p;
        q.scenario.horizon = Horizon::Truncate;
        assert!(!q.shortcut_exact());
        // A log-law wind depends on height alone: still exact.
        let mut q = p;
        q.scenario.wind.log_law = Some(crate::scenario::LogLaw {
            u_star: 0.3,
            z0: 0.02,
            direction: 0.0,
        });
        assert!(q.shortcut_exact());
    }

    #[test]
    fn bad_inputs_are_named() {
        let mut p = Pass::<f32>::builtin();
        p.state.velocity = [1.0, -70.0, 0.0];
        assert_eq!(p.validate(16), Err(Error::OutOfRange("state.velocity")));
        // A crab and a climb are valid; a climb is not a pass the shortcut is exact for.
        p.state.velocity = [5.0, 70.0, 1.0];
        p.validate(16).unwrap();
        assert!(!p.shortcut_exact());
        p.state.velocity[2] = 0.0;
        assert!(p.shortcut_exact());
        let mut p = Pass::<f32>::builtin();
        p.state.position[2] = f32::NAN;
        assert_eq!(p.validate(16), Err(Error::NonFinite("state.z")));
        let mut p = Pass::<f32>::builtin();
        p.sprayer.radius = 0.0;
        assert!(matches!(Host::new(&p), Err(Error::NotPositive("R"))));
        let p = Pass::<f32>::builtin();
        let mut empty = Host::EMPTY;
        assert_eq!(empty.decide(&p, &mut []), Err(Error::EmptyField));
        let mut p = Pass::<f32>::builtin();
        p.search.population = 40;
        assert!(matches!(
            Host::new(&p),
            Err(Error::Capacity {
                what: "population",
                ..
            })
        ));
    }

    #[test]
    fn small_fan_buffer_is_a_capacity_error() {
        let p = Pass::<f32>::builtin();
        let mut pl = Host::new(&p).unwrap();
        let mut fan = [[0.0; 2]; 10];
        assert!(matches!(
            pl.decide(&p, &mut fan),
            Err(Error::Capacity {
                what: "fan parcels",
                needed: ONBOARD_BUDGET,
                capacity: 10
            })
        ));
    }

    #[test]
    fn full_scoring_equals_the_evaluator() {
        // The planner's own scoring is the evaluator's Pi, bit for bit.
        let p = Pass::<f32>::builtin();
        let mut pl = Host::new(&p).unwrap();
        let mut ev = SeedEvaluator::<f32>::new(&p.scenario).unwrap();
        for (a, b) in [(0.3_f32, 1.9_f32), (1.0, 1.5), (2.0, 1.0), (0.0, 2.5)] {
            let (pi, _) = pl.score_full(&p, a, b).unwrap();
            let want = ev.evaluate(&p.design(a, b), &mut NoSink).unwrap().pi;
            assert_eq!(pi.to_bits(), want.to_bits(), "window ({a}, {b})");
        }
    }

    #[test]
    fn shortcut_matches_full_evaluation() {
        // Exact up to the rounding of the landing coordinates: on a sweep of windows, including
        // one with all three nozzles and a constant crosswind, the two agree exactly.
        let mut windy = Pass::<f32>::builtin();
        windy.scenario.wind.constant = [3.0, -2.0, 0.0];
        windy.scenario.geometry = crate::scenario::Geometry::seed(crate::scenario::Nozzles::All);
        for p in [Pass::<f32>::builtin(), windy] {
            let mut pl = Host::new(&p).unwrap();
            let mut fan = [[0.0; 2]; ONBOARD_FAN];
            let (m, _) = pl.simulate_fan(&p, &mut fan).unwrap();
            assert_eq!(m, ONBOARD_BUDGET);
            let mut equal = 0;
            let mut total = 0;
            for i in 0..10 {
                for j in 0..10 {
                    let (a, b) = (i as f32 * 0.25, 0.1 + j as f32 * 0.25);
                    let fast = pl.score_shortcut(&p, &fan, a, b).unwrap();
                    let (full, _) = pl.score_full(&p, a, b).unwrap();
                    total += 1;
                    equal += usize::from(fast == full);
                    assert!(
                        (fast - full).abs() <= 2.0 / m as f32 + 0.005,
                        "window ({a}, {b}): shortcut {fast} full {full}"
                    );
                }
            }
            assert_eq!(equal, total, "{equal} of {total} windows agree exactly");
        }
    }

    #[test]
    fn decision_beats_spraying_the_whole_pass_and_is_deterministic() {
        let p = Pass::<f32>::builtin();
        let a = onboard(&p);
        assert_eq!(a, onboard(&p));
        assert_eq!(a.method, Method::Shortcut);
        assert_eq!(a.evaluations, 88);
        assert!(a.t_i < a.t_f && a.t_i >= 0.0 && a.t_f <= p.scenario.t_total);
        let mut pl = Host::new(&p).unwrap();
        let (whole, _) = pl.score_full(&p, 0.0, p.scenario.t_total).unwrap();
        assert!(a.pi < whole, "decision {} vs whole pass {whole}", a.pi);
        // The reported cost is the chosen window's.
        let (full, _) = pl.score_full(&p, a.t_i, a.t_f).unwrap();
        assert_eq!(full, a.pi);
    }

    fn log_law(p: &mut Pass<f32>) {
        p.scenario.wind.log_law = Some(crate::scenario::LogLaw {
            u_star: 0.3,
            z0: 0.02,
            direction: 0.7,
        });
    }

    #[test]
    fn shortcut_is_exact_in_a_log_law_wind() {
        // A log-law wind depends on height alone: the shortcut applies, and agrees with full
        // evaluation on every window of a sweep (with and without a constant part, one and
        // three nozzles).
        let mut a = Pass::<f32>::builtin();
        log_law(&mut a);
        let mut b = a;
        b.scenario.wind.constant = [2.0, -3.0, 0.0];
        b.scenario.geometry = crate::scenario::Geometry::seed(crate::scenario::Nozzles::All);
        b.state.velocity[0] = 4.0;
        for p in [a, b] {
            assert!(p.shortcut_exact());
            assert_eq!(p.method(), Method::Shortcut);
            let mut pl = Host::new(&p).unwrap();
            let mut fan = [[0.0; 2]; ONBOARD_FAN];
            let (m, _) = pl.simulate_fan(&p, &mut fan).unwrap();
            assert_eq!(m, ONBOARD_BUDGET);
            let (mut equal, mut total) = (0, 0);
            for i in 0..10 {
                for j in 0..10 {
                    let (t_i, t_f) = (i as f32 * 0.25, 0.1 + j as f32 * 0.25);
                    let fast = pl.score_shortcut(&p, &fan, t_i, t_f).unwrap();
                    let (full, _) = pl.score_full(&p, t_i, t_f).unwrap();
                    total += 1;
                    equal += usize::from(fast.to_bits() == full.to_bits());
                }
            }
            assert_eq!(equal, total, "{equal} of {total} windows agree exactly");
        }
        // The decision takes the shortcut and reports the window's full-evaluation cost.
        let d = onboard(&a);
        assert_eq!(d.method, Method::Shortcut);
        let mut pl = Host::new(&a).unwrap();
        assert_eq!(pl.score_full(&a, d.t_i, d.t_f).unwrap().0, d.pi);
    }

    /// The turning, rolling and climbing passes the interpolated method is checked on.
    fn non_straight_passes() -> [(&'static str, Pass<f32>); 8] {
        let base = Pass::<f32>::builtin();
        let with = |f: &dyn Fn(&mut Pass<f32>)| {
            let mut p = base;
            f(&mut p);
            p
        };
        [
            ("omega_z 0.05", with(&|p| p.state.omega = [0.0, 0.0, 0.05])),
            ("omega_z 0.3", with(&|p| p.state.omega = [0.0, 0.0, 0.3])),
            (
                "omega_z -0.3 coordinated, crosswind",
                with(&|p| {
                    p.state.omega = [0.0, 0.0, -0.3];
                    p.scenario.coordinated = true;
                    p.scenario.wind.constant = [3.0, -2.0, 0.0];
                }),
            ),
            (
                "omega (0.1, -0.1, 0.3)",
                with(&|p| p.state.omega = [0.1, -0.1, 0.3]),
            ),
            (
                "omega (0.1, -0.1, 0.3) coordinated, three nozzles",
                with(&|p| {
                    p.state.omega = [0.1, -0.1, 0.3];
                    p.scenario.coordinated = true;
                    p.scenario.geometry =
                        crate::scenario::Geometry::seed(crate::scenario::Nozzles::All);
                }),
            ),
            ("climb 2 m/s", with(&|p| p.state.velocity[2] = 2.0)),
            (
                "descent 2 m/s, omega_z 0.1, log-law wind",
                with(&|p| {
                    p.state.velocity[2] = -2.0;
                    p.state.omega[2] = 0.1;
                    p.scenario.coordinated = true;
                    log_law(p);
                }),
            ),
            (
                "omega_z 0.2, valve delays",
                with(&|p| {
                    p.state.omega[2] = 0.2;
                    p.valve = Valve {
                        delay_on: 0.4,
                        delay_off: 0.6,
                    };
                }),
            ),
        ]
    }

    /// The largest distance between the interpolated and the fully evaluated landing point of
    /// every parcel of a sweep of windows of `p` (and the count of windows whose `Pi` differ).
    fn interpolation_error(p: &Pass<f32>) -> (f64, usize, usize) {
        let mut pl = Host::new(p).unwrap();
        let mut fan = vec![[0.0_f32; 2]; (p.fast.knots * ONBOARD_BUDGET) as usize];
        let (m, _) = pl.simulate_knots(p, &mut fan).unwrap();
        let mut ev = Integrator::<f32, 16>::with_targets(&p.scenario, &[[0.0; 2]]).unwrap();
        let (lo, t) = (p.valve.delay_on, p.scenario.t_total);
        let mut worst = 0.0_f64;
        let (mut differ, mut total) = (0, 0);
        for i in 0..7 {
            for j in 0..7 {
                let a = lo + (t - lo) * i as f32 / 7.0;
                let b = lo + (t - lo) * (0.1 + j as f32) / 7.0;
                let (a, b) = if b < a { (b, a) } else { (a, b) };
                ev.evaluate(&p.design(a, b), &mut |r: &ParcelRecord<f32>| {
                    if r.fate == Fate::Landed {
                        let l = Host::interpolated_landing(p, &fan, m, r.index, r.release_time);
                        let f = p.frame.model_to_field(r.landing[0], r.landing[1]);
                        let d = f64::from(l[0] - f[0]).hypot(f64::from(l[1] - f[1]));
                        worst = worst.max(if d.is_finite() { d } else { f64::INFINITY });
                    }
                })
                .unwrap();
                let fast = pl.score_interpolated(p, &fan, a, b).unwrap();
                let (full, _) = pl.score_full(p, a, b).unwrap();
                total += 1;
                differ += usize::from(fast != full);
            }
        }
        (worst, differ, total)
    }

    #[test]
    fn interpolated_landings_are_within_the_bound() {
        for (name, p) in non_straight_passes() {
            assert_eq!(p.method(), Method::Interpolated, "{name}");
            let (worst, differ, total) = interpolation_error(&p);
            std::println!(
                "{name}: {} knots, worst landing error {worst:.4} m, {differ} of {total} windows' Pi differ",
                p.fast.knots
            );
            assert!(worst <= f64::from(INTERPOLATION_BOUND), "{name}: {worst} m");
        }
    }

    #[test]
    #[ignore = "a report: the interpolated method's error against the knot count"]
    fn interpolation_error_by_knots() {
        for knots in 4..=MAX_KNOTS {
            let mut w = 0.0_f64;
            for (_, mut p) in non_straight_passes() {
                p.fast.knots = knots;
                w = w.max(interpolation_error(&p).0);
            }
            std::println!("{knots} knots: worst landing error {w:.4} m");
        }
    }

    /// The worst landing-point distance, over every parcel of the whole pass, between the
    /// shortcut planned for `p` snapped to straight level flight and full evaluation of `p`.
    fn snapping_error(p: &Pass<f32>) -> f64 {
        let mut flat = *p;
        flat.state.omega = [0.0; 3];
        flat.state.velocity[2] = 0.0;
        let mut pl = Host::new(&flat).unwrap();
        let mut fan = [[0.0; 2]; ONBOARD_BUDGET as usize];
        pl.simulate_fan(&flat, &mut fan).unwrap();
        let v = flat
            .frame
            .model_to_field(flat.state.velocity[0], flat.state.velocity[1]);
        let mut ev = Integrator::<f32, 16>::with_targets(&p.scenario, &[[0.0; 2]]).unwrap();
        let mut worst = 0.0_f64;
        ev.evaluate(
            &p.design(0.0, p.scenario.t_total),
            &mut |r: &ParcelRecord<f32>| {
                if let (Fate::Landed, Some(l)) = (r.fate, fan.get(r.index as usize)) {
                    let t = r.release_time;
                    let s = [l[0] + v[0] * t, l[1] + v[1] * t];
                    let f = p.frame.model_to_field(r.landing[0], r.landing[1]);
                    worst = worst.max(f64::from(s[0] - f[0]).hypot(f64::from(s[1] - f[1])));
                }
            },
        )
        .unwrap();
        worst
    }

    #[test]
    fn dead_band_landing_error() {
        // The landing error of planning a pass with small rates (or a small climb) as straight
        // level flight, measured: the module docs' table and the defaults come from it.
        let base = Pass::<f32>::builtin();
        let band = FastPath::<f32>::onboard();
        for (what, x, set) in [
            ("yaw rate", 1e-4_f32, 0usize),
            ("yaw rate", 1e-3, 0),
            ("yaw rate", 1e-2, 0),
            ("roll rate", 1e-4, 1),
            ("roll rate", 1e-3, 1),
            ("pitch rate", 1e-4, 2),
            ("pitch rate", 1e-3, 2),
            ("climb", 0.01, 3),
            ("climb", 0.1, 3),
        ] {
            let mut p = base;
            match set {
                0 => p.state.omega[2] = x,
                1 => p.state.omega[1] = x,
                2 => p.state.omega[0] = x,
                _ => p.state.velocity[2] = x,
            }
            let e = snapping_error(&p);
            std::println!("{what} {x}: worst landing error {e:.4} m");
            let inside = if set == 3 {
                x <= band.climb_dead_band
            } else {
                x <= band.rate_dead_band
            };
            if inside {
                // The defaults keep the error of snapping within the interpolated method's
                // bound.
                assert!(e <= f64::from(INTERPOLATION_BOUND), "{what} {x}: {e} m");
                assert_eq!(p.method(), Method::Shortcut);
            } else {
                assert_ne!(p.method(), Method::Shortcut);
            }
        }
    }

    #[test]
    fn methods_are_chosen_by_the_pass() {
        let p = Pass::<f32>::builtin();
        assert_eq!(p.method(), Method::Shortcut);
        let mut q = p;
        q.state.omega[2] = 0.05;
        assert_eq!(q.method(), Method::Interpolated);
        q.fast.knots = 0;
        assert_eq!(q.method(), Method::Full);
        let mut q = p;
        q.state.omega[2] = 0.05;
        q.scenario.horizon = Horizon::Truncate;
        assert_eq!(q.method(), Method::Full);
        // Inside the dead-band: the snapped pass, the shortcut.
        let mut q = p;
        q.state.omega = [-5e-5, 1e-4, 2e-5];
        q.state.velocity[2] = -0.01;
        assert!(!q.shortcut_exact());
        assert_eq!(q.method(), Method::Shortcut);
        assert_eq!(q.snapped().state, p.state);
        q.fast = FastPath::EXACT;
        assert_eq!(q.method(), Method::Full);
        // Bad settings are named.
        for (f, e) in [
            (
                FastPath {
                    knots: 3,
                    ..FastPath::onboard()
                },
                Error::OutOfRange("fast.knots"),
            ),
            (
                FastPath {
                    knots: MAX_KNOTS + 1,
                    ..FastPath::onboard()
                },
                Error::OutOfRange("fast.knots"),
            ),
            (
                FastPath {
                    rate_dead_band: -1.0,
                    ..FastPath::onboard()
                },
                Error::Negative("fast.rate_dead_band"),
            ),
            (
                FastPath {
                    climb_dead_band: f32::NAN,
                    ..FastPath::onboard()
                },
                Error::NonFinite("fast.climb_dead_band"),
            ),
        ] {
            let mut q = p;
            q.fast = f;
            assert_eq!(q.validate(16), Err(e));
        }
        // The interpolated scoring refuses passes it is not for; short buffers are errors.
        let mut q = p;
        q.state.omega[2] = 0.1;
        let mut pl = Host::new(&q).unwrap();
        let mut fan = [[0.0; 2]; 100];
        assert!(matches!(
            pl.simulate_knots(&q, &mut fan),
            Err(Error::Capacity {
                what: "fan parcels",
                needed: 480,
                capacity: 100
            })
        ));
        q.scenario.horizon = Horizon::Truncate;
        assert_eq!(
            pl.score_interpolated(&q, &fan, 0.0, 1.0),
            Err(Error::OutOfRange("interpolated"))
        );
        // Four knots, the fewest, are scored; three are refused even on an unvalidated pass.
        let mut q = p;
        q.state.omega[2] = 0.1;
        q.fast.knots = 4;
        let mut fan = [[0.0; 2]; ONBOARD_FAN];
        pl.simulate_knots(&q, &mut fan).unwrap();
        assert!(
            pl.score_interpolated(&q, &fan, 0.5, 1.5)
                .unwrap()
                .is_finite()
        );
        q.fast.knots = 3;
        assert_eq!(
            pl.score_interpolated(&q, &fan, 0.5, 1.5),
            Err(Error::OutOfRange("interpolated"))
        );
    }

    #[test]
    fn interpolated_decision_reports_its_window_and_is_deterministic() {
        let mut p = Pass::<f32>::builtin();
        p.state.omega = [0.0, 0.0, 0.1];
        let a = onboard(&p);
        assert_eq!(a, onboard(&p));
        assert_eq!(a.method, Method::Interpolated);
        assert_eq!(a.evaluations, 88);
        let mut pl = Host::new(&p).unwrap();
        let mut fan = [[0.0; 2]; ONBOARD_FAN];
        let (m, steps) = pl.simulate_knots(&p, &mut fan).unwrap();
        assert_eq!((m, steps), (a.parcels, a.steps));
        assert_eq!(pl.score_interpolated(&p, &fan, a.t_i, a.t_f).unwrap(), a.pi);
        let (whole, _) = pl.score_full(&p, 0.0, p.scenario.t_total).unwrap();
        assert!(a.pi < whole, "decision {} vs whole pass {whole}", a.pi);
    }

    #[test]
    fn fans_in_parts_are_the_whole_fans_bit_for_bit() {
        // The resumable search integrates a log-law pass's fans in parts (evaluate_parcels):
        // every landing is the whole fan's, bit for bit, for the shortcut's fan and the knot
        // fans, whatever the part count.
        let mut p = Pass::<f32>::builtin();
        log_law(&mut p);
        let mut q = p;
        q.state.omega = [0.1, -0.1, 0.3];
        let bits = |f: &[[f32; 2]]| f.iter().map(|l| l.map(f32::to_bits)).collect::<Vec<_>>();
        let mut pl = Host::new(&p).unwrap();
        let mut whole = [[0.0; 2]; ONBOARD_FAN];
        let (m, steps) = pl.simulate_fan(&p, &mut whole).unwrap();
        let mut knots = [[0.0; 2]; ONBOARD_FAN];
        let (mk, ksteps) = pl.simulate_knots(&q, &mut knots).unwrap();
        for parts in [2, 3, 7] {
            let mut ev = pl.start(&p).unwrap();
            let mut fan = [[1.0; 2]; ONBOARD_FAN];
            let mut s = 0;
            for part in 0..parts {
                let (n, st) = Host::fan(&mut ev, &p, &mut fan, part, parts).unwrap();
                assert_eq!(n, m);
                s += st;
            }
            assert_eq!(bits(&fan), bits(&whole), "{parts} parts");
            assert_eq!(s, steps);
            let mut fan = [[1.0; 2]; ONBOARD_FAN];
            let mut s = 0;
            for k in 0..q.fast.knots {
                for part in 0..parts {
                    s += Host::knot(&q, &mut fan, k, mk, part, parts).unwrap();
                }
            }
            assert_eq!(bits(&fan), bits(&knots), "{parts} parts");
            assert_eq!(s, ksteps);
        }
        assert_eq!(p.fan_parts(), LOG_LAW_FAN_PARTS);
        assert_eq!(Pass::<f32>::builtin().fan_parts(), 1);
    }

    #[test]
    fn interpolated_scoring_samples_four_release_times_per_parcel() {
        // A budgeted window is scored with RELEASE_SAMPLES M release times, sample i the
        // landing of knot-fan parcel i mod M released at its own time (the module docs).
        let mut p = Pass::<f32>::builtin();
        p.state.omega = [0.0, 0.0, 0.1];
        p.scenario.parcel_budget = Some(16);
        let mut pl = Host::new(&p).unwrap();
        let mut fan = [[0.0; 2]; 5 * 16];
        let (m, _) = pl.simulate_knots(&p, &mut fan).unwrap();
        assert_eq!(m, 16);
        for (a, b) in [(0.6_f32, 1.9_f32), (1.0, 1.2), (0.0, 2.5)] {
            let pi = pl.score_interpolated(&p, &fan, a, b).unwrap();
            let mut sc = p.scenario;
            sc.parcel_budget = Some(RELEASE_SAMPLES * m);
            let c = parcel_count(&p.design(a, b), &sc).unwrap();
            assert_eq!(c.simulated, 64);
            pl.field.clear_hits();
            let mut hit = 0;
            for i in 0..c.simulated {
                let l = Host::interpolated_landing(&p, &fan, m, i % m, c.time(i));
                hit += u32::from(pl.field.hit(l[0], l[1]));
            }
            let want = pl.score(&p.scenario, hit, c.simulated).pi;
            assert_eq!(pi.to_bits(), want.to_bits(), "window ({a}, {b})");
        }
        // A window with fewer physical parcels than that scores each of them once.
        let mut q = p;
        q.sprayer.zeta = 0.02;
        let mut pl = Host::new(&q).unwrap();
        let (m, _) = pl.simulate_knots(&q, &mut fan).unwrap();
        assert_eq!(m, 11);
        let c = parcel_count(&q.design(0.5, 1.5), &q.scenario).unwrap();
        assert!(c.physical < u64::from(m));
        pl.score_interpolated(&q, &fan, 0.5, 1.5).unwrap();
    }

    #[test]
    fn full_method_is_used_when_the_aircraft_turns() {
        let mut p = Pass::<f32>::builtin();
        p.fast.knots = 0;
        p.state.omega = [0.0, 0.0, 0.05];
        p.scenario.parcel_budget = Some(16);
        p.search = Settings {
            population: 4,
            parents: 2,
            children: 2,
            new_genes: 0,
            generations: 2,
            readapt_every: 0,
            seed: 1,
        };
        let mut pl = Host::new(&p).unwrap();
        let d = pl.decide(&p, &mut []).unwrap();
        assert_eq!(d.method, Method::Full);
        assert_eq!(d.evaluations, 4 + 2);
        assert!(d.steps > 0);
        let (pi, _) = pl.score_full(&p, d.t_i, d.t_f).unwrap();
        assert_eq!(pi, d.pi);
    }
}
