//! The problem as data: dynamics, agents, the sensor catalogue, baselines and optimizer options
//! (docs/spec.md §1), with the reading and validation of scenario files.

use super::location::{ErrorSite, FileError};
use super::text;
use serde::Deserialize;
use toml::Spanned;

/// The largest number of UAVs a scenario may have (UAV sets are 64-bit masks).
pub const MAX_AGENTS: usize = 64;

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

/// The accepted range of a number in a scenario file (docs/spec.md §1): inside it every
/// quantity the covariance analysis computes is a finite number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Range {
    const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// Whether `x` lies in the range (bounds included).
    pub fn contains(self, x: f64) -> bool {
        x >= self.min && x <= self.max
    }
}

/// `dynamics.dt`, in s.
pub const DT_RANGE: Range = Range::new(1e-6, 1e3);
/// `dynamics.accel_noise`.
pub const ACCEL_NOISE_RANGE: Range = Range::new(1e-12, 1e6);
/// The variances of the state: `initial_variance` and requirement entries.
pub const VARIANCE_RANGE: Range = Range::new(1e-12, 1e12);
/// A sensor's `reference_variance`: its lower bound keeps the spread between the covariance of a
/// state no measurement observes (up to about 1e5) and the smallest measurement variance within
/// what the evaluator resolves in float64 (docs/model.md, "Precision").
pub const MEASUREMENT_VARIANCE_RANGE: Range = Range::new(1e-9, 1e12);
/// Every entry of `state` and `estimate` (m, m/s, m/s^2), in magnitude.
pub const STATE_RANGE: Range = Range::new(-1e7, 1e7);
/// `heading`, in rad.
pub const HEADING_RANGE: Range = Range::new(-1e3, 1e3);
/// Every cost entry.
pub const COST_RANGE: Range = Range::new(0.0, 1e12);
/// The largest accepted precision spread (see [`precision_spread`]): up to it every number is
/// finite and the fast evaluator and the reference analysis agree to about 2e-3 relative or
/// better (measured, docs/model.md, "Precision"). Above it scenarios are refused.
pub const PRECISION_SPREAD_LIMIT: f64 = 1e11;
/// The precision spread up to which both analyses agree to 1e-6 relative (about 4e-7 at it);
/// between it and [`PRECISION_SPREAD_LIMIT`] a scenario is accepted with a warning that says
/// how far its numbers can be trusted.
pub const PRECISION_SPREAD_ACCURATE: f64 = 1e7;
/// The weight of the velocity and acceleration terms (`dt^4`) of [`precision_spread`]: states
/// a measurement resolves only through the motion model lose precision about 1e4 times faster
/// per unit of spread than the measured positions (measured, docs/model.md, "Precision").
pub const RATE_SPREAD_WEIGHT: f64 = 1e5;
/// Names longer than this many characters are accepted with a warning.
pub const LONG_NAME: usize = 64;

/// A complete problem: what flies, what can be fitted, and what accuracy is required when.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub dynamics: Dynamics,
    pub agents: Vec<Agent>,
    pub sensors: SensorCatalogue,
    pub baselines: Vec<Baseline>,
    pub optimizer: OptimizerSettings,
    pub analysis: AnalysisOptions,
}

/// `[analysis] min_separation`, in m.
pub const SEPARATION_RANGE: Range = Range::new(0.0, 1e6);

/// The `[analysis]` table: opt-in changes of the covariance analysis (docs/spec.md §4). The
/// defaults are the pinned analysis; a scenario without the table is analysed as before.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnalysisOptions {
    /// Ranges and bearings between two UAVs closer than this (m) are not fused at that epoch:
    /// at their nominal positions, by the analysis and by the simulated filters alike.
    /// 0 (the default): only below 1e-9 m, as docs/spec.md §3 pins.
    pub min_separation: f64,
}

/// The discrete Wiener-process acceleration model and the analysis window.
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    /// Sampling interval in seconds.
    pub dt: f64,
    /// q: variance of the acceleration increment per step, both axes.
    pub accel_noise: f64,
    /// Epochs 1..=horizon_steps are analysed.
    pub horizon_steps: usize,
    /// The requirement is checked on epochs settle_steps..=horizon_steps.
    pub settle_steps: usize,
}

/// One UAV.
#[derive(Debug, Clone, PartialEq)]
pub struct Agent {
    pub name: String,
    /// True initial state [px, vx, ax, py, vy, ay].
    pub state: [f64; 6],
    /// Initial estimate (Monte Carlo simulation only).
    pub estimate: [f64; 6],
    /// P0 block = initial_variance * I6.
    pub initial_variance: f64,
    /// Heading in rad, known exactly.
    pub heading: f64,
}

/// Which sensor a catalogue entry describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorKind {
    Gnss,
    Uwb,
    Vision,
}

impl SensorKind {
    /// All kinds, in SC row order.
    pub const ALL: [SensorKind; 3] = [SensorKind::Gnss, SensorKind::Uwb, SensorKind::Vision];

