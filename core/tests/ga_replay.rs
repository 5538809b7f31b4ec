//! The GA against a small independent replay of MODEL.md 6.
//!
//! The replay below is written from MODEL.md 6 and the draw order documented in `ga.rs`
//! (initial genes variable by variable; per generation each pair's first child's `NV` `phi`
//! draws, then its second child's `NV` `psi` draws, then the new genes), with nothing taken from
//! the GA's code but the random stream (`cropdust_core::rng`, the same Xoshiro128++ words and
//! uniforms). Every generation's pending genes, best cost, mean and interval must be the same
//! bits: a wrong mating pair, a wrong re-adaptation (half-width, centre, clipping, the bounds it
//! uses) or a changed draw order fails.

use cropdust_core::ga::{Ga, Settings};
use cropdust_core::rng::{Stream, stream, uniform};

const NV: usize = 3;
const S: usize = 16;

/// The replay's state: the population in rank order after `rank`, its costs, the interval.
struct Replay {
    st: Settings,
    bounds: [(f64, f64); NV],
    interval: [(f64, f64); NV],
    rng: Stream,
    genes: Vec<[f64; NV]>,
    costs: Vec<f64>,
    /// How often each side of `max(2 sigma, 0.02 (upper - lower))` won, and how many
    /// re-adaptations started from an interval other than the bounds.
    sigma_won: u32,
    floor_won: u32,
    from_narrowed: u32,
}

fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

impl Replay {
    fn new(bounds: [(f64, f64); NV], st: Settings) -> Self {
        let mut r = Replay {
            st,
            bounds,
            interval: bounds,
            rng: stream(st.seed),
            genes: Vec::new(),
            costs: Vec::new(),
            sigma_won: 0,
            floor_won: 0,
            from_narrowed: 0,
        };
        for _ in 0..st.population {
            let g = r.new_gene();
            r.genes.push(g);
        }
        r
    }

    fn new_gene(&mut self) -> [f64; NV] {
        let mut g = [0.0; NV];
        for (i, x) in g.iter_mut().enumerate() {
            let (lo, hi) = self.interval[i];
            let u: f64 = uniform(&mut self.rng);
            *x = clip(lo + u * (hi - lo), lo, hi);
        }
        g
    }

    /// Ranks (stable, ascending) the population given the costs of every gene.
    fn rank(&mut self) {
        let mut idx: Vec<usize> = (0..self.genes.len()).collect();
        idx.sort_by(|&a, &b| self.costs[a].total_cmp(&self.costs[b])); // stable
        self.genes = idx.iter().map(|&i| self.genes[i]).collect();
        self.costs = idx.iter().map(|&i| self.costs[i]).collect();
    }

    fn readapt(&mut self) {
        let k = self.st.parents;
        if self.interval != self.bounds {
            self.from_narrowed += 1;
        }
        for i in 0..NV {
            let mean = self.genes[..k].iter().map(|g| g[i]).sum::<f64>() / k as f64;
            let var = self.genes[..k]
                .iter()
                .map(|g| (g[i] - mean) * (g[i] - mean))
                .sum::<f64>()
                / (k - 1) as f64;
            let two_sigma = 2.0 * var.sqrt();
            let (lo, hi) = self.bounds[i];
            let floor = 0.02 * (hi - lo);
            if two_sigma > floor {
                self.sigma_won += 1;
            } else {
                self.floor_won += 1;
            }
            let half = two_sigma.max(floor);
            let c = self.genes[0][i];
            self.interval[i] = (clip(c - half, lo, hi), clip(c + half, lo, hi));
        }
    }

