//! The file form of a scenario: the TOML tables as serde reads them, each value with its place
//! in the file so that validation (`validate.rs`) can point at it. Unknown keys are refused.

use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) description: Option<Spanned<String>>,
    pub(super) dynamics: RawDynamics,
    #[serde(default)]
    pub(super) agent: Vec<Spanned<RawAgent>>,
    pub(super) sensors: RawSensors,
    #[serde(default)]
    pub(super) baseline: Vec<Spanned<RawBaseline>>,
    #[serde(default)]
    pub(super) optimizer: Option<RawOptimizer>,
    #[serde(default)]
    pub(super) analysis: Option<RawAnalysis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAnalysis {
    pub(super) min_separation: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDynamics {
    pub(super) dt: Spanned<f64>,
    pub(super) accel_noise: Spanned<f64>,
    pub(super) horizon_steps: Spanned<i64>,
    pub(super) settle_steps: Spanned<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAgent {
    pub(super) name: Spanned<String>,
    pub(super) state: Spanned<Vec<Spanned<f64>>>,
    #[serde(default)]
    pub(super) estimate: Option<Spanned<Vec<Spanned<f64>>>>,
    pub(super) initial_variance: Spanned<f64>,
    #[serde(default)]
    pub(super) heading: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensors {
    pub(super) gnss: Spanned<RawSensorType>,
    pub(super) uwb: Spanned<RawSensorType>,
    pub(super) vision: Spanned<RawSensorType>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensorType {
    pub(super) cost: Spanned<Vec<Spanned<f64>>>,
    pub(super) reference_variance: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBaseline {
    pub(super) name: Spanned<String>,
    pub(super) weight: Spanned<f64>,
    pub(super) requirement: Spanned<toml::Value>,
    #[serde(default)]
    pub(super) criterion: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOptimizer {
    pub(super) p_nbhd: Option<Spanned<f64>>,
    pub(super) initial_temperature: Option<Spanned<f64>>,
    pub(super) min_temperature: Option<Spanned<f64>>,
    pub(super) cooling: Option<Spanned<f64>>,
    pub(super) inner_iterations: Option<Spanned<i64>>,
    pub(super) normalization_samples: Option<Spanned<i64>>,
    pub(super) seed: Option<Spanned<i64>>,
    pub(super) neighbourhood: Option<Spanned<String>>,
    pub(super) chains: Option<Spanned<i64>>,
    pub(super) algorithm: Option<Spanned<String>>,
    pub(super) population: Option<Spanned<i64>>,
    pub(super) descents: Option<Spanned<i64>>,
    pub(super) polish: Option<bool>,
}