    /// The key used in files.
    pub fn key(self) -> &'static str {
        match self {
            SensorKind::Gnss => "gnss",
            SensorKind::Uwb => "uwb",
            SensorKind::Vision => "vision",
        }
    }
}

/// Cost per level and the level-1 variance of one sensor type.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorType {
    /// Cost of levels 0..=Lmax.
    pub cost: Vec<f64>,
    /// Level-1 variance; level L has reference_variance / L.
    pub reference_variance: f64,
}

impl SensorType {
    /// The highest level.
    pub fn max_level(&self) -> u8 {
        // Validation keeps the list between 2 and 256 entries.
        (self.cost.len().saturating_sub(1)).min(u8::MAX as usize) as u8
    }

    /// Noise variance of level `level` (>= 1).
    pub fn variance(&self, level: u8) -> f64 {
        self.reference_variance / f64::from(level.max(1))
    }

    /// Cost of level `level`.
    pub fn cost_of(&self, level: u8) -> f64 {
        self.cost.get(usize::from(level)).copied().unwrap_or(0.0)
    }
}

/// The sensor catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorCatalogue {
    pub gnss: SensorType,
    pub uwb: SensorType,
    pub vision: SensorType,
}

impl SensorCatalogue {
    /// The entry of `kind`.
    pub fn get(&self, kind: SensorKind) -> &SensorType {
        match kind {
            SensorKind::Gnss => &self.gnss,
            SensorKind::Uwb => &self.uwb,
            SensorKind::Vision => &self.vision,
        }
    }

    /// The highest level, common to all three types.
    pub fn max_level(&self) -> u8 {
        self.gnss.max_level()
    }
}

/// How a UAV's covariance is compared with its requirement (docs/spec.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// P <= Req in the Loewner order: lambda_max(W P W) <= 1.
    #[default]
    Loewner,
    /// Every variance below its bound: `max_d P[d,d] / req[d] <= 1`.
    Diagonal,
}

impl Criterion {
    /// The name used in files.
    pub fn key(self) -> &'static str {
        match self {
            Criterion::Loewner => "loewner",
            Criterion::Diagonal => "diagonal",
        }
    }
}

/// One flight phase with its own requirement.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    pub name: String,
    /// The weight as written (positive); see [`Scenario::normalized_weights`].
    pub weight: f64,
    /// Diagonal of Req, in state order [px, vx, ax, py, vy, ay].
    pub requirement: [f64; 6],
    pub criterion: Criterion,
}

/// Which neighbourhood operator the annealer uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Neighbourhood {
    /// The paper's operator: every gene changes with probability p_nbhd.
    Paper,
    /// coopnav's default: a few genes change, adapted to the encoding length (docs/model.md).
    #[default]
    Adaptive,
}

impl Neighbourhood {
    /// The name used in files and on the command line.
    pub fn key(self) -> &'static str {
        match self {
            Neighbourhood::Paper => "paper",
            Neighbourhood::Adaptive => "adaptive",
        }
    }

    /// Parses a name used in files and on the command line.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "paper" => Some(Neighbourhood::Paper),
            "adaptive" => Some(Neighbourhood::Adaptive),
            _ => None,
        }
    }
}

/// Which search algorithm `coopnav run` and the explorer use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// Multi-objective simulated annealing: one chain (the paper's Algorithm 1) or several.
    #[default]
    Annealing,
    /// NSGA-II with block crossover (docs/model.md, "The nsga2 algorithm").
    Nsga2,
}

impl Algorithm {
    /// The name used in files and on the command line.
    pub fn key(self) -> &'static str {
        match self {
            Algorithm::Annealing => "annealing",
            Algorithm::Nsga2 => "nsga2",
        }
    }

    /// The archive `[run]` table's `algorithm`: the name, or empty for the default
    /// annealing (so archives of annealing runs read as they always did).
    pub fn run_note(self) -> String {
        match self {
            Algorithm::Annealing => String::new(),
            Algorithm::Nsga2 => self.key().to_string(),
        }
    }

    /// Parses a name used in files and on the command line.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "annealing" => Some(Algorithm::Annealing),
            "nsga2" => Some(Algorithm::Nsga2),
            _ => None,
        }
    }
}

/// The `[optimizer]` table (docs/spec.md §1 and §6).
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizerSettings {
    pub p_nbhd: f64,
    pub initial_temperature: f64,
    pub min_temperature: f64,
    pub cooling: f64,
    pub inner_iterations: usize,
    pub normalization_samples: usize,
    pub seed: u64,
    /// coopnav's own key: the neighbourhood operator.
    pub neighbourhood: Neighbourhood,
    /// coopnav's own key: the number of annealing chains (1: the paper's Algorithm 1).
    pub chains: usize,
    /// coopnav's own key: the search algorithm.
    pub algorithm: Algorithm,
    /// coopnav's own key: the population size of `nsga2`.
    pub population: usize,
    /// coopnav's own key: cost descents of the sensor configuration in the start-up of a
    /// multi-chain annealing run (0: none).
    pub descents: usize,
    /// coopnav's own key: the topology polish that ends a multi-chain annealing run.
    pub polish: bool,
}

