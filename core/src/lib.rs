//! # cropdust-core
//!
//! The `no_std`, allocation-free simulation core of **cropdust**: parcels released from a moving,
//! rotating aircraft fall under gravity, wind and Chow's drag law; landed parcels are scored
//! against a target field; a compact genetic algorithm searches the design space.
//!
//! `../shared/MODEL.md` (the project's model statement) is the specification; the module docs
//! say where a choice was made that it leaves open.
//!
//! Design rules, after `heapless` and `smoltcp`:
//! * no heap, no panics on any input: capacities are const generics, bad input gets an
//!   [`Error`], and work larger than a buffer is batched;
//! * one numeric abstraction, [`Real`], for `f32` (production, firmware) and `f64` (cross-checks);
//!   maths by `libm::` path; no `f64` in the `f32` path; no fused multiply-add;
//! * same seeds, same bits, on every machine.
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]
#![deny(unsafe_code)]

pub mod aircraft;
pub mod drag;
pub mod error;
pub mod eval;
#[cfg(feature = "fixed")]
pub mod fixed;
pub mod geodetic;
pub mod real;
pub mod rng;
pub mod scenario;
pub mod spectrum;
pub mod targets;
pub mod wind;

pub use error::Error;
pub use eval::{Evaluator, Fate, NoSink, Outcome, ParcelRecord, ParcelSink, SeedEvaluator};
pub use real::Real;
pub use scenario::{
    Design, Horizon, NVARS, Noise, Nozzles, Scenario, Scheme, VAR_NAMES, Waste, Wind,
};
pub use spectrum::Spectrum;

pub mod ga;
pub mod timing;

// The kernels: crate-private, or public with the `internals` feature (unstable, outside semver:
// for the workspace's host, tests, fuzz targets, benches and Python bindings). One declaration
// per case; no outer doc comment, so that the module's own docs (and their links) serve both.
#[cfg(feature = "internals")]
pub mod integrate;
#[cfg(not(feature = "internals"))]
#[allow(dead_code)]
pub(crate) mod integrate;
#[cfg(feature = "internals")]
pub mod isa;
#[cfg(not(feature = "internals"))]
#[allow(dead_code)]
pub(crate) mod isa;
#[cfg(feature = "internals")]
pub mod release;
#[cfg(not(feature = "internals"))]
#[allow(dead_code)]
pub(crate) mod release;
