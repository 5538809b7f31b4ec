//! The C program `tests/c/drive.c`, compiled with the system `cc` against the staticlib
//! (`libcropdust_capi.a`, built by cargo beside this test), drives the whole interface; its
//! printed inputs and commands must be, bit for bit, those of the core's re-planning loop
//! ([`tick`], what `cropdust replay` and the firmware run) for the same inputs, and every one of
//! its status checks must pass.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use cropdust_core::timing::{
    FlightState, Method, Onboard, Pass, Plan, Ticker, Valve, onboard_decision, tick, work,
};

/// The staticlib cargo built with the rlib this test links: the newest
/// `libcropdust_capi-<hash>.a` in `target/<profile>/deps/`, beside this test's executable
/// (cargo does not copy a test build's staticlib up to `target/<profile>/`).
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("target/<profile>/deps/<test>");
    std::fs::read_dir(deps)
        .expect("read deps/")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("libcropdust_capi-") && n.ends_with(".a"))
        })
        .max_by_key(|p| p.metadata().and_then(|m| m.modified()).ok())
        .expect("libcropdust_capi-*.a in deps/")
}

fn hex(x: f32) -> String {
    format!("{:08x}", x.to_bits())
}

fn vec3(name: &str, v: [f32; 3]) -> String {
    format!(" {name}={},{},{}", hex(v[0]), hex(v[1]), hex(v[2]))
}

fn state_line(label: &str, s: &FlightState<f32>) -> String {
    format!(
        "input {label}: timestamp_us={}{}{} heading={}{}{} ground_down={}",
        s.timestamp_us,
        vec3("position_ned", s.position),
        vec3("velocity_ned", s.velocity),
        hex(s.heading),
        vec3("rates_frd", s.rates),
        vec3("wind_ned", s.wind),
        hex(s.ground_down)
    )
}

fn config_line(label: &str, p: &Pass<f32>, targets: &[[f32; 2]]) -> String {
    let mut h: u32 = 2_166_136_261;
    for t in targets {
        for x in t {
            h = (h ^ x.to_bits()).wrapping_mul(16_777_619);
        }
    }
    let s = &p.scenario;
    let ph = &s.physics;
    let sp = &p.sprayer;
    format!(
        "config {label}: physics={},{},{},{} drag={} sprayer={},{},{},{} valve={},{} T={} beta={} \
         target_radius={} budget={} nozzles={} coordinated={} ga_seed={} targets={} \
         targets_hash={h:08x}",
        hex(ph.g),
        hex(ph.rho_a),
        hex(ph.rho_p),
        hex(ph.mu_f),
        match ph.drag {
            cropdust_core::drag::DragLaw::Chow => 0,
            cropdust_core::drag::DragLaw::Sphere => 1,
        },
        hex(sp.radius),
        hex(sp.amplitude),
        hex(sp.zeta),
        hex(sp.v_drop),
        hex(p.valve.delay_on),
        hex(p.valve.delay_off),
        hex(s.t_total),
        hex(s.beta),
        hex(s.target_radius),
        s.parcel_budget.unwrap_or(0),
        match s.geometry.seed_preset() {
            Some(cropdust_core::Nozzles::Centre) => 0,
            Some(cropdust_core::Nozzles::All) => 1,
            None => 2,
        },
        u8::from(s.coordinated),
        p.search.seed,
        targets.len(),
    )
}

fn plan_line(label: &str, p: &Plan<f32>, targets_total: usize) -> String {
    let mut l = format!(
        "plan {label}: t0_us={} open_us={} close_us={} t_i={} t_f={} start_distance={} \
         end_distance={}",
        p.t0_us,
        p.open_us,
        p.close_us,
        hex(p.t_i),
        hex(p.t_f),
        hex(p.start_distance),
        hex(p.end_distance)
    );
    l += &vec3("start_ned", p.start_ned);
    l += &vec3("end_ned", p.end_ned);
    let _ = write!(
        l,
        " pi={} pi_bits={} targets_hit={} targets_total={targets_total} parcels_on_target={} \
         parcels_released={} method={} current=1 evaluations={} steps={}",
        hex(p.pi),
        hex(p.pi),
        p.targets_hit,
        p.parcels_on_target,
        p.parcels_released,
        p.method.name(),
        p.evaluations,
        p.steps
    );
    l
}

/// The C program's decisions on one configuration, made by the core's re-planning loop: the
/// first cold, each later one warm-started from the previous plan (a new search starts at the
/// first tick after one finishes). Returns the expected lines and the plans.
fn replan(
    label_config: &str,
    base: &Pass<f32>,
    targets: &[[f32; 2]],
    decisions: &[(&str, FlightState<f32>, u32)],
) -> (Vec<String>, Vec<Plan<f32>>) {
    let mut lines = vec![config_line(label_config, base, targets)];
    let mut planner = Box::new(Onboard::EMPTY);
    if targets.is_empty() {
        planner.init(base).unwrap();
    } else {
        planner.init_with_targets(base, targets).unwrap();
    }
    let mut ticker = Box::new(Ticker::<f32, 16, 96>::NEW);
    let mut plans = Vec::new();
    for (label, state, per_call) in decisions {
        lines.push(state_line(label, state));
        let units = work(&base.at(state).unwrap(), 16).unwrap().units;
        let mut calls = 0u32;
        let plan = loop {
            let k = tick(&mut *planner, &mut *ticker, base, state, *per_call).unwrap();
            calls += 1;
            assert_eq!(k.started, calls == 1);
            if k.done {
                break k.plan.unwrap();
            }
        };
        lines.push(format!(
            "work {label}: per_call={per_call} calls={calls} units={}/{units}",
            plan.evaluations
        ));
        lines.push(plan_line(label, &plan, planner.field().len()));
        plans.push(plan);
    }
    (lines, plans)
}

