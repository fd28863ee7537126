//! The scenario: the dynamics, the agents, the sensor catalogue, the baselines and the optimizer
//! options (docs/spec.md §1), with the reading and validation of scenario files.
//!
//! The folder, by layer (code outside uses only what this facade re-exports):
//! - `types.rs`: the validated [`Scenario`] and its parts, as the rest of coopnav reads them;
//! - `raw.rs`: the file form, the TOML tables as serde reads them, each value with its place;
//! - `validate.rs`: file text to [`Scenario`], table by table, with the warnings;
//! - `values.rs`: the checks of one value (a number in its range, a name, a count, a requirement);
//! - `ranges.rs`: the accepted range of every number and the limits of counts and names;
//! - `conditioning.rs`: the precision spread, and the bounds up to which float64 is trusted;
//! - `embedded.rs`: the shipped scenarios compiled into the binary;
//! - `margin.rs`: the requirement margin, the fraction of each requirement the analysis checks.
//!
//! Every error and warning message is output that tests pin to the letter.
//!
//! # Adding a key
//! A field in `types.rs` (with its default, if optional), its raw shape in `raw.rs`, its range
//! in `ranges.rs` if it is a number, and its check in `validate.rs`. If the objectives or the
//! feasibility of a design depend on it, `model/fingerprint.rs` must cover it, written so that
//! scenarios without the key keep their fingerprint (as `analysis.min_separation` is).
//!
//! # Adding a sensor type
//! In this folder: a variant of [`SensorKind`] (with its place in `SensorKind::ALL` and its
//! `key`), a field of [`SensorCatalogue`] (and its arm in `get`), a field of `RawSensors` and
//! its line in `RawSensors::validate` (which also holds every level list to one length). The
//! precision spread and the fingerprint go through `SensorKind::ALL` and follow by themselves;
//! the new catalogue entries change every scenario's fingerprint, so archives written before
//! no longer merge with new ones.
//!
//! Then, in `model/design.rs`: a row of [`SensorConfig`](crate::model::SensorConfig) (its
//! `cost`, the `sc` rows read and written in design files) and, if it measures something new,
//! an MT layer and its arm in `missing_hardware`. The layers above follow in this order:
//! `eval::structure` (the measurements a design switches on), `eval::dynamics` (the measurement
//! model and its Jacobian), `simulate::run` (the simulated reading), `optimize::encoding` (the SC
//! genes) with the operators that change levels (`optimize::descent`, `optimize::runners_up`),
//! and the explorer's design and details views (`tui::views`).

mod conditioning;
mod effort;
mod embedded;
mod flight;
mod margin;
mod mission;
mod ranges;
mod raw;
mod types;
mod validate;
mod values;

pub use conditioning::{
    PRECISION_SPREAD_ACCURATE, PRECISION_SPREAD_LIMIT, RATE_SPREAD_WEIGHT, precision_spread,
    trusted_to,
};
pub use effort::Effort;
pub use embedded::{PAPER_SCENARIO, SHIPPED_SCENARIOS};
pub use flight::{NominalEpochs, NominalFlight, heading_at, path_state, transition};
pub use margin::margin_problem;
pub use mission::FileReader;
pub use ranges::{
    ACCEL_NOISE_RANGE, COST_RANGE, DT_RANGE, HEADING_RANGE, LONG_NAME, MAX_AGENTS, MAX_CHAINS,
    MAX_DESCENTS, MAX_POPULATION, MEASUREMENT_VARIANCE_RANGE, RANGE_LIMIT_RANGE, Range,
    SEPARATION_RANGE, STATE_RANGE, VARIANCE_RANGE, WARN_SEPARATION_RANGE,
};
pub use types::{
    Agent, Algorithm, AnalysisOptions, Baseline, Criterion, DEFAULT_CHAINS, DEFAULT_DESCENTS,
    DEFAULT_POPULATION, DEFAULT_WARN_SEPARATION, Dynamics, Heading, Neighbourhood,
    OptimizerSettings, Scenario, SensorCatalogue, SensorKind, SensorType,
};

#[cfg(test)]
mod tests;