/// Default number of cost descents.
pub const DEFAULT_DESCENTS: usize = 15;
/// Largest number of cost descents.
pub const MAX_DESCENTS: usize = 10_000;

/// Default population size of `nsga2`.
pub const DEFAULT_POPULATION: usize = 200;
/// Largest population size of `nsga2`.
pub const MAX_POPULATION: usize = 100_000;

/// Default number of annealing chains.
pub const DEFAULT_CHAINS: usize = 8;
/// Largest number of annealing chains.
pub const MAX_CHAINS: usize = 4096;

impl Default for OptimizerSettings {
    fn default() -> Self {
        Self {
            p_nbhd: 0.35,
            initial_temperature: 1000.0,
            min_temperature: 0.5,
            cooling: 0.95,
            inner_iterations: 100,
            normalization_samples: 20,
            seed: 1,
            neighbourhood: Neighbourhood::default(),
            chains: DEFAULT_CHAINS,
            algorithm: Algorithm::default(),
            population: DEFAULT_POPULATION,
            descents: DEFAULT_DESCENTS,
            polish: true,
        }
    }
}

impl Scenario {
    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.agents.len()
    }

    /// Baseline weights normalised to sum to 1. The weights are first divided by the largest,
    /// so that no sum overflows whatever finite positive weights are given.
    pub fn normalized_weights(&self) -> Vec<f64> {
        let largest = self
            .baselines
            .iter()
            .map(|b| b.weight)
            .fold(0.0_f64, f64::max);
        let scaled: Vec<f64> = self.baselines.iter().map(|b| b.weight / largest).collect();
        let total: f64 = scaled.iter().sum();
        scaled.iter().map(|w| w / total).collect()
    }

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

    /// Reads and validates a scenario from TOML text; `path` names the file in messages.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Scenario, FileError> {
        Scenario::from_toml_str_with_warnings(text, path).map(|(s, _)| s)
    }

    /// Like [`Scenario::from_toml_str`], also returning the warnings: things accepted that are
    /// probably not meant (a level-0 cost, a better level that costs less, a very long name).
    pub fn from_toml_str_with_warnings(
        text: &str,
        path: &str,
    ) -> Result<(Scenario, Vec<FileError>), FileError> {
        let site = ErrorSite::new(path, text);
        let raw: RawScenario = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
        let mut warnings = Vec::new();
        let scenario = raw.validate(&site, &mut warnings)?;
        Ok((scenario, warnings))
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &std::path::Path) -> Result<Scenario, FileError> {
        Scenario::load_with_warnings(path).map(|(s, _)| s)
    }

    /// Reads and validates a scenario file, also returning its warnings.
    pub fn load_with_warnings(
        path: &std::path::Path,
    ) -> Result<(Scenario, Vec<FileError>), FileError> {
        let shown = path.display().to_string();
        let text = super::read_text(path)?;
        Scenario::from_toml_str_with_warnings(&text, &shown)
    }
}

