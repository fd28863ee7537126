//! File helpers of the commands: loading a scenario.

use super::CliError;
use crate::model::Scenario;
use std::path::Path;

/// Loads a scenario file, printing its warnings on stderr, or the embedded paper scenario
/// when `path` is `None`.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario, CliError> {
    match path {
        Some(p) => {
            let (scenario, warnings) = Scenario::load_with_warnings(p)?;
            for w in warnings {
                eprintln!("coopnav: warning: {w}");
            }
            Ok(scenario)
        }
        None => Ok(Scenario::paper()),
    }
}
