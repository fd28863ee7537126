//! The scenarios shipped in `scenarios/`, embedded in the binary so that `coopnav` runs and
//! plots them without the files at hand. A new shipped scenario is one more `include_str!`
//! entry in [`SHIPPED_SCENARIOS`] (and its path files in [`SHIPPED_PATH_FILES`]); a unit test
//! checks that each parses and is named as its file.

use super::types::Scenario;

/// The scenario embedded in the binary: the paper's Table 4 setting.
pub const PAPER_SCENARIO: &str = include_str!("../../../scenarios/paper-3uav.toml");

/// The scenarios shipped in `scenarios/`, embedded in the binary: (name, TOML text).
pub const SHIPPED_SCENARIOS: [(&str, &str); 5] = [
    ("paper-3uav", PAPER_SCENARIO),
    (
        "wedge-5uav",
        include_str!("../../../scenarios/wedge-5uav.toml"),
    ),
    (
        "relay-6uav",
        include_str!("../../../scenarios/relay-6uav.toml"),
    ),
    (
        "survey-6uav",
        include_str!("../../../scenarios/survey-6uav.toml"),
    ),
    (
        "corridor-4uav",
        include_str!("../../../scenarios/corridor-4uav.toml"),
    ),
];

/// The path files the shipped scenarios name (an agent's `path`), embedded with them:
/// (name as written in the scenario, CSV text).
pub const SHIPPED_PATH_FILES: [(&str, &str); 1] = [(
    "corridor-4uav.csv",
    include_str!("../../../scenarios/corridor-4uav.csv"),
)];

impl Scenario {
    /// The shipped scenario named `name`, if there is one.
    pub fn shipped(name: &str) -> Option<Scenario> {
        let (_, text) = SHIPPED_SCENARIOS.iter().find(|(n, _)| *n == name)?;
        let files = |file: &str| {
            SHIPPED_PATH_FILES
                .iter()
                .find(|(n, _)| *n == file)
                .map(|(_, csv)| (*csv).to_string())
                .ok_or_else(|| format!("{file} is not embedded"))
        };
        let label = format!("<embedded scenarios/{name}.toml>");
        Scenario::from_toml_str_reading(text, &label, &files)
            .ok()
            .map(|(s, _)| s)
    }

    /// The paper's scenario, embedded in the binary.
    pub fn paper() -> Scenario {
        match Scenario::from_toml_str(PAPER_SCENARIO, "<embedded paper-3uav.toml>") {
            Ok(s) => s,
            // The embedded file is checked by a unit test; this branch cannot be reached.
            Err(e) => unreachable!("embedded scenario is invalid: {e}"),
        }
    }
}
