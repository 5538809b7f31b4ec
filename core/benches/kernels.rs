//! Criterion benches of the core's kernels. Run: `cargo bench -p cropdust-core`.
//!
//! Figures printed: one drag evaluation; one batch step of 64 lanes (throughput in
//! parcel-steps, so criterion prints parcel-steps per second; ns per parcel-step is its
//! inverse); full evaluations of seed designs (throughput in parcels; the step count per parcel
//! is printed once up front so ns per parcel-step of a full evaluation can be derived); the hit
//! test against the 1000-target seed field (throughput in landed parcels).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cropdust_core::drag::DragModel;
use cropdust_core::integrate::{Dynamics, Lane, Stepper, attempt_dp54, attempt_fixed};
use cropdust_core::rng::{stream, uniform};
use cropdust_core::scenario::{Scheme, seed_bounds};
use cropdust_core::targets::TargetField;
use cropdust_core::wind::WindModel;
use cropdust_core::{Design, NoSink, Scenario, SeedEvaluator};
use std::hint::black_box;

fn dynamics(radius: f32) -> Dynamics<f32> {
    let s = Scenario::<f32>::seed();
    let p = s.physics;
    Dynamics {
        g: p.g,
        drag: DragModel::new(radius, p.rho_p, p.rho_a, p.mu_f),
        wind: WindModel::new(&s.wind),
    }
}

fn bench_drag(c: &mut Criterion) {
    let d = DragModel::new(0.1_f32, 1000.0, 1.225, 1.8e-5);
    let s2: Vec<f32> = (0..1024).map(|i| (i as f32 * 0.37).powi(2)).collect();
    let mut g = c.benchmark_group("drag");
    g.throughput(Throughput::Elements(s2.len() as u64));
    g.bench_function("factor x1024 (f32)", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &x in black_box(&s2) {
                acc += d.factor(x);
            }
            acc
        })
    });
    g.finish();
}

/// 64 lanes in structure-of-arrays form, stepped like the evaluator's sweep.
struct Soa {
    lanes: [Lane<f32>; 64],
}

fn lanes(d: &Dynamics<f32>, st: &Stepper<f32>) -> Soa {
    let mut s = stream(1);
    Soa {
        lanes: core::array::from_fn(|_| {
            let v = [
                uniform::<f32>(&mut s) * 50.0,
                60.0 + uniform::<f32>(&mut s) * 200.0,
                -150.0,
            ];
            st.start(d, [0.0, 0.0, 1.0e6], v, 1.0e9)
        }),
    }
}

fn bench_step(c: &mut Criterion) {
    let d = dynamics(0.1);
    let mut g = c.benchmark_group("batch step (64 lanes)");
    g.throughput(Throughput::Elements(64));
    for (name, scheme) in [
        ("dp54 default", Scheme::default_adaptive()),
        ("rk4", Scheme::Rk4 { dt: 0.01 }),
        ("euler", Scheme::Euler { dt: 1e-3 }),
    ] {
        let st = Stepper::new(scheme);
        let mut soa = lanes(&d, &st);
        let mut prev = [([0.0_f32; 3], [0.0_f32; 3]); 64];
        g.bench_function(name, |b| {
            b.iter(|| {
                for (l, p) in soa.lanes.iter_mut().zip(prev.iter_mut()) {
                    // Keep the lanes in the air so every iteration does the same work.
                    l.r[2] = 1.0e6;
                    l.tau = 0.0;
                    match scheme {
                        Scheme::Dp54 {
                            atol_pos,
                            atol_vel,
                            dt_max,
                            ..
                        } => attempt_dp54(&d, l, p, 1.0 / atol_pos, 1.0 / atol_vel, dt_max, 1e-6),
                        Scheme::Rk4 { dt } => attempt_fixed::<f32, _, true>(&d, l, p, dt),
                        Scheme::Euler { dt } => attempt_fixed::<f32, _, false>(&d, l, p, dt),
                    };
                }
                black_box(&soa.lanes[7].v);
            })
        });
    }
    g.finish();
}

/// Designs across the seed bounds (fixed seed), from few to many parcels.
fn designs() -> Vec<Design<f32>> {
    let b = seed_bounds(2.5_f32);
    let mut s = stream(2024);
    (0..4)
        .map(|k| {
            let mut a: [f32; 13] =
                core::array::from_fn(|i| b[i].0 + (b[i].1 - b[i].0) * uniform::<f32>(&mut s));
            a[7] = [0.2, 0.15, 0.1, 0.07][k];
            Design::from_array(a)
        })
        .collect()
}

fn bench_evaluate(c: &mut Criterion) {
    let scen = Scenario::<f32>::seed();
    let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
    let mut g = c.benchmark_group("evaluate seed design");
    g.sample_size(10);
    for (k, d) in designs().iter().enumerate() {
        let o = ev.evaluate(d, &mut NoSink).unwrap();
        println!(
            "design {k}: R = {:.3} m, N = {}, steps/parcel = {:.2}, Pi = {:.4}",
            d.radius,
            o.simulated,
            o.steps as f64 / o.simulated.max(1) as f64,
            o.pi
        );
        g.throughput(Throughput::Elements(o.simulated as u64));
        g.bench_function(format!("design {k} (N = {})", o.simulated), |b| {
            b.iter(|| ev.evaluate(black_box(d), &mut NoSink).unwrap())
        });
    }
    g.finish();
}

fn bench_hit(c: &mut Criterion) {
    let scen = Scenario::<f32>::seed();
    let mut f = TargetField::<f32, 32, 4096>::disk(&scen.targets).unwrap();
    let mut s = stream(5);
    let pts: Vec<(f32, f32)> = (0..4096)
        .map(|_| {
            (
                60.0 + 130.0 * uniform::<f32>(&mut s),
                60.0 + 130.0 * uniform::<f32>(&mut s),
            )
        })
        .collect();
    let mut g = c.benchmark_group("hit test (1000 targets)");
    g.throughput(Throughput::Elements(pts.len() as u64));
    for radius in [0.05_f32, 0.2] {
        let h = scen.beta * radius + scen.target_radius;
        f.index(h);
        g.bench_function(format!("h = {h} m"), |b| {
            b.iter(|| {
                let mut n = 0;
                for &(x, y) in black_box(&pts) {
                    n += f.hit(x, y) as u32;
                }
                n
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_drag, bench_step, bench_evaluate, bench_hit);
criterion_main!(benches);
