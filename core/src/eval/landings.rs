//! Where the lanes that finish in a sweep go: [`Retired`] (in retirement order, with where each
//! is scored) and, on hosts, [`Landings`], their landing steps interpolated together in chunks
//! that vectorise.

use super::kernel::window;
use crate::integrate::{self, land};
use crate::real::Real;
use crate::release::Release;

/// The parcels that finished in one sweep (at most `B`), in retirement order, with what scoring
/// them needs: where each is scored and its flight time.
#[derive(Clone, Debug)]
pub(super) struct Retired<R, const B: usize> {
    /// Entries in use.
    pub(super) n: usize,
    pub(super) ev: [u8; B],
    /// Abandoned at the step limit.
    pub(super) over: [bool; B],
    pub(super) meta: [Release<R>; B],
    /// The landing point for `ev == LAND`, else the last position (x, y), m.
    pub(super) x: [R; B],
    pub(super) y: [R; B],
    /// Flight time, s.
    pub(super) time: [R; B],
}

impl<R: Real, const B: usize> Retired<R, B> {
    pub(super) fn new() -> Self {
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
    pub(super) fn put_scored(&mut self, k: usize, x: R, y: R, time: R) {
        if let (Some(px), Some(py), Some(pt)) =
            (self.x.get_mut(k), self.y.get_mut(k), self.time.get_mut(k))
        {
            (*px, *py, *pt) = (x, y, time);
        }
    }
}

/// The landings of one sweep (host path): both ends of each landing step, and the entry of
/// [`Retired`] each result goes to. Capacity `N` = [`LAND_AHEAD`](super::LAND_AHEAD): 0 on the firmware, which
/// lands each parcel at once and so spends no memory on this.
#[derive(Clone, Debug)]
pub(super) struct Landings<R, const N: usize> {
    pub(super) n: usize,
    pub(super) slot: [usize; N],
    pub(super) x: [R; N],
    pub(super) y: [R; N],
    pub(super) z: [R; N],
    pub(super) vx: [R; N],
    pub(super) vy: [R; N],
    pub(super) vz: [R; N],
    pub(super) px: [R; N],
    pub(super) py: [R; N],
    pub(super) pz: [R; N],
    pub(super) pvx: [R; N],
    pub(super) pvy: [R; N],
    pub(super) pvz: [R; N],
    pub(super) tau: [R; N],
    pub(super) dt: [R; N],
}

impl<R: Real, const N: usize> Landings<R, N> {
    pub(super) fn new() -> Self {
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
    pub(super) fn land_into<const CH: usize, const B: usize>(&self, out: &mut Retired<R, B>) {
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
pub(super) fn landing<R: Real>(
    r0: [R; 3],
    v0: [R; 3],
    r1: [R; 3],
    v1: [R; 3],
    tau: R,
    dt: R,
) -> (R, R, R) {
    let (x, y, th) = land(r0, v0, r1, v1, dt);
    (x, y, tau + th * dt)
}