// ---------------------------------------------------------------------------------------------
// File form

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Spanned<String>,
    #[serde(default)]
    description: Option<Spanned<String>>,
    dynamics: RawDynamics,
    #[serde(default)]
    agent: Vec<Spanned<RawAgent>>,
    sensors: RawSensors,
    #[serde(default)]
    baseline: Vec<Spanned<RawBaseline>>,
    #[serde(default)]
    optimizer: Option<RawOptimizer>,
    #[serde(default)]
    analysis: Option<RawAnalysis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnalysis {
    min_separation: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDynamics {
    dt: Spanned<f64>,
    accel_noise: Spanned<f64>,
    horizon_steps: Spanned<i64>,
    settle_steps: Spanned<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAgent {
    name: Spanned<String>,
    state: Spanned<Vec<Spanned<f64>>>,
    #[serde(default)]
    estimate: Option<Spanned<Vec<Spanned<f64>>>>,
    initial_variance: Spanned<f64>,
    #[serde(default)]
    heading: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    gnss: Spanned<RawSensorType>,
    uwb: Spanned<RawSensorType>,
    vision: Spanned<RawSensorType>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensorType {
    cost: Spanned<Vec<Spanned<f64>>>,
    reference_variance: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBaseline {
    name: Spanned<String>,
    weight: Spanned<f64>,
    requirement: Spanned<toml::Value>,
    #[serde(default)]
    criterion: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimizer {
    p_nbhd: Option<Spanned<f64>>,
    initial_temperature: Option<Spanned<f64>>,
    min_temperature: Option<Spanned<f64>>,
    cooling: Option<Spanned<f64>>,
    inner_iterations: Option<Spanned<i64>>,
    normalization_samples: Option<Spanned<i64>>,
    seed: Option<Spanned<i64>>,
    neighbourhood: Option<Spanned<String>>,
    chains: Option<Spanned<i64>>,
    algorithm: Option<Spanned<String>>,
    population: Option<Spanned<i64>>,
    descents: Option<Spanned<i64>>,
    polish: Option<bool>,
}

/// A finite number > 0.
fn positive(site: &ErrorSite, key: &str, v: &Spanned<f64>) -> Result<f64, FileError> {
    let x = *v.get_ref();
    if !x.is_finite() || x <= 0.0 {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a finite number > 0, got {}", text::number(x)),
        ));
    }
    Ok(x)
}

/// A finite number.
fn finite(site: &ErrorSite, key: &str, v: &Spanned<f64>) -> Result<f64, FileError> {
    let x = *v.get_ref();
    if !x.is_finite() {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a finite number, got {}", text::number(x)),
        ));
    }
    Ok(x)
}

/// The message for a number outside its accepted range.
fn out_of_range(x: f64, range: Range) -> String {
    format!(
        "must be a number from {} to {}, got {}: outside this range the covariance analysis \
         cannot be trusted to give finite numbers (accepted ranges: docs/spec.md §1)",
        text::number(range.min),
        text::number(range.max),
        text::number(x)
    )
}

/// A finite number > 0 inside `range`.
fn positive_in(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<f64>,
    range: Range,
) -> Result<f64, FileError> {
    let x = positive(site, key, v)?;
    if !range.contains(x) {
        return Err(site.at(key, v.span(), out_of_range(x, range)));
    }
    Ok(x)
}

/// A finite number inside `range`.
fn finite_in(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<f64>,
    range: Range,
) -> Result<f64, FileError> {
    let x = finite(site, key, v)?;
    if !range.contains(x) {
        return Err(site.at(key, v.span(), out_of_range(x, range)));
    }
    Ok(x)
}

/// A name: trimmed, not empty, no control characters; a very long one gives a warning.
fn name(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<String>,
    warnings: &mut Vec<FileError>,
) -> Result<String, FileError> {
    let name = v.get_ref().trim().to_string();
    if name.is_empty() {
        return Err(site.at(key, v.span(), "must not be empty"));
    }
    if let Some((k, c)) = name
        .chars()
        .enumerate()
        .find(|(_, c)| !text::allowed_in_name(*c))
    {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must not contain control characters, found U+{:04X} at character {} of \"{}\"",
                u32::from(c),
                k + 1,
                text::name(&name)
            ),
        ));
    }
    let len = name.chars().count();
    if len > LONG_NAME {
        warnings.push(site.at(
            key,
            v.span(),
            format!("the name is {len} characters long; reports show only its first {LONG_NAME}"),
        ));
    }
    Ok(name)
}

/// Refuses a name already used by an earlier entry of the same list (`what` = `agent`).
fn unique<'a>(
    site: &ErrorSite,
    what: &str,
    names: impl Iterator<Item = (&'a str, std::ops::Range<usize>)>,
) -> Result<(), FileError> {
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (k, (name, span)) in names.enumerate() {
        if let Some(first) = seen.insert(name, k + 1) {
            return Err(site.at(
                format!("{what}[{}].name", k + 1),
                span,
                format!(
                    "the name \"{}\" is already used by {what}[{first}]; names must be distinct",
                    text::name(name)
                ),
            ));
        }
    }
    Ok(())
}

/// The free-text description: any text but control characters other than newline and tab.
fn description(site: &ErrorSite, v: &Spanned<String>) -> Result<String, FileError> {
    let d = v.get_ref();
    if let Some(c) = d
        .chars()
        .find(|c| c.is_control() && *c != '\n' && *c != '\t')
    {
        return Err(site.at(
            "description",
            v.span(),
            format!(
                "must not contain control characters other than newline and tab, found U+{:04X}",
                u32::from(c)
            ),
        ));
    }
    Ok(d.clone())
}

fn state6(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<Vec<Spanned<f64>>>,
) -> Result<[f64; 6], FileError> {
    let items = v.get_ref();
    if items.len() != 6 {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must have 6 entries [px, vx, ax, py, vy, ay], got {}",
                items.len()
            ),
        ));
    }
    let mut out = [0.0; 6];
    for (d, item) in items.iter().enumerate() {
        out[d] = finite_in(site, &format!("{key}[{}]", d + 1), item, STATE_RANGE)?;
    }
    Ok(out)
}

