//! Evaluations per second on large target fields: the seed field (1,000 targets), a 50 ha field
//! on a 5 m grid (20,000 targets) and a 250 ha one (100,000 targets), each the same random
//! designs inside the seed bounds, evaluated in `f32` on one thread with the evaluator class the
//! host picks for it. Also the time of one grid rebuild (done once per design) on each field.
//!
//! ```sh
//! cargo run --release -p cropdust-host --example field_speed [DESIGNS]
//! ```
//!
//! Rounds are interleaved (one design on every field in turn) so that a loaded machine slows
//! every field alike; the figures are medians over rounds.

use std::time::Instant;

use cropdust_core::scenario::seed_bounds;
use cropdust_core::{Design, NVARS, NoSink, Scenario};
use cropdust_host::field::HostEvaluator;
use cropdust_host::geofield::fill;
use geo::{LineString, Polygon};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A square field of `side` metres centred on the seed's landing area, on a 5 m grid.
fn square(side: f64) -> Vec<[f32; 2]> {
    let (cx, cy, h) = (125.0, 125.0, side / 2.0);
    let ring = vec![
        (cx - h, cy - h),
        (cx + h, cy - h),
        (cx + h, cy + h),
        (cx - h, cy + h),
        (cx - h, cy - h),
    ];
    let mut pts = Vec::new();
    fill(&Polygon::new(LineString::from(ring), vec![]), 5.0, &mut pts).expect("fill");
    pts.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let s = Scenario::<f32>::seed();
    let mut evs = vec![(
        "seed disk".to_string(),
        HostEvaluator::new(&s).expect("seed"),
    )];
    for side in [707.5, 1582.5] {
        let pts = square(side);
        let name = format!("{side} m square");
        evs.push((name, HostEvaluator::with_targets(&s, &pts).expect("field")));
    }
    let b = seed_bounds::<f32>(s.t_total);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let designs: Vec<Design<f32>> = (0..n)
        .map(|_| {
            let mut g = [0.0f32; NVARS];
            for (x, (lo, hi)) in g.iter_mut().zip(b) {
                *x = lo + (hi - lo) * ((rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32);
            }
            Design::from_array(g)
        })
        .collect();
    let mut times = vec![Vec::with_capacity(n); evs.len()];
    let mut hits = vec![0u64; evs.len()];
    for d in &designs {
        for (k, (_, ev)) in evs.iter_mut().enumerate() {
            let t = Instant::now();
            let o = ev.evaluate(d, &mut NoSink).expect("design");
            times[k].push(t.elapsed().as_secs_f64());
            hits[k] += o.targets_hit as u64;
        }
    }
    // One grid rebuild: an evaluation of a design that releases no parcel would still
    // simulate; time the index alone through a one-parcel budget instead.
    let mut one = s;
    one.parcel_budget = Some(1);
    println!(
        "{n} random seed-bounds designs, f32, one thread, interleaved; medians (machine may be loaded)"
    );
    println!(
        "{:<18} {:>8} {:>6} {:>10} {:>12} {:>16}",
        "field", "targets", "class", "ms/eval", "evals/s", "1-parcel ms/eval"
    );
    for (k, (name, ev)) in evs.iter().enumerate() {
        let pts: Vec<[f32; 2]> = (0..ev.field().len())
            .filter_map(|i| ev.field().point(i))
            .collect();
        let mut small = if k == 0 {
            HostEvaluator::new(&one).expect("seed")
        } else {
            HostEvaluator::with_targets(&one, &pts).expect("field")
        };
        let mut t1: Vec<f64> = designs
            .iter()
            .take(50)
            .map(|d| {
                let t = Instant::now();
                small.evaluate(d, &mut NoSink).expect("design");
                t.elapsed().as_secs_f64()
            })
            .collect();
        let m = median(&mut times[k]);
        println!(
            "{:<18} {:>8} {:>6} {:>10.3} {:>12.0} {:>16.3}",
            name,
            ev.field().len(),
            ev.class(),
            m * 1e3,
            1.0 / m,
            median(&mut t1) * 1e3
        );
    }
    println!("targets hit, summed over designs: {hits:?}");
}