    /// The next generation: parents kept, then the children of (1,2), (3,4), ..., then new genes.
    fn breed(&mut self) {
        let (k, c) = (self.st.parents, self.st.children);
        let mut next: Vec<[f64; NV]> = self.genes[..k].to_vec();
        for p in 0..c / 2 {
            let (a, b) = (self.genes[2 * p], self.genes[2 * p + 1]);
            let mut c1 = [0.0; NV];
            let mut c2 = [0.0; NV];
            for i in 0..NV {
                let phi: f64 = uniform(&mut self.rng);
                c1[i] = phi * a[i] + (1.0 - phi) * b[i];
            }
            for i in 0..NV {
                let psi: f64 = uniform(&mut self.rng);
                c2[i] = psi * b[i] + (1.0 - psi) * a[i];
            }
            for i in 0..NV {
                let (lo, hi) = self.bounds[i];
                c1[i] = clip(c1[i], lo, hi);
                c2[i] = clip(c2[i], lo, hi);
            }
            next.push(c1);
            next.push(c2);
        }
        while next.len() < self.st.population {
            let g = self.new_gene();
            next.push(g);
        }
        self.genes = next;
        self.costs.truncate(k);
    }
}

/// A cost with distinct values (no ties) that pulls the population towards a point near one
/// corner, so later intervals are clipped by the bounds and narrow below the 2 % floor.
fn cost(g: &[f64; NV]) -> f64 {
    let t = [0.9, -1.7, 3.1];
    g.iter()
        .zip(t)
        .enumerate()
        .map(|(i, (x, t))| (i as f64 + 1.0) * (x - t) * (x - t))
        .sum()
}

fn replay_matches(st: Settings, bounds: [(f64, f64); NV]) -> Replay {
    let mut ga: Ga<f64, NV, S> = Ga::new(&bounds, &st).unwrap();
    let mut r = Replay::new(bounds, st);
    for g in 1..=st.generations {
        let pending = ga.pending().to_vec();
        let k = if g == 1 { 0 } else { st.parents };
        assert_eq!(
            pending,
            r.genes[k..],
            "generation {g}: genes to evaluate differ"
        );
        let new: Vec<f64> = pending.iter().map(cost).collect();
        r.costs.extend(&new);
        let rec = ga.tell(&new).unwrap();
        let drawn_from = r.interval;
        r.rank();
        assert_eq!(
            rec.best_cost.to_bits(),
            r.costs[0].to_bits(),
            "generation {g}"
        );
        assert_eq!(rec.best, r.genes[0], "generation {g}");
        let mean = r.costs.iter().sum::<f64>() / r.costs.len() as f64;
        assert!(
            (rec.mean_cost - mean).abs() <= 1e-12 * mean.abs(),
            "generation {g}"
        );
        assert_eq!(rec.interval, drawn_from, "generation {g}: interval");
        let (parents, pcosts) = ga.parents();
        assert_eq!(parents, &r.genes[..st.parents]);
        assert_eq!(pcosts, &r.costs[..st.parents]);
        if g < st.generations {
            if st.readapt_every > 0 && g % st.readapt_every == 0 {
                r.readapt();
            }
            r.breed();
            assert_eq!(ga.interval(), &r.interval, "generation {g}: next interval");
        }
    }
    assert!(ga.is_done());
    r
}

#[test]
fn ga_equals_an_independent_replay_of_model_6() {
    let st = Settings::new(S, 6, 6, 4, 120, 8, 42);
    let bounds = [(-4.0, 2.0), (-2.0, 5.0), (-1.0, 3.2)];
    let r = replay_matches(st, bounds);
    // The run exercised what the replay checks: both sides of the max, and re-adaptations
    // from an interval that is not the bounds (where a rule reading the current interval
    // instead of the original bounds would differ).
    assert!(r.sigma_won > 0, "2 sigma never won");
    assert!(r.floor_won > 0, "the 2 % floor never won");
    assert!(r.from_narrowed >= 10, "{}", r.from_narrowed);
}

#[test]
fn replay_without_readaptation_and_with_one_pair() {
    let st = Settings::new(9, 3, 2, 4, 30, 0, 3);
    let r = replay_matches(st, [(0.0, 1.0), (-3.0, 3.0), (10.0, 11.0)]);
    assert_eq!(r.sigma_won + r.floor_won, 0);
}