impl RawScenario {
    fn validate(
        self,
        site: &ErrorSite,
        warnings: &mut Vec<FileError>,
    ) -> Result<Scenario, FileError> {
        let name = name(site, "name", &self.name, warnings)?;
        let description = match &self.description {
            Some(d) => description(site, d)?,
            None => String::new(),
        };
        let dynamics = self.dynamics.validate(site)?;
        if self.agent.is_empty() {
            return Err(site.nowhere("agent", "at least one [[agent]] is required"));
        }
        if self.agent.len() > MAX_AGENTS {
            return Err(site.at(
                "agent",
                self.agent[MAX_AGENTS].span(),
                format!("at most {MAX_AGENTS} agents are supported"),
            ));
        }
        let agents = self
            .agent
            .iter()
            .enumerate()
            .map(|(i, a)| a.get_ref().validate(site, i + 1, warnings))
            .collect::<Result<Vec<_>, _>>()?;
        unique(
            site,
            "agent",
            self.agent
                .iter()
                .zip(&agents)
                .map(|(raw, a)| (a.name.as_str(), raw.get_ref().name.span())),
        )?;
        let sensors = self.sensors.validate(site, warnings)?;
        precision_spread_within_limit(site, &self, &dynamics, &agents, &sensors, warnings)?;
        if self.baseline.is_empty() {
            return Err(site.nowhere("baseline", "at least one [[baseline]] is required"));
        }
        let baselines = self
            .baseline
            .iter()
            .enumerate()
            .map(|(i, b)| b.get_ref().validate(site, i + 1, warnings))
            .collect::<Result<Vec<_>, _>>()?;
        unique(
            site,
            "baseline",
            self.baseline
                .iter()
                .zip(&baselines)
                .map(|(raw, b)| (b.name.as_str(), raw.get_ref().name.span())),
        )?;
        let optimizer = match self.optimizer {
            Some(o) => o.validate(site)?,
            None => OptimizerSettings::default(),
        };
        let mut analysis = AnalysisOptions::default();
        if let Some(d) = self
            .analysis
            .as_ref()
            .and_then(|a| a.min_separation.as_ref())
        {
            analysis.min_separation =
                finite_in(site, "analysis.min_separation", d, SEPARATION_RANGE)?;
        }
        Ok(Scenario {
            name,
            description,
            dynamics,
            agents,
            sensors,
            baselines,
            optimizer,
            analysis,
        })
    }
}

/// The precision spread of a scenario:
/// `max(initial_variance * max(1, w dt^4), w q dt^4) / r_min` with w = [`RATE_SPREAD_WEIGHT`],
/// `initial_variance` the largest agent's, q = `accel_noise` and r_min the smallest
/// measurement variance (the top level of the most accurate sensor type). A measurement with
/// variance r_min brings the variance of a position, velocity or acceleration down, within a
/// few epochs, from its prior (about `initial_variance`, or the `q dt^4` the process noise adds
/// to a position per epoch) to about `r_min`, `r_min / dt^2` or `r_min / dt^4`; the covariance
/// analysis computes that fall as a difference of numbers near the prior and loses about
/// 1e-14 of it per unit of `initial_variance / r_min` (positions), about 1e-10 per unit of
/// `initial_variance dt^4 / r_min` or `q dt^4 / r_min` (velocities and accelerations).
/// Scenarios above [`PRECISION_SPREAD_LIMIT`] are refused, those above
/// [`PRECISION_SPREAD_ACCURATE`] accepted with a warning (docs/model.md, "Precision").
pub fn precision_spread(
    initial_variance: f64,
    dynamics: &Dynamics,
    sensors: &SensorCatalogue,
) -> f64 {
    let (from_prior, from_noise) = spread_terms(initial_variance, dynamics, sensors);
    from_prior.max(from_noise)
}

/// The two terms of [`precision_spread`]: from the initial variance, from the process noise.
fn spread_terms(
    initial_variance: f64,
    dynamics: &Dynamics,
    sensors: &SensorCatalogue,
) -> (f64, f64) {
    let rate = RATE_SPREAD_WEIGHT * dynamics.dt.powi(4);
    let r_min = smallest_measurement_variance(sensors).1;
    (
        initial_variance * rate.max(1.0) / r_min,
        dynamics.accel_noise * rate / r_min,
    )
}

/// The sensor type whose top level has the smallest variance, and that variance.
fn smallest_measurement_variance(sensors: &SensorCatalogue) -> (SensorKind, f64) {
    SensorKind::ALL
        .into_iter()
        .map(|k| {
            let t = sensors.get(k);
            (k, t.variance(t.max_level()))
        })
        .fold((SensorKind::Gnss, f64::INFINITY), |a, b| {
            if b.1 < a.1 { b } else { a }
        })
}

