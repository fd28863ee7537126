//! `coopnav tui` (and `coopnav` with no command): the terminal explorer.

use super::{CliError, CliResult, TuiArgs};
use crate::model::Neighbourhood;
use crate::tui::app::App;
use crate::worker::{WorkerOptions, spawn};
use std::io::IsTerminal;

/// Runs the command.
pub fn run(args: TuiArgs) -> CliResult {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(CliError::input(
            "the explorer needs a terminal (stdin and stdout); `coopnav run` works without one",
        ));
    }
    let neighbourhood = match args.neighbourhood.as_deref() {
        None => scenario.optimizer.neighbourhood,
        Some(s) => Neighbourhood::parse(s).ok_or_else(|| {
            CliError::input(format!(
                "--neighbourhood: `{s}` is not one of: adaptive, paper"
            ))
        })?,
    };
    let options = WorkerOptions {
        seed: args.seed.unwrap_or(scenario.optimizer.seed),
        neighbourhood,
        threads: 0,
    };
    let app = App::new(scenario.clone(), args.export_dir, args.dot_marker);
    let worker = spawn(scenario, options);
    crate::tui::run(app, worker).map_err(|e| CliError::failure(format!("terminal: {e}")))
}
