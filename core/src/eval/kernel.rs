//! The chunk kernels: one step attempt of one lane per scheme ([`LaneStep`]: Euler, RK4,
//! Dormand-Prince), run over a local copy of `CH` lanes ([`Chunk`]) in loops with a constant
//! trip count that the compiler vectorises.

use super::lanes::Lanes;
use crate::integrate::{self, Accel, Lane};
use crate::real::Real;

/// `a[i0..i0 + CH]` as an array (zeros if out of range; callers check `i0 + CH <= B`). A slice
/// copy, which is inlined into the vector variants: `core::array::from_fn` over an index
/// closure was compiled out of line, as a scalar loop with bounds checks, and took 11 % of an
/// evaluation of random seed designs (sampled profile).
#[inline(always)]
pub(super) fn window<R: Real, const B: usize, const CH: usize>(a: &[R; B], i0: usize) -> [R; CH] {
    let mut out = [R::ZERO; CH];
    if let Some(src) = a.get(i0..i0 + CH) {
        out.copy_from_slice(src);
    }
    out
}

/// Lanes stepped together by one pass of the vectorised loop: 8 with SSE2 (and lane by lane on
/// Cortex-M), 16 with AVX2, 32 with AVX-512: two vectors per loop iteration, which x86-64 builds
/// interleave (`-force-vector-interleave=2`, `.cargo/config.toml`).
pub(super) const CHUNK: usize = 8;

/// A local copy of `CH` lanes (structure of arrays).
pub(super) struct Chunk<R, const CH: usize> {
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
    // `load`, `lane`, `put` and `store` spell out every field, as `Lanes::load`/`store` and the
    // landing buffers do (a repetition kept on purpose): the hot loop needs each array copied by
    // name into non-aliasing locals, fixed-size copies that inline into every vector variant
    // (see `window` for what a generic copy cost). A change here is checked with the kernels
    // bench and the records digest.
    /// Lanes `i0..i0 + CH` of `l` (the caller checks `i0 + CH <= B`).
    #[inline(always)]
    pub(super) fn load<const B: usize>(l: &Lanes<R, B>, i0: usize) -> Self {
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
    pub(super) fn sweep<F: LaneStep<R>, const SAMPLED: bool>(
        &mut self,
        f: &F,
        flags: &mut [bool; CH],
    ) {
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
    pub(super) fn put(&mut self, j: usize, l: &Lane<R>, prev: &([R; 3], [R; 3]), e: u8) {
        (self.x[j], self.y[j], self.z[j]) = (l.r[0], l.r[1], l.r[2]);
        (self.vx[j], self.vy[j], self.vz[j]) = (l.v[0], l.v[1], l.v[2]);
        (self.ax[j], self.ay[j], self.az[j]) = (l.a[0], l.a[1], l.a[2]);
        (self.tau[j], self.dt[j]) = (l.tau, l.dt);
        (self.px[j], self.py[j], self.pz[j]) = (prev.0[0], prev.0[1], prev.0[2]);
        (self.pvx[j], self.pvy[j], self.pvz[j]) = (prev.1[0], prev.1[1], prev.1[2]);
        self.ev[j] = e;
    }

    #[inline(always)]
    pub(super) fn store<const B: usize>(&self, l: &mut Lanes<R, B>, i0: usize) {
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

/// One step attempt of one lane, for the batch loop. A trait with an `#[inline(always)]`
/// method rather than a closure, so that the attempt is inlined into every instruction-set
/// variant of the loop (a closure is not forced inline, and a call per lane stops the loop from
/// vectorising).
pub(super) trait LaneStep<R> {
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
pub(super) struct FixedStep<'a, R, D, const RK4: bool>(pub(super) &'a D, pub(super) R);

impl<R: Real, D: Accel<R>, const RK4: bool> LaneStep<R> for FixedStep<'_, R, D, RK4> {
    #[inline(always)]
    fn attempt(&self, lane: &mut Lane<R>, prev: &mut ([R; 3], [R; 3])) -> u8 {
        integrate::attempt_fixed::<R, D, RK4>(self.0, lane, prev, self.1)
    }
}

/// Dormand-Prince 5(4) with its settings prepared once per sweep.
pub(super) struct Dp54Step<'a, R, D> {
    pub(super) d: &'a D,
    pub(super) inv_atol_pos: R,
    pub(super) inv_atol_vel: R,
    pub(super) dt_max: R,
    pub(super) dt_min: R,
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
