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
//! design.radius = 0.2; // a few hundred parcels: quick
//! let out = ev.evaluate(&design, &mut NoSink).unwrap();
//! assert!(out.pi >= 0.0 && out.pi <= 2.0);
//! assert_eq!(out.landed + out.lost + out.truncated + out.step_limited, out.simulated);
//! ```

use crate::aircraft::Kinematics;
use crate::drag::DragModel;
use crate::error::Error;
use crate::integrate::{self, Accel, Dynamics, Lane, Stepper, attempt, event, land};
use crate::real::Real;
use crate::release::noise_direction;
use crate::release::{Count, Release, ReleaseBlock, parcel_count, release, release_block_isa};
use crate::rng::{Stream, stream};
use crate::scenario::{Design, Horizon, Scenario, Scheme};
use crate::targets::TargetField;
use crate::wind::WindModel;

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

/// Structure-of-arrays lane buffer.
#[derive(Clone, Debug)]
struct Lanes<R, const B: usize> {
    x: [R; B],
    y: [R; B],
    z: [R; B],
    vx: [R; B],
    vy: [R; B],
    vz: [R; B],
    ax: [R; B],
    ay: [R; B],
    az: [R; B],
    tau: [R; B],
    dt: [R; B],
    tmax: [R; B],
    /// Start of the last attempt (for landing interpolation).
    px: [R; B],
    py: [R; B],
    pz: [R; B],
    pvx: [R; B],
    pvy: [R; B],
    pvz: [R; B],
    ev: [u8; B],
    /// Step attempts so far.
    steps: [u32; B],
    /// Whether the lane finished in the last sweep (set by `retire`).
    done: [bool; B],
    /// Each lane's parcel as released (the kernel does not touch it).
    meta: [Release<R>; B],
    /// The lanes that finished in the last sweep, in retirement order (when
    /// [`Lanes::BATCHED`]).
    out: Retired<R, RETIRE_AHEAD>,
    /// The last sweep's landings, before interpolation (hosts).
    landings: Landings<R, LAND_AHEAD>,
    /// Per chunk (indexed by its first lane): sweeps left in the always-sampling pass (see
    /// `sweep_with`).
    hot: [u8; B],
}

/// The parcels that finished in one sweep (at most `B`), in retirement order, with what scoring
/// them needs: where each is scored and its flight time.
#[derive(Clone, Debug)]
struct Retired<R, const B: usize> {
    /// Entries in use.
    n: usize,
    ev: [u8; B],
    /// Abandoned at the step limit.
    over: [bool; B],
    meta: [Release<R>; B],
    /// The landing point for `ev == LAND`, else the last position (x, y), m.
    x: [R; B],
    y: [R; B],
    /// Flight time, s.
    time: [R; B],
}

impl<R: Real, const B: usize> Retired<R, B> {
    fn new() -> Self {
        let z = [R::ZERO; B];
        Retired {
            n: 0,
            ev: [0; B],
            over: [false; B],
            meta: [Release::default(); B],
            x: z,
            y: z,
            time: z,
        }
    }

    /// Entry `k`'s scoring point (x, y) and flight time.
    #[inline(always)]
    fn put_scored(&mut self, k: usize, x: R, y: R, time: R) {
        if let (Some(px), Some(py), Some(pt)) =
            (self.x.get_mut(k), self.y.get_mut(k), self.time.get_mut(k))
        {
            (*px, *py, *pt) = (x, y, time);
        }
    }
}

/// The landings of one sweep (host path): both ends of each landing step, and the entry of
/// [`Retired`] each result goes to. Capacity `N` = [`LAND_AHEAD`]: 0 on the firmware, which
/// lands each parcel at once and so spends no memory on this.
#[derive(Clone, Debug)]
struct Landings<R, const N: usize> {
    n: usize,
    slot: [usize; N],
    x: [R; N],
    y: [R; N],
    z: [R; N],
    vx: [R; N],
    vy: [R; N],
    vz: [R; N],
    px: [R; N],
    py: [R; N],
    pz: [R; N],
    pvx: [R; N],
    pvy: [R; N],
    pvz: [R; N],
    tau: [R; N],
    dt: [R; N],
}

impl<R: Real, const N: usize> Landings<R, N> {
    fn new() -> Self {
        let z = [R::ZERO; N];
        Landings {
            n: 0,
            slot: [0; N],
            x: z,
            y: z,
            z,
            vx: z,
            vy: z,
            vz: z,
            px: z,
            py: z,
            pz: z,
            pvx: z,
            pvy: z,
            pvz: z,
            tau: z,
            dt: z,
        }
    }

    /// Interpolates every landing, in chunks of `CH` by the branch-free iteration
    /// ([`integrate::land_branch_free`]'s parts): one loop over the chunk per Newton iteration,
    /// which vectorises (a chunk's unused entries are computed too, and ignored). The rest, one
    /// by one by [`land`]. The results go to `out`: the same bits as [`land`] on each.
    #[inline(always)]
    fn land_into<const CH: usize, const B: usize>(&self, out: &mut Retired<R, B>) {
        let n = self.n.min(N);
        let mut k0 = 0;
        while k0 < n && k0 + CH <= N {
            self.land_chunk::<CH, B>(k0, n, out);
            k0 += CH;
        }
        for k in k0..n {
            let r0 = [self.px[k], self.py[k], self.pz[k]];
            let v0 = [self.pvx[k], self.pvy[k], self.pvz[k]];
            let r1 = [self.x[k], self.y[k], self.z[k]];
            let v1 = [self.vx[k], self.vy[k], self.vz[k]];
            let (x, y, t) = landing(r0, v0, r1, v1, self.tau[k], self.dt[k]);
            out.put_scored(self.slot[k], x, y, t);
        }
    }

    /// Lands entries `k0..k0 + CH` (the caller checks `k0 + CH <= N`); those below `n` go to
    /// `out`.
    #[inline(always)]
    fn land_chunk<const CH: usize, const B: usize>(
        &self,
        k0: usize,
        n: usize,
        out: &mut Retired<R, B>,
    ) {
        let g = |a: &[R; N]| -> [R; CH] { window(a, k0) };
        let (px, py, pz) = (g(&self.px), g(&self.py), g(&self.pz));
        let (pvx, pvy, pvz) = (g(&self.pvx), g(&self.pvy), g(&self.pvz));
        let (x, y, z) = (g(&self.x), g(&self.y), g(&self.z));
        let (vx, vy, vz, dt) = (g(&self.vx), g(&self.vy), g(&self.vz), g(&self.dt));
        let tau = g(&self.tau);
        let (mut m0, mut m1) = ([R::ZERO; CH], [R::ZERO; CH]);
        for j in 0..CH {
            (m0[j], m1[j]) = (dt[j] * pvz[j], dt[j] * vz[j]);
        }
        let mut t = [R::ZERO; CH];
        let mut lo = [R::ZERO; CH];
        let mut hi = [R::ZERO; CH];
        let mut done = [false; CH];
        for j in 0..CH {
            let s = integrate::LandNewton::start(pz[j], z[j]);
            (t[j], lo[j], hi[j], done[j]) = (s.t, s.lo, s.hi, s.done);
        }
        for _ in 0..8 {
            for j in 0..CH {
                let mut s = integrate::LandNewton {
                    t: t[j],
                    lo: lo[j],
                    hi: hi[j],
                    done: done[j],
                };
                s.iterate(pz[j], m0[j], z[j], m1[j]);
                (t[j], lo[j], hi[j], done[j]) = (s.t, s.lo, s.hi, s.done);
            }
        }
        let (mut lx, mut ly, mut ft) = ([R::ZERO; CH], [R::ZERO; CH], [R::ZERO; CH]);
        for j in 0..CH {
            (lx[j], ly[j]) = integrate::land_xy(
                t[j],
                [px[j], py[j], pz[j]],
                [pvx[j], pvy[j], pvz[j]],
                [x[j], y[j], z[j]],
                [vx[j], vy[j], vz[j]],
                dt[j],
            );
            ft[j] = tau[j] + t[j] * dt[j];
        }
        for j in 0..CH.min(n.saturating_sub(k0)) {
            if let Some(&slot) = self.slot.get(k0 + j) {
                out.put_scored(slot, lx[j], ly[j], ft[j]);
            }
        }
    }
}

