//! File helpers of the commands: loading a scenario, warning of a trusted archive.

use super::CliError;
use crate::model::Scenario;
use crate::model::archive_file::trusted_values;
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

/// Warns on stderr when archive `text` (of file `shown`) was merged with `--trust`, whose
/// values nothing checked; `here` says what the command does with them.
pub fn warn_if_trusted(shown: &str, text: &str, here: &str) {
    if trusted_values(text) {
        eprintln!(
            "coopnav: warning: {shown}: the archive was merged with --trust: its stored \
             objective values were never checked; {here}"
        );
    }
}
