//! `coopnav plot` (not built yet).

use super::CliResult;

/// Runs the command.
pub fn run(_args: super::PlotArgs) -> CliResult {
    Err(super::CliError::failure("`coopnav plot` is not built yet"))
}
