//! `run --margin M` (or the scenario's `[analysis] margin`): the run optimizes against M times
//! every requirement. A margin the richest design cannot meet is refused before any file is
//! claimed, naming the phases it misses (docs/spec.md §4, "Margin").

use super::super::CliError;
use crate::eval::Evaluator;
use crate::model::scenario::margin_problem;
use crate::model::text::{fixed, name};
use crate::model::{Design, Scenario};

/// Sets the margin of `--margin` on `scenario`, refusing one outside (0, 1].
pub(super) fn apply(scenario: &mut Scenario, margin: Option<f64>) -> Result<(), CliError> {
    let Some(m) = margin else {
        return Ok(());
    };
    if let Some(why) = margin_problem(scenario, m) {
        return Err(CliError::input(format!("--margin {why}")));
    }
    scenario.analysis.margin = m;
    Ok(())
}

/// Refuses a margin below 1 under which even the richest design (and so every design) misses
/// some phase's requirement although it meets the written one. A scenario the richest design
/// cannot meet at all is left to the run's own check (exit 1), as without a margin.
pub(super) fn check_startup(scenario: &Scenario) -> Result<(), CliError> {
    let m = scenario.analysis.margin;
    if m == 1.0 {
        return Ok(());
    }
    let richest = Evaluator::new(scenario).evaluate(&Design::richest(scenario));
    // Both criteria scale as 1 / requirement, so the ratio to the written requirement is the
    // ratio to the margined one times the margin.
    let written: Vec<f64> = richest
        .baselines
        .iter()
        .map(|b| b.worst_ratio * m)
        .collect();
    if richest.feasible() || written.iter().any(|&r| r.is_nan() || r > 1.0) {
        return Ok(());
    }
    let missed: Vec<String> = richest
        .baselines
        .iter()
        .zip(&written)
        .enumerate()
        .filter(|(_, (b, _))| !b.feasible())
        .map(|(k, (_, r))| {
            format!(
                "baseline {} `{}` (the richest design reaches {} of its requirement)",
                k + 1,
                name(&scenario.baselines[k].name),
                fixed(*r, 3)
            )
        })
        .collect();
    Err(CliError::input(format!(
        "scenario `{}`: margin {m}: no design can meet {m} times the requirement of {}; \
         nothing was written (a margin from {} up is within reach)",
        name(&scenario.name),
        missed.join(" and "),
        // Rounded up, so that the margin named is within reach.
        fixed(
            (written.iter().copied().fold(0.0, f64::max) * 1e3).ceil() / 1e3,
            3
        )
    )))
}
