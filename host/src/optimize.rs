//! Placeholder: filled in by its owner.
use crate::cli_error::CliError;

/// Arguments.
#[derive(clap::Args)]
pub struct OptimizeArgs {}

/// Runs the subcommand.
pub fn run(_a: OptimizeArgs) -> Result<(), CliError> {
    Err(CliError::input("optimize: not built yet"))
}
