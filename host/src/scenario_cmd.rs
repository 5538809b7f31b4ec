//! `cropdust scenario`: print a scenario as the TOML users edit, list the built-ins, write the
//! target field as CSV.

use std::path::PathBuf;

use crate::cli_error::CliError;
use crate::evaluation::evaluator;
use crate::io::{self, ScenarioArgs};

/// Arguments of `cropdust scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioCmdArgs {
    #[command(subcommand)]
    cmd: ScenarioCmd,
}

#[derive(clap::Subcommand, Debug)]
enum ScenarioCmd {
    /// Print a scenario (built-in name or TOML file; default seed) as complete, commented TOML.
    Show {
        /// Built-in name (seed, script, drone) or TOML file.
        #[arg(value_name = "NAME|FILE")]
        name: Option<PathBuf>,
        /// Write to this file instead of standard output.
        #[arg(long, short, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// List the built-in scenarios.
    List,
    /// Write the scenario's target field as CSV (index, x_m, y_m), as the f32 core lays it out
    /// (printed with f64 digits).
    Targets {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Write to this file instead of standard output.
        #[arg(long, short, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

/// Runs `cropdust scenario ...`.
pub fn run(a: ScenarioCmdArgs) -> Result<(), CliError> {
    match a.cmd {
        ScenarioCmd::Show { name, out } => {
            let h = io::load_host_scenario(name.as_deref())?;
            let text = io::scenario_toml(&h);
            match out {
                Some(p) => io::write_text(&p, &text),
                None => {
                    print!("{text}");
                    Ok(())
                }
            }
        }
        ScenarioCmd::List => {
            for (name, what) in io::BUILTIN {
                println!("{name:<8} {what}");
            }
            Ok(())
        }
        ScenarioCmd::Targets { scenario, out } => {
            let h = scenario.load()?;
            let ev = evaluator::<f32>(&h)?;
            let f = ev.field();
            let mut w = csv::Writer::from_writer(Vec::new());
            let fail = |e: csv::Error| CliError::input(format!("cannot write CSV: {e}"));
            w.write_record(["index", "x_m", "y_m"]).map_err(fail)?;
            for i in 0..f.len() {
                if let Some(p) = f.point(i) {
                    w.write_record([
                        i.to_string(),
                        format!("{:?}", p[0] as f64),
                        format!("{:?}", p[1] as f64),
                    ])
                    .map_err(fail)?;
                }
            }
            let bytes = w
                .into_inner()
                .map_err(|e| CliError::input(format!("cannot write CSV: {e}")))?;
            let text = String::from_utf8_lossy(&bytes);
            match out {
                Some(p) => io::write_text(&p, &text),
                None => {
                    print!("{text}");
                    Ok(())
                }
            }
        }
    }
}
