//! The wind field `v_f(z)`: a constant vector plus an optional neutral log-law boundary layer
//! (MODEL.md 1). The field does not depend on time or on horizontal position, so parcel motion is
//! autonomous: only altitude matters.

use crate::real::{Real, k};
use crate::scenario::Wind;

/// Von Kármán's constant.
pub const KARMAN: f64 = 0.41;

/// The wind, prepared for the step kernels: constant part, and the log-law as
/// `gain * ln(max(z, z0) / z0)` along a horizontal unit vector.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WindModel<R> {
    /// Constant wind (x, y, z), m/s.
    pub constant: [R; 3],
    /// `true` when the log-law profile is on.
    pub profile: bool,
    /// `u_star / 0.41` times the direction's x and y components.
    pub gain: [R; 2],
    /// Roughness length, m.
    pub z0: R,
    /// `1 / z0`.
    pub inv_z0: R,
}

impl<R: Real> WindModel<R> {
    /// Prepares a validated [`Wind`].
    pub fn new(w: &Wind<R>) -> Self {
        match w.log_law {
            Some(l) => {
                let g = l.u_star / k!(0.41);
                WindModel {
                    constant: w.constant,
                    profile: true,
                    gain: [g * l.direction.cos(), g * l.direction.sin()],
                    z0: l.z0,
                    inv_z0: R::ONE / l.z0,
                }
            }
            None => WindModel {
                constant: w.constant,
                profile: false,
                gain: [R::ZERO; 2],
                z0: R::ONE,
                inv_z0: R::ONE,
            },
        }
    }

    /// Wind at altitude `z` (kernel form: fast logarithm).
    #[inline(always)]
    pub fn at(&self, z: R) -> [R; 3] {
        if self.profile {
            let l = (z.max(self.z0) * self.inv_z0).fast_ln();
            [
                self.constant[0] + self.gain[0] * l,
                self.constant[1] + self.gain[1] * l,
                self.constant[2],
            ]
        } else {
            self.constant
        }
    }
}

/// Wind at altitude `z`, with `libm`'s accurate logarithm (for references and reports).
pub fn wind_at<R: Real>(w: &Wind<R>, z: R) -> [R; 3] {
    match w.log_law {
        Some(l) => {
            let m = (l.u_star / k!(0.41)) * (z.max(l.z0) / l.z0).ln();
            [
                w.constant[0] + m * l.direction.cos(),
                w.constant[1] + m * l.direction.sin(),
                w.constant[2],
            ]
        }
        None => w.constant,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::LogLaw;

    #[test]
    fn profile_is_zero_below_z0_and_logarithmic_above() {
        let w = Wind {
            constant: [1.0_f64, 0.0, 0.0],
            log_law: Some(LogLaw {
                u_star: 0.41,
                z0: 0.02,
                direction: core::f64::consts::FRAC_PI_2,
            }),
        };
        assert_eq!(wind_at(&w, 0.0)[1], 0.0);
        assert!((wind_at(&w, 0.02 * core::f64::consts::E)[1] - 1.0).abs() < 1e-12);
        let m = WindModel::new(&w);
        for z in [0.0, 0.01, 0.5, 3.0, 200.0] {
            let (a, b) = (m.at(z), wind_at(&w, z));
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-12);
            }
        }
        let m32 = WindModel::new(&Wind {
            constant: [0.0_f32; 3],
            log_law: Some(LogLaw {
                u_star: 0.3,
                z0: 0.02,
                direction: 0.0,
            }),
        });
        let want = 0.3 / 0.41 * (150.0_f64 / 0.02).ln();
        assert!((m32.at(150.0)[0] as f64 / want - 1.0).abs() < 1e-6);
    }
}
