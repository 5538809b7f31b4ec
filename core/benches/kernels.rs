//! Criterion benches of the core's kernels. Run: `cargo bench -p cropdust-core`.
//!
//! Figures printed: one drag evaluation; one batch step of 64 lanes, Chow's and the sphere drag
//! law (throughput in parcel-steps, so criterion prints parcel-steps per second; ns per parcel-step is its
//! inverse); full evaluations of seed designs (throughput in parcels; the step count per parcel
//! is printed once up front so ns per parcel-step of a full evaluation can be derived); the hit
//! test against the 1000-target seed field (throughput in landed parcels); releasing the
//! parcels of the seed's best design, scalar against blocks (throughput in parcels).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cropdust_core::drag::DragModel;
use cropdust_core::rng::{stream, uniform};
use cropdust_core::scenario::{DragLaw, Scheme, seed_bounds};
use cropdust_core::targets::TargetField;
use cropdust_core::{Design, NoSink, Scenario, SeedEvaluator};
use std::hint::black_box;

fn bench_drag(c: &mut Criterion) {
    println!(
        "batch loop: {} (VectorIsa::Auto on this CPU)",
        cropdust_core::isa::batch_loop_note(cropdust_core::isa::VectorIsa::Auto)
    );
    let d = DragModel::new(0.1_f32, 1000.0, 1.225, 1.8e-5);
    let s2: Vec<f32> = (0..1024).map(|i| (i as f32 * 0.37).powi(2)).collect();
    let mut g = c.benchmark_group("drag");
    g.throughput(Throughput::Elements(s2.len() as u64));
    let mut out = vec![0.0_f32; s2.len()];
    g.bench_function("factor x1024 (f32)", |b| {
        b.iter(|| {
            for (o, &x) in out.iter_mut().zip(black_box(&s2)) {
                *o = d.factor(x);
            }
            black_box(&out);
        })
    });
    g.finish();
}

/// The evaluator's batch loop per scheme, on one seed design (R = 0.1 m) with a budget of 512
/// parcels: throughput in parcel-step attempts, so criterion's elements/s is parcel-steps/s
/// (ns per parcel-step = 1e9 / that), release and retirement included.
fn bench_step(c: &mut Criterion) {
    let d = designs()[2];
    let mut g = c.benchmark_group("batch steps (evaluator loop)");
    g.sample_size(10);
    // The same design under the sphere drag law (MODEL.md 12): what its branches cost the batch
    // loop against Chow's, measured side by side.
    for (name, scheme, law) in [
        ("dp54 default", Scheme::default_adaptive(), DragLaw::Chow),
        (
            "dp54 default, sphere drag",
            Scheme::default_adaptive(),
            DragLaw::Sphere,
        ),
        ("rk4 dt=0.01", Scheme::Rk4 { dt: 0.01 }, DragLaw::Chow),
        ("euler dt=0.001", Scheme::Euler { dt: 1e-3 }, DragLaw::Chow),
    ] {
        let mut scen = Scenario::<f32>::seed();
        scen.scheme = scheme;
        scen.physics.drag = law;
        scen.parcel_budget = Some(512);
        let mut ev = SeedEvaluator::<f32>::new(&scen).unwrap();
        let o = ev.evaluate(&d, &mut NoSink).unwrap();
        println!(
            "{name}: {} parcels, {:.1} step attempts per parcel",
            o.simulated,
            o.steps as f64 / o.simulated as f64
        );
        g.throughput(Throughput::Elements(o.steps));
        g.bench_function(name, |b| {
            b.iter(|| ev.evaluate(black_box(&d), &mut NoSink).unwrap())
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

/// Releasing every parcel of the seed's best design: the scalar sequence
/// (`noise_direction` + `release` per parcel, as the evaluator releases today) against
/// `release_block_isa` in blocks of 16 and 64 (the widest ISA variant of this CPU). Throughput
/// in parcels, so ns per parcel = 1e9 / elements per second.
fn bench_release(c: &mut Criterion) {
    use cropdust_core::aircraft::Kinematics;
    use cropdust_core::eval::VectorIsa;
    use cropdust_core::release::{
        ReleaseBlock, noise_direction, parcel_count, release, release_block_isa,
    };
    let d = Design::from_array(BEST_SEED.map(|x| x as f32));
    let scen = Scenario::<f32>::seed();
    let count = parcel_count(&d, &scen).unwrap();
    let kin = Kinematics::new(&d, scen.coordinated);
    let total = count.simulated;
    println!(
        "release: best seed design, {total} parcels, {:?} noise, {:?} nozzles, coordinated {}, ISA {}",
        scen.noise,
        scen.geometry.seed_preset(),
        scen.coordinated,
        VectorIsa::Auto.effective().name()
    );
    let mut g = c.benchmark_group("release (best seed design)");
    g.throughput(Throughput::Elements(total as u64));
    g.bench_function("scalar noise_direction + release", |b| {
        b.iter(|| {
            let mut s = stream(scen.noise_seed);
            let mut acc = 0.0_f32;
            for j in 0..total {
                let xi = noise_direction(&mut s, scen.noise);
                let r = release(&kin, black_box(&d), &scen.geometry, j, count.time(j), xi);
                acc += r.vel[2];
            }
            acc
        })
    });
    fn blocks<const N: usize>(
        isa: VectorIsa,
        kin: &Kinematics<f32>,
        d: &Design<f32>,
        scen: &Scenario<f32>,
        count: &cropdust_core::release::Count<f32>,
    ) -> f32 {
        let mut s = stream(scen.noise_seed);
        let mut out = ReleaseBlock::<f32, N>::new();
        let mut acc = 0.0_f32;
        let mut first = 0;
        while first < count.simulated {
            release_block_isa(
                isa,
                kin,
                d,
                &scen.geometry,
                scen.noise,
                &mut s,
                count,
                first,
                N,
                &mut out,
            );
            acc += out.vel[2][0];
            first += out.len as u32;
        }
        acc
    }
    let auto = VectorIsa::Auto;
    g.bench_function("release_block_isa N = 16", |b| {
        b.iter(|| blocks::<16>(auto, &kin, black_box(&d), &scen, &count))
    });
    g.bench_function("release_block_isa N = 64", |b| {
        b.iter(|| blocks::<64>(auto, &kin, black_box(&d), &scen, &count))
    });
    // The narrower variants, for CPUs without AVX-512 (capped by what this CPU has).
    for isa in [VectorIsa::Avx2, VectorIsa::Baseline] {
        let name = format!("release_block_isa N = 16, {}", isa.effective().name());
        g.bench_function(name, |b| {
            b.iter(|| blocks::<16>(isa, &kin, black_box(&d), &scen, &count))
        });
    }
    g.finish();
}

/// The best design of the seed optimisation, in `Design::from_array` order.
const BEST_SEED: [f64; 13] = [
    151.2445526123047,
    -0.5175546407699585,
    -0.2527734041213989,
    -0.5527640581130981,
    99.88851928710938,
    -28.58159637451172,
    203.21641540527344,
    0.14494073390960693,
    0.28421464562416077,
    0.17405717074871063,
    0.8648556470870972,
    27.961061477661133,
    238.57725524902344,
];

criterion_group!(
    benches,
    bench_drag,
    bench_step,
    bench_evaluate,
    bench_hit,
    bench_release
);
criterion_main!(benches);
