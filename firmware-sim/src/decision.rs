//! The work the firmware measures: the core's on-board release-timing decision for the built-in
//! pass ([`Pass::builtin`]), exactly as the host computes it ([`onboard_decision`]).
use cortex_m_semihosting::hprintln;
use cropdust_core::Error;
use cropdust_core::timing::{Decision, Method, Onboard, Pass, onboard_decision};

/// `x` in decimal with six decimals, by integer arithmetic: `core`'s float formatting would
/// add about 14 KB of flash for these three numbers. The bit patterns printed beside them are
/// the exact values.
struct Dec(f32);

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
    decision: Decision<f32>,
}

impl Report {
    /// Prints the decision; the `decision:` and `pi:` lines carry the IEEE-754 bits that
    /// tests/firmware.rs compares with the host's.
    pub fn print(&self) {
        let d = &self.decision;
        #[cfg(feature = "defmt")]
        defmt::println!("decision {}", d);
        hprintln!(
            "decision: T_i={} ({:#010x}) T_f={} ({:#010x}) s",
            Dec(d.t_i),
            d.t_i.to_bits(),
            Dec(d.t_f),
            d.t_f.to_bits()
        );
        hprintln!(
            "pi: pi={} ({:#010x}) under the parcel budget",
            Dec(d.pi),
            d.pi.to_bits()
        );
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
pub fn setup(planner: &mut Onboard) -> Result<Pass<f32>, Error> {
    let pass = Pass::<f32>::builtin();
    planner.init(&pass)?;
    Ok(pass)
}

/// The decision for one pass.
pub fn run(planner: &mut Onboard, pass: &Pass<f32>) -> Result<Report, Error> {
    Ok(Report {
        decision: onboard_decision(planner, pass)?,
    })
}
