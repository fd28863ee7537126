//! `coopnav tui` (and `coopnav` with no command): the terminal explorer.

use super::{CliError, CliResult, TuiArgs};
use crate::model::Neighbourhood;
use crate::tui::app::App;
use crate::worker::{WorkerOptions, spawn};

/// Runs the command.
pub fn run(args: TuiArgs) -> CliResult {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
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
    };
    let app = App::new(scenario.clone(), args.export_dir, args.dot_marker);
    let worker = spawn(scenario, options);
    crate::tui::run(app, worker).map_err(|e| CliError::failure(format!("terminal: {e}")))
}