/// The landing point (x, y) and flight time of a parcel whose step from `(r0, v0)` to
/// `(r1, v1)`, of length `dt` and starting at flight time `tau`, crossed the ground ([`land`]).
#[inline(always)]
fn landing<R: Real>(r0: [R; 3], v0: [R; 3], r1: [R; 3], v1: [R; 3], tau: R, dt: R) -> (R, R, R) {
    let (x, y, th) = land(r0, v0, r1, v1, dt);
    (x, y, tau + th * dt)
}

/// `a[i0..i0 + CH]` as an array (zeros if out of range; callers check `i0 + CH <= B`). A slice
/// copy, which is inlined into the vector variants: `core::array::from_fn` over an index
/// closure was compiled out of line, as a scalar loop with bounds checks, and took 11 % of an
/// evaluation of random seed designs (sampled profile).
#[inline(always)]
fn window<R: Real, const B: usize, const CH: usize>(a: &[R; B], i0: usize) -> [R; CH] {
    let mut out = [R::ZERO; CH];
    if let Some(src) = a.get(i0..i0 + CH) {
        out.copy_from_slice(src);
    }
    out
}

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

/// Sweeps a chunk stays in the always-sampling pass after a lane was near the drag crisis.
const HOT_SWEEPS: u8 = 8;

/// Lanes stepped together by one pass of the vectorised loop: 8 with SSE2 (and lane by lane on
/// Cortex-M), 16 with AVX2, 32 with AVX-512: two vectors per loop iteration, which x86-64 builds
/// interleave (`-force-vector-interleave=2`, `.cargo/config.toml`).
const CHUNK: usize = 8;

/// A local copy of `CH` lanes (structure of arrays).
struct Chunk<R, const CH: usize> {
    x: [R; CH],
    y: [R; CH],
    z: [R; CH],
    vx: [R; CH],
    vy: [R; CH],
    vz: [R; CH],
    ax: [R; CH],
    ay: [R; CH],
    az: [R; CH],
    tau: [R; CH],
    dt: [R; CH],
    tmax: [R; CH],
    px: [R; CH],
    py: [R; CH],
    pz: [R; CH],
    pvx: [R; CH],
    pvy: [R; CH],
    pvz: [R; CH],
    ev: [u8; CH],
}

impl<R: Real, const CH: usize> Chunk<R, CH> {
    /// Lanes `i0..i0 + CH` of `l` (the caller checks `i0 + CH <= B`).
    #[inline(always)]
    fn load<const B: usize>(l: &Lanes<R, B>, i0: usize) -> Self {
        let g = |a: &[R; B]| -> [R; CH] { window(a, i0) };
        Chunk {
            x: g(&l.x),
            y: g(&l.y),
            z: g(&l.z),
            vx: g(&l.vx),
            vy: g(&l.vy),
            vz: g(&l.vz),
            ax: g(&l.ax),
            ay: g(&l.ay),
            az: g(&l.az),
            tau: g(&l.tau),
            dt: g(&l.dt),
            tmax: g(&l.tmax),
            px: [R::ZERO; CH],
            py: [R::ZERO; CH],
            pz: [R::ZERO; CH],
            pvx: [R::ZERO; CH],
            pvy: [R::ZERO; CH],
            pvz: [R::ZERO; CH],
            ev: [0; CH],
        }
    }

    /// One attempt for every lane of the chunk by one of [`LaneStep`]'s two passes, its second
    /// result into `flags`. A loop with a constant trip count and no branch: it
    /// vectorises.
    /// (`SAMPLED` picks the pass at compile time: an `impl Fn` argument would not be inlined
    /// into the AVX variants.)
    #[inline(always)]
    fn sweep<F: LaneStep<R>, const SAMPLED: bool>(&mut self, f: &F, flags: &mut [bool; CH]) {
        for (j, flag) in flags.iter_mut().enumerate() {
            let mut l = self.lane(j);
            let mut prev = ([R::ZERO; 3], [R::ZERO; 3]);
            let e;
            (e, *flag) = if SAMPLED {
                f.attempt_sampled(&mut l, &mut prev)
            } else {
                f.attempt_vectorised(&mut l, &mut prev)
            };
            self.put(j, &l, &prev, e);
        }
    }

    /// Lane `j` of the chunk.
    #[inline(always)]
    fn lane(&self, j: usize) -> Lane<R> {
        Lane {
            r: [self.x[j], self.y[j], self.z[j]],
            v: [self.vx[j], self.vy[j], self.vz[j]],
            a: [self.ax[j], self.ay[j], self.az[j]],
            tau: self.tau[j],
            dt: self.dt[j],
            tmax: self.tmax[j],
        }
    }

    /// Writes lane `j`'s state after an attempt, the attempt's start and its event.
    #[inline(always)]
    fn put(&mut self, j: usize, l: &Lane<R>, prev: &([R; 3], [R; 3]), e: u8) {
        (self.x[j], self.y[j], self.z[j]) = (l.r[0], l.r[1], l.r[2]);
        (self.vx[j], self.vy[j], self.vz[j]) = (l.v[0], l.v[1], l.v[2]);
        (self.ax[j], self.ay[j], self.az[j]) = (l.a[0], l.a[1], l.a[2]);
        (self.tau[j], self.dt[j]) = (l.tau, l.dt);
        (self.px[j], self.py[j], self.pz[j]) = (prev.0[0], prev.0[1], prev.0[2]);
        (self.pvx[j], self.pvy[j], self.pvz[j]) = (prev.1[0], prev.1[1], prev.1[2]);
        self.ev[j] = e;
    }

    #[inline(always)]
    fn store<const B: usize>(&self, l: &mut Lanes<R, B>, i0: usize) {
        let put = |dst: &mut [R; B], src: &[R; CH]| dst[i0..i0 + CH].copy_from_slice(src);
        put(&mut l.x, &self.x);
        put(&mut l.y, &self.y);
        put(&mut l.z, &self.z);
        put(&mut l.vx, &self.vx);
        put(&mut l.vy, &self.vy);
        put(&mut l.vz, &self.vz);
        put(&mut l.ax, &self.ax);
        put(&mut l.ay, &self.ay);
        put(&mut l.az, &self.az);
        put(&mut l.tau, &self.tau);
        put(&mut l.dt, &self.dt);
        put(&mut l.px, &self.px);
        put(&mut l.py, &self.py);
        put(&mut l.pz, &self.pz);
        put(&mut l.pvx, &self.pvx);
        put(&mut l.pvy, &self.pvy);
        put(&mut l.pvz, &self.pvz);
        l.ev[i0..i0 + CH].copy_from_slice(&self.ev);
    }
}

impl<R: Real, const B: usize> Lanes<R, B> {
    fn new() -> Self {
        let z = [R::ZERO; B];
        Lanes {
            x: z,
            y: z,
            z,
            vx: z,
            vy: z,
            vz: z,
            ax: z,
            ay: z,
            az: z,
            tau: z,
            dt: z,
            tmax: z,
            px: z,
            py: z,
            pz: z,
            pvx: z,
            pvy: z,
            pvz: z,
            ev: [0; B],
            steps: [0; B],
            done: [false; B],
            meta: [Release::default(); B],
            out: Retired::new(),
            landings: Landings::new(),
            hot: [0; B],
        }
    }

    #[inline(always)]
    fn load(&self, i: usize) -> Lane<R> {
        Lane {
            r: [self.x[i], self.y[i], self.z[i]],
            v: [self.vx[i], self.vy[i], self.vz[i]],
            a: [self.ax[i], self.ay[i], self.az[i]],
            tau: self.tau[i],
            dt: self.dt[i],
            tmax: self.tmax[i],
        }
    }

    #[inline(always)]
    fn store(&mut self, i: usize, l: &Lane<R>) {
        (self.x[i], self.y[i], self.z[i]) = (l.r[0], l.r[1], l.r[2]);
        (self.vx[i], self.vy[i], self.vz[i]) = (l.v[0], l.v[1], l.v[2]);
        (self.ax[i], self.ay[i], self.az[i]) = (l.a[0], l.a[1], l.a[2]);
        self.tau[i] = l.tau;
        self.dt[i] = l.dt;
        self.tmax[i] = l.tmax;
    }

