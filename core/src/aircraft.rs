//! The aircraft: a 13-point rigid body moving with constant velocity and turning with constant
//! angular velocity about its centre (MODEL.md 2).
//!
//! The centre velocity at time 0 is the full vector [`Design::centre_velocity`]: the seed's
//! `(0, v_plane, 0)`, or a ground velocity with a crab (`v_side`) and a climb (`v_climb`) as the
//! on-board planner gives it (MODEL.md 11).
//!
//! Offsets follow the exact rigid rotation `r_cp(t) = Rot(omega t) r_cp(0)` (Rodrigues'
//! formula), the solution the seed's Euler update (eqs. 1.6-1.9) approximates. With
//! `coordinated`, the centre velocity turns with the body, `v_c(t) = Rot(omega t) v_c(0)`, and
//! the centre's position is its exact integral.

use crate::real::{Real, k};
use crate::scenario::Design;

/// The body's 13 points relative to the centre, m (MODEL.md 2, seed `Plane.m`). Index `i` is
/// MODEL.md's point `i + 1`.
pub const BODY: [[f32; 3]; 13] = [
    [0.0, 15.0, 0.0],   // 1 cockpit
    [-20.0, 5.0, 0.0],  // 2 left wingtip
    [20.0, 5.0, 0.0],   // 3 right wingtip
    [0.0, -15.0, 0.0],  // 4 tail centre
    [-5.0, -15.0, 0.0], // 5 tail left
    [5.0, -15.0, 0.0],  // 6 tail right
    [0.0, -15.0, 5.0],  // 7 top of tail
    [-20.0, 5.0, 0.0],  // 8 left nozzle root
    [-20.0, 5.0, -2.0], // 9 left nozzle tip
    [0.0, 5.0, 0.0],    // 10 centre nozzle root
    [0.0, 5.0, -2.0],   // 11 centre nozzle tip
    [20.0, 5.0, 0.0],   // 12 right nozzle root
    [20.0, 5.0, -2.0],  // 13 right nozzle tip
];

/// Indices into [`BODY`] of the nozzle tips: left, centre, right.
pub const NOZZLE_TIPS: [usize; 3] = [8, 10, 12];

/// Cross product.
#[inline(always)]
pub fn cross<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Dot product.
#[inline(always)]
pub fn dot<R: Real>(a: [R; 3], b: [R; 3]) -> R {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The factors `(f1, f2)` of the coordinated centre's integral (`Kinematics::centre`) for
/// rotation angle `th`, by their Taylor series: what `centre_at` uses for `|th| < 0.02`.
#[inline(always)]
fn integral_series<R: Real>(th: R) -> (R, R) {
    let t2 = th * th;
    (
        th * (k!(0.5) - t2 / k!(24.0)),
        t2 * (R::ONE / k!(6.0) - t2 / k!(120.0)),
    )
}

/// The same factors in closed form, `((1 - cos th) / th, 1 - sin th / th)`, from `sn = sin th`
/// and `cs = cos th`.
#[inline(always)]
fn integral_exact<R: Real>(th: R, sn: R, cs: R) -> (R, R) {
    ((R::ONE - cs) / th, R::ONE - sn / th)
}

/// A body offset as type `R`.
pub fn body_point<R: Real>(i: usize) -> [R; 3] {
    let p = BODY[i % 13];
    // The table's values are small integers: exact in both precisions.
    p.map(|c| R::lit(c, c as f64))
}

/// The aircraft's motion for one design.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Kinematics<R> {
    r0: [R; 3],
    v0: [R; 3],
    omega: [R; 3],
    /// |omega|.
    rate: R,
    /// omega / |omega| (zero when at rest).
    axis: [R; 3],
    coordinated: bool,
}

impl<R: Real> Kinematics<R> {
    /// The motion of `design`'s aircraft; `coordinated` as in the scenario.
    pub fn new(design: &Design<R>, coordinated: bool) -> Self {
        let omega = design.omega;
        let rate = dot(omega, omega).sqrt();
        let axis = if rate > R::ZERO {
            omega.map(|w| w / rate)
        } else {
            [R::ZERO; 3]
        };
        Kinematics {
            r0: design.r0,
            v0: design.centre_velocity(),
            omega,
            rate,
            axis,
            coordinated,
        }
    }

