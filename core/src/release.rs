//! Release: how many parcels, when, from where, in which direction (MODEL.md 3).

use crate::aircraft::{Kinematics, NOZZLE_TIPS};
use crate::error::Error;
use crate::real::{Real, k};
use crate::rng::{Stream, uniform};
use crate::scenario::{Design, Noise, Nozzles, Scenario};

/// Largest number of physical parcels an evaluation accepts without a parcel budget: `2^24`,
/// where `f32` still counts exactly (and far beyond the seed's 286 479).
pub const MAX_PARCELS: u32 = 1 << 24;

/// The release schedule of one design.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Count<R> {
    /// `N`, the physical parcels (saturated at `u64::MAX`).
    pub physical: u64,
    /// Computational parcels simulated: `N`, or the budget when `N` exceeds it.
    pub simulated: u32,
    /// First release time `T_i`, s.
    pub t_i: R,
    /// Interval between computational releases, s.
    pub interval: R,
}

impl<R: Real> Count<R> {
    /// Release time of computational parcel `j`: `T_i + j * interval`.
    #[inline]
    pub fn time(&self, j: u32) -> R {
        self.t_i + R::from_u32(j) * self.interval
    }
}

/// `N = floor(zeta (T_f - T_i) / V)`, `V = 4/3 pi R^3`, and the schedule. `T_f <= T_i` or
/// `N = 0` releases nothing. More than [`MAX_PARCELS`] without a budget is
/// [`Error::Capacity`] (nothing is silently dropped). Assumes a validated design.
pub fn parcel_count<R: Real>(d: &Design<R>, s: &Scenario<R>) -> Result<Count<R>, Error> {
    let none = Count {
        physical: 0,
        simulated: 0,
        t_i: d.t_i,
        interval: R::ZERO,
    };
    let window = d.t_f - d.t_i;
    if window <= R::ZERO {
        return Ok(none);
    }
    // zeta (T_f - T_i) / (4/3 pi R^3), divided by R one factor at a time so that no
    // intermediate underflows in narrow types (R^3 of a 0.1 mm droplet is 1e-12: zero in the
    // fixed-point type's 2.3e-10 resolution).
    let n =
        (d.zeta * window / (k!(4.0) / k!(3.0) * R::pi() * d.radius) / d.radius / d.radius).floor();
    if !n.is_finite() || n >= k!(1.8e19) {
        return Err(Error::Capacity {
            what: "parcels",
            needed: u32::MAX,
            capacity: MAX_PARCELS,
        });
    }
    if n < R::ONE {
        return Ok(none);
    }
    // n < 1.8e19 fits u64; conversion through f64 only on this rare, once-per-design path would
    // bring f64 into f32 builds, so count with u32 pieces instead.
    let physical = to_u64(n);
    let simulated = match s.parcel_budget {
        Some(b) if physical > b as u64 => b,
        _ => {
            if physical > MAX_PARCELS as u64 {
                return Err(Error::Capacity {
                    what: "parcels",
                    needed: physical.min(u32::MAX as u64) as u32,
                    capacity: MAX_PARCELS,
                });
            }
            physical as u32
        }
    };
    Ok(Count {
        physical,
        simulated,
        t_i: d.t_i,
        interval: window / R::from_u32(simulated),
    })
}

/// A non-negative integral real below 1.8e19 as `u64`, with `f32`/`f64` operations only.
fn to_u64<R: Real>(n: R) -> u64 {
    let two32 = k!(4_294_967_296.0);
    let hi = (n / two32).floor();
    let lo = n - hi * two32;
    let part = |x: R| -> u64 {
        // x in [0, 2^32): split again so each piece fits the exact u32 range of `from_u32`.
        let h = (x / k!(65536.0)).floor();
        let l = x - h * k!(65536.0);
        (h.floor_i32().max(0) as u64) << 16 | l.floor_i32().max(0) as u64
    };
    part(hi) << 32 | part(lo.max(R::ZERO))
}

/// The random unit vector `xi` of one parcel (two draws for `Isotropic`, three for `Octant`).
pub fn noise_direction<R: Real>(s: &mut Stream, noise: Noise) -> [R; 3] {
    match noise {
        Noise::Isotropic => {
            let u1: R = uniform(s);
            let u2: R = uniform(s);
            let z = R::ONE - k!(2.0) * u1;
            let phi = k!(2.0) * R::pi() * u2;
            let rho = (R::ONE - z * z).max(R::ZERO).sqrt();
            let (sn, cs) = phi.sin_cos();
            [rho * cs, rho * sn, z]
        }
        Noise::Octant => {
            let v: [R; 3] = [uniform(s), uniform(s), uniform(s)];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > R::ZERO {
                v.map(|c| c / n)
            } else {
                [R::ONE / k!(3.0).sqrt(); 3]
            }
        }
    }
}

