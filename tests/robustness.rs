//! Hostile input for the core: designs and scenarios over the whole design space and
//! past it — NaN, infinities, huge and negative values, zero and negative radius or rate,
//! inverted windows, altitudes below ground, zero targets, capacities exceeded. The core must
//! return its typed error or a finite outcome with Pi in [0, 2]; it never panics (a panic fails
//! the property). Every `Error` variant is reached by some case here.

use cropdust_core::scenario::{Horizon, NVARS, Noise, Nozzles, Scheme, seed_bounds};
use cropdust_core::{Design, Error, Evaluator, ParcelRecord, Scenario};
use proptest::prelude::*;

/// A value for variable `i`: mostly inside the seed bounds, sometimes far outside, sometimes
/// not a number at all.
fn value(i: usize) -> impl Strategy<Value = f64> {
    let (lo, hi) = seed_bounds(2.5_f64)[i];
    prop_oneof![
        6 => lo..=hi,
        1 => (lo - 10.0 * (hi - lo))..(hi + 10.0 * (hi - lo)),
        1 => prop::sample::select(vec![
            0.0, -0.0, -1.0, 1e-30, -1e-30, 1e30, -1e30, f64::MAX, f64::MIN_POSITIVE,
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
        ]),
    ]
}

fn design() -> impl Strategy<Value = [f64; NVARS]> {
    let parts: Vec<_> = (0..NVARS).map(value).collect();
    parts.prop_map(|v| core::array::from_fn(|i| v[i]))
}

fn scheme() -> impl Strategy<Value = Scheme<f64>> {
    prop_oneof![
        4 => Just(Scheme::default_adaptive()),
        1 => (1e-4..0.5_f64).prop_map(|dt| Scheme::Rk4 { dt }),
        1 => (1e-4..0.5_f64).prop_map(|dt| Scheme::Euler { dt }),
        1 => (1e-9..1e-2_f64, 1e-9..1e-2_f64).prop_map(|(a, b)| Scheme::Dp54 {
            atol_pos: a,
            atol_vel: b,
            dt_init: 0.02,
            dt_max: 0.5,
        }),
    ]
}

fn scenario() -> impl Strategy<Value = Scenario<f64>> {
    (
        scheme(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        -30.0..30.0_f64,
        1u32..400,
    )
        .prop_map(
            |(scheme, truncate, octant, all, coordinated, wind, budget)| {
                let mut s = Scenario::<f64>::seed();
                s.scheme = scheme;
                s.horizon = if truncate {
                    Horizon::Truncate
                } else {
                    Horizon::Follow {
                        max_flight_time: 60.0,
                    }
                };
                s.noise = if octant {
                    Noise::Octant
                } else {
                    Noise::Isotropic
                };
                s.nozzles = if all { Nozzles::All } else { Nozzles::Centre };
                s.coordinated = coordinated;
                s.wind.constant = [wind, -wind / 2.0, 0.0];
                // Bounded work per case: at most `budget` computational parcels.
                s.parcel_budget = Some(budget);
                s.max_steps_per_parcel = 20_000;
                s
            },
        )
}

fn check<R: cropdust_core::Real>(s: &Scenario<f64>, d: &[f64; NVARS]) -> Result<(), TestCaseError> {
    let s: Scenario<R> = s.cast();
    let d: Design<R> = Design::<f64>::from_array(*d).cast();
    let mut ev = Evaluator::<R, 16, 32, 1024>::new(&s).expect("the seed field is valid");
    let mut all_finite = true;
    let mut n = 0u32;
    let res = ev.evaluate(&d, &mut |r: &ParcelRecord<R>| {
        n += 1;
        if matches!(
            r.fate,
            cropdust_core::Fate::Landed | cropdust_core::Fate::Truncated
        ) {
            all_finite &= r.landing.iter().all(|c| c.is_finite()) && r.flight_time.is_finite();
        }
    });
    match res {
        Ok(o) => {
            let pi = o.pi.to_f64();
            prop_assert!((0.0..=2.0).contains(&pi), "Pi = {pi}");
            prop_assert!(o.pi1.is_finite() && o.pi2.is_finite());
            prop_assert_eq!(
                o.landed + o.lost + o.truncated + o.step_limited,
                o.simulated
            );
            prop_assert_eq!(n, o.simulated);
            prop_assert!(all_finite, "a scored parcel has a non-finite landing");
        }
        Err(e) => {
            // Typed, and it names what is wrong.
            prop_assert!(!e.to_string().is_empty());
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn hostile_designs_give_an_error_or_a_finite_outcome(s in scenario(), d in design()) {
        check::<f32>(&s, &d)?;
        check::<f64>(&s, &d)?;
    }
}

/// Each error variant, reached.
#[test]
fn every_error_variant_is_reached() {
    let seed = Scenario::<f32>::seed();
    let mid = Design::<f32>::seed_midpoint(2.5);
    let eval = |s: &Scenario<f32>, d: &Design<f32>| -> Error {
        match Evaluator::<f32, 8, 32, 1024>::new(s) {
            Err(e) => e,
            Ok(mut ev) => ev.evaluate(d, &mut cropdust_core::NoSink).unwrap_err(),
        }
    };
    let mut d = mid;
    d.v_drop = f32::NAN;
    assert_eq!(eval(&seed, &d), Error::NonFinite("v_drop"));
    let mut d = mid;
    d.radius = -0.1;
    assert_eq!(eval(&seed, &d), Error::NotPositive("R"));
    let mut d = mid;
    d.amplitude = -0.1;
    assert_eq!(eval(&seed, &d), Error::Negative("A"));
    let mut s = seed;
    s.parcel_budget = Some(0);
    assert_eq!(eval(&s, &mid), Error::OutOfRange("parcel_budget"));
    let mut s = seed;
    s.targets.count = 0;
    assert_eq!(eval(&s, &mid), Error::EmptyField);
    let mut s = seed;
    s.targets.count = 2000;
    assert!(matches!(
        eval(&s, &mid),
        Error::Capacity {
            what: "targets",
            needed: 2000,
            capacity: 1024
        }
    ));
    let mut d = mid;
    d.radius = 1e-3; // 2e10 parcels, no budget
    assert!(matches!(
        eval(&seed, &d),
        Error::Capacity {
            what: "parcels",
            ..
        }
    ));
    // Inverted bounds: the GA's bound check.
    let mut b = seed_bounds(2.5_f32);
    b[3] = (1.0, -1.0);
    assert_eq!(
        cropdust_core::ga::check_bounds(&b, &cropdust_core::VAR_NAMES),
        Err(Error::InvertedBounds("omega_z"))
    );
}