    /// One sweep of the first `lanes.end` lanes, of which `lanes` are new (their first-stage
    /// accelerations are computed first): one attempt each (the vectorised loop, one per scheme
    /// so that the loop body has no switch), then the step counters and `done` flags. When
    /// [`Lanes::BATCHED`] the finished lanes also move to `self.out` (landings interpolated) and
    /// the others close up. Returns the number of lanes still active, lanes `0..` that.
    /// On x86-64 the sweep is compiled three times (SSE2, AVX2, AVX-512) and the widest one the
    /// CPU has and `isa` allows is run (see [`VectorIsa`]).
    #[inline(never)]
    fn sweep(
        &mut self,
        lanes: core::ops::Range<usize>,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        isa: VectorIsa,
        max_steps: u32,
    ) -> usize {
        let (fresh, n) = (lanes.start, lanes.end);
        #[cfg(target_arch = "x86_64")]
        match isa {
            VectorIsa::Auto | VectorIsa::Avx512 => {
                if let Some(a) = simd::avx512(self, fresh, n, st, d, max_steps) {
                    return a;
                }
                if let Some(a) = simd::avx2(self, fresh, n, st, d, max_steps) {
                    return a;
                }
            }
            VectorIsa::Avx2 => {
                if let Some(a) = simd::avx2(self, fresh, n, st, d, max_steps) {
                    return a;
                }
            }
            VectorIsa::Baseline => {}
        }
        let _ = isa;
        self.sweep_body::<CHUNK>(fresh, n, st, d, max_steps)
    }

    /// The sweep's body, inlined into each instruction-set variant of [`Lanes::sweep`].
    #[inline(always)]
    fn sweep_body<const CH: usize>(
        &mut self,
        fresh: usize,
        n: usize,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        max_steps: u32,
    ) -> usize {
        if d.wind.profile {
            self.prime(fresh, n, d);
            self.sweep_scheme::<_, CH>(n, st, d)
        } else {
            let u = integrate::UniformWind(d);
            self.prime(fresh, n, &u);
            self.sweep_scheme::<_, CH>(n, st, &u)
        }
        if Self::BATCHED {
            self.retire::<CH>(n, max_steps)
        } else {
            self.count(n, max_steps);
            n
        }
    }

    /// Whether a sweep retires its finished lanes itself (into `self.out`, landings
    /// interpolated together): on hosts, when the buffer holds every lane. Otherwise the
    /// evaluation retires them one by one after the sweep ([`Lanes::scored_at`]). The same records,
    /// in the same order, either way.
    const BATCHED: bool = VECTOR_LOOPS && B <= RETIRE_AHEAD;

    /// Counts the sweep's attempt of lanes `0..n` and flags (`done`) those that finished: an
    /// event, or `max_steps` attempts. Returns whether any did.
    #[inline(always)]
    fn count(&mut self, n: usize, max_steps: u32) -> bool {
        let n = n.min(B);
        let mut any = false;
        let (steps, done, ev) = (&mut self.steps[..n], &mut self.done[..n], &self.ev[..n]);
        for ((s, d), &e) in steps.iter_mut().zip(done.iter_mut()).zip(ev) {
            // Retired at `max_steps` <= u32::MAX: never wraps.
            *s = s.wrapping_add(1);
            *d = e != event::NONE || *s >= max_steps;
            any |= *d;
        }
        any
    }

    /// Where lane `i` is scored, (x, y), and its flight time: the interpolated landing for a
    /// `LAND` event, else its position and time.
    #[inline(always)]
    fn scored_at(&self, i: usize) -> (R, R, R) {
        if i >= B {
            return (R::ZERO, R::ZERO, R::ZERO); // unreachable: callers pass a lane
        }
        let l = self.load(i);
        if self.ev[i] != event::LAND {
            return (l.r[0], l.r[1], l.tau);
        }
        let r0 = [self.px[i], self.py[i], self.pz[i]];
        let v0 = [self.pvx[i], self.pvy[i], self.pvz[i]];
        landing(r0, v0, l.r, l.v, l.tau, l.dt)
    }

    /// The first-stage acceleration of the new lanes `fresh..n`, [`Stepper::start`]'s value, in
    /// one loop (it vectorises; one lane at a time it took 13 % of an evaluation of the best
    /// seed design). [`integrate::UniformWind`] gives the same bits as [`Dynamics`] when the
    /// wind has no profile.
    #[inline(always)]
    fn prime<D: Accel<R>>(&mut self, fresh: usize, n: usize, d: &D) {
        let n = n.min(B);
        let (Some(z), Some(vx), Some(vy), Some(vz)) = (
            self.z.get(fresh..n),
            self.vx.get(fresh..n),
            self.vy.get(fresh..n),
            self.vz.get(fresh..n),
        ) else {
            return;
        };
        let (Some(ax), Some(ay), Some(az)) = (
            self.ax.get_mut(fresh..n),
            self.ay.get_mut(fresh..n),
            self.az.get_mut(fresh..n),
        ) else {
            return;
        };
        for i in 0..z.len().min(vx.len()).min(vy.len()).min(vz.len()) {
            let a = d.accel(z[i], [vx[i], vy[i], vz[i]]);
            if let (Some(x), Some(y), Some(w)) = (ax.get_mut(i), ay.get_mut(i), az.get_mut(i)) {
                (*x, *y, *w) = (a[0], a[1], a[2]);
            }
        }
    }

    /// Counts the sweep's attempt of lanes `0..n` and moves the lanes that finished (an event,
    /// or `max_steps` attempts) to `self.out`, in lane order, each freed lane taking the last
    /// active one (swap-remove: the moved lane is examined next), with where each is scored:
    /// the landings interpolated together on hosts ([`Landings`]), one by one elsewhere.
    /// Returns the lanes left.
    #[inline(always)]
    fn retire<const CH: usize>(&mut self, n: usize, max_steps: u32) -> usize {
        let n = n.min(B);
        self.out.n = 0;
        if !self.count(n, max_steps) {
            return n;
        }
        self.landings.n = 0;
        let mut active = n;
        let mut i = 0;
        // `active <= B` always holds; saying so lets the compiler drop the bounds checks, so
        // that the firmware links no panic path (firmware-sim/panics-*.txt).
        while i < active && active <= B {
            if !self.done[i] {
                i += 1;
                continue;
            }
            self.retire_lane(i, max_steps);
            active -= 1;
            if i != active {
                self.move_lane(active, i);
            }
        }
        self.landings.land_into::<CH, RETIRE_AHEAD>(&mut self.out);
        active
    }

    /// Appends lane `i` to `self.out`; a landing goes to `self.landings`, to be interpolated with
    /// the sweep's others (were that buffer full, which `LAND_AHEAD = RETIRE_AHEAD` rules out,
    /// it would be interpolated at once).
    #[inline(always)]
    fn retire_lane(&mut self, i: usize, max_steps: u32) {
        let k = self.out.n;
        if k >= RETIRE_AHEAD || i >= B {
            return; // unreachable: at most B <= RETIRE_AHEAD lanes retire per sweep
        }
        let e = self.ev[i];
        let o = &mut self.out;
        o.n += 1;
        o.ev[k] = e;
        o.over[k] = self.steps[i] >= max_steps;
        o.meta[k] = self.meta[i];
        let j = self.landings.n;
        if e != event::LAND || j >= LAND_AHEAD {
            let (x, y, t) = self.scored_at(i);
            self.out.put_scored(k, x, y, t);
            return;
        }
        let l = &mut self.landings;
        l.n += 1;
        l.slot[j] = k;
        (l.x[j], l.y[j], l.z[j]) = (self.x[i], self.y[i], self.z[i]);
        (l.vx[j], l.vy[j], l.vz[j]) = (self.vx[i], self.vy[i], self.vz[i]);
        (l.px[j], l.py[j], l.pz[j]) = (self.px[i], self.py[i], self.pz[i]);
        (l.pvx[j], l.pvy[j], l.pvz[j]) = (self.pvx[i], self.pvy[i], self.pvz[i]);
        (l.tau[j], l.dt[j]) = (self.tau[i], self.dt[i]);
    }

    #[inline(always)]
    fn sweep_scheme<D: Accel<R>, const CH: usize>(&mut self, n: usize, st: &Stepper<R>, d: &D) {
        match st.scheme {
            Scheme::Euler { dt } => self.sweep_with::<_, CH>(n, &FixedStep::<_, _, false>(d, dt)),
            Scheme::Rk4 { dt } => self.sweep_with::<_, CH>(n, &FixedStep::<_, _, true>(d, dt)),
            Scheme::Dp54 {
                atol_pos,
                atol_vel,
                dt_max,
                ..
            } => {
                let step = Dp54Step {
                    d,
                    inv_atol_pos: R::ONE / atol_pos,
                    inv_atol_vel: R::ONE / atol_vel,
                    dt_max,
                    dt_min: st.dt_min,
                };
                self.sweep_with::<_, CH>(n, &step)
            }
        }
    }