/// Refuses a scenario whose precision spread exceeds [`PRECISION_SPREAD_LIMIT`], naming the key
/// of its larger term (the agent with the largest initial variance, or `dynamics.accel_noise`)
/// and the keys it is weighed against; warns, naming the same keys, above
/// [`PRECISION_SPREAD_ACCURATE`].
fn precision_spread_within_limit(
    site: &ErrorSite,
    raw: &RawScenario,
    dynamics: &Dynamics,
    agents: &[Agent],
    sensors: &SensorCatalogue,
    warnings: &mut Vec<FileError>,
) -> Result<(), FileError> {
    // The first agent with the largest initial variance.
    let Some((i, agent)) = agents.iter().enumerate().reduce(|best, x| {
        if x.1.initial_variance > best.1.initial_variance {
            x
        } else {
            best
        }
    }) else {
        return Ok(());
    };
    let (from_prior, from_noise) = spread_terms(agent.initial_variance, dynamics, sensors);
    let spread = from_prior.max(from_noise);
    if spread <= PRECISION_SPREAD_ACCURATE {
        return Ok(());
    }
    let (kind, r_min) = smallest_measurement_variance(sensors);
    let t = sensors.get(kind);
    let (key, span, what, formula) = if from_prior >= from_noise {
        (
            format!("agent[{}].initial_variance", i + 1),
            raw.agent[i].get_ref().initial_variance.span(),
            text::number(agent.initial_variance),
            "initial_variance * max(1, 1e5 dt^4)",
        )
    } else {
        (
            "dynamics.accel_noise".to_string(),
            raw.dynamics.accel_noise.span(),
            text::number(dynamics.accel_noise),
            "1e5 accel_noise * dt^4",
        )
    };
    let weighed = format!(
        "{what} with dynamics.dt = {} and sensors.{}.reference_variance = {} ({r_min:.2e} at \
         level {}): {formula} / smallest measurement variance is {spread:.1e}",
        text::number(dynamics.dt),
        kind.key(),
        text::number(t.reference_variance),
        t.max_level(),
    );
    if spread <= PRECISION_SPREAD_LIMIT {
        warnings.push(site.at(
            key,
            span,
            format!(
                "{weighed}, above {PRECISION_SPREAD_ACCURATE:.0e}: the covariance analysis is \
                 trusted there only to about {:.0e} relative (1e-6 up to \
                 {PRECISION_SPREAD_ACCURATE:.0e}; docs/model.md, \"Precision\")",
                trusted_to(spread),
            ),
        ));
        return Ok(());
    }
    Err(site.at(
        key,
        span,
        format!(
            "{weighed}, beyond where the covariance analysis is reliable in float64: at most \
             {PRECISION_SPREAD_LIMIT:.0e} is accepted (docs/spec.md §1; docs/model.md, \
             \"Precision\"); lower it or dt, or raise the reference_variance",
        ),
    ))
}

/// How far the numbers of a scenario with this precision spread are trusted, relative: the
/// agreement of the fast and reference analyses that the sweep of docs/model.md, "Precision"
/// measured, rounded up by decade (4.2e-7 at 1e7, 1.1e-5 at 1e8, 3.7e-5 at 1e9, 7.2e-4 at
/// 1e10, 1.7e-3 at 1e11). The tests hold both analyses to it.
pub fn trusted_to(spread: f64) -> f64 {
    if spread <= PRECISION_SPREAD_ACCURATE {
        1e-6
    } else if spread <= 1e8 {
        2e-5
    } else if spread <= 1e9 {
        5e-5
    } else if spread <= 1e10 {
        1e-3
    } else {
        2e-3
    }
}

impl RawDynamics {
    fn validate(&self, site: &ErrorSite) -> Result<Dynamics, FileError> {
        let dt = positive_in(site, "dynamics.dt", &self.dt, DT_RANGE)?;
        let accel_noise = positive_in(
            site,
            "dynamics.accel_noise",
            &self.accel_noise,
            ACCEL_NOISE_RANGE,
        )?;
        let horizon = *self.horizon_steps.get_ref();
        if !(1..=1_000_000).contains(&horizon) {
            return Err(site.at(
                "dynamics.horizon_steps",
                self.horizon_steps.span(),
                format!("must be a whole number from 1 to 1000000, got {horizon}"),
            ));
        }
        let settle = *self.settle_steps.get_ref();
        if settle < 1 {
            return Err(site.at(
                "dynamics.settle_steps",
                self.settle_steps.span(),
                format!("must be a whole number >= 1 (epochs are numbered from 1), got {settle}"),
            ));
        }
        if settle > horizon {
            return Err(site.at(
                "dynamics.settle_steps",
                self.settle_steps.span(),
                format!("must not exceed dynamics.horizon_steps ({horizon}), got {settle}"),
            ));
        }
        Ok(Dynamics {
            dt,
            accel_noise,
            horizon_steps: horizon as usize,
            settle_steps: settle as usize,
        })
    }
}

impl RawAgent {
    fn validate(
        &self,
        site: &ErrorSite,
        index: usize,
        warnings: &mut Vec<FileError>,
    ) -> Result<Agent, FileError> {
        let key = format!("agent[{index}]");
        let name = name(site, &format!("{key}.name"), &self.name, warnings)?;
        let state = state6(site, &format!("{key}.state"), &self.state)?;
        let estimate = match &self.estimate {
            Some(e) => state6(site, &format!("{key}.estimate"), e)?,
            None => state,
        };
        let initial_variance = positive_in(
            site,
            &format!("{key}.initial_variance"),
            &self.initial_variance,
            VARIANCE_RANGE,
        )?;
        let heading = match &self.heading {
            Some(h) => finite_in(site, &format!("{key}.heading"), h, HEADING_RANGE)?,
            None => 0.0,
        };
        Ok(Agent {
            name,
            state,
            estimate,
            initial_variance,
            heading,
        })
    }
}

