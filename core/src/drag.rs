//! Chow's drag law (MODEL.md 1, seed 1.1.1) and the per-step drag kernel.
//!
//! The drag acceleration on a sphere of radius `R` with air velocity `u` relative to it is
//! `a = 1/2 rho_a Cd(Re) |u| u A / m`. Writing `Cd |u| = (Cd Re) / c_R` with `c_R = 2 R rho_a /
//! mu_f` keeps the force finite as `Re -> 0`: `Cd Re -> 24`, the Stokes limit
//! `F = 6 pi mu_f R u`, and `u = 0` gives zero force, never `0/0`.
//!
//! In the kernel ([`DragModel::factor`]) every regime is a power of `s2 = |u|^2`:
//!
//! | Re | `Cd |u|` |
//! |---|---|
//! | <= 1 | `24 / c_R` |
//! | 1-400 | `24 c_R^-0.646 s2^0.177` |
//! | 400-3e5 | `0.5 s2^0.5` |
//! | 3e5-2e6 | `0.000366 c_R^0.4275 s2^0.71375` |
//! | > 2e6 | `0.18 s2^0.5` |
//!
//! so one step needs one [`Real::fast_pow`] per stage and no square root. Each power is taken of
//! `s2` scaled to about 1 inside its regime (the scale folded into the coefficient once per
//! design), which keeps the `f32` error near 3e-7 relative. Regime thresholds are compared on
//! `s2` against `(Re_k / c_R)^2`.

use crate::real::{Real, k};

/// Chow's drag coefficient `Cd(Re)`, exactly as MODEL.md 1 tabulates it. `Re <= 0` gives
/// `+inf` (the coefficient diverges; use [`chow_cd_re`], which is finite there).
pub fn chow_cd<R: Real>(re: R) -> R {
    if re <= R::ZERO {
        return k!(1.0) / R::ZERO;
    }
    chow_cd_re(re) / re
}

/// `Cd(Re) * Re`, finite for every `Re >= 0` (24 as `Re -> 0`, the Stokes limit). NaN in, NaN out.
pub fn chow_cd_re<R: Real>(re: R) -> R {
    if re <= k!(1.0) {
        k!(24.0)
    } else if re <= k!(400.0) {
        k!(24.0) * re.powf(k!(0.354))
    } else if re <= k!(3.0e5) {
        k!(0.5) * re
    } else if re <= k!(2.0e6) {
        k!(0.000366) * re.powf(k!(1.4275))
    } else if re > k!(2.0e6) {
        k!(0.18) * re
    } else {
        re // NaN
    }
}

/// One regime of the kernel: `Cd |u| * k_d = coef * (s2 * scale)^p` for `s2 <= limit`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
struct Regime<R> {
    limit: R,
    coef: R,
    scale: R,
    p: R,
}

/// The drag law specialised to one parcel radius: gives the factor `f` with
/// `a_drag = f(|u|^2) u`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DragModel<R> {
    /// `Cd |u| k_d` in the Stokes regime (constant).
    stokes: R,
    /// `s2` at Re = 1.
    s2_stokes: R,
    regimes: [Regime<R>; 4],
}

impl<R: Real> DragModel<R> {
    /// The kernel for parcels of radius `radius` and density `rho_p` in air of density `rho_a`
    /// and viscosity `mu_f`. Inputs must be finite and positive (the scenario and design are
    /// validated first); otherwise the factors are NaN or infinite.
    pub fn new(radius: R, rho_p: R, rho_a: R, mu_f: R) -> Self {
        // a = 1/2 rho_a Cd |u| u A / m, A / m = 3 / (4 rho_p R).
        let kd = k!(3.0) * rho_a / (k!(8.0) * rho_p * radius);
        let c_r = k!(2.0) * radius * rho_a / mu_f;
        let s2_at = |re: R| {
            let s = re / c_r;
            s * s
        };
        // (exponent of s2, Cd|u| coefficient before scaling, lower and upper Re of the regime)
        let defs: [(R, R, R, R); 4] = [
            (
                k!(0.177),
                k!(24.0) * c_r.powf(k!(-0.646)),
                k!(1.0),
                k!(400.0),
            ),
            (k!(0.5), k!(0.5), k!(400.0), k!(3.0e5)),
            (
                k!(0.71375),
                k!(0.000366) * c_r.powf(k!(0.4275)),
                k!(3.0e5),
                k!(2.0e6),
            ),
            (k!(0.5), k!(0.18), k!(2.0e6), k!(2.0e7)),
        ];
        let regimes = defs.map(|(p, coef, lo, hi)| {
            // Scale s2 to 1 at the regime's geometric centre: |log2(s2 * scale)| stays small.
            let centre = s2_at((lo * hi).sqrt());
            let scale = R::ONE / centre;
            Regime {
                limit: s2_at(hi),
                coef: kd * coef * centre.powf(p),
                scale,
                p,
            }
        });
        let mut regimes = regimes;
        regimes[3].limit = k!(1.0) / R::ZERO; // open above
        DragModel {
            stokes: kd * k!(24.0) / c_r,
            s2_stokes: s2_at(R::ONE),
            regimes,
        }
    }

