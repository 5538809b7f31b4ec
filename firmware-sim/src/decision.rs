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
use crate::host::hprintln;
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

/// `x` in decimal with six decimals, by integer arithmetic on the raw I32F32 bits.
#[cfg(real_fixed)]
struct DecFx(R);

#[cfg(real_fixed)]
impl core::fmt::Display for DecFx {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let b = self.0.to_bits();
        let (sign, m) = if b < 0 {
            ("-", b.unsigned_abs())
        } else {
            ("", b as u64)
        };
        // Six decimals, rounded: (m * 10^6 + 2^31) / 2^32, in 128 bits (no overflow).
        let scaled = ((m as u128 * 1_000_000 + (1 << 31)) >> 32) as u64;
        write!(f, "{sign}{}.{:06}", scaled / 1_000_000, scaled % 1_000_000)
    }
}

/// A value and its exact bit pattern, as `<decimal> (0x<hex>)`.
struct Shown(R);

impl core::fmt::Display for Shown {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        #[cfg(not(real_fixed))]
        return write!(f, "{} ({:#010x})", Dec(self.0), self.0.to_bits());
        #[cfg(real_fixed)]
        return write!(f, "{} ({:#018x})", DecFx(self.0), self.0.to_bits());
    }
}

/// `x` in decimal with six decimals, by integer arithmetic: `core`'s float formatting would
/// add about 14 KB of flash for these three numbers. The bit patterns printed beside them are
/// the exact values.
#[cfg(not(real_fixed))]
struct Dec(f32);

#[cfg(not(real_fixed))]
impl core::fmt::Display for Dec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let x = self.0;
        if !x.is_finite() || x.abs() >= 1.0e9 {
            return f.write_str(if x.is_nan() { "NaN" } else { "(large)" });
        }
        // x * 1e6 rounded (|x| < 1e9, so it fits i64 exactly enough for six decimals of an f32).
        let scaled = (x as f64 * 1.0e6 + if x < 0.0 { -0.5 } else { 0.5 }) as i64;
        let (sign, m) = if scaled < 0 {
            ("-", -scaled)
        } else {
            ("", scaled)
        };
        write!(f, "{sign}{}.{:06}", m / 1_000_000, m % 1_000_000)
    }
}

/// What the firmware reports.
pub struct Report {
    decision: Decision<R>,
}

impl Report {
    /// Prints the decision; the `decision:` and `pi:` lines carry the IEEE-754 bits that
    /// tests/firmware.rs compares with the host's.
    pub fn print(&self) {
        let d = &self.decision;
        #[cfg(feature = "defmt")]
        defmt::println!("decision {}", d);
        hprintln!("real: {}", REAL);
        hprintln!("decision: T_i={} T_f={} s", Shown(d.t_i), Shown(d.t_f));
        hprintln!("pi: pi={} under the parcel budget", Shown(d.pi));
        hprintln!(
            "search: {} windows scored by {}, {} parcels, {} integration steps",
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

/// The mission set-up, done once before any pass: validates the built-in pass and lays out
/// its target field in `planner` (in place: the planner lives in static memory).
pub fn setup(planner: &mut Planner) -> Result<Pass<R>, Error> {
    let pass = Pass::<R>::builtin();
    planner.init(&pass)?;
    Ok(pass)
}

/// The decision for one pass.
pub fn run(planner: &mut Planner, pass: &Pass<R>) -> Result<Report, Error> {
    Ok(Report {
        decision: decide(planner, pass)?,
    })
}