    /// `(theta, sin theta, cos theta)` of the rotation at time `t`, `theta = |omega| t`.
    #[inline]
    fn angle(&self, t: R) -> (R, R, R) {
        let th = self.rate * t;
        let (s, c) = th.sin_cos();
        (th, s, c)
    }

    /// `Rot(omega t) v`.
    pub fn rotate(&self, t: R, v: [R; 3]) -> [R; 3] {
        let (_, s, c) = self.angle(t);
        self.rotate_sc(s, c, v)
    }

    /// `Rot(theta) v` given `sin theta`, `cos theta` (`v` itself when not turning).
    #[inline]
    fn rotate_sc(&self, s: R, c: R, v: [R; 3]) -> [R; 3] {
        if self.rate <= R::ZERO {
            return v;
        }
        let kv = cross(self.axis, v);
        let kd = dot(self.axis, v) * (R::ONE - c);
        [
            v[0] * c + kv[0] * s + self.axis[0] * kd,
            v[1] * c + kv[1] * s + self.axis[1] * kd,
            v[2] * c + kv[2] * s + self.axis[2] * kd,
        ]
    }

    /// [`Kinematics::rotate_formula`] when `ROT`, else `v` (for the lane loops).
    #[inline(always)]
    fn rotate_if<const ROT: bool>(&self, s: R, c: R, v: [R; 3]) -> [R; 3] {
        if ROT { self.rotate_formula(s, c, v) } else { v }
    }

    /// Rodrigues' formula `v c + (k x v) s + k (k . v)(1 - c)` with `k` the axis: the body of
    /// [`Kinematics::rotate_sc`], kept separate because calling it from there changed the
    /// firmware's inlining (M0 fixed point: 1.2 KB more flash, measured).
    #[inline(always)]
    fn rotate_formula(&self, s: R, c: R, v: [R; 3]) -> [R; 3] {
        let kv = cross(self.axis, v);
        let kd = dot(self.axis, v) * (R::ONE - c);
        [
            v[0] * c + kv[0] * s + self.axis[0] * kd,
            v[1] * c + kv[1] * s + self.axis[1] * kd,
            v[2] * c + kv[2] * s + self.axis[2] * kd,
        ]
    }

    /// Centre position `r_c(t)`.
    pub fn centre(&self, t: R) -> [R; 3] {
        self.centre_at(t, self.angle(t))
    }

    /// [`Kinematics::centre`] with the rotation angle of `t` and its sine and cosine.
    #[inline]
    fn centre_at(&self, t: R, (th, sn, cs): (R, R, R)) -> [R; 3] {
        let d = if self.coordinated && self.rate > R::ZERO {
            // Integral of Rot(omega s) v0 over [0, t]:
            // t v0 + t f1(th) (k x v0) + t f2(th) (k x (k x v0)),
            // f1 = (1 - cos th) / th, f2 = 1 - sin th / th (series for small th).
            let (f1, f2) = if th.abs() < k!(0.02) {
                integral_series(th)
            } else {
                integral_exact(th, sn, cs)
            };
            let kv = cross(self.axis, self.v0);
            let kkv = cross(self.axis, kv);
            core::array::from_fn(|i| t * (self.v0[i] + f1 * kv[i] + f2 * kkv[i]))
        } else {
            self.v0.map(|v| v * t)
        };
        [self.r0[0] + d[0], self.r0[1] + d[1], self.r0[2] + d[2]]
    }

    /// Centre velocity `v_c(t)`.
    pub fn centre_velocity(&self, t: R) -> [R; 3] {
        if self.coordinated {
            self.rotate(t, self.v0)
        } else {
            self.v0
        }
    }

    /// Position of body point `i` (0-based; MODEL.md's point `i + 1`) at time `t`.
    pub fn point(&self, i: usize, t: R) -> [R; 3] {
        let c = self.centre(t);
        let o = self.rotate(t, body_point(i));
        [c[0] + o[0], c[1] + o[1], c[2] + o[2]]
    }

