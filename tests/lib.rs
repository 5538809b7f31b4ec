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
