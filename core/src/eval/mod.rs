//! Evaluating one design on one scenario: release, flight, landing, scoring (MODEL.md 1-4).
//!
//! Parcels flow through a fixed buffer of `B` lanes laid out as a structure of arrays. Each sweep
//! makes one step attempt for every active lane (the loop vectorises on the host), then the lanes
//! that landed or reached their horizon are retired (landing interpolated, hit test, record to
//! the sink) and refilled with the next parcels of the release schedule. On hosts the per-parcel
//! work is batched as well, in loops that vectorise: parcels are released 64 at a time, and a
//! sweep computes the first-stage accelerations of its new lanes and the landings of its retired
//! ones together. On Cortex-M each parcel is released and landed on its own (no buffer memory,
//! branches that skip work). Memory does not grow with the number of parcels `N`; a parcel's
//! result does not depend on `B`, on its lane or on the path (tested bit for bit).
//!
//! ```
//! use cropdust_core::{Design, Scenario};
//! use cropdust_core::eval::{NoSink, SeedEvaluator};
//!
//! let scenario = Scenario::<f32>::seed();
//! let mut ev = SeedEvaluator::<f32>::new(&scenario).unwrap();
//! let mut design = Design::seed_midpoint(scenario.t_total);
//! design.radius = 0.2; // 1305 parcels: quick
//! design.r0 = [100.0, -100.0, 175.0]; // a pass over the field
//! let out = ev.evaluate(&design, &mut NoSink).unwrap();
//! assert!(out.targets_hit > 0 && out.pi < 2.0);
//! assert_eq!(out.landed + out.lost + out.truncated + out.step_limited, out.simulated);
//! ```
//!
//! The modules, one at a time:
//! * [`evaluator`]: the [`Evaluator`], which releases, flies and scores one design's parcels;
//! * [`outcome`]: what it reports, each parcel's [`ParcelRecord`] and the design's [`Outcome`];
//! * `lanes`: the structure-of-arrays lane buffer and its sweep;
//! * `kernel`: the chunk kernels, one step attempt per lane over a local chunk of lanes;
//! * `landings`: the lanes a sweep retires and their landings, interpolated together;
//! * `dispatch`: the sweep's SSE2, AVX2 and AVX-512 compilations, picked at run time (the
//!   host can limit them with the `internals` feature's `VectorIsa`).

mod dispatch;
pub mod evaluator;
mod kernel;
mod landings;
mod lanes;
pub mod outcome;
#[cfg(test)]
mod tests;

/// The batch loop's vector instruction sets (unstable internals: feature `internals`).
#[cfg(feature = "internals")]
pub use crate::isa::VectorIsa;
pub use crate::release::{Count, MAX_PARCELS, parcel_count};
pub use evaluator::{Evaluator, SeedEvaluator, needs_droplets};
pub use outcome::{Fate, NoSink, Outcome, ParcelRecord, ParcelSink};

/// Landings interpolated together: those of the lanes a sweep retires into its buffer.
const LAND_AHEAD: usize = RETIRE_AHEAD;

/// Lanes a host sweep can retire into its buffer ([`Retired`]); 0 elsewhere, where the
/// evaluation retires and scores each finished lane at once, and no memory is spent on it.
const RETIRE_AHEAD: usize = if VECTOR_LOOPS { 64 } else { 0 };

/// Parcels released ahead in one block on hosts (1 elsewhere, where the block is not used: no
/// memory for it on the firmware's stack).
const RELEASE_AHEAD: usize = if VECTOR_LOOPS { 64 } else { 1 };

/// Whether the batch loop is written for vector units (chunks of lanes, branch-free landing):
/// where the loops vectorise. Elsewhere (Cortex-M) lanes are stepped and landed one by one,
/// with branches that skip work. The results are the same bits either way.
const VECTOR_LOOPS: bool = cfg!(any(
    target_arch = "x86_64",
    target_arch = "x86",
    target_arch = "aarch64"
));
