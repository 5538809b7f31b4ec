//! Shared helpers for the cross-crate tests (the tests are the `[[test]]` files beside it).

use cropdust_core::Design;
use cropdust_core::rng::{stream, uniform};
use cropdust_core::scenario::seed_bounds;

/// `n` designs drawn uniformly inside the seed bounds (MODEL.md 5) from the stream `seed`.
pub fn random_designs(n: usize, seed: u64) -> Vec<Design<f64>> {
    let b = seed_bounds(2.5_f64);
    let mut s = stream(seed);
    (0..n)
        .map(|_| {
            Design::from_array(core::array::from_fn(|i| {
                b[i].0 + (b[i].1 - b[i].0) * uniform::<f64>(&mut s)
            }))
        })
        .collect()
}

/// The fixed-point type against `f64` on one set of designs: per-parcel landing and
/// flight-time differences and per-design score differences.
#[derive(Clone, Debug, Default)]
pub struct FixedVsF64 {
    /// Horizontal distance between the two landing points, m, one per parcel landed in both.
    pub landing: Vec<f64>,
    /// `|flight time difference|`, s, one per parcel landed in both.
    pub flight_time: Vec<f64>,
    /// Parcels whose fate differs between the two types.
    pub fate_differs: usize,
    /// `|T_h(fixed) - T_h(f64)|` per design.
    pub targets_hit: Vec<u32>,
    /// `|P_h(fixed) - P_h(f64)|` per design.
    pub parcels_hit: Vec<u32>,
    /// `|Pi(fixed) - Pi(f64)|` per design.
    pub pi: Vec<f64>,
    /// Designs the fixed type evaluated with an error the f64 one did not have (or vice versa).
    pub errors_differ: usize,
}

/// Evaluates every design with the core in `cropdust_core::fixed::Fx` and in `f64`, on the seed
/// scenario with a parcel budget of `budget` parcels per design. Both evaluations get exactly the
/// same inputs: the scenario is the fixed-point one (`Scenario::<Fx>::seed()`) and each design is
/// rounded to `Fx` first, then both are cast to `f64` (exact for these magnitudes).
///
/// This is what a `--real fixed` crosscheck computes; the host's crosscheck can do the same with
/// its generic evaluation instantiated at `Fx`.
pub fn fixed_vs_f64(designs: &[Design<f64>], budget: u32) -> FixedVsF64 {
    real_vs_f64::<cropdust_core::fixed::Fx>(designs, budget)
}

/// [`fixed_vs_f64`] for any real type `Fx` (`f32` gives the single-precision figures to compare
/// the fixed-point ones with): the scenario is `Scenario::<Fx>::seed()` with the budget, the
/// designs are rounded to `Fx`, and `f64` gets the same inputs.
pub fn real_vs_f64<Fx: cropdust_core::Real>(designs: &[Design<f64>], budget: u32) -> FixedVsF64 {
    real_vs_f64_in(cropdust_core::Scenario::<Fx>::seed(), designs, budget)
}

/// [`real_vs_f64`] on the scenario `sf` (its budget replaced by `budget`) instead of the seed's.
pub fn real_vs_f64_in<Fx: cropdust_core::Real>(
    sf: cropdust_core::Scenario<Fx>,
    designs: &[Design<f64>],
    budget: u32,
) -> FixedVsF64 {
    use cropdust_core::{Fate, ParcelRecord, SeedEvaluator};
    let mut sf = sf;
    sf.parcel_budget = Some(budget);
    let s64: cropdust_core::Scenario<f64> = sf.cast();
    let mut evf = SeedEvaluator::<Fx>::new(&sf).expect("seed scenario in fixed point");
    let mut ev64 = SeedEvaluator::<f64>::new(&s64).expect("seed scenario in f64");
    let mut out = FixedVsF64::default();
    for d in designs {
        let df: Design<Fx> = d.cast();
        let d64: Design<f64> = df.cast();
        let mut recf: Vec<Option<ParcelRecord<Fx>>> = vec![None; budget as usize];
        let mut rec64: Vec<Option<ParcelRecord<f64>>> = vec![None; budget as usize];
        let of = evf.evaluate(&df, &mut |r: &ParcelRecord<Fx>| {
            if let Some(slot) = recf.get_mut(r.index as usize) {
                *slot = Some(*r);
            }
        });
        let o64 = ev64.evaluate(&d64, &mut |r: &ParcelRecord<f64>| {
            if let Some(slot) = rec64.get_mut(r.index as usize) {
                *slot = Some(*r);
            }
        });
        let (of, o64) = match (of, o64) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(a), Err(b)) if a == b => continue,
            _ => {
                out.errors_differ += 1;
                continue;
            }
        };
        for (a, b) in recf.iter().zip(&rec64) {
            match (a, b) {
                (Some(a), Some(b)) if a.fate == b.fate => {
                    let a: &ParcelRecord<Fx> = a;
                    if a.fate == Fate::Landed {
                        let dx = a.landing[0].to_f64() - b.landing[0];
                        let dy = a.landing[1].to_f64() - b.landing[1];
                        let e = (dx * dx + dy * dy).sqrt();
                        if e > 0.01 && std::env::var_os("FIXED_DEBUG").is_some() {
                            eprintln!(
                                "design {:?}\n parcel {} err {e} ft {:?} vs {} rel {:?} vel {:?}",
                                d64.to_array(),
                                a.index,
                                a.flight_time,
                                b.flight_time,
                                b.release_pos,
                                b.release_vel
                            );
                        }
                        out.landing.push(e);
                        out.flight_time
                            .push((a.flight_time.to_f64() - b.flight_time).abs());
                    }
                }
                (None, None) => {}
                _ => out.fate_differs += 1,
            }
        }
        out.targets_hit
            .push(of.targets_hit.abs_diff(o64.targets_hit));
        out.parcels_hit
            .push(of.parcels_hit.abs_diff(o64.parcels_hit));
        out.pi.push((of.pi.to_f64() - o64.pi).abs());
    }
    out
}

/// The median and maximum of `v` (0 for an empty slice).
pub fn median_max(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let med = s.get(s.len() / 2).copied().unwrap_or(0.0);
    (med, s.last().copied().unwrap_or(0.0))
}