    /// `|u|^2` at Re = 3e5, the drag crisis where Chow's law jumps from 0.5 to 0.080.
    #[inline(always)]
    pub fn crisis_s2(&self) -> R {
        self.regimes[1].limit
    }

    /// `f(s2)` with `a_drag = f(s2) u`, `s2 = |u|^2`. Branch-free (selects), one fast power:
    /// this is the inner kernel of every step.
    #[inline(always)]
    pub fn factor(&self, s2: R) -> R {
        let [r1, r2, r3, r4] = self.regimes;
        let pick = |a: Regime<R>, b: Regime<R>, c: bool| if c { a } else { b };
        let hi = pick(r3, r4, s2 <= r3.limit);
        let lo = pick(r1, r2, s2 <= r1.limit);
        let r = pick(lo, hi, s2 <= r2.limit);
        let v = r.coef * (s2 * r.scale).fast_pow(r.p);
        if s2 <= self.s2_stokes { self.stokes } else { v }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regimes_as_tabulated() {
        assert_eq!(chow_cd(0.5_f64), 48.0);
        assert!((chow_cd(100.0_f64) - 24.0 / 100f64.powf(0.646)).abs() < 1e-12);
        assert_eq!(chow_cd(1000.0_f64), 0.5);
        assert!((chow_cd(1.0e6_f64) - 0.000366 * 1e6f64.powf(0.4275)).abs() < 1e-12);
        assert_eq!(chow_cd(3.0e6_f64), 0.18);
    }

    #[test]
    fn continuity_and_the_drag_crisis() {
        let jump =
            |re: f64| (chow_cd(re * (1.0 + 1e-12)) / chow_cd(re * (1.0 - 1e-12)) - 1.0).abs();
        assert!(jump(1.0) < 1e-9);
        assert!(jump(400.0) < 1e-3, "{}", jump(400.0)); // continuous to 0.1 %
        // MODEL.md calls it continuous; the tabulated constants give a 0.49 % step.
        assert!(jump(2.0e6) < 5e-3, "{}", jump(2.0e6));
        // The drag crisis: 0.5 drops to 0.080 at Re = 3e5 (physical; kept).
        let after = chow_cd(3.0e5 * (1.0 + 1e-12));
        assert!((after - 0.080).abs() < 5e-4, "{after}");
        assert_eq!(chow_cd(3.0e5_f64), 0.5);
    }

    #[test]
    fn stokes_limit_is_finite() {
        assert_eq!(chow_cd_re(0.0_f64), 24.0);
        assert!(chow_cd(0.0_f64).is_infinite());
        assert!(chow_cd_re(f64::NAN).is_nan());
        let m = DragModel::new(1e-4_f64, 1000.0, 1.225, 1.8e-5);
        // Stokes: a = 6 pi mu R u / m = 9 mu / (2 rho_p R^2) u.
        let stokes = 9.0 * 1.8e-5 / (2.0 * 1000.0 * 1e-8);
        assert!((m.factor(0.0) - stokes).abs() < 1e-9 * stokes);
    }

    /// The kernel equals the tabulated law: `f(s2) = kd Cd(Re) |u|`, in both precisions, across
    /// every regime and radius of interest.
    #[test]
    fn kernel_matches_law() {
        for &radius in &[1e-4_f64, 2e-3, 0.05, 0.1, 0.2] {
            let m64 = DragModel::new(radius, 1000.0, 1.225, 1.8e-5);
            let m32 = DragModel::new(radius as f32, 1000.0, 1.225, 1.8e-5);
            let kd = 3.0 * 1.225 / (8.0 * 1000.0 * radius);
            let c_r = 2.0 * radius * 1.225 / 1.8e-5;
            let mut re = 1e-3_f64;
            while re < 1e8 {
                let s = re / c_r;
                let want = kd * chow_cd_re(re) / c_r;
                let got64 = m64.factor(s * s);
                // Away from the jump at 3e5, where the f32 threshold may fall on either side.
                if (re / 3.0e5 - 1.0).abs() > 1e-5 {
                    assert!((got64 / want - 1.0).abs() < 1e-9, "f64 R {radius} Re {re}");
                    let got32 = m32.factor((s * s) as f32) as f64;
                    assert!((got32 / want - 1.0).abs() < 2e-6, "f32 R {radius} Re {re}");
                }
                re *= 1.01;
            }
        }
    }

    /// `Cd` straight from MODEL.md 1's table (written out here, not taken from the code above).
    fn model_cd(re: f64) -> f64 {
        if re <= 1.0 {
            24.0 / re
        } else if re <= 400.0 {
            24.0 / re.powf(0.646)
        } else if re <= 3.0e5 {
            0.5
        } else if re <= 2.0e6 {
            0.000366 * re.powf(0.4275)
        } else {
            0.18
        }
    }

    /// The law and the kernel against MODEL.md's table at Re on both sides of every regime
    /// boundary (1, 400, 3e5, 2e6), from 0.5x to 2x the boundary: a boundary moved by a few per
    /// cent (e.g. 2e6 -> 2.2e6, where the two branches differ by 2.5 %) or a wrong exponent or
    /// coefficient in any regime fails here.
    #[test]
    fn law_and_kernel_against_the_model_table_around_every_boundary() {
        const BOUNDS: [f64; 4] = [1.0, 400.0, 3.0e5, 2.0e6];
        const SIDES: [f64; 12] = [
            0.5, 0.8, 0.9, 0.95, 0.99, 0.9999, 1.0001, 1.01, 1.05, 1.1, 1.25, 2.0,
        ];
        let (rho_p, rho_a, mu) = (1000.0, 1.225, 1.8e-5);
        let mut checked = 0;
        for &b in &BOUNDS {
            for &side in &SIDES {
                let re = b * side;
                let want = model_cd(re);
                let law = chow_cd(re);
                assert!(
                    (law / want - 1.0).abs() < 1e-12,
                    "law Re {re}: {law} vs {want}"
                );
                let law32 = chow_cd(re as f32) as f64;
                assert!((law32 / want - 1.0).abs() < 2e-6, "f32 law Re {re}");
                // The kernel: f = kd Cd(Re) |u| with |u| = Re / c_R, for several radii.
                for &radius in &[1e-4_f64, 2e-3, 0.05, 0.2] {
                    let kd = 3.0 * rho_a / (8.0 * rho_p * radius);
                    let c_r = 2.0 * radius * rho_a / mu;
                    let u = re / c_r;
                    let want_f = kd * want * u;
                    let m64 = DragModel::new(radius, rho_p, rho_a, mu);
                    let got = m64.factor(u * u);
                    assert!(
                        (got / want_f - 1.0).abs() < 1e-9,
                        "f64 kernel R {radius} Re {re}"
                    );
                    let m32 = DragModel::new(radius as f32, 1000.0, 1.225, 1.8e-5);
                    let got32 = m32.factor((u * u) as f32) as f64;
                    assert!(
                        (got32 / want_f - 1.0).abs() < 2e-6,
                        "f32 kernel R {radius} Re {re}"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, BOUNDS.len() * SIDES.len() * 4);
        // At the boundaries themselves the lower regime applies (`Re <= bound`); only the
        // crisis at 3e5 makes that visible.
        assert_eq!(chow_cd(3.0e5_f64), model_cd(3.0e5));
        assert!((chow_cd(2.0e6_f64) / model_cd(2.0e6) - 1.0).abs() < 1e-12);
        assert_eq!(chow_cd(1.0_f64), 24.0);
    }
}
