//! `coopnav tui` (not built yet).

use super::CliResult;

/// Runs the command.
pub fn run(_args: super::TuiArgs) -> CliResult {
    Err(super::CliError::failure("`coopnav tui` is not built yet"))
}