    /// Steps lanes `0..n` in chunks of `CH` lanes copied to local arrays: a loop with a
    /// constant trip count over non-aliasing locals, which the compiler vectorises without
    /// run-time checks. A chunk may run past `n` into idle lanes (their results are ignored);
    /// lanes past the last full chunk of the buffer are stepped one by one.
    #[inline(always)]
    fn sweep_with<F: LaneStep<R>, const CH: usize>(&mut self, n: usize, f: &F) {
        let n = n.min(B);
        let mut i0 = 0;
        // Chunks pay off only where the loop vectorises; elsewhere (Cortex-M) lanes are stepped
        // one by one. The results are the same bits either way.
        while VECTOR_LOOPS && i0 < n && i0 + CH <= B {
            let mut c = Chunk::<R, CH>::load(self, i0);
            let mut redo = [false; CH];
            // A chunk that had a lane near the drag crisis in its last sweep is likely to have
            // one again (parcels approach it over several steps): it takes the pass that always
            // samples. The others take the pass without sampling; where a lane needed the
            // sampling, that lane is redone on the scalar path, or the whole chunk by the
            // sampling pass when several did. Same bits every way (`attempt_sampled` and
            // `attempt` equal the sampling-free pass wherever no crossing is possible).
            let hot = self.hot.get(i0).copied().unwrap_or(0) > 0;
            let needed = if hot {
                0
            } else {
                c.sweep::<F, false>(f, &mut redo);
                redo.iter().filter(|&&x| x).count()
            };
            if hot || needed > 1 {
                if !hot {
                    // Back to the old state (still in `self`).
                    c = Chunk::<R, CH>::load(self, i0);
                }
                c.sweep::<F, true>(f, &mut redo);
            } else if needed == 1 {
                // The old state is still in `self`.
                for (j, _) in redo.iter().enumerate().filter(|(_, x)| **x) {
                    let mut l = self.load(i0 + j);
                    let mut prev = ([R::ZERO; 3], [R::ZERO; 3]);
                    let e = f.attempt(&mut l, &mut prev);
                    c.put(j, &l, &prev, e);
                }
            }
            if let Some(h) = self.hot.get_mut(i0) {
                // `redo` holds the flags of the last pass over the chunk. A chunk stays hot for
                // HOT_SWEEPS sweeps after its last lane near the crisis: such lanes come and go
                // from sweep to sweep, and a cold pass that must be redone costs two passes.
                *h = if redo.iter().any(|&x| x) {
                    HOT_SWEEPS
                } else {
                    h.saturating_sub(1)
                };
            }
            c.store(self, i0);
            i0 += CH;
        }
        for i in i0..n {
            let mut l = self.load(i);
            let mut prev = ([R::ZERO; 3], [R::ZERO; 3]);
            let e = f.attempt(&mut l, &mut prev);
            self.store(i, &l);
            (self.px[i], self.py[i], self.pz[i]) = (prev.0[0], prev.0[1], prev.0[2]);
            (self.pvx[i], self.pvy[i], self.pvz[i]) = (prev.1[0], prev.1[1], prev.1[2]);
            self.ev[i] = e;
        }
    }

    /// Moves lane `from` to lane `to`: its state, last attempt, event, counters and metadata.
    #[inline(always)]
    fn move_lane(&mut self, from: usize, to: usize) {
        let l = self.load(from);
        self.store(to, &l);
        (self.px[to], self.py[to], self.pz[to]) = (self.px[from], self.py[from], self.pz[from]);
        (self.pvx[to], self.pvy[to], self.pvz[to]) =
            (self.pvx[from], self.pvy[from], self.pvz[from]);
        self.ev[to] = self.ev[from];
        self.steps[to] = self.steps[from];
        self.done[to] = self.done[from];
        self.meta[to] = self.meta[from];
    }
}

