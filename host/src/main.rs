//! `cropdust`: the command-line harness around `cropdust-core`.
//!
//! Each subcommand lives in its own module with its own `clap::Args` struct; `main` only
//! dispatches and turns errors into one line on stderr with exit code 2.

use clap::{Parser, Subcommand};

mod cli_error;
mod io;
mod optimize;
mod plot;
mod reference;
mod study;

use cli_error::CliError;

/// Plans aerial releases of water and agricultural chemicals.
#[derive(Parser)]
#[command(name = "cropdust", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the genetic algorithm on a scenario (the seed assignment by default).
    Optimize(optimize::OptimizeArgs),
    /// Reports that measure the framework (GA quality, integrator convergence, ...).
    Study(study::StudyArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match cli.command {
        Command::Optimize(a) => optimize::run(a),
        Command::Study(a) => study::run(a),
    };
    if let Err(e) = result {
        eprintln!("cropdust: error: {e}");
        std::process::exit(e.exit_code());
    }
}