fn north() -> FlightState<f32> {
    FlightState {
        timestamp_us: 5_000_000,
        position: [-40.0, 125.0, -150.0],
        velocity: [70.0, 0.0, 0.0],
        heading: 0.0,
        rates: [0.0; 3],
        wind: [0.0; 3],
        ground_down: 0.0,
    }
}

/// The expected lines of `drive.c` (its input, config, work and plan lines, in order).
fn expected() -> Vec<String> {
    // The interface's default configuration: the built-in pass, coordinated motion.
    let mut base = Pass::<f32>::builtin();
    base.scenario.coordinated = true;
    let mut later = north();
    later.timestamp_us = 5_250_000;
    later.position[0] = -22.5;
    let (mut lines, plans) = replan("A", &base, &[], &[("A", north(), 10), ("B", later, 1)]);
    // The first decision is the firmware's one-call decision of the built-in pass.
    let mut ob = Box::new(Onboard::new(&Pass::builtin()).unwrap());
    let d = onboard_decision(&mut ob, &Pass::builtin()).unwrap();
    assert_eq!(
        [plans[0].t_i, plans[0].t_f, plans[0].pi].map(f32::to_bits),
        [d.t_i, d.t_f, d.pi].map(f32::to_bits)
    );

    let grid: Vec<[f32; 2]> = (0..256u32)
        .map(|i| [45.0 + 3.0 * (i % 16) as f32, -96.0 + 3.0 * (i / 16) as f32])
        .collect();
    let mut c = base;
    c.valve = Valve::new(0.35, 0.2);
    let crab = FlightState {
        timestamp_us: 12_000_000,
        position: [0.0, 0.0, -117.0],
        velocity: [-43.88, 40.92, 0.0],
        heading: 2.3211,
        rates: [0.0; 3],
        wind: [1.5, -3.0, 0.0],
        ground_down: 3.0,
    };
    let (l, p) = replan("C", &c, &grid, &[("C", crab, 16)]);
    assert_eq!(p[0].method, Method::Shortcut);
    assert!(p[0].targets_hit > 0, "the 137-degree pass hits its targets");
    lines.extend(l);

    let mut d = base;
    d.scenario.parcel_budget = Some(16);
    let mut turn = north();
    turn.rates[2] = 0.05;
    let (l, p) = replan("D", &d, &[], &[("D", turn, 5)]);
    assert_eq!(p[0].method, Method::Interpolated);
    lines.extend(l);
    lines
}

#[test]
fn c_program_matches_the_core_bit_for_bit() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = staticlib();
    let exe = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cropdust-capi-drive");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-I",
        ])
        .arg(dir.join("include"))
        .arg(dir.join("tests/c/drive.c"))
        .arg(&lib)
        .arg("-o")
        .arg(&exe)
        // The staticlib's std needs these on Linux (`rustc --print native-static-libs`).
        .args([
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
        ])
        .output()
        .expect("run cc");
    assert!(
        out.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(&exe).output().expect("run the C program");
    let stdout = String::from_utf8(run.stdout).expect("UTF-8 output");
    print!("{stdout}");
    assert!(run.status.success(), "the C program failed:\n{stdout}");
    assert!(stdout.lines().any(|l| l == "END"), "no END line");
    let checks = stdout
        .lines()
        .find(|l| l.starts_with("status checks: "))
        .expect("status checks line");
    assert!(checks.ends_with(" passed, 0 failed"), "{checks}");
    let n: u32 = checks
        .trim_start_matches("status checks: ")
        .split(' ')
        .next()
        .and_then(|x| x.parse().ok())
        .expect("count");
    assert!(n > 100, "only {n} status checks ran");
    // The C compiler lays the structs out as Rust does.
    use cropdust_capi::*;
    use std::mem::size_of;
    let layout = format!(
        "layout: config={} state={} progress={} commands={} error={} target={}",
        size_of::<CropdustConfig>(),
        size_of::<CropdustFlightState>(),
        size_of::<CropdustProgress>(),
        size_of::<CropdustCommands>(),
        size_of::<CropdustErrorInfo>(),
        size_of::<CropdustTarget>()
    );
    assert!(stdout.lines().any(|l| l == layout), "no line `{layout}`");
    let got: Vec<&str> = stdout
        .lines()
        .filter(|l| {
            ["input ", "config ", "work ", "plan "]
                .iter()
                .any(|p| l.starts_with(p))
        })
        .collect();
    let want = expected();
    assert_eq!(got.len(), want.len(), "lines:\n{}", got.join("\n"));
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, w);
    }
}
