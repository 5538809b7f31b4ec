//! What an evaluation reports: each parcel's [`ParcelRecord`] (with its [`Fate`]) to a
//! [`ParcelSink`], and the design's scores in an [`Outcome`] (MODEL.md 4).

use crate::real::Real;

/// How a parcel's flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Fate {
    /// Reached the ground (landing point interpolated to z = 0).
    Landed,
    /// Still airborne after `max_flight_time`: drift, hits nothing.
    Lost,
    /// `Truncate` horizon: airborne at `T`, scored at its ground projection.
    Truncated,
    /// Abandoned after `max_steps_per_parcel` step attempts; hits nothing.
    StepLimited,
}

/// One computational parcel's result, passed to a [`ParcelSink`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ParcelRecord<R> {
    /// Computational index (release order).
    pub index: u32,
    /// Nozzle: 0 left, 1 centre, 2 right.
    pub nozzle: u8,
    /// Release time, s.
    pub release_time: R,
    /// Release position, m.
    pub release_pos: [R; 3],
    /// Release velocity, m/s.
    pub release_vel: [R; 3],
    /// Where it was scored (x, y), m: the landing point, or the ground projection for
    /// `Truncated`, or the last position for `Lost` and `StepLimited`.
    pub landing: [R; 2],
    /// Flight time, s.
    pub flight_time: R,
    /// How the flight ended.
    pub fate: Fate,
    /// Whether it hit at least one target.
    pub hit: bool,
}

/// Receives every parcel's record, in completion order (not index order).
pub trait ParcelSink<R> {
    /// Called once per computational parcel.
    fn record(&mut self, rec: &ParcelRecord<R>);
}

/// A sink that discards records.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSink;

impl<R> ParcelSink<R> for NoSink {
    #[inline]
    fn record(&mut self, _: &ParcelRecord<R>) {}
}

impl<R, F: FnMut(&ParcelRecord<R>)> ParcelSink<R> for F {
    fn record(&mut self, rec: &ParcelRecord<R>) {
        self(rec)
    }
}

/// The result of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Outcome<R> {
    /// Physical parcels `N`.
    pub n_physical: u64,
    /// Computational parcels simulated (`N`, or the budget, each then standing for
    /// `n_physical / simulated` physical parcels).
    pub simulated: u32,
    /// Parcels that reached the ground.
    pub landed: u32,
    /// Parcels lost to drift (airborne past `max_flight_time`).
    pub lost: u32,
    /// Parcels airborne at `T` under the `Truncate` horizon.
    pub truncated: u32,
    /// Parcels abandoned at the step limit.
    pub step_limited: u32,
    /// Targets in the field, `T_tot`.
    pub targets_total: u32,
    /// Targets hit, `T_h`.
    pub targets_hit: u32,
    /// Computational parcels that hit at least one target, `P_h` (in computational parcels).
    pub parcels_hit: u32,
    /// `1 - T_h / T_tot`.
    pub pi1: R,
    /// `1 - P_h / P_tot` (1 when nothing is released).
    pub pi2: R,
    /// `w1 pi1 + w2 pi2`.
    pub pi: R,
    /// Step attempts made, all parcels together.
    pub steps: u64,
}

impl<R: Real> Outcome<R> {
    /// `true` when the scores count weighted computational parcels (a parcel budget applied).
    pub fn weighted(&self) -> bool {
        (self.simulated as u64) < self.n_physical
    }
}
