//! `cropdust sweep`: a 1-D or 2-D grid over named design variables around a base design,
//! written as CSV and drawn as a line plot (1-D) or heat maps (2-D) of Pi, T_h/T_tot and
//! P_h/P_tot. Evaluated in parallel, collected in grid order: bit-identical for any thread count.

use std::path::PathBuf;

use cropdust_core::scenario::VAR_UNITS;
use cropdust_core::{Design, Outcome, Real, VAR_NAMES};

use crate::batch::{evaluate_all, results_csv};
use crate::cli_error::CliError;
use crate::io::{self, DesignArgs, HostScenario, ScenarioArgs};
use crate::plot;

/// Arguments of `cropdust sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// A swept variable: `NAME=LO:HI:N` (N evenly spaced values from LO to HI). Give it once for
    /// a 1-D sweep, twice for a 2-D grid (the first along x).
    #[arg(long = "var", value_name = "NAME=LO:HI:N", required = true)]
    vars: Vec<String>,
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    base: DesignArgs,
    /// CSV output (default: standard output).
    #[arg(long, short, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Draw the scores (SVG or PNG by extension).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Evaluate in f64 instead of the production f32.
    #[arg(long)]
    f64: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// One swept axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Index of the variable in [`VAR_NAMES`].
    pub var: usize,
    /// Grid values.
    pub values: Vec<f64>,
}

/// Largest number of grid points per axis.
pub const MAX_POINTS: usize = 10_000;

