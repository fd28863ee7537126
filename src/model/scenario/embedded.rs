//! The scenarios shipped in `scenarios/`, embedded in the binary so that `coopnav` runs and
//! plots them without the files at hand. A new shipped scenario is one more `include_str!`
//! entry in [`SHIPPED_SCENARIOS`]; a unit test checks that each parses and is named as its file.

use super::types::Scenario;

/// The scenario embedded in the binary: the paper's Table 4 setting.
pub const PAPER_SCENARIO: &str = include_str!("../../../scenarios/paper-3uav.toml");

/// The scenarios shipped in `scenarios/`, embedded in the binary: (name, TOML text).
pub const SHIPPED_SCENARIOS: [(&str, &str); 3] = [
    ("paper-3uav", PAPER_SCENARIO),
    (
        "wedge-5uav",
        include_str!("../../../scenarios/wedge-5uav.toml"),
    ),
    (
        "relay-6uav",
        include_str!("../../../scenarios/relay-6uav.toml"),
    ),
];

impl Scenario {
    /// The shipped scenario named `name`, if there is one.
    pub fn shipped(name: &str) -> Option<Scenario> {
        let (_, text) = SHIPPED_SCENARIOS.iter().find(|(n, _)| *n == name)?;
        Scenario::from_toml_str(text, &format!("<embedded scenarios/{name}.toml>")).ok()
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