impl RawSensors {
    fn validate(
        &self,
        site: &ErrorSite,
        warnings: &mut Vec<FileError>,
    ) -> Result<SensorCatalogue, FileError> {
        let gnss = self
            .gnss
            .get_ref()
            .validate(site, "sensors.gnss", warnings)?;
        let uwb = self.uwb.get_ref().validate(site, "sensors.uwb", warnings)?;
        let vision = self
            .vision
            .get_ref()
            .validate(site, "sensors.vision", warnings)?;
        for (key, s, raw) in [
            ("sensors.uwb", &uwb, &self.uwb),
            ("sensors.vision", &vision, &self.vision),
        ] {
            if s.cost.len() != gnss.cost.len() {
                return Err(site.at(
                    format!("{key}.cost"),
                    raw.get_ref().cost.span(),
                    format!(
                        "every level list must have the same length: sensors.gnss.cost has {}, this has {}",
                        gnss.cost.len(),
                        s.cost.len()
                    ),
                ));
            }
        }
        Ok(SensorCatalogue { gnss, uwb, vision })
    }
}

impl RawSensorType {
    fn validate(
        &self,
        site: &ErrorSite,
        key: &str,
        warnings: &mut Vec<FileError>,
    ) -> Result<SensorType, FileError> {
        let items = self.cost.get_ref();
        if items.len() < 2 || items.len() > 256 {
            return Err(site.at(
                format!("{key}.cost"),
                self.cost.span(),
                format!(
                    "must list the cost of levels 0..Lmax (2 to 256 entries), got {}",
                    items.len()
                ),
            ));
        }
        let mut cost = Vec::with_capacity(items.len());
        for (l, c) in items.iter().enumerate() {
            let k = format!("{key}.cost[{}]", l + 1);
            let x = finite(site, &k, c)?;
            if x < 0.0 {
                return Err(site.at(
                    k,
                    c.span(),
                    format!("a cost must not be negative, got {}", text::number(x)),
                ));
            }
            if !COST_RANGE.contains(x) {
                return Err(site.at(
                    k,
                    c.span(),
                    format!(
                        "a cost must be from 0 to {}, got {} (accepted ranges: docs/spec.md §1)",
                        text::number(COST_RANGE.max),
                        text::number(x)
                    ),
                ));
            }
            if l == 0 && x != 0.0 {
                warnings.push(site.at(
                    &k,
                    c.span(),
                    format!(
                        "level 0 means \"not fitted\", yet it costs {}: every UAV pays it whatever the design",
                        text::number(x)
                    ),
                ));
            }
            if l >= 2 && x < cost[l - 1] {
                warnings.push(site.at(
                    &k,
                    c.span(),
                    format!(
                        "level {l} costs less than level {} ({} < {}) although it is more accurate: level {} will never be worth choosing",
                        l - 1,
                        text::number(x),
                        text::number(cost[l - 1]),
                        l - 1
                    ),
                ));
            }
            cost.push(x);
        }
        let reference_variance = positive_in(
            site,
            &format!("{key}.reference_variance"),
            &self.reference_variance,
            MEASUREMENT_VARIANCE_RANGE,
        )?;
        Ok(SensorType {
            cost,
            reference_variance,
        })
    }
}

impl RawBaseline {
    fn validate(
        &self,
        site: &ErrorSite,
        index: usize,
        warnings: &mut Vec<FileError>,
    ) -> Result<Baseline, FileError> {
        let key = format!("baseline[{index}]");
        let name = name(site, &format!("{key}.name"), &self.name, warnings)?;
        let weight = positive(site, &format!("{key}.weight"), &self.weight)?;
        let requirement = requirement(site, &format!("{key}.requirement"), &self.requirement)?;
        let criterion = match &self.criterion {
            None => Criterion::Loewner,
            Some(c) => match c.get_ref().as_str() {
                "loewner" => Criterion::Loewner,
                "diagonal" => Criterion::Diagonal,
                other => {
                    return Err(site.at(
                        format!("{key}.criterion"),
                        c.span(),
                        format!("must be \"loewner\" or \"diagonal\", got \"{other}\""),
                    ));
                }
            },
        };
        Ok(Baseline {
            name,
            weight,
            requirement,
            criterion,
        })
    }
}

/// A requirement: one positive number r (Req = r I6) or six positive diagonal entries.
fn requirement(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<toml::Value>,
) -> Result<[f64; 6], FileError> {
    let bad = |msg: String| site.at(key, v.span(), msg);
    let number = |x: &toml::Value| match x {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    };
    let check = |x: f64, what: &str| {
        if !(x.is_finite() && x > 0.0) {
            Err(bad(format!(
                "{what} must be a finite number > 0, got {}",
                text::number(x)
            )))
        } else if !VARIANCE_RANGE.contains(x) {
            Err(bad(format!("{what} {}", out_of_range(x, VARIANCE_RANGE))))
        } else {
            Ok(x)
        }
    };
    match v.get_ref() {
        toml::Value::Array(items) => {
            if items.len() != 6 {
                return Err(bad(format!(
                    "must be one number or a list of six (px, vx, ax, py, vy, ay), got a list of {}",
                    items.len()
                )));
            }
            let mut out = [0.0; 6];
            for (d, item) in items.iter().enumerate() {
                let x = number(item).ok_or_else(|| {
                    bad(format!(
                        "entry {} must be a number, got {}",
                        d + 1,
                        item.type_str()
                    ))
                })?;
                out[d] = check(x, &format!("entry {}", d + 1))?;
            }
            Ok(out)
        }
        other => match number(other) {
            Some(x) => Ok([check(x, "the requirement")?; 6]),
            None => Err(bad(format!(
                "must be one number or a list of six numbers, got {}",
                other.type_str()
            ))),
        },
    }
}