/// Parses `NAME=LO:HI:N`.
pub fn parse_axis(s: &str) -> Result<Axis, CliError> {
    let ctx = format!("--var {s}");
    let (name, spec) = s
        .split_once('=')
        .ok_or_else(|| CliError::input(format!("{ctx}: expected NAME=LO:HI:N")))?;
    let var = io::var_index(name.trim(), &ctx)?;
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 3 {
        return Err(CliError::input(format!("{ctx}: expected NAME=LO:HI:N")));
    }
    let num = |v: &str, what: &str| {
        io::parse_finite(v).map_err(|m| CliError::input(format!("{ctx}: {what} {v:?} is {m}")))
    };
    let lo = num(parts[0], "LO")?;
    let hi = num(parts[1], "HI")?;
    let n: usize = parts[2]
        .trim()
        .parse()
        .map_err(|_| CliError::input(format!("{ctx}: N {:?} is not a whole number", parts[2])))?;
    if n == 0 || n > MAX_POINTS {
        return Err(CliError::input(format!(
            "{ctx}: N must be between 1 and {MAX_POINTS}"
        )));
    }
    if n > 1 && lo == hi {
        return Err(CliError::input(format!("{ctx}: LO equals HI with N > 1")));
    }
    let values = (0..n)
        .map(|i| {
            if n == 1 {
                lo
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    Ok(Axis { var, values })
}

/// One grid point: its indices along the axes and its design.
pub type GridPoint = (Vec<usize>, Design<f64>);

/// The grid's designs, x fastest, and their grid indices.
pub fn grid(base: &Design<f64>, axes: &[Axis]) -> Result<Vec<GridPoint>, CliError> {
    let mut out = Vec::new();
    let ny = axes.get(1).map_or(1, |a| a.values.len());
    for iy in 0..ny {
        for (ix, &x) in axes[0].values.iter().enumerate() {
            let mut a = base.to_array();
            a[axes[0].var] = x;
            let mut idx = vec![ix];
            if let Some(ay) = axes.get(1) {
                a[ay.var] = ay.values[iy];
                idx.push(iy);
            }
            let d = Design::from_array(a);
            // An empty window (T_f <= T_i) is a valid grid point: it releases nothing.
            d.validate().map_err(|e| {
                CliError::input(format!(
                    "sweep point {}: {e}",
                    axes.iter()
                        .zip(&idx)
                        .map(|(ax, &i)| format!("{} = {}", VAR_NAMES[ax.var], ax.values[i]))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            out.push((idx, d));
        }
    }
    Ok(out)
}

fn scores<R: Real>(o: &Outcome<R>) -> [f64; 3] {
    let th = o.targets_hit as f64 / o.targets_total.max(1) as f64;
    let ph = if o.simulated == 0 {
        0.0
    } else {
        o.parcels_hit as f64 / o.simulated as f64
    };
    [o.pi.to_f64(), th, ph]
}

fn run_typed<R: Real>(
    a: &SweepArgs,
    h: &HostScenario,
    base: &Design<f64>,
    axes: &[Axis],
) -> Result<(), CliError> {
    let pts = grid(base, axes)?;
    let designs: Vec<Design<f64>> = pts.iter().map(|p| p.1).collect();
    let outs = evaluate_all::<R>(h, &designs, a.threads, "sweep")?;
    let key_names: Vec<String> = axes
        .iter()
        .enumerate()
        .map(|(k, _)| ["ix", "iy"][k].to_string())
        .collect();
    let keys: Vec<&str> = key_names.iter().map(String::as_str).collect();
    let key_values: Vec<Vec<String>> = pts
        .iter()
        .map(|p| p.0.iter().map(|i| i.to_string()).collect())
        .collect();
    let text = results_csv(&keys, &key_values, &designs, &outs)?;
    match &a.out {
        Some(p) => io::write_text(p, &text)?,
        None => print!("{text}"),
    }
    if let Some(p) = &a.plot {
        let label = |v: usize| format!("{}, {}", VAR_NAMES[v], VAR_UNITS[v]);
        let s: Vec<[f64; 3]> = outs.iter().map(scores).collect();
        let col = |k: usize| s.iter().map(|v| v[k]).collect::<Vec<f64>>();
        let title = format!("cropdust sweep: {} ({})", h.source, R::NAME);
        if axes.len() == 1 {
            plot::render(
                p,
                (1000, 650),
                &plot::Sweep1Plot {
                    title,
                    var: label(axes[0].var),
                    xs: axes[0].values.clone(),
                    scores: [col(0), col(1), col(2)],
                },
            )?;
        } else {
            plot::render(
                p,
                (1650, 600),
                &plot::Sweep2Plot {
                    title,
                    vars: [label(axes[0].var), label(axes[1].var)],
                    xs: axes[0].values.clone(),
                    ys: axes[1].values.clone(),
                    scores: [col(0), col(1), col(2)],
                },
            )?;
        }
    }
    Ok(())
}

/// Runs `cropdust sweep`.
pub fn run(a: SweepArgs) -> Result<(), CliError> {
    if a.vars.len() > 2 {
        return Err(CliError::input(
            "sweep: give --var once (1-D) or twice (2-D)",
        ));
    }
    let axes = a
        .vars
        .iter()
        .map(|s| parse_axis(s))
        .collect::<Result<Vec<_>, _>>()?;
    if axes.len() == 2 && axes[0].var == axes[1].var {
        return Err(CliError::input(format!(
            "sweep: --var {} is given twice",
            VAR_NAMES[axes[0].var]
        )));
    }
    if let Some(p) = &a.plot {
        plot::format_of(p)?;
    }
    let h = a.scenario.load()?;
    let (base, _) = a.base.load_host(&h)?;
    if a.f64 {
        run_typed::<f64>(&a, &h, &base, &axes)
    } else {
        run_typed::<f32>(&a, &h, &base, &axes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse() {
        let a = parse_axis("R=0.05:0.2:4").unwrap();
        assert_eq!(a.var, 7);
        assert_eq!(a.values.len(), 4);
        assert!((a.values[3] - 0.2).abs() < 1e-15);
        assert!(parse_axis("R=0.05:0.2").is_err());
        assert!(parse_axis("Q=0:1:2").is_err());
        assert!(parse_axis("R=0:1:0").is_err());
        assert!(
            parse_axis("R=nan:1:3")
                .unwrap_err()
                .to_string()
                .contains("finite")
        );
    }

    #[test]
    fn grid_is_x_fastest_and_checks_points() {
        let base = Design::seed_midpoint(2.5);
        let axes = [
            parse_axis("R=0.1:0.2:2").unwrap(),
            parse_axis("A=0:0.5:3").unwrap(),
        ];
        let g = grid(&base, &axes).unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g[1].0, vec![1, 0]);
        assert_eq!(g[1].1.radius, 0.2);
        assert_eq!(g[2].1.amplitude, 0.25);
        let bad = [parse_axis("R=-0.1:0.1:3").unwrap()];
        assert!(
            grid(&base, &bad)
                .unwrap_err()
                .to_string()
                .contains("R = -0.1")
        );
    }
}
