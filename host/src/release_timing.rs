//! `cropdust release-timing`: the on-board release-window decision (issue 5) on the host, with
//! the same inputs as the firmware (a scenario plus the aircraft's state and the sprayer), and
//! the quality check of the issue (`--quality`): the decision's window and the best window a
//! large-budget host search finds, both evaluated with every parcel.
//!
//! Without options it decides the firmware's built-in pass (`cropdust_core::timing::Pass::builtin`)
//! with the firmware's planner and prints the same bits the firmware prints.

use std::time::Instant;

use cropdust_core::Scenario;
use cropdust_core::ga::Settings;
use cropdust_core::timing::{
    Decision, Method, ONBOARD_BUDGET, Onboard, Pass, Planner, REFERENCE_BUDGET, REFERENCE_SEARCH,
    onboard_decision,
};

use crate::cli_error::CliError;
use crate::io::ScenarioArgs;

/// The host's planner: 64 lanes, 1024 targets, 4096 grid cells, 64 genes.
type Host = Planner<f32, 64, 32, 4096, HOST_GENES>;

/// GA population capacity of the host planner.
const HOST_GENES: usize = 64;

/// Arguments of `cropdust release-timing`.
#[derive(clap::Args, Debug)]
pub struct ReleaseTimingArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Aircraft centre at time 0, `x,y,z` m. Default: the built-in pass's (125,-40,150).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3)]
    position: Option<[f64; 3]>,
    /// Velocity at time 0, `vx,vy,vz` m/s, along +y: `0,v,0`. Default 0,70,0.
    #[arg(long, value_name = "VX,VY,VZ", value_parser = parse_vec3)]
    velocity: Option<[f64; 3]>,
    /// Angular velocity, `wx,wy,wz` rad/s. Default 0,0,0 (straight flight: the fan shortcut).
    #[arg(long, value_name = "WX,WY,WZ", value_parser = parse_vec3)]
    omega: Option<[f64; 3]>,
    /// Parcel radius R, m. Default 0.1.
    #[arg(long, value_name = "M")]
    radius: Option<f64>,
    /// Sprayer amplitude A. Default 0.25.
    #[arg(long, value_name = "A")]
    amplitude: Option<f64>,
    /// Drop rate zeta, m^3/s. Default 35.
    #[arg(long, value_name = "M3S")]
    zeta: Option<f64>,
    /// Drop velocity v_drop, m/s. Default 250.
    #[arg(long = "v-drop", value_name = "MS")]
    v_drop: Option<f64>,
    /// Parcel budget M of the decision. Default: the scenario's `parcel_budget`, else 128 (the
    /// firmware's).
    #[arg(long, value_name = "M")]
    budget: Option<u32>,
    /// Also run the quality check: every-parcel Pi of the decision's window against the best
    /// window of a large-budget host search; exits 1 when the gap exceeds 0.02.
    #[arg(long)]
    quality: bool,
    /// With --quality: repeat the decision with GA seeds 1..=N and report the spread of the gap.
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("`{s}`: expected three numbers separated by commas"));
    }
    let mut v = [0.0; 3];
    for (x, p) in v.iter_mut().zip(&parts) {
        *x = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{p}` is not a finite number"))?;
    }
    Ok(v)
}

/// A pass, its explicit target points (if the scenario file lists them) and where it came from.
type Inputs = (Pass<f32>, Option<Vec<[f32; 2]>>, String);

/// The pass from the arguments: the built-in pass with the scenario and every option given
/// replacing its part.
fn pass_from(a: &ReleaseTimingArgs) -> Result<Inputs, CliError> {
    let mut pass = Pass::<f32>::builtin();
    let mut points = None;
    let mut source = String::from("built-in pass (seed scenario)");
    if a.scenario.scenario.is_some() {
        let h = a.scenario.load()?;
        let s: Scenario<f32> = h.scenario.cast();
        pass.scenario = Scenario {
            parcel_budget: s.parcel_budget.or(Some(ONBOARD_BUDGET)),
            ..s
        };
        points = h
            .points
            .map(|p| p.iter().map(|q| [q[0] as f32, q[1] as f32]).collect());
        source = format!("scenario {}", h.source);
    }
    let f = |x: f64| x as f32;
    if let Some(p) = a.position {
        pass.state.position = p.map(f);
    }
    if let Some(v) = a.velocity {
        if v[0] != 0.0 || v[2] != 0.0 || v[1] < 0.0 {
            return Err(CliError::input(format!(
                "--velocity {},{},{}: the core's aircraft flies along +y; give 0,v,0 with v >= 0 \
                 (state in the pass frame)",
                v[0], v[1], v[2]
            )));
        }
        pass.state.velocity = v.map(f);
    }
    if let Some(w) = a.omega {
        pass.state.omega = w.map(f);
    }
    let set = |dst: &mut f32, v: Option<f64>, name: &str| -> Result<(), CliError> {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(CliError::input(format!(
                    "--{name} {v}: not a finite number"
                )));
            }
            *dst = v as f32;
        }
        Ok(())
    };
    set(&mut pass.sprayer.radius, a.radius, "R")?;
    set(&mut pass.sprayer.amplitude, a.amplitude, "A")?;
    set(&mut pass.sprayer.zeta, a.zeta, "zeta")?;
    set(&mut pass.sprayer.v_drop, a.v_drop, "v-drop")?;
    if let Some(b) = a.budget {
        if b == 0 {
            return Err(CliError::input(
                "--budget 0: the parcel budget must be at least 1",
            ));
        }
        pass.scenario.parcel_budget = Some(b);
    }
    pass.validate(HOST_GENES)
        .map_err(|e| CliError::input(format!("release-timing: {e}")))?;
    Ok((pass, points, source))
}

/// Runs the subcommand.
pub fn run(a: ReleaseTimingArgs) -> Result<(), CliError> {
    let (pass, points, source) = pass_from(&a)?;
    let mut planner = Box::new(Host::EMPTY);
    match &points {
        Some(p) => planner.init_with_targets(&pass, p)?,
        None => planner.init(&pass)?,
    }
    let budget = pass.scenario.parcel_budget.unwrap_or(ONBOARD_BUDGET);
    let fan_len = budget.max(REFERENCE_BUDGET) as usize;
    let mut fan = vec![[0.0_f32; 2]; fan_len];

    // The decision: for the built-in field, with the firmware's own planner type and function,
    // so the bits are the firmware's; otherwise with the host planner (same code, larger
    // capacities; capacities change no result).
    let t0 = Instant::now();
    let decision = if points.is_none() && budget == ONBOARD_BUDGET {
        let mut ob = Box::new(Onboard::EMPTY);
        ob.init(&pass)?;
        onboard_decision(&mut ob, &pass)?
    } else {
        planner.decide(&pass, &mut fan)?
    };
    let decide_time = t0.elapsed();

    let mut quality = None;
    let mut spread = Vec::new();
    if a.quality {
        eprintln!(
            "release-timing: reference search ({} parcels, {} windows) and every-parcel evaluations ...",
            REFERENCE_BUDGET,
            REFERENCE_SEARCH.evaluations()
        );
        let t1 = Instant::now();
        let q = planner.quality(
            &pass,
            &decision,
            REFERENCE_BUDGET,
            REFERENCE_SEARCH,
            &mut fan,
        )?;
        eprintln!("release-timing: reference done in {:.2?}", t1.elapsed());
        if let Some(n) = a.seeds {
            for seed in 1..=n {
                eprintln!("release-timing: GA seed {seed} of {n}");
                let p = pass.with_search(
                    pass.scenario.parcel_budget,
                    Settings {
                        seed,
                        ..pass.search
                    },
                );
                let d = planner.decide(&p, &mut fan)?;
                let every = pass.with_search(None, pass.search);
                let (pi, _) = planner.score_full(&every, d.t_i, d.t_f)?;
                spread.push((seed, d, pi - q.reference_pi));
            }
        }
        quality = Some(q);
    }

    let method = |d: &Decision<f32>| match d.method {
        Method::Shortcut => "shortcut",
        Method::Full => "full",
    };
    if a.json {
        let mut v = serde_json::json!({
            "source": source,
            "state": {"position": pass.state.position, "velocity": pass.state.velocity,
                      "omega": pass.state.omega},
            "sprayer": {"R": pass.sprayer.radius, "A": pass.sprayer.amplitude,
                        "zeta": pass.sprayer.zeta, "v_drop": pass.sprayer.v_drop},
            "parcel_budget": budget,
            "decision": {"T_i": decision.t_i, "T_f": decision.t_f, "pi": decision.pi,
                         "T_i_bits": format!("{:#010x}", decision.t_i.to_bits()),
                         "T_f_bits": format!("{:#010x}", decision.t_f.to_bits()),
                         "pi_bits": format!("{:#010x}", decision.pi.to_bits()),
                         "method": method(&decision), "evaluations": decision.evaluations,
                         "parcels": decision.parcels, "steps": decision.steps,
                         "seconds": decide_time.as_secs_f64()},
        });
        if let Some(q) = &quality {
            v["quality"] = serde_json::json!({
                "decision_pi_every_parcel": q.decision_pi,
                "reference": {"T_i": q.reference.t_i, "T_f": q.reference.t_f,
                              "pi_budget": q.reference.pi, "budget": REFERENCE_BUDGET,
                              "evaluations": q.reference.evaluations},
                "reference_pi_every_parcel": q.reference_pi,
                "gap": q.gap, "tolerance": 0.02, "met": q.gap <= 0.02,
                "seeds": spread.iter().map(|(s, d, g)| serde_json::json!(
                    {"seed": s, "T_i": d.t_i, "T_f": d.t_f, "gap": g})).collect::<Vec<_>>(),
            });
        }
        println!("{v:#}");
    } else {
        println!("release-timing: {source}, parcel budget {budget}");
        println!(
            "decision: T_i={} ({:#010x}) T_f={} ({:#010x}) s",
            decision.t_i,
            decision.t_i.to_bits(),
            decision.t_f,
            decision.t_f.to_bits()
        );
        println!(
            "pi: pi={} ({:#010x}) under the parcel budget",
            decision.pi,
            decision.pi.to_bits()
        );
        println!(
            "search: {} windows scored by the {} method, {} parcels, {} integration steps, {:.2?}",
            decision.evaluations,
            method(&decision),
            decision.parcels,
            decision.steps,
            decide_time
        );
        if let Some(q) = &quality {
            println!(
                "every-parcel Pi of the decision's window: {}",
                q.decision_pi
            );
            println!(
                "reference (budget {REFERENCE_BUDGET}, {} windows): T_i={} T_f={}, every-parcel Pi {}",
                q.reference.evaluations, q.reference.t_i, q.reference.t_f, q.reference_pi
            );
            println!(
                "quality gap: {:.4} (goal <= 0.02: {})",
                q.gap,
                if q.gap <= 0.02 { "met" } else { "MISSED" }
            );
            if !spread.is_empty() {
                let mut gaps: Vec<f32> = spread.iter().map(|s| s.2).collect();
                gaps.sort_by(f32::total_cmp);
                let within = gaps.iter().filter(|g| **g <= 0.02).count();
                println!(
                    "GA seeds 1..={}: gap median {:.4}, max {:.4}, {within} of {} within 0.02",
                    gaps.len(),
                    gaps[gaps.len() / 2],
                    gaps[gaps.len() - 1],
                    gaps.len()
                );
            }
        }
    }
    match &quality {
        Some(q) if q.gap > 0.02 => Err(CliError::failed(format!(
            "release-timing: quality gap {} exceeds 0.02",
            q.gap
        ))),
        _ => Ok(()),
    }
}
