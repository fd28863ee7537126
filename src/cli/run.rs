//! `coopnav run` (not built yet).

use super::CliResult;

/// Runs the command.
pub fn run(_args: super::RunArgs) -> CliResult {
    Err(super::CliError::failure("`coopnav run` is not built yet"))
}