/// One parcel's initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Release<R> {
    /// Computational index.
    pub index: u32,
    /// Nozzle: 0 left, 1 centre, 2 right.
    pub nozzle: u8,
    /// Release time, s.
    pub time: R,
    /// Position (x, y, z), m.
    pub pos: [R; 3],
    /// Velocity, m/s.
    pub vel: [R; 3],
}

/// The state of computational parcel `index` released at `time`, with noise `xi`:
/// at the nozzle tip, velocity `v_tip + v_drop unit(n0 + A xi)`.
pub fn release<R: Real>(
    kin: &Kinematics<R>,
    d: &Design<R>,
    nozzles: Nozzles,
    index: u32,
    time: R,
    xi: [R; 3],
) -> Release<R> {
    let nozzle = match nozzles {
        Nozzles::Centre => 1,
        Nozzles::All => (index % 3) as u8,
    };
    let tip = NOZZLE_TIPS[nozzle as usize];
    // One rotation (one sine and cosine) for the nozzle, the tip's position and velocity.
    let (n0, pos, vt) = kin.release_state(tip, time);
    let raw: [R; 3] = core::array::from_fn(|i| n0[i] + d.amplitude * xi[i]);
    let norm = (raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2]).sqrt();
    let n = if norm > R::ZERO {
        raw.map(|c| c / norm)
    } else {
        n0
    };
    Release {
        index,
        nozzle,
        time,
        pos,
        vel: core::array::from_fn(|i| vt[i] + d.v_drop * n[i]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_and_schedule() {
        let s = Scenario::<f64>::seed();
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 0.1;
        d.zeta = 20.0;
        d.t_i = 0.5;
        d.t_f = 1.5;
        let c = parcel_count(&d, &s).unwrap();
        let v = 4.0 / 3.0 * core::f64::consts::PI * 1e-3;
        assert_eq!(c.physical, (20.0 / v).floor() as u64);
        assert_eq!(c.simulated as u64, c.physical);
        assert_eq!(c.time(0), 0.5);
        let last = c.time(c.simulated - 1);
        assert!(last < 1.5 && (1.5 - last - 1.0 / c.simulated as f64).abs() < 1e-12);
        // Inverted or empty windows release nothing.
        d.t_f = 0.5;
        assert_eq!(parcel_count(&d, &s).unwrap().simulated, 0);
        d.t_f = 0.4;
        assert_eq!(parcel_count(&d, &s).unwrap().physical, 0);
    }

    #[test]
    fn budget_represents_many_parcels() {
        let mut s = Scenario::<f32>::seed();
        let mut d = Design::seed_midpoint(2.5);
        d.radius = 1e-4;
        d.zeta = 1.0;
        d.t_i = 0.0;
        d.t_f = 1.0;
        assert!(matches!(
            parcel_count(&d, &s),
            Err(Error::Capacity {
                what: "parcels",
                ..
            })
        ));
        s.parcel_budget = Some(500);
        let c = parcel_count(&d, &s).unwrap();
        assert_eq!(c.simulated, 500);
        let want = 1.0 / (4.0 / 3.0 * core::f64::consts::PI * 1e-12);
        assert!(
            (c.physical as f64 / want - 1.0).abs() < 1e-6,
            "{}",
            c.physical
        );
    }

    #[test]
    fn to_u64_is_exact() {
        for n in [
            0u64,
            1,
            65535,
            65536,
            4_294_967_295,
            4_294_967_296,
            1 << 40,
            123_456_789_012,
        ] {
            assert_eq!(to_u64(n as f64), n);
        }
    }

    #[test]
    fn noise_is_unit_and_octant_positive() {
        let mut s = crate::rng::stream(3);
        let mut mean = [0.0_f64; 3];
        for _ in 0..20_000 {
            let v: [f64; 3] = noise_direction(&mut s, Noise::Isotropic);
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - 1.0).abs() < 1e-12);
            (0..3).for_each(|i| mean[i] += v[i] / 20_000.0);
            let o: [f64; 3] = noise_direction(&mut s, Noise::Octant);
            assert!(o.iter().all(|&c| c >= 0.0));
        }
        assert!(mean.iter().all(|m| m.abs() < 0.02), "{mean:?}");
    }
}