    /// Velocity of body point `i` at time `t`: `v_c + omega x r_cp`.
    pub fn point_velocity(&self, i: usize, t: R) -> [R; 3] {
        let vc = self.centre_velocity(t);
        let w = cross(self.omega, self.rotate(t, body_point(i)));
        [vc[0] + w[0], vc[1] + w[1], vc[2] + w[2]]
    }

    /// Unit nozzle direction `n0(t) = unit(tip - root) = Rot(omega t) (0, 0, -1)` (all three
    /// nozzles point the same way).
    pub fn nozzle_dir(&self, t: R) -> [R; 3] {
        self.rotate(t, [R::ZERO, R::ZERO, -R::ONE])
    }

    /// `(nozzle_dir(t), point(i, t), point_velocity(i, t))`, the same values computed with one
    /// sine and cosine of the rotation angle instead of one per rotation.
    pub fn release_state(&self, i: usize, t: R) -> ([R; 3], [R; 3], [R; 3]) {
        let ang = self.angle(t);
        let (_, s, c) = ang;
        let rot = |v: [R; 3]| self.rotate_sc(s, c, v);
        let n0 = rot([R::ZERO, R::ZERO, -R::ONE]);
        let o = rot(body_point(i));
        let cp = self.centre_at(t, ang);
        let vc = if self.coordinated {
            rot(self.v0)
        } else {
            self.v0
        };
        let w = cross(self.omega, o);
        (
            n0,
            [cp[0] + o[0], cp[1] + o[1], cp[2] + o[2]],
            [vc[0] + w[0], vc[1] + w[1], vc[2] + w[2]],
        )
    }

    /// [`Kinematics::release_state`] for `N` lanes at once, in structure-of-arrays form: lane
    /// `k` of `n0`, `pos` and `vel` gets, bit for bit, `release_state(i, t[k])` for the body
    /// point `i` whose offset [`body_point`]`(i)` is `(body[0][k], body[1][k], body[2][k])`
    /// (test `release_states_equal_release_state`; also for NaN, infinite or huge `t` and
    /// `omega`, where a NaN result is NaN exactly where the scalar one is, its sign and payload
    /// unspecified as in Rust).
    ///
    /// Written for vectorisation when inlined into a vector-ISA function: the design's
    /// branches (turning or not, `coordinated`, the exact centre integral) are picked once,
    /// outside the lane loops (one loop per case, by const generics), the per-lane branch of
    /// the small-angle series is a select, and the sines and cosines go through
    /// [`Real::sin_cos_lanes`] (skipped when not turning, where the scalar path's values are
    /// not used).
    #[inline(always)]
    pub fn release_states<const N: usize>(
        &self,
        body: &[[R; N]; 3],
        t: &[R; N],
        n0: &mut [[R; N]; 3],
        pos: &mut [[R; N]; 3],
        vel: &mut [[R; N]; 3],
    ) {
        // The scalar path's tests: `rotate_sc` rotates unless `rate <= 0` (so also for a NaN
        // rate); `centre_at` integrates when `coordinated && rate > 0`; `vc` rotates with
        // `coordinated` (the identity when not turning).
        let still = self.rate <= R::ZERO;
        let integral = self.coordinated && self.rate > R::ZERO;
        match (!still, self.coordinated, integral) {
            (false, _, _) => self.release_lanes::<N, false, false, false>(body, t, n0, pos, vel),
            (true, false, _) => self.release_lanes::<N, true, false, false>(body, t, n0, pos, vel),
            (true, true, false) => {
                self.release_lanes::<N, true, true, false>(body, t, n0, pos, vel)
            }
            (true, true, true) => self.release_lanes::<N, true, true, true>(body, t, n0, pos, vel),
        }
    }

