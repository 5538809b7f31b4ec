//! The work the firmware measures: the core's on-board release-timing decision for the built-in
//! pass ([`Pass::builtin`]), exactly as the host computes it (`onboard_decision`, or
//! `cropdust_core::fixed::onboard_decision_fx` in the `fixed` build).
//!
//! The real type (`cfg(real_fixed)`, set by build.rs): by default fixed point on the Cortex-M0
//! and `f32` on the Cortex-M4F; the cargo features `fixed` and `f32` force one. The defaults
//! come from the measured guest instructions per decision (run.sh has the figures): on the M0,
//! which has no FPU, the fixed-point decision takes about 40 % fewer instructions than the
//! software-f32 one, for about 16 KB more static RAM (64-bit reals), well within the board's
//! 64 KB; on the M4F the hardware f32 decision is several times faster than fixed point.
//! Values are printed in decimal and as their exact bit patterns: 8 hex digits (IEEE-754) for
//! `f32`, 16 (the raw I32F32 bits) for `Fx`.
use cropdust_core::Error;
use cropdust_core::timing::{Decision, Method, Pass};

#[cfg(not(real_fixed))]
pub use cropdust_core::timing::Onboard as Planner;
/// The on-board decision in the planner's real type.
#[cfg(not(real_fixed))]
pub use cropdust_core::timing::onboard_decision as decide;
/// The real type of the planner.
#[cfg(not(real_fixed))]
pub type R = f32;

#[cfg(real_fixed)]
pub use cropdust_core::fixed::OnboardFx as Planner;
/// The on-board decision in the planner's real type.
#[cfg(real_fixed)]
pub use cropdust_core::fixed::onboard_decision_fx as decide;
/// The real type of the planner.
#[cfg(real_fixed)]
pub type R = cropdust_core::fixed::Fx;

/// The bit pattern of `x` (IEEE-754 for `f32`, the raw I32F32 bits for `Fx`), widened.
#[cfg(feature = "stress")]
pub fn bits(x: R) -> u64 {
    #[cfg(not(real_fixed))]
    return u64::from(x.to_bits());
    #[cfg(real_fixed)]
    return x.to_bits() as u64;
}

/// The name of the real type, for the report.
pub const REAL: &str = if cfg!(real_fixed) {
    "fixed point I32F32 (cropdust_core::fixed::Fx)"
} else {
    "f32"
};

/// `x` rounded to six decimals, as (negative, integer part, millionths): the integer
/// `round(|x| * 10^6)` (halves away from zero) computed exactly from the raw I32F32 bits.
#[cfg(real_fixed)]
fn decimal(x: R) -> Option<(bool, u64)> {
    let b = x.to_bits();
    // Six decimals, rounded: (m * 10^6 + 2^31) / 2^32, in 128 bits (no overflow).
    let scaled = ((u128::from(b.unsigned_abs()) * 1_000_000 + (1 << 31)) >> 32) as u64;
    Some((b < 0, scaled)) // the former printer's sign: `-0.000000` for tiny negatives
}

/// `x` rounded to six decimals, as (negative, `round(|x| * 10^6)`), by integer arithmetic on the
/// IEEE-754 fields, so that the f32 firmware links no f64 routine (the symbol check of run.sh);
/// `None` when `x` is not finite or `|x| >= 10^9` (printed as `NaN` or `(large)`).
///
/// The same text as the former printer, `(x as f64 * 1e6 ± 0.5) as i64`: for `|x| < 10^9` the
/// f64 product `|x| * 10^6` is exact (24 + 14 significant bits) and adding 0.5 is exact below
/// 2^52, so that printer computed `floor(|x| * 10^6 + 1/2)` exactly, as this one does.
#[cfg(not(real_fixed))]
fn decimal(x: R) -> Option<(bool, u64)> {
    if !x.is_finite() || x.abs() >= 1.0e9 {
        return None;
    }
    let bits = x.to_bits();
    let exp = ((bits >> 23) & 0xff) as i32;
    // |x| = m * 2^e with m an integer of at most 24 bits (subnormals: exp 0, no hidden bit).
    let (m, e) = if exp == 0 {
        (u64::from(bits & 0x7f_ffff), -149)
    } else {
        (u64::from(bits & 0x7f_ffff | 0x80_0000), exp - 150)
    };
    let p = m * 1_000_000; // < 2^44
    let scaled = if e >= 0 {
        // |x| < 10^9: p * 2^e < 10^15, no overflow.
        p << e
    } else if e > -64 {
        let k = e.unsigned_abs();
        (p + (1 << (k - 1))) >> k // floor(p / 2^k + 1/2); p + 2^62 < 2^63
    } else {
        0 // p / 2^k < 2^-20
    };
    Some((bits >> 31 == 1 && scaled != 0, scaled))
}