impl RawOptimizer {
    fn validate(&self, site: &ErrorSite) -> Result<OptimizerSettings, FileError> {
        let mut o = OptimizerSettings::default();
        if let Some(p) = &self.p_nbhd {
            let x = positive(site, "optimizer.p_nbhd", p)?;
            if x > 1.0 {
                return Err(site.at(
                    "optimizer.p_nbhd",
                    p.span(),
                    format!("must be in (0, 1], got {}", text::number(x)),
                ));
            }
            o.p_nbhd = x;
        }
        if let Some(t) = &self.initial_temperature {
            o.initial_temperature = positive(site, "optimizer.initial_temperature", t)?;
        }
        if let Some(t) = &self.min_temperature {
            o.min_temperature = positive(site, "optimizer.min_temperature", t)?;
        }
        if o.min_temperature > o.initial_temperature {
            let span = self
                .min_temperature
                .as_ref()
                .or(self.initial_temperature.as_ref())
                .map(|s| s.span());
            let msg = format!(
                "optimizer.min_temperature ({}) must not exceed optimizer.initial_temperature ({})",
                text::number(o.min_temperature),
                text::number(o.initial_temperature)
            );
            return Err(match span {
                Some(s) => site.at("optimizer.min_temperature", s, msg),
                None => site.nowhere("optimizer.min_temperature", msg),
            });
        }
        if let Some(c) = &self.cooling {
            let x = positive(site, "optimizer.cooling", c)?;
            if x >= 1.0 {
                return Err(site.at(
                    "optimizer.cooling",
                    c.span(),
                    format!("must be in (0, 1), got {}", text::number(x)),
                ));
            }
            o.cooling = x;
        }
        if let Some(n) = &self.inner_iterations {
            o.inner_iterations = count(site, "optimizer.inner_iterations", n, 1)?;
        }
        if let Some(n) = &self.normalization_samples {
            o.normalization_samples = count(site, "optimizer.normalization_samples", n, 2)?;
        }
        if let Some(s) = &self.seed {
            let x = *s.get_ref();
            if x < 0 {
                return Err(site.at(
                    "optimizer.seed",
                    s.span(),
                    format!("must be a whole number >= 0, got {x}"),
                ));
            }
            o.seed = x as u64;
        }
        if let Some(n) = &self.chains {
            o.chains = count_at_most(site, "optimizer.chains", n, 1, MAX_CHAINS)?;
        }
        if let Some(n) = &self.neighbourhood {
            o.neighbourhood = Neighbourhood::parse(n.get_ref()).ok_or_else(|| {
                site.at(
                    "optimizer.neighbourhood",
                    n.span(),
                    format!("must be \"adaptive\" or \"paper\", got \"{}\"", n.get_ref()),
                )
            })?;
        }
        if let Some(a) = &self.algorithm {
            o.algorithm = Algorithm::parse(a.get_ref()).ok_or_else(|| {
                site.at(
                    "optimizer.algorithm",
                    a.span(),
                    format!(
                        "must be \"annealing\" or \"nsga2\", got \"{}\"",
                        a.get_ref()
                    ),
                )
            })?;
        }
        if let Some(n) = &self.population {
            o.population = count_at_most(site, "optimizer.population", n, 4, MAX_POPULATION)?;
        }
        if let Some(n) = &self.descents {
            o.descents = count_at_most(site, "optimizer.descents", n, 0, MAX_DESCENTS)?;
        }
        if let Some(p) = self.polish {
            o.polish = p;
        }
        Ok(o)
    }
}

/// A whole number from `min` to `max` (a bound of coopnav's, tighter than [`count`]'s).
fn count_at_most(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<i64>,
    min: i64,
    max: usize,
) -> Result<usize, FileError> {
    let x = *v.get_ref();
    if x < min {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a whole number from {min} to {max}, got {x}"),
        ));
    }
    match usize::try_from(x) {
        Ok(n) if n <= max => Ok(n),
        _ => Err(site.at(key, v.span(), format!("must be at most {max}, got {x}"))),
    }
}

fn count(site: &ErrorSite, key: &str, v: &Spanned<i64>, min: i64) -> Result<usize, FileError> {
    let x = *v.get_ref();
    if x < min || x > 100_000_000 {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a whole number from {min} to 100000000, got {x}"),
        ));
    }
    Ok(x as usize)
}

#[cfg(test)]
mod tests;