    /// One case of [`Kinematics::release_states`]: `ROT` rotates, `CVC` rotates the centre
    /// velocity, `INT` takes the exact centre integral.
    #[inline(always)]
    fn release_lanes<const N: usize, const ROT: bool, const CVC: bool, const INT: bool>(
        &self,
        body: &[[R; N]; 3],
        t: &[R; N],
        n0: &mut [[R; N]; 3],
        pos: &mut [[R; N]; 3],
        vel: &mut [[R; N]; 3],
    ) {
        let mut th = [R::ZERO; N];
        let (mut sn, mut cs) = ([R::ZERO; N], [R::ZERO; N]);
        if ROT {
            for k in 0..N {
                th[k] = self.rate * t[k];
            }
            R::sin_cos_lanes(&th, &mut sn, &mut cs);
        }
        // Loop invariants of `centre_at`'s integral (the same values it computes per call).
        let kv0 = cross(self.axis, self.v0);
        let kkv0 = cross(self.axis, kv0);
        let down = [R::ZERO, R::ZERO, -R::ONE];
        for k in 0..N {
            let (s, c, tk) = (sn[k], cs[k], t[k]);
            let nd = self.rotate_if::<ROT>(s, c, down);
            let o = self.rotate_if::<ROT>(s, c, [body[0][k], body[1][k], body[2][k]]);
            let cp: [R; 3] = if INT {
                let thk = th[k];
                // Both of `centre_at`'s branches, then its test as a select.
                let small = integral_series(thk);
                let large = integral_exact(thk, s, c);
                let series = thk.abs() < k!(0.02);
                let f1 = if series { small.0 } else { large.0 };
                let f2 = if series { small.1 } else { large.1 };
                let (v, r0) = (self.v0, self.r0);
                [
                    r0[0] + tk * (v[0] + f1 * kv0[0] + f2 * kkv0[0]),
                    r0[1] + tk * (v[1] + f1 * kv0[1] + f2 * kkv0[1]),
                    r0[2] + tk * (v[2] + f1 * kv0[2] + f2 * kkv0[2]),
                ]
            } else {
                let v = self.v0;
                [
                    self.r0[0] + v[0] * tk,
                    self.r0[1] + v[1] * tk,
                    self.r0[2] + v[2] * tk,
                ]
            };
            let vc = if CVC {
                self.rotate_if::<ROT>(s, c, self.v0)
            } else {
                self.v0
            };
            let w = cross(self.omega, o);
            for i in 0..3 {
                n0[i][k] = nd[i];
                pos[i][k] = cp[i] + o[i];
                vel[i][k] = vc[i] + w[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `release_state` is the three separate calls, bit for bit, in both precisions, turning
    /// or not, coordinated or not.
    #[test]
    fn release_state_equals_separate_calls() {
        fn check<R: Real>() {
            for (k, omega) in [
                [0.0, 0.0, 0.0],
                [0.1, -0.2, 0.3],
                [0.0, 0.0, 1e-4],
                [2.0, 1.0, -3.0],
            ]
            .into_iter()
            .enumerate()
            {
                let mut d = Design::<f64>::seed_midpoint(2.5);
                d.omega = omega;
                let d: Design<R> = d.cast();
                for coordinated in [false, true] {
                    let kin = Kinematics::new(&d, coordinated);
                    for j in 0..50 {
                        let t = R::from_f64(0.137 * j as f64 + 0.01 * k as f64);
                        for i in NOZZLE_TIPS {
                            let want =
                                (kin.nozzle_dir(t), kin.point(i, t), kin.point_velocity(i, t));
                            assert_eq!(kin.release_state(i, t), want);
                        }
                    }
                }
            }
        }
        check::<f32>();
        check::<f64>();
        check::<crate::fixed::Fx>();
    }

    /// `release_states` is `release_state` lane for lane (NaN as one value: its sign is
    /// unspecified in Rust), for every case of the design's branches, hostile rates and times
    /// included, in every precision.
    #[test]
    fn release_states_equal_release_state() {
        fn check<R: Real>(bits: impl Fn(R) -> u64) {
            let omegas = [
                [0.0, 0.0, 0.0],
                [0.1, -0.2, 0.3],
                [0.0, 0.0, 1e-4],
                [2.0, 1.0, -3.0],
                [f64::NAN, 0.0, 0.0],
                [1e30, 0.0, -1e30],
                [f64::INFINITY, 1.0, 0.0],
            ];
            for (k, omega) in omegas.into_iter().enumerate() {
                let mut d = Design::<f64>::seed_midpoint(2.5);
                d.omega = omega;
                let d: Design<R> = d.cast();
                for coordinated in [false, true] {
                    let kin = Kinematics::new(&d, coordinated);
                    let t: [R; 16] = core::array::from_fn(|j| match j {
                        13 => R::from_f64(f64::NAN),
                        14 => R::from_f64(1e7),
                        15 => R::from_f64(-f64::INFINITY),
                        _ => R::from_f64(0.137 * j as f64 + 0.01 * k as f64 - 0.3),
                    });
                    let tips: [usize; 16] = core::array::from_fn(|j| NOZZLE_TIPS[j % 3]);
                    let body: [[R; 16]; 3] =
                        core::array::from_fn(|c| core::array::from_fn(|j| body_point(tips[j])[c]));
                    let (mut n0, mut pos, mut vel) =
                        ([[R::ZERO; 16]; 3], [[R::ZERO; 16]; 3], [[R::ZERO; 16]; 3]);
                    kin.release_states(&body, &t, &mut n0, &mut pos, &mut vel);
                    for j in 0..16 {
                        let (wn, wp, wv) = kin.release_state(tips[j], t[j]);
                        let lane = |a: &[[R; 16]; 3]| [a[0][j], a[1][j], a[2][j]].map(&bits);
                        assert_eq!(
                            (lane(&n0), lane(&pos), lane(&vel)),
                            (wn.map(&bits), wp.map(&bits), wv.map(&bits)),
                            "{} omega {omega:?} coordinated {coordinated} lane {j}",
                            R::NAME
                        );
                    }
                }
            }
        }
        let canon = |nan: bool, b: u64| if nan { u64::MAX } else { b };
        check::<f32>(|x| canon(x.is_nan(), x.to_bits() as u64));
        check::<f64>(|x| canon(x.is_nan(), x.to_bits()));
        check::<crate::fixed::Fx>(|x| x.to_bits() as u64);
    }

    fn design(omega: [f64; 3]) -> Design<f64> {
        let mut d = Design::seed_midpoint(2.5);
        d.omega = omega;
        d
    }

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    #[test]
    fn rigid_rotation_keeps_distances() {
        let kin = Kinematics::new(&design([0.7, -1.3, 1.9]), false);
        for &t in &[0.0, 0.3, 1.1, 2.5] {
            for i in 0..13 {
                for j in 0..13 {
                    let d0 = dist(kin.point(i, 0.0), kin.point(j, 0.0));
                    let dt = dist(kin.point(i, t), kin.point(j, t));
                    assert!((d0 - dt).abs() < 1e-9, "points {i},{j} at t={t}");
                }
            }
        }
    }

    #[test]
    fn rotation_is_about_the_centre() {
        let kin = Kinematics::new(&design([0.0, 0.0, 1.0]), false);
        let d = design([0.0, 0.0, 1.0]);
        let c = kin.centre(1.0);
        assert!((c[1] - (d.r0[1] + d.v_plane)).abs() < 1e-12);
        // Cockpit at (0, 15, 0) turned by 1 rad about z.
        let p = kin.point(0, 1.0);
        assert!((p[0] - c[0] + 15.0 * 1.0_f64.sin()).abs() < 1e-12);
        assert!((p[1] - c[1] - 15.0 * 1.0_f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn velocities_are_derivatives_of_positions() {
        for coordinated in [false, true] {
            for omega in [[0.0, 0.0, 0.0], [0.2, -0.5, 1.5], [1e-4, 0.0, 2e-4]] {
                let kin = Kinematics::new(&design(omega), coordinated);
                for &t in &[0.1, 0.9, 2.2] {
                    let h = 1e-6;
                    for i in [0usize, 10, 12] {
                        let (a, b) = (kin.point(i, t + h), kin.point(i, t - h));
                        let v = kin.point_velocity(i, t);
                        for c in 0..3 {
                            let fd = (a[c] - b[c]) / (2.0 * h);
                            assert!((fd - v[c]).abs() < 1e-5, "{coordinated} {omega:?} {i} {c}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn nozzle_points_down_without_rotation() {
        let kin = Kinematics::new(&design([0.0; 3]), true);
        assert_eq!(kin.nozzle_dir(1.0), [0.0, 0.0, -1.0]);
        let tip = kin.point(10, 0.0);
        let root = kin.point(9, 0.0);
        assert_eq!(tip[2] - root[2], -2.0);
    }
}