/// The text for a value [`decimal`] does not show (f32 only: every I32F32 value is shown).
fn unshown(x: R) -> &'static str {
    #[cfg(not(real_fixed))]
    if x.is_nan() {
        return "NaN";
    }
    let _ = x;
    "(large)"
}

/// A value and its exact bit pattern, as `<decimal> (0x<hex>)`: six decimals, rounded (by
/// integer arithmetic: `core`'s float formatting would add about 14 KB of flash), and 8 hex
/// digits (IEEE-754) for `f32`, 16 (the raw I32F32 bits) for `Fx`. The bit patterns are the
/// exact values; tests/firmware.rs compares them with the host's.
pub struct Shown(pub R);

impl defmt::Format for Shown {
    fn format(&self, f: defmt::Formatter) {
        match decimal(self.0) {
            Some((negative, scaled)) => defmt::write!(
                f,
                "{=str}{=u64}.{=u64:06}",
                if negative { "-" } else { "" },
                scaled / 1_000_000,
                scaled % 1_000_000
            ),
            None => defmt::write!(f, "{=str}", unshown(self.0)),
        }
        #[cfg(not(real_fixed))]
        defmt::write!(f, " ({=u32:#010x})", self.0.to_bits());
        #[cfg(real_fixed)]
        defmt::write!(f, " ({=u64:#018x})", self.0.to_bits() as u64);
    }
}

/// The state the planner is fed each tick. Today: the built-in pass ([`Pass::builtin`]); the
/// flight-log replay (MODEL.md 11) will feed the aircraft's state from the log here.
pub struct State {
    /// The pass to plan.
    pub pass: Pass<R>,
}

/// The commands a tick publishes: the release window (open the valve at `T_i`, close it at
/// `T_f`) and its cost.
#[derive(Clone, Copy)]
pub struct Commands {
    /// The decision the window comes from.
    pub decision: Decision<R>,
}

/// The work of one 5 Hz tick: plans `state` and returns the commands to publish. Today it runs
/// the whole on-board decision ([`decide`]); the bounded, resumable step of MODEL.md 11 (at most
/// E evaluations per tick, warm start from the last decision) replaces this one call.
pub fn tick(planner: &mut Planner, state: &State) -> Result<Commands, Error> {
    Ok(Commands {
        decision: decide(planner, &state.pass)?,
    })
}

/// `tick <n>: ` (or nothing), before a logged line.
struct Prefix(Option<u32>);

impl defmt::Format for Prefix {
    fn format(&self, f: defmt::Formatter) {
        if let Some(n) = self.0 {
            defmt::write!(f, "tick {=u32}: ", n);
        }
    }
}

impl Commands {
    /// Logs the commands: the `decision:` and `pi:` lines carry the bit patterns that
    /// tests/firmware.rs compares with the host's; prefixed with `tick <n>: ` for a tick's.
    pub fn log(&self, tick: Option<u32>) {
        let prefix = Prefix(tick);
        let d = &self.decision;
        defmt::println!(
            "{}decision: T_i={} T_f={} s",
            prefix,
            Shown(d.t_i),
            Shown(d.t_f)
        );
        defmt::println!("{}pi: pi={} under the parcel budget", prefix, Shown(d.pi));
        defmt::println!(
            "{}search: {=u64} windows scored by {=str}, {=u32} parcels, {=u64} integration steps",
            prefix,
            d.evaluations,
            match d.method {
                Method::Shortcut => "the fan shortcut",
                Method::Full => "full evaluation",
            },
            d.parcels,
            d.steps
        );
    }
}

/// The mission set-up, done once before the first tick: validates the built-in pass and lays
/// out its target field in `planner` (in place: the planner lives in static memory).
pub fn setup(planner: &mut Planner) -> Result<(), Error> {
    planner.init(&Pass::<R>::builtin())
}

/// The state of tick `n` (1-based). Today every tick plans the built-in pass.
pub fn flight_state(_n: u32) -> State {
    State {
        pass: Pass::<R>::builtin(),
    }
}
