//! The evaluator's scores against MODEL.md 4 recomputed here from its parcel records.
//!
//! For each design every computational parcel's record is kept; the test then finds, by brute
//! force over the field's points, which targets lie within `beta R + R_t` of a scored parcel
//! (landed, or truncated at its ground projection; lost and step-limited parcels hit nothing),
//! and computes `T_h`, `P_h` and `Pi = w1 (1 - T_h / T_tot) + w2 (1 - P_h / P_tot)` with unequal
//! weights, so that a swapped weight, a wrong denominator or a term counted from the wrong set
//! fails.

use cropdust_core::rng::{stream, uniform};
use cropdust_core::scenario::seed_bounds;
use cropdust_core::{Design, Fate, Horizon, NVARS, ParcelRecord, Scenario, SeedEvaluator};

const W1: f64 = 0.7;
const W2: f64 = 1.9;

fn scenario(horizon: Horizon<f64>) -> Scenario<f64> {
    let mut s = Scenario::seed();
    s.w1 = W1;
    s.w2 = W2;
    s.horizon = horizon;
    s.parcel_budget = Some(150);
    s
}

/// Designs uniform in the seed bounds, with the release start/end drawn so that some windows
/// are empty (`T_f <= T_i` releases nothing).
fn designs(n: usize, seed: u64) -> Vec<Design<f64>> {
    let b = seed_bounds(2.5_f64);
    let mut s = stream(seed);
    (0..n)
        .map(|_| {
            Design::from_array(core::array::from_fn::<f64, NVARS, _>(|i| {
                b[i].0 + (b[i].1 - b[i].0) * uniform::<f64>(&mut s)
            }))
        })
        .collect()
}

/// What the test recomputes for one design: `(T_h, P_h, P_tot)`.
fn recount(
    ev: &SeedEvaluator<f64>,
    d: &Design<f64>,
    recs: &[ParcelRecord<f64>],
) -> (u32, u32, u32) {
    let s = ev.scenario();
    let h = s.beta * d.radius + s.target_radius;
    let field = ev.field();
    let mut target_hit = vec![false; field.len()];
    let mut parcels_hit = 0;
    for r in recs {
        let scored = matches!(r.fate, Fate::Landed | Fate::Truncated);
        let mut any = false;
        for (j, t) in target_hit.iter_mut().enumerate() {
            let p = field.point(j).unwrap();
            let (dx, dy) = (p[0] - r.landing[0], p[1] - r.landing[1]);
            if scored && dx * dx + dy * dy <= h * h {
                *t = true;
                any = true;
            }
        }
        assert_eq!(r.hit, any, "parcel {} hit flag", r.index);
        parcels_hit += any as u32;
    }
    let th = target_hit.iter().filter(|&&b| b).count() as u32;
    (th, parcels_hit, recs.len() as u32)
}

fn check_designs(horizon: Horizon<f64>, n: usize, seed: u64) -> (u32, u32) {
    let s = scenario(horizon);
    let mut ev = SeedEvaluator::<f64>::new(&s).unwrap();
    let t_tot = ev.field().len() as f64;
    let (mut partial, mut empty) = (0, 0);
    for (k, d) in designs(n, seed).iter().enumerate() {
        let mut recs = Vec::new();
        let o = ev
            .evaluate(d, &mut |r: &ParcelRecord<f64>| recs.push(*r))
            .unwrap();
        assert_eq!(recs.len() as u32, o.simulated, "design {k}");
        assert_eq!(o.targets_total as f64, t_tot);
        let (th, ph, p_tot) = recount(&ev, d, &recs);
        assert_eq!(o.targets_hit, th, "design {k}: T_h");
        assert_eq!(o.parcels_hit, ph, "design {k}: P_h");
        let term1 = 1.0 - th as f64 / t_tot;
        let term2 = if p_tot == 0 {
            1.0
        } else {
            1.0 - ph as f64 / p_tot as f64
        };
        let pi = W1 * term1 + W2 * term2;
        assert!(
            (o.pi1 - term1).abs() <= 1e-15,
            "design {k}: pi1 {} vs {term1}",
            o.pi1
        );
        assert!(
            (o.pi2 - term2).abs() <= 1e-15,
            "design {k}: pi2 {} vs {term2}",
            o.pi2
        );
        assert!(
            (o.pi - pi).abs() <= 1e-14,
            "design {k}: Pi {} vs {pi}",
            o.pi
        );
        assert!((0.0..=W1 + W2).contains(&o.pi));
        partial += (th > 0 && th < o.targets_total && ph > 0 && ph < p_tot) as u32;
        empty += (p_tot == 0) as u32;
    }
    (partial, empty)
}

/// Followed to the ground (the default horizon), 60 designs: enough of them hit some but not
/// all targets with some but not all parcels that every term of Pi is exercised.
#[test]
fn pi_equals_the_model_formula_recomputed_from_the_records() {
    let (partial, _) = check_designs(
        Horizon::Follow {
            max_flight_time: 60.0,
        },
        60,
        19,
    );
    assert!(
        partial >= 10,
        "only {partial} designs hit part of the field"
    );
}

/// The script's horizon (scored at the ground projection at `T`), including parcels still in
/// the air.
#[test]
fn pi_recomputed_under_the_truncate_horizon() {
    let (partial, _) = check_designs(Horizon::Truncate, 30, 23);
    assert!(partial >= 3, "only {partial} designs hit part of the field");
}

/// Nothing released (`T_f <= T_i`): `P_h / P_tot = 0`, so `Pi = w1 + w2`.
#[test]
fn nothing_released_scores_both_weights() {
    let s = scenario(Horizon::Follow {
        max_flight_time: 60.0,
    });
    let mut ev = SeedEvaluator::<f64>::new(&s).unwrap();
    let mut d = Design::seed_midpoint(2.5);
    d.t_f = d.t_i;
    let o = ev.evaluate(&d, &mut cropdust_core::NoSink).unwrap();
    assert_eq!((o.simulated, o.targets_hit, o.parcels_hit), (0, 0, 0));
    assert_eq!((o.pi1, o.pi2, o.pi), (1.0, 1.0, W1 + W2));
}
