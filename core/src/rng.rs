//! Random streams (MODEL.md 7): one seedable Xoshiro family everywhere.
//!
//! `Xoshiro128++` produces 32-bit words, cheap on 32-bit flight controllers; uniforms take the top
//! 24 bits ([`Real::unit_from_bits`]), exact in `f32` and `f64`, so both precisions draw the same
//! parcels and targets.

use crate::real::Real;
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro128PlusPlus;

/// The generator used for targets, spray noise and the GA: `Xoshiro128++` seeded by
/// `SeedableRng::seed_from_u64` (the `rand_xoshiro` crate's, specified bit for bit), wrapped so
/// that the core's public types do not name another crate's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stream(Xoshiro128PlusPlus);

impl Stream {
    /// The stream of a 64-bit seed (`Xoshiro128PlusPlus::seed_from_u64(seed)`).
    pub fn new(seed: u64) -> Self {
        Stream(Xoshiro128PlusPlus::seed_from_u64(seed))
    }

    /// The next 32-bit word.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        self.0.next_u32()
    }
}

/// A stream from a 64-bit seed ([`Stream::new`]).
pub fn stream(seed: u64) -> Stream {
    Stream::new(seed)
}

/// A uniform number in `[0, 1)` from the next word of `s`.
#[inline]
pub fn uniform<R: Real>(s: &mut Stream) -> R {
    R::unit_from_bits(s.next_u32())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_in_both_precisions() {
        let (mut a, mut b) = (stream(7), stream(7));
        for _ in 0..100 {
            let x: f32 = uniform(&mut a);
            let y: f64 = uniform(&mut b);
            assert_eq!(x as f64, y);
        }
        let mut c = stream(8);
        let first: f64 = uniform(&mut c);
        let mut d = stream(7);
        assert_ne!(first, uniform::<f64>(&mut d));
    }
}
