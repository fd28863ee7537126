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
    pub(super) warn_separation: Option<Spanned<f64>>,
    pub(super) margin: Option<Spanned<f64>>,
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
    #[serde(default)]
    pub(super) state: Option<Spanned<Vec<Spanned<f64>>>>,
    #[serde(default)]
    pub(super) waypoints: Option<RawPoints>,
    #[serde(default)]
    pub(super) path: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) estimate: Option<Spanned<Vec<Spanned<f64>>>>,
    pub(super) initial_variance: Spanned<f64>,
    /// A number (rad) or the word "course".
    #[serde(default)]
    pub(super) heading: Option<Spanned<toml::Value>>,
    #[serde(default)]
    pub(super) sensors: Option<Spanned<RawLimits>>,
}

/// `waypoints = [[t, x, y], ...]`, each number with its place.
pub(super) type RawPoints = Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>;

/// `sensors = { gnss = 3, uwb = 0, vision = 2 }` of an agent: the highest level of each type.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLimits {
    pub(super) gnss: Option<Spanned<i64>>,
    pub(super) uwb: Option<Spanned<i64>>,
    pub(super) vision: Option<Spanned<i64>>,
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
    #[serde(default)]
    pub(super) max_range: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) field_of_view: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBaseline {
    pub(super) name: Spanned<String>,
    pub(super) weight: Spanned<f64>,
    pub(super) requirement: Spanned<toml::Value>,
    #[serde(default)]
    pub(super) criterion: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) window: Option<Spanned<Vec<Spanned<f64>>>>,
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
    pub(super) effort: Option<Spanned<toml::Value>>,
}
