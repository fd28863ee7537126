//! `coopnav tui` (and `coopnav` with no command): the terminal explorer.

use super::interrupt::exit_code;
use super::{CliError, CliResult, TuiArgs};
use crate::model::Design;
use crate::model::Neighbourhood;
use crate::model::archive_file::{archive_from_toml_str, recorded_margin, trusted_values};
use crate::model::scenario::margin_problem;
use crate::tui::app::{App, Status};
use crate::tui::{Exit, signal_name};
use crate::worker::{WorkerOptions, spawn, spawn_paused};
use std::io::IsTerminal;
use std::path::Path;

/// Runs the command.
pub fn run(args: TuiArgs) -> CliResult {
    let mut scenario = super::load_scenario(args.scenario.as_deref())?;
    let opened = match &args.archive {
        Some(path) => Some(load_archive(path, &mut scenario)?),
        None => None,
    };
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
    if let Some(effort) = args.effort {
        // The worker reads the effort from the scenario, so a restart can choose another.
        scenario.optimizer.effort = effort;
    }
    let options = WorkerOptions {
        seed: args.seed.unwrap_or(scenario.optimizer.seed),
        neighbourhood,
        threads: 0,
    };
    let mut app = App::new(scenario.clone(), args.export_dir, args.dot_marker);
    app.seed = options.seed;
    let worker = match opened {
        Some((designs, trusted)) => {
            app.archive.opened = args.archive.clone();
            if trusted {
                app.status = Some(Status::error(
                    "this archive was merged with --trust: its stored values were never \
                     checked; the designs are shown as evaluated here",
                ));
            }
            spawn_paused(scenario, options, designs)
        }
        None => spawn(scenario, options),
    };
    match crate::tui::run(app, worker) {
        Ok(Exit::Quit) => Ok(()),
        Ok(Exit::Signal(sig)) => Err(CliError {
            message: format!("stopped by {}", signal_name(sig)),
            code: exit_code(sig),
        }),
        Err(e) => Err(CliError::failure(format!("terminal: {e}"))),
    }
}

/// The designs of an archive file made for `scenario` (by name), and whether its values were
/// merged with `--trust`. A margin the archive records becomes the scenario's, so that the
/// explorer shows it and continues the front against the same requirements.
fn load_archive(
    path: &Path,
    scenario: &mut crate::model::Scenario,
) -> Result<(Vec<Design>, bool), CliError> {
    let shown = path.display().to_string();
    let text = crate::model::read_text(path)?;
    if let Some(m) = recorded_margin(&text) {
        if let Some(why) = margin_problem(scenario, m) {
            return Err(CliError::input(format!("{shown}: key `run.margin`: {why}")));
        }
        scenario.analysis.margin = m;
    }
    // The scenario's name first: designs of another scenario fail on their shape otherwise.
    if let Ok(table) = text.parse::<toml::Table>()
        && let Some(name) = table.get("scenario").and_then(|v| v.as_str())
        && name != scenario.name
    {
        return Err(CliError::input(format!(
            "{shown}: scenario: the archive was made for scenario `{name}`, not `{}`; \
             pass its file with --scenario",
            scenario.name
        )));
    }
    let file = archive_from_toml_str(&text, &shown, scenario)?;
    if file.solutions.is_empty() {
        return Err(CliError::input(format!(
            "{shown}: solution: the archive holds no design"
        )));
    }
    let designs = file.solutions.into_iter().map(|s| s.design).collect();
    Ok((designs, trusted_values(&text)))
}