/// One step attempt of one lane, for the batch loop. A trait with an `#[inline(always)]`
/// method rather than a closure, so that the attempt is inlined into every instruction-set
/// variant of the loop (a closure is not forced inline, and a call per lane stops the loop from
/// vectorising).
trait LaneStep<R> {
    fn attempt(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> u8;
    /// The attempt in the vectorised pass; `true` asks for the lane to be redone with
    /// [`LaneStep::attempt`] from its old state (its result here is then discarded).
    #[inline(always)]
    fn attempt_vectorised(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> (u8, bool) {
        (self.attempt(lane, prev), false)
    }
    /// [`LaneStep::attempt`] with a constant trip count (vectorises), and whether the lane was
    /// near the drag crisis.
    #[inline(always)]
    fn attempt_sampled(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> (u8, bool) {
        (self.attempt(lane, prev), false)
    }
}

/// Forward Euler (`RK4 = false`) or classical RK4 with step `.1`.
struct FixedStep<'a, R, D, const RK4: bool>(&'a D, R);

impl<R: Real, D: Accel<R>, const RK4: bool> LaneStep<R> for FixedStep<'_, R, D, RK4> {
    #[inline(always)]
    fn attempt(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> u8 {
        integrate::attempt_fixed::<R, D, RK4>(self.0, lane, prev, self.1)
    }
}

/// Dormand-Prince 5(4) with its settings prepared once per sweep.
struct Dp54Step<'a, R, D> {
    d: &'a D,
    inv_atol_pos: R,
    inv_atol_vel: R,
    dt_max: R,
    dt_min: R,
}

impl<R: Real, D: Accel<R>> Dp54Step<'_, R, D> {
    /// The attempt with the drag-crisis sampling chosen by `SCAN` (an [`integrate::scan`] code).
    #[inline(always)]
    fn scan<const SCAN: u8>(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> (u8, bool) {
        integrate::attempt_dp54_scan::<R, D, SCAN>(
            self.d,
            lane,
            prev,
            self.inv_atol_pos,
            self.inv_atol_vel,
            self.dt_max,
            self.dt_min,
        )
    }
}

impl<R: Real, D: Accel<R>> LaneStep<R> for Dp54Step<'_, R, D> {
    /// Sampling only where a crossing is possible (the scalar path).
    #[inline(always)]
    fn attempt(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> u8 {
        self.scan::<{ integrate::scan::WHEN_POSSIBLE }>(lane, prev)
            .0
    }
    /// Always sampling the step for a drag-crisis crossing.
    #[inline(always)]
    fn attempt_sampled(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> (u8, bool) {
        self.scan::<{ integrate::scan::ALWAYS }>(lane, prev)
    }
    /// Without the drag-crisis sampling (no crossing is possible in nearly every attempt); the
    /// lanes where one is possible are redone.
    #[inline(always)]
    fn attempt_vectorised(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> (u8, bool) {
        self.scan::<{ integrate::scan::NEVER }>(lane, prev)
    }
}

/// Everything one evaluation needs, with fixed capacities: `B` lanes, `32 * C` targets, `G`
/// grid cells. Build once per scenario ([`Evaluator::new`]), evaluate many designs. `Clone` it
/// for each thread.
#[derive(Clone, Debug)]
pub struct Evaluator<R, const B: usize, const C: usize, const G: usize> {
    scenario: Scenario<R>,
    field: TargetField<R, C, G>,
    lanes: Lanes<R, B>,
    isa: VectorIsa,
}

/// The host's evaluator for the seed's sizes: 64 lanes, 1024 targets, 4096 grid cells
/// (about 40 KB).
pub type SeedEvaluator<R> = Evaluator<R, 64, 32, 4096>;

/// Refuses a fixed-step scheme whose step is beyond the explicit stability limit for this
/// design's parcels (tiny droplets relax to the air speed in milliseconds): `dt * lambda` must
/// stay below 2 (Euler) or 2.78 (RK4), where `lambda` bounds the drag's rate `|d a / d v|`
/// over every relative speed the parcels can reach (release speed, terminal speed, wind). The
/// adaptive scheme needs no check: its step adapts. The bound is conservative.
fn check_stability<R: Real>(s: &Scenario<R>, d: &Design<R>, dy: &Dynamics<R>) -> Result<(), Error> {
    let (dt, limit) = match s.scheme {
        Scheme::Euler { dt } => (dt, R::lit(2.0, 2.0)),
        Scheme::Rk4 { dt } => (dt, R::lit(2.78, 2.78)),
        Scheme::Dp54 { .. } => return Ok(()),
    };
    let w = s.wind.constant;
    let mut wind = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if let Some(l) = s.wind.log_law {
        // The profile at 10 km: far above any parcel of the seed's kind.
        wind += l.u_star / R::lit(0.41, 0.41) * (R::lit(1.0e4, 1.0e4) / l.z0).max(R::ONE).ln();
    }
    let om = d.omega;
    let spin = (om[0] * om[0] + om[1] * om[1] + om[2] * om[2]).sqrt();
    // |v_c| <= |v_side| + v_plane + |v_climb| (exact, v_plane, for the seed's (0, v_plane, 0)).
    let release =
        d.v_plane + d.v_side.abs() + d.v_climb.abs() + spin * R::lit(21.0, 21.0) + d.v_drop;
    // Terminal speed: f(s^2) s = g, by bisection (f grows with s).
    let (mut lo, mut hi) = (R::ZERO, R::lit(1.0e5, 1.0e5));
    for _ in 0..60 {
        let mid = (lo + hi) * R::lit(0.5, 0.5);
        if dy.drag.factor(mid * mid) * mid < dy.g {
            lo = mid
        } else {
            hi = mid
        }
    }
    let smax = release.max(hi) + wind;
    // f is non-decreasing in s except for its drop at the crisis: its largest value up to smax is
    // at smax or just below the crisis.
    let s2 = smax * smax;
    let f = dy
        .drag
        .factor(s2)
        .max(dy.drag.factor(dy.drag.crisis_s2().min(s2)));
    // d(f(s) u)/du <= (1 + 2 p) f with p <= 0.71375 (the steepest regime).
    let lambda = R::lit(2.43, 2.43) * f;
    if dt * lambda > limit || !(dt * lambda).is_finite() {
        return Err(Error::OutOfRange(
            "scheme.dt (above the explicit stability limit for this parcel radius)",
        ));
    }
    Ok(())
}

/// What one design needs during its evaluation.
struct Run<R> {
    dynamics: Dynamics<R>,
    stepper: Stepper<R>,
    kin: Kinematics<R>,
    count: Count<R>,
    noise: Stream,
    /// The next parcel to release.
    next: u32,
    /// Parcels released ahead ([`release_block_isa`], hosts), `block.get(cursor)` the next.
    block: ReleaseBlock<R, RELEASE_AHEAD>,
    cursor: usize,
}

impl<R: Real, const B: usize, const C: usize, const G: usize> Evaluator<R, B, C, G> {
    /// An evaluator for `scenario`, its targets laid out by `scenario.targets`.
    pub fn new(scenario: &Scenario<R>) -> Result<Self, Error> {
        scenario.validate()?;
        Self::check_lanes()?;
        Ok(Evaluator {
            scenario: *scenario,
            field: TargetField::disk(&scenario.targets)?,
            lanes: Lanes::new(),
            isa: VectorIsa::Auto,
        })
    }

    /// An evaluator for `scenario` with explicit target points (x, y) instead of the disk.
    pub fn with_targets(scenario: &Scenario<R>, points: &[[R; 2]]) -> Result<Self, Error> {
        scenario.validate()?;
        Self::check_lanes()?;
        Ok(Evaluator {
            scenario: *scenario,
            field: TargetField::from_points(points)?,
            lanes: Lanes::new(),
            isa: VectorIsa::Auto,
        })
    }

    fn check_lanes() -> Result<(), Error> {
        if B == 0 {
            return Err(Error::Capacity {
                what: "lanes",
                needed: 1,
                capacity: 0,
            });
        }
        Ok(())
    }

    /// Limits the vector instructions the batch loop may use (default [`VectorIsa::Auto`]: the
    /// widest the CPU has). Every choice gives the same bits; this exists to measure and to
    /// test that.
    pub fn set_vector_isa(&mut self, isa: VectorIsa) {
        self.isa = isa;
    }

    /// The vector instructions the batch loop runs with: the setting, capped by what this CPU
    /// has (always [`VectorIsa::Baseline`] off x86-64).
    pub fn vector_isa(&self) -> VectorIsa {
        self.isa.effective()
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario<R> {
        &self.scenario
    }

    /// The target field (its hit flags are those of the last evaluation).
    pub fn field(&self) -> &TargetField<R, C, G> {
        &self.field
    }

    /// Original indices of the targets hit in the last evaluation.
    pub fn targets_hit(&self) -> impl Iterator<Item = u32> + '_ {
        self.field.hit_targets()
    }

    fn prepare(&self, design: &Design<R>) -> Result<Run<R>, Error> {
        design.validate()?;
        let s = &self.scenario;
        let p = &s.physics;
        let dynamics = Dynamics {
            g: p.g,
            drag: DragModel::new(design.radius, p.rho_p, p.rho_a, p.mu_f),
            wind: WindModel::new(&s.wind),
        };
        check_stability(s, design, &dynamics)?;
        Ok(Run {
            dynamics,
            stepper: Stepper::new(s.scheme),
            kin: Kinematics::new(design, s.coordinated),
            count: parcel_count(design, s)?,
            noise: stream(s.noise_seed),
            next: 0,
            block: ReleaseBlock::new(),
            cursor: 0,
        })
    }

    /// The next parcel of the schedule. On hosts the parcels are released 64 at a time by
    /// [`release_block_isa`] (vectorised: 6x faster per parcel than one at a time, the same
    /// bits and the same draws from the noise stream, in the same order); elsewhere one by one
    /// ([`Self::next_release_scalar`]). Call only while `run.next < run.count.simulated`.
    #[inline]
    fn next_release(&self, run: &mut Run<R>, design: &Design<R>) -> Release<R> {
        if !VECTOR_LOOPS {
            return self.next_release_scalar(run, design);
        }
        if run.cursor >= run.block.len {
            let s = &self.scenario;
            release_block_isa(
                self.isa,
                &run.kin,
                design,
                s.nozzles,
                s.noise,
                &mut run.noise,
                &run.count,
                run.next,
                RELEASE_AHEAD,
                &mut run.block,
            );
            run.cursor = 0;
        }
        match run.block.get(run.cursor) {
            Some(rel) => {
                run.cursor += 1;
                run.next += 1;
                rel
            }
            // Unreachable while `run.next < simulated` (the block then holds at least one).
            None => self.next_release_scalar(run, design),
        }
    }

    /// The next parcel, released on its own.
    fn next_release_scalar(&self, run: &mut Run<R>, design: &Design<R>) -> Release<R> {
        let j = run.next;
        run.next += 1;
        let xi = noise_direction(&mut run.noise, self.scenario.noise);
        release(
            &run.kin,
            design,
            self.scenario.nozzles,
            j,
            run.count.time(j),
            xi,
        )
    }

    fn horizon(&self, t_release: R) -> R {
        match self.scenario.horizon {
            Horizon::Follow { max_flight_time } => max_flight_time,
            Horizon::Truncate => self.scenario.t_total - t_release,
        }
    }

    /// Evaluates `design`: every parcel is released, flown and scored; each record goes to
    /// `sink`. Errors: an invalid design ([`Design::validate`]) or more parcels than
    /// [`crate::release::MAX_PARCELS`] without a budget.
    pub fn evaluate<S: ParcelSink<R>>(
        &mut self,
        design: &Design<R>,
        sink: &mut S,
    ) -> Result<Outcome<R>, Error> {
        let mut run = self.prepare(design)?;
        let s = self.scenario;
        let h = s.beta * design.radius + s.target_radius;
        self.field.index(h);
        let mut out = Outcome {
            n_physical: run.count.physical,
            simulated: run.count.simulated,
            landed: 0,
            lost: 0,
            truncated: 0,
            step_limited: 0,
            targets_total: self.field.len() as u32,
            targets_hit: 0,
            parcels_hit: 0,
            pi1: R::ZERO,
            pi2: R::ZERO,
            pi: R::ZERO,
            steps: 0,
        };
        let total = run.count.simulated;
        let mut active = 0usize;
        loop {
            // Lanes `fresh..active` are new this sweep: the sweep computes their first-stage
            // accelerations.
            let fresh = active;
            // Fill free lanes; parcels released on or below the ground, or with no time left,
            // are scored at once.
            while active < B && run.next < total {
                let rel = self.next_release(&mut run, design);
                let tmax = self.horizon(rel.time);
                if rel.pos[2] <= R::ZERO || tmax <= R::ZERO {
                    let fate = if rel.pos[2] <= R::ZERO {
                        Fate::Landed
                    } else {
                        Fate::Truncated
                    };
                    self.finish(&mut out, sink, &rel, rel.pos, R::ZERO, fate);
                    continue;
                }
                let lane = run.stepper.start_unprimed(rel.pos, rel.vel, tmax);
                self.lanes.store(active, &lane);
                self.lanes.meta[active] = rel;
                self.lanes.steps[active] = 0;
                active += 1;
            }
            if active == 0 {
                break;
            }
            out.steps += active as u64;
            // One attempt for every active lane. When batched, the lanes that finished are in
            // `lanes.out` and the others in `0..active`; otherwise they are flagged `done`.
            active = self.lanes.sweep(
                fresh..active,
                &run.stepper,
                &run.dynamics,
                self.isa,
                s.max_steps_per_parcel,
            );
            if Lanes::<R, B>::BATCHED {
                let done = self.lanes.out.n.min(RETIRE_AHEAD);
                for k in 0..done {
                    let o = &self.lanes.out;
                    let (Some(&m), Some(&e), Some(&over)) =
                        (o.meta.get(k), o.ev.get(k), o.over.get(k))
                    else {
                        break; // unreachable: k < n <= RETIRE_AHEAD
                    };
                    let (x, y, t) = (o.x[k], o.y[k], o.time[k]);
                    self.score(&mut out, sink, m, e, over, [x, y, R::ZERO], t);
                }
            } else {
                // Retire the finished lanes one by one (swap-remove: the moved lane is examined
                // next), in the order the batched sweep retires them.
                let mut i = 0;
                while i < active && active <= B {
                    if !self.lanes.done[i] {
                        i += 1;
                        continue;
                    }
                    let l = &self.lanes;
                    let (m, e) = (l.meta[i], l.ev[i]);
                    let over = l.steps[i] >= s.max_steps_per_parcel;
                    let (x, y, t) = l.scored_at(i);
                    self.score(&mut out, sink, m, e, over, [x, y, R::ZERO], t);
                    active -= 1;
                    if i != active {
                        self.lanes.move_lane(active, i);
                    }
                }
            }
        }
        out.targets_hit = self.field.hit_count();
        let t_tot = R::from_u32(out.targets_total);
        out.pi1 = R::ONE - R::from_u32(out.targets_hit) / t_tot;
        out.pi2 = if total == 0 {
            R::ONE
        } else {
            R::ONE - R::from_u32(out.parcels_hit) / R::from_u32(total)
        };
        out.pi = s.w1 * out.pi1 + s.w2 * out.pi2;
        Ok(out)
    }

    /// Scores a retired parcel: its fate from its event, then [`Self::finish`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn score<S: ParcelSink<R>>(
        &mut self,
        out: &mut Outcome<R>,
        sink: &mut S,
        rel: Release<R>,
        e: u8,
        over: bool,
        at: [R; 3],
        flight_time: R,
    ) {
        let fate = if e == event::LAND {
            Fate::Landed
        } else if over && e == event::NONE {
            Fate::StepLimited
        } else if matches!(self.scenario.horizon, Horizon::Truncate) {
            Fate::Truncated
        } else {
            Fate::Lost
        };
        self.finish(out, sink, &rel, at, flight_time, fate);
    }

    fn finish<S: ParcelSink<R>>(
        &mut self,
        out: &mut Outcome<R>,
        sink: &mut S,
        rel: &Release<R>,
        at: [R; 3],
        flight_time: R,
        fate: Fate,
    ) {
        // A state that turned non-finite (never seen within the scenario's limits; guarded all
        // the same) is reported as abandoned and hits nothing.
        let finite = at[0].is_finite() && at[1].is_finite() && flight_time.is_finite();
        let fate = if finite { fate } else { Fate::StepLimited };
        let scored = matches!(fate, Fate::Landed | Fate::Truncated);
        let hit = scored && self.field.hit(at[0], at[1]);
        match fate {
            Fate::Landed => out.landed += 1,
            Fate::Lost => out.lost += 1,
            Fate::Truncated => out.truncated += 1,
            Fate::StepLimited => out.step_limited += 1,
        }
        out.parcels_hit += hit as u32;
        sink.record(&ParcelRecord {
            index: rel.index,
            nozzle: rel.nozzle,
            release_time: rel.time,
            release_pos: rel.pos,
            release_vel: rel.vel,
            landing: [at[0], at[1]],
            flight_time,
            fate,
            hit,
        });
    }

    /// Follows computational parcel `parcel` of `design` alone and calls `f(flight_time,
    /// position)` at release and after every accepted step, ending with the landing point (or the
    /// last position). Returns the parcel's record (not hit-tested: `hit` is `false`), or `None`
    /// when the design releases fewer parcels.
    pub fn trace<F: FnMut(R, [R; 3])>(
        &self,
        design: &Design<R>,
        parcel: u32,
        mut f: F,
    ) -> Result<Option<ParcelRecord<R>>, Error> {
        let mut run = self.prepare(design)?;
        if parcel >= run.count.simulated {
            return Ok(None);
        }
        let mut rel = self.next_release_scalar(&mut run, design);
        while rel.index < parcel {
            rel = self.next_release_scalar(&mut run, design);
        }
        let tmax = self.horizon(rel.time);
        let mut rec = ParcelRecord {
            index: rel.index,
            nozzle: rel.nozzle,
            release_time: rel.time,
            release_pos: rel.pos,
            release_vel: rel.vel,
            landing: [rel.pos[0], rel.pos[1]],
            flight_time: R::ZERO,
            fate: Fate::Landed,
            hit: false,
        };
        f(R::ZERO, rel.pos);
        if rel.pos[2] <= R::ZERO || tmax <= R::ZERO {
            rec.fate = if rel.pos[2] <= R::ZERO {
                Fate::Landed
            } else {
                Fate::Truncated
            };
            return Ok(Some(rec));
        }
        let mut lane = run.stepper.start(&run.dynamics, rel.pos, rel.vel, tmax);
        let mut prev = ([R::ZERO; 3], [R::ZERO; 3]);
        for _ in 0..self.scenario.max_steps_per_parcel {
            let tau0 = lane.tau;
            match attempt(&run.stepper, &run.dynamics, &mut lane, &mut prev) {
                event::LAND => {
                    let (x, y, th) = land(prev.0, prev.1, lane.r, lane.v, lane.dt);
                    rec.landing = [x, y];
                    rec.flight_time = lane.tau + th * lane.dt;
                    f(rec.flight_time, [x, y, R::ZERO]);
                    return Ok(Some(rec));
                }
                event::HORIZON => {
                    f(lane.tau, lane.r);
                    rec.landing = [lane.r[0], lane.r[1]];
                    rec.flight_time = lane.tau;
                    rec.fate = if matches!(self.scenario.horizon, Horizon::Truncate) {
                        Fate::Truncated
                    } else {
                        Fate::Lost
                    };
                    return Ok(Some(rec));
                }
                _ => {
                    if lane.tau > tau0 {
                        f(lane.tau, lane.r);
                    }
                }
            }
        }
        rec.landing = [lane.r[0], lane.r[1]];
        rec.flight_time = lane.tau;
        rec.fate = Fate::StepLimited;
        Ok(Some(rec))
    }
}

/// The vector instruction sets the batch loop is compiled for (x86-64 hosts).
///
/// The step kernels are IEEE-754 `+ - * /`, compares and selects, with no fused multiply-add
/// and no approximate reciprocals, so every variant computes the same bits as the baseline
/// (test `vector_paths_agree`, every scheme, both precisions): only the number of lanes per instruction
/// changes. The variant is picked at run time, after CPU detection (`cpufeatures`), so one
/// binary runs everywhere. Off x86-64 (Cortex-M, aarch64) only the baseline exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum VectorIsa {
    /// The widest variant the CPU supports.
    #[default]
    Auto,
    /// The target's baseline (SSE2 on x86-64): 4 `f32` lanes per instruction.
    Baseline,
    /// AVX2: 8 `f32` lanes per instruction.
    Avx2,
    /// AVX-512 (F, VL, BW, DQ): 16 `f32` lanes per instruction, 16-lane chunks.
    Avx512,
}

impl VectorIsa {
    /// Every setting, in order of width (`Auto` first).
    pub const ALL: [VectorIsa; 4] = [
        VectorIsa::Auto,
        VectorIsa::Baseline,
        VectorIsa::Avx2,
        VectorIsa::Avx512,
    ];

