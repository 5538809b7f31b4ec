//! Placeholder: filled in by its owner.
use crate::cli_error::CliError;

/// Arguments.
#[derive(clap::Args)]
pub struct StudyArgs {}

/// Runs the subcommand.
pub fn run(_a: StudyArgs) -> Result<(), CliError> {
    Err(CliError::input("study: not built yet"))
}
