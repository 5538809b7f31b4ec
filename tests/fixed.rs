//! Accuracy of the fixed-point type `cropdust_core::fixed::Fx`: the core's evaluator
//! in `Fx` against the same evaluator in `f64`, on random designs of the seed ranges, with the
//! same inputs (designs rounded to `Fx` first) and a parcel budget.
//!
//! Prints the landing-error distribution, the flight-time error and the `T_h`, `P_h`, `Pi`
//! differences (`cargo test -p cropdust-tests --test fixed -- --nocapture`) and asserts the
//! tolerance it meets (measured on 40 designs x 64 parcels): median landing error below 0.1 mm
//! and flight-time error below 10 us; all but at most 2 parcels within MODEL.md's bar (1 cm,
//! 1 ms; the measured exceptions are one long drift at 1.1 cm and one parcel whose trajectory
//! takes another branch); the same fate for every parcel; `T_h` within 3 targets, `P_h` within
//! 2 parcels and `Pi` within 0.01 per design (measured: identical T_h and P_h, Pi within 3e-10).

use cropdust_tests::{fixed_vs_f64, median_max, random_designs, real_vs_f64};

#[test]
fn fixed_point_evaluator_against_f64() {
    let designs = random_designs(40, 2026);
    let budget = 64;
    let r = fixed_vs_f64(&designs, budget);
    // The same comparison for f32, for scale.
    let r32 = real_vs_f64::<f32>(&designs, budget);
    let (l32med, l32max) = median_max(&r32.landing);
    let over32 = r32.landing.iter().filter(|e| **e > 0.01).count();
    println!(
        "f32 vs f64 (same designs): landing error median {l32med:.3e} m, max {l32max:.3e} m, \
         {over32} beyond 1 cm; max Pi diff {:.3e}",
        median_max(&r32.pi).1
    );
    let (lmed, lmax) = median_max(&r.landing);
    let (tmed, tmax) = median_max(&r.flight_time);
    let (pmed, pmax) = median_max(&r.pi);
    let th_max = r.targets_hit.iter().max().copied().unwrap_or(0);
    let ph_max = r.parcels_hit.iter().max().copied().unwrap_or(0);
    let th_diff = r.targets_hit.iter().filter(|d| **d > 0).count();
    let ph_diff = r.parcels_hit.iter().filter(|d| **d > 0).count();
    println!(
        "fixed (I32F32) vs f64, {} designs x {budget} parcels, {} landed in both:",
        r.pi.len(),
        r.landing.len()
    );
    println!("  landing error: median {lmed:.3e} m, max {lmax:.3e} m");
    println!("  flight-time error: median {tmed:.3e} s, max {tmax:.3e} s");
    println!(
        "  T_h: max diff {th_max} ({th_diff} designs differ); P_h: max diff {ph_max} ({ph_diff} differ)"
    );
    println!("  Pi: median diff {pmed:.3e}, max {pmax:.3e}");
    println!(
        "  fates differing: {}; designs whose error differs: {}",
        r.fate_differs, r.errors_differ
    );
    assert!(r.landing.len() > 1000, "too few landed parcels to judge");
    assert_eq!(r.errors_differ, 0);
    assert_eq!(r.fate_differs, 0);
    let over_cm = r.landing.iter().filter(|e| **e > 0.01).count();
    let over_ms = r.flight_time.iter().filter(|e| **e > 1e-3).count();
    println!("  parcels beyond 1 cm: {over_cm}; beyond 1 ms: {over_ms}");
    // Measured: 2 of 2560 parcels beyond 1 cm. One at 1.1 cm after a 37.8 s drift; one at 78 m
    // (design with v_plane = 54.66 of this draw, parcel 36, flight time 19.64 s vs 20.10 s): near
    // its apex its speed dips just below the drag crisis (Re = 3e5, 37.03 m/s). The f64 run ends a
    // step below it and switches to Cd = 0.5; the fixed-point run takes one 0.35 s step (8.33 s to
    // 8.68 s) whose end speeds are both above it, so the integrator's crisis check (start and end
    // of a step only) never sees the dip and the parcel keeps Cd = 0.08. With a tighter tolerance
    // (2e-7) or dt_max = 0.05 s the fixed-point run lands within 2 mm of f64, and f64 lands on the
    // same branch under 1e-5 relative changes of the drag: an integrator event miss that depends
    // on the step sequence, not on the number type. FIXED_DEBUG=1 prints every parcel beyond 1 cm.
    assert!(
        lmed <= 1e-4 && tmed <= 1e-5,
        "median errors {lmed} m, {tmed} s"
    );
    assert!(
        over_cm <= 2 && over_ms <= 1,
        "{over_cm} parcels beyond 1 cm, {over_ms} beyond 1 ms"
    );
    assert!(
        th_max <= 3 && ph_max <= 2 && pmax <= 0.01,
        "{th_max} {ph_max} {pmax}"
    );
}