    /// The variant that runs for this setting on this CPU.
    pub fn effective(self) -> VectorIsa {
        #[cfg(target_arch = "x86_64")]
        {
            let (avx2, avx512) = simd::detected();
            match self {
                VectorIsa::Auto | VectorIsa::Avx512 if avx512 => VectorIsa::Avx512,
                VectorIsa::Auto | VectorIsa::Avx512 | VectorIsa::Avx2 if avx2 => VectorIsa::Avx2,
                _ => VectorIsa::Baseline,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            VectorIsa::Baseline
        }
    }

    /// A short name: `auto`, `baseline`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            VectorIsa::Auto => "auto",
            VectorIsa::Baseline => "baseline",
            VectorIsa::Avx2 => "avx2",
            VectorIsa::Avx512 => "avx512",
        }
    }
}

/// The AVX2 and AVX-512 compilations of the sweep. The crate's only `unsafe`: calling a
/// `#[target_feature]` function, which is sound exactly when the CPU has the features; each
/// call below is guarded by `cpufeatures`' detection (CPUID and the OS's XSAVE state).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod simd {
    use super::{CHUNK, Lanes};
    use crate::integrate::{Dynamics, Stepper};
    use crate::real::Real;

    cpufeatures::new!(has_avx2, "avx2");
    cpufeatures::new!(has_avx512, "avx512f", "avx512vl", "avx512bw", "avx512dq");

    /// Whether the CPU has (AVX2, AVX-512 F/VL/BW/DQ); detected once, then cached.
    pub(super) fn detected() -> (bool, bool) {
        (has_avx2::get(), has_avx512::get())
    }

    /// Runs the AVX2 sweep and returns the lanes left, or `None` when the CPU lacks AVX2.
    pub(super) fn avx2<R: Real, const B: usize>(
        l: &mut Lanes<R, B>,
        fresh: usize,
        n: usize,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        max_steps: u32,
    ) -> Option<usize> {
        if !has_avx2::get() {
            return None;
        }
        // SAFETY: the CPU has AVX2 (checked just above).
        Some(unsafe { sweep_avx2(l, fresh, n, st, d, max_steps) })
    }

    /// Runs the AVX-512 sweep (16-lane chunks) and returns the lanes left, or `None` when the
    /// CPU lacks AVX-512 F/VL/BW/DQ.
    pub(super) fn avx512<R: Real, const B: usize>(
        l: &mut Lanes<R, B>,
        fresh: usize,
        n: usize,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        max_steps: u32,
    ) -> Option<usize> {
        if !has_avx512::get() {
            return None;
        }
        // SAFETY: the CPU has AVX-512 F, VL, BW and DQ (checked just above).
        Some(unsafe { sweep_avx512(l, fresh, n, st, d, max_steps) })
    }

    #[target_feature(enable = "avx2")]
    fn sweep_avx2<R: Real, const B: usize>(
        l: &mut Lanes<R, B>,
        fresh: usize,
        n: usize,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        max_steps: u32,
    ) -> usize {
        l.sweep_body::<{ 2 * CHUNK }>(fresh, n, st, d, max_steps)
    }

    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512bw,avx512dq")]
    fn sweep_avx512<R: Real, const B: usize>(
        l: &mut Lanes<R, B>,
        fresh: usize,
        n: usize,
        st: &Stepper<R>,
        d: &Dynamics<R>,
        max_steps: u32,
    ) -> usize {
        l.sweep_body::<{ 4 * CHUNK }>(fresh, n, st, d, max_steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, uniform};

    /// A random design inside the seed bounds, with a large radius so that N stays small.
    fn random_design(s: &mut Stream) -> Design<f64> {
        let b = crate::scenario::seed_bounds(2.5);
        let mut a: [f64; 13] =
            core::array::from_fn(|i| b[i].0 + (b[i].1 - b[i].0) * uniform::<f64>(s));
        a[7] = 0.15 + 0.05 * uniform::<f64>(s);
        a[11] = 10.0 + 10.0 * uniform::<f64>(s);
        Design::from_array(a)
    }

    fn records<R: Real, const B: usize>(
        scen: &Scenario<R>,
        d: &Design<R>,
    ) -> (Outcome<R>, std::vec::Vec<ParcelRecord<R>>) {
        let mut ev = Evaluator::<R, B, 32, 4096>::new(scen).unwrap();
        let mut v = std::vec::Vec::new();
        let out = ev
            .evaluate(d, &mut |r: &ParcelRecord<R>| v.push(*r))
            .unwrap();
        v.sort_by_key(|r| r.index);
        (out, v)
    }

    #[test]
    fn outcome_is_consistent_and_in_range() {
        let scen = Scenario::<f64>::seed();
        let mut s = stream(21);
        for _ in 0..6 {
            let d = random_design(&mut s);
            let (o, recs) = records::<f64, 64>(&scen, &d);
            assert_eq!(
                o.landed + o.lost + o.truncated + o.step_limited,
                o.simulated
            );
            assert_eq!(recs.len() as u32, o.simulated);
            assert_eq!(recs.iter().filter(|r| r.hit).count() as u32, o.parcels_hit);
            assert!((0.0..=2.0).contains(&o.pi), "{}", o.pi);
            assert!(o.targets_hit <= o.targets_total);
            for (k, r) in recs.iter().enumerate() {
                assert_eq!(r.index as usize, k);
                assert!(r.flight_time.is_finite() && r.landing.iter().all(|c| c.is_finite()));
            }
        }
    }

    /// A parcel's result does not depend on the batch size or its lane: same bits.
    #[test]
    fn batch_size_does_not_change_any_bit() {
        const { assert!(Lanes::<f32, 64>::BATCHED) };
        let scen = Scenario::<f32>::seed();
        let mut s = stream(4);
        for _ in 0..3 {
            let d: Design<f32> = random_design(&mut s).cast();
            let (o1, r1) = records::<f32, 1>(&scen, &d);
            let (o7, r7) = records::<f32, 7>(&scen, &d);
            let (o64, r64) = records::<f32, 64>(&scen, &d);
            // More lanes than a host sweep retires itself: the one-by-one path.
            const { assert!(!Lanes::<f32, 96>::BATCHED) };
            let (o96, r96) = records::<f32, 96>(&scen, &d);
            assert_eq!(o1, o7);
            assert_eq!(o1, o64);
            assert_eq!(o1, o96);
            assert_eq!(r1, r7);
            assert_eq!(r1, r64);
            assert_eq!(r1, r96);
        }
    }

    fn records_isa<R: Real, const B: usize>(
        scen: &Scenario<R>,
        d: &Design<R>,
        isa: VectorIsa,
    ) -> (Outcome<R>, std::vec::Vec<ParcelRecord<R>>) {
        let mut ev = Evaluator::<R, B, 32, 4096>::new(scen).unwrap();
        ev.set_vector_isa(isa);
        let mut v = std::vec::Vec::new();
        let out = ev
            .evaluate(d, &mut |r: &ParcelRecord<R>| v.push(*r))
            .unwrap();
        v.sort_by_key(|r| r.index);
        (out, v)
    }

    /// Every instruction-set variant of the batch loop (those this CPU has) gives the same
    /// bits as the baseline, for every scheme, with and without a wind profile, in f32 and
    /// f64, with lane buffers that are and are not multiples of the chunk sizes.
    #[test]
    fn vector_paths_agree() {
        fn check<R: Real>(seed: u64) {
            let mut s = stream(seed);
            // Small parcels too: their crisis speed is near the release speeds, so parcels cross
            // it and chunks take the always-sampling pass as well as the skipping one.
            for (k, (scheme, radius)) in [
                (Scheme::default_adaptive(), 0.17),
                (Scheme::default_adaptive(), 0.05),
                (Scheme::default_adaptive(), 0.06),
                (Scheme::Rk4 { dt: 0.02 }, 0.15),
                (Scheme::Euler { dt: 0.005 }, 0.15),
            ]
            .into_iter()
            .enumerate()
            {
                let mut scen = Scenario::<f64>::seed();
                scen.scheme = scheme;
                scen.parcel_budget = Some(300);
                if k != 3 {
                    scen.wind.constant = [2.0, -1.0, 0.0];
                    scen.wind.log_law = Some(crate::scenario::LogLaw {
                        u_star: 0.4,
                        z0: 0.05,
                        direction: 0.9,
                    });
                }
                let scen: Scenario<R> = scen.cast();
                let mut d: Design<R> = random_design(&mut s).cast();
                d.radius = R::from_f64(radius);
                let (o, r) = records_isa::<R, 64>(&scen, &d, VectorIsa::Baseline);
                let (o24, r24) = records_isa::<R, 24>(&scen, &d, VectorIsa::Baseline);
                assert_eq!((o, &r), (o24, &r24));
                // 4 lanes: fewer than a chunk, stepped one by one on the scalar path.
                let (o4, r4) = records_isa::<R, 4>(&scen, &d, VectorIsa::Baseline);
                assert_eq!((o, &r), (o4, &r4));
                for isa in [VectorIsa::Avx2, VectorIsa::Avx512, VectorIsa::Auto] {
                    assert_eq!(
                        records_isa::<R, 64>(&scen, &d, isa),
                        (o, r.clone()),
                        "{isa:?}"
                    );
                    assert_eq!(
                        records_isa::<R, 24>(&scen, &d, isa),
                        (o, r.clone()),
                        "{isa:?}"
                    );
                }
            }
        }
        check::<f32>(11);
        check::<f64>(12);
    }

    #[test]
    fn effective_isa_is_capped_by_the_cpu() {
        let auto = VectorIsa::Auto.effective();
        assert_ne!(auto, VectorIsa::Auto);
        assert_eq!(VectorIsa::Baseline.effective(), VectorIsa::Baseline);
        // A narrower request is honoured; a wider one is capped at what Auto found.
        let rank = |i: VectorIsa| {
            [VectorIsa::Baseline, VectorIsa::Avx2, VectorIsa::Avx512]
                .iter()
                .position(|&x| x == i)
                .unwrap()
        };
        for isa in [VectorIsa::Avx2, VectorIsa::Avx512] {
            assert!(rank(isa.effective()) <= rank(auto).min(rank(isa)));
        }
    }

    #[test]
    fn deterministic_across_calls() {
        let scen = Scenario::<f32>::seed();
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let d: Design<f32> = random_design(&mut stream(9)).cast();
        let a = ev.evaluate(&d, &mut NoSink).unwrap();
        let b = ev.evaluate(&d, &mut NoSink).unwrap();
        assert_eq!(a, b);
    }

    /// f32 against f64 with the default scheme, parcel by parcel (same noise): landing within
    /// 1 cm, flight time within 1 ms, on designs across the bounds.
    #[test]
    fn f32_tracks_f64() {
        let s64 = Scenario::<f64>::seed();
        let s32 = Scenario::<f32>::seed();
        let mut s = stream(33);
        let mut worst = (0.0_f64, 0.0_f64);
        for _ in 0..6 {
            let d = random_design(&mut s);
            let (o64, r64) = records::<f64, 64>(&s64, &d);
            let (o32, r32) = records::<f32, 64>(&s32, &d.cast());
            assert_eq!(o64.simulated, o32.simulated);
            for (a, b) in r64.iter().zip(&r32) {
                let dx = a.landing[0] - b.landing[0] as f64;
                let dy = a.landing[1] - b.landing[1] as f64;
                worst.0 = worst.0.max((dx * dx + dy * dy).sqrt());
                worst.1 = worst.1.max((a.flight_time - b.flight_time as f64).abs());
            }
            assert!(
                (o64.pi - o32.pi as f64).abs() < 0.02,
                "{} vs {}",
                o64.pi,
                o32.pi
            );
        }
        assert!(worst.0 < 0.01 && worst.1 < 1e-3, "{worst:?}");
    }

    #[test]
    fn nothing_released_scores_two_or_less() {
        let scen = Scenario::<f64>::seed();
        let mut ev = SeedEvaluator::<f64>::new(&scen).unwrap();
        let mut d = Design::seed_midpoint(2.5);
        d.t_f = d.t_i; // empty window
        let o = ev.evaluate(&d, &mut NoSink).unwrap();
        assert_eq!(
            (o.simulated, o.targets_hit, o.pi1, o.pi2, o.pi),
            (0, 0, 1.0, 1.0, 2.0)
        );
    }

    #[test]
    fn truncate_scores_airborne_parcels() {
        let mut scen = Scenario::<f64>::seed();
        scen.horizon = Horizon::Truncate;
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 0.2;
        d.r0[2] = 250.0;
        d.v_drop = 100.0;
        d.omega = [0.0; 3];
        let (o, recs) = records::<f64, 64>(&scen, &d);
        assert!(o.truncated > 0);
        for r in &recs {
            assert!(r.release_time + r.flight_time <= 2.5 + 1e-9);
        }
    }

    #[test]
    fn drift_is_lost() {
        let mut scen = Scenario::<f64>::seed();
        scen.horizon = Horizon::Follow {
            max_flight_time: 0.5,
        };
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 0.2;
        let (o, recs) = records::<f64, 64>(&scen, &d);
        assert_eq!(o.lost, o.simulated);
        assert!(recs.iter().all(|r| r.fate == Fate::Lost && !r.hit));
        assert_eq!(o.parcels_hit, 0);
    }

    #[test]
    fn released_underground_lands_at_once() {
        let scen = Scenario::<f64>::seed();
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 0.2;
        d.r0[2] = -10.0;
        let (o, recs) = records::<f64, 64>(&scen, &d);
        assert_eq!(o.landed, o.simulated);
        assert!(recs.iter().all(|r| r.flight_time == 0.0));
    }

    #[test]
    fn budget_weights_parcels() {
        let mut scen = Scenario::<f32>::seed();
        scen.parcel_budget = Some(100);
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let d = Design::seed_midpoint(2.5);
        let o = ev.evaluate(&d, &mut NoSink).unwrap();
        assert_eq!(o.simulated, 100);
        assert!(o.weighted() && o.n_physical > 100);
    }

    #[test]
    fn step_limit_is_reported() {
        let mut scen = Scenario::<f64>::seed();
        scen.max_steps_per_parcel = 2;
        scen.scheme = Scheme::Rk4 { dt: 1e-3 };
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 0.2;
        let (o, _) = records::<f64, 64>(&scen, &d);
        assert_eq!(o.step_limited, o.simulated);
    }

    #[test]
    fn trace_matches_evaluate() {
        let scen = Scenario::<f32>::seed();
        let ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let d: Design<f32> = random_design(&mut stream(2)).cast();
        let (_, recs) = records::<f32, 64>(&scen, &d);
        let mut points = 0;
        let last = ev.trace(&d, 5, |_, _| points += 1).unwrap().unwrap();
        assert!(points >= 2);
        assert_eq!(last.landing, recs[5].landing);
        assert_eq!(last.flight_time, recs[5].flight_time);
        assert!(ev.trace(&d, u32::MAX, |_, _| {}).unwrap().is_none());
    }

    /// Tiny droplets relax in milliseconds: a fixed step beyond the explicit stability limit is
    /// refused with a clear error, while the adaptive scheme adapts and lands every parcel.
    #[test]
    fn unstable_steps_are_refused_or_adapted() {
        let mut scen = Scenario::<f32>::seed();
        scen.parcel_budget = Some(50);
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 1e-4;
        d.zeta = 1e-3;
        d.r0[2] = 3.0;
        d.v_drop = 5.0;
        d.v_plane = 5.0;
        d.omega = [0.0; 3];
        for scheme in [Scheme::Euler { dt: 0.5 }, Scheme::Rk4 { dt: 0.5 }] {
            scen.scheme = scheme;
            let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
            assert!(
                matches!(ev.evaluate(&d, &mut NoSink), Err(Error::OutOfRange(m)) if m.starts_with("scheme.dt")),
                "{scheme:?}"
            );
        }
        scen.scheme = Scheme::Euler { dt: 1e-3 };
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        assert_eq!(ev.evaluate(&d, &mut NoSink).unwrap().landed, 50);
        scen.scheme = Scheme::default_adaptive();
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let mut finite = true;
        let o = ev
            .evaluate(&d, &mut |r: &ParcelRecord<f32>| {
                finite &= r.landing.iter().all(|c| c.is_finite()) && r.flight_time.is_finite()
            })
            .unwrap();
        assert_eq!(o.landed, 50);
        assert!(finite);
    }

    #[test]
    fn bad_input_is_an_error() {
        let scen = Scenario::<f32>::seed();
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let mut d = Design::seed_midpoint(2.5);
        d.radius = f32::NAN;
        assert_eq!(ev.evaluate(&d, &mut NoSink), Err(Error::NonFinite("R")));
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 1e-4; // 4e8 parcels with no budget
        assert!(matches!(
            ev.evaluate(&d, &mut NoSink),
            Err(Error::Capacity {
                what: "parcels",
                ..
            })
        ));
        let mut bad = scen;
        bad.targets.count = 0;
        assert_eq!(
            SeedEvaluator::<f32>::new(&bad).unwrap_err(),
            Error::EmptyField
        );
        bad.targets.count = 5000;
        assert!(matches!(
            SeedEvaluator::<f32>::new(&bad),
            Err(Error::Capacity {
                what: "targets",
                ..
            })
        ));
    }
}
