//! File helpers of the commands: loading a scenario.

use super::CliError;
use crate::model::Scenario;
use std::path::Path;

/// Loads a scenario file, or the embedded paper scenario when `path` is `None`.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario, CliError> {
    match path {
        Some(p) => Ok(Scenario::load(p)?),
        None => Ok(Scenario::paper()),
    }
}
