//! `coopnav simulate` (not built yet).

use super::CliResult;

/// Runs the command.
pub fn run(_args: super::SimulateArgs) -> CliResult {
    Err(super::CliError::failure(
        "`coopnav simulate` is not built yet",
    ))
}
