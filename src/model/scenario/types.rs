//! The validated scenario: the dynamics, the agents, the sensor catalogue, the baselines and
//! the optimizer options (docs/spec.md §1), as the rest of coopnav reads them.

/// A complete problem: what flies, what can be fitted, and what accuracy is required when.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The name archives and design files record (`scenario = ...`).
    pub name: String,
    /// Free text for people; not part of the problem.
    pub description: String,
    /// The motion model and the analysis window.
    pub dynamics: Dynamics,
    /// The UAVs, in file order (UAV 1 first).
    pub agents: Vec<Agent>,
    /// What each sensor type costs and how accurate it is.
    pub sensors: SensorCatalogue,
    /// The flight phases, each with its requirement, in file order.
    pub baselines: Vec<Baseline>,
    /// How the front is searched.
    pub optimizer: OptimizerSettings,
    /// Opt-in changes of the covariance analysis.
    pub analysis: AnalysisOptions,
}

/// The `[analysis]` table: opt-in changes of the covariance analysis (docs/spec.md §4). The
/// defaults are the pinned analysis, which a scenario without the table gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Ranges and bearings between two UAVs closer than this (m) are not fused at that epoch:
    /// at their nominal positions, by the analysis and by the simulated filters alike.
    /// 0 (the default): only below 1e-9 m, as docs/spec.md §3 pins.
    pub min_separation: f64,
    /// Two UAVs whose nominal positions come closer than this (m) are named in a warning
    /// (docs/spec.md §1); it changes no number.
    pub warn_separation: f64,
    /// The covariance analysis checks `margin` times each written requirement, in (0, 1]
    /// (`[analysis] margin`, `run --margin`); 1 (the default) is the pinned analysis.
    pub margin: f64,
}

/// The default `[analysis] warn_separation`, m.
pub const DEFAULT_WARN_SEPARATION: f64 = 0.5;

impl AnalysisOptions {
    /// The margin when it is not the default 1: what archives and checkpoints record.
    pub fn margin_note(&self) -> Option<f64> {
        (self.margin != 1.0).then_some(self.margin)
    }
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            min_separation: 0.0,
            warn_separation: DEFAULT_WARN_SEPARATION,
            margin: 1.0,
        }
    }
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
    /// The UAV's name, for reports.
    pub name: String,
    /// True initial state [px, vx, ax, py, vy, ay].
    pub state: [f64; 6],
    /// Initial estimate (Monte Carlo simulation only).
    pub estimate: [f64; 6],
    /// P0 block = initial_variance * I6.
    pub initial_variance: f64,
    /// The frame of its bearings, known exactly.
    pub heading: Heading,
    /// The nominal path `[t, x, y]` (s, m, m) from `waypoints` or a `path` file, t strictly
    /// increasing from 0 to at least the horizon; `None`: the constant-acceleration flight
    /// from `state`. With a path, `state` is its start: the first point, the first segment's
    /// velocity and no acceleration.
    pub path: Option<Vec<[f64; 3]>>,
    /// The highest level of each sensor type (in [`SensorKind::ALL`] order) the UAV may
    /// carry (`sensors = { ... }`; 0: cannot be fitted); the catalogue's top level by default.
    pub max_levels: [u8; 3],
}

impl Agent {
    /// The highest level of `kind` the UAV may carry.
    pub fn max_level(&self, kind: SensorKind) -> u8 {
        self.max_levels[kind.index()]
    }
}

/// The frame in which a UAV's camera takes its bearings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Heading {
    /// A fixed heading, rad (`heading = 0.3`; 0 when the key is absent).
    Fixed(f64),
    /// `heading = "course"`: the direction of the nominal velocity at each epoch.
    Course,
}

/// Which sensor a catalogue entry describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorKind {
    /// A GNSS receiver: absolute position fixes.
    Gnss,
    /// An ultra-wideband radio: ranges between two fitted UAVs.
    Uwb,
    /// A camera: bearings from the observing UAV to another.
    Vision,
}

impl SensorKind {
    /// All kinds, in SC row order.
    pub const ALL: [SensorKind; 3] = [SensorKind::Gnss, SensorKind::Uwb, SensorKind::Vision];

    /// The place of the kind in [`SensorKind::ALL`] (its SC row).
    pub fn index(self) -> usize {
        match self {
            SensorKind::Gnss => 0,
            SensorKind::Uwb => 1,
            SensorKind::Vision => 2,
        }
    }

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
    /// UWB and vision: a range or bearing is fused only between UAVs at most this far apart
    /// (m) at their nominal positions; `None`: unlimited.
    pub max_range: Option<f64>,
    /// Vision: the full width (rad) of the field of view, centred on the observer's heading;
    /// `None`: all around.
    pub field_of_view: Option<f64>,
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
    /// `[sensors.gnss]`.
    pub gnss: SensorType,
    /// `[sensors.uwb]`.
    pub uwb: SensorType,
    /// `[sensors.vision]`.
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
    /// The phase's name; design files match baselines by position and check it.
    pub name: String,
    /// The weight as written (positive); see [`Scenario::normalized_weights`].
    pub weight: f64,
    /// Diagonal of Req, in state order [px, vx, ax, py, vy, ay].
    pub requirement: [f64; 6],
    /// How the covariance is compared with the requirement.
    pub criterion: Criterion,
    /// `window = [t_from, t_to]` (s): the requirement is checked on the epochs k with k dt in
    /// it; `None`: on settle_steps..=horizon_steps ([`Scenario::window`]).
    pub window: Option<[f64; 2]>,
}

/// Which neighbourhood operator the annealer uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Neighbourhood {
    /// The paper's operator: every gene changes with probability p_nbhd.
    Paper,
    /// coopnav's default: a few genes change, adapted to the encoding length
    /// (docs/model.md#adaptive-operator).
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
    /// NSGA-II with block crossover (docs/model.md#the-nsga2-algorithm).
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
    /// annealing (so an annealing run's archive has no `algorithm` key).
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
    /// The probability that the paper's operator changes a gene.
    pub p_nbhd: f64,
    /// The annealing's starting temperature.
    pub initial_temperature: f64,
    /// The temperature at which the annealing stops.
    pub min_temperature: f64,
    /// The factor applied to the temperature after each level, in (0, 1).
    pub cooling: f64,
    /// Moves tried at each temperature.
    pub inner_iterations: usize,
    /// Feasible designs drawn at the start-up to normalise the objectives.
    pub normalization_samples: usize,
    /// The seed of every random draw of a run.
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
    /// coopnav's own key: how many candidates the levels try (docs/model.md#effort).
    pub effort: super::Effort,
}

/// Default number of cost descents.
pub const DEFAULT_DESCENTS: usize = 15;
/// Default population size of `nsga2`.
pub const DEFAULT_POPULATION: usize = 200;
/// Default number of annealing chains.
pub const DEFAULT_CHAINS: usize = 8;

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
            effort: super::Effort::Default,
        }
    }
}

impl Scenario {
    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.agents.len()
    }

    /// The epochs (first, last) on which baseline `b`'s requirement is checked: those of its
    /// `window`, or settle_steps..=horizon_steps. Validation keeps the window inside the
    /// horizon and holding at least one epoch.
    pub fn window(&self, b: usize) -> (usize, usize) {
        let d = &self.dynamics;
        match self.baselines.get(b).and_then(|x| x.window) {
            None => (d.settle_steps, d.horizon_steps),
            Some([from, to]) => window_epochs(from, to, d.dt, d.horizon_steps),
        }
    }

    /// The first epoch of any baseline's window: where the analyses start keeping posteriors.
    pub fn first_window_epoch(&self) -> usize {
        (0..self.baselines.len())
            .map(|b| self.window(b).0)
            .min()
            .unwrap_or(self.dynamics.settle_steps)
    }

    /// Whether some UAV has a `sensors` limit below the catalogue's top level.
    pub fn has_sensor_limits(&self) -> bool {
        let top = self.sensors.max_level();
        self.agents
            .iter()
            .any(|a| a.max_levels.iter().any(|&l| l < top))
    }

    /// Whether some baseline has a `window` (the analyses then check each baseline on its own
    /// epochs).
    pub fn has_windows(&self) -> bool {
        self.baselines.iter().any(|b| b.window.is_some())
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
}

/// The epochs k in 1..=horizon with `from <= k dt <= to`, as (first, last); first > last when
/// there is none.
pub(super) fn window_epochs(from: f64, to: f64, dt: f64, horizon: usize) -> (usize, usize) {
    let time = |k: usize| k as f64 * dt;
    // The quotients land within an epoch of the answer; the loops settle it on k dt itself.
    let mut first = ((from / dt).ceil().max(1.0) as usize).min(horizon + 1);
    while first > 1 && time(first - 1) >= from {
        first -= 1;
    }
    while first <= horizon && time(first) < from {
        first += 1;
    }
    let mut last = ((to / dt).floor().max(0.0) as usize).min(horizon);
    while last < horizon && time(last + 1) <= to {
        last += 1;
    }
    while last > 0 && time(last) > to {
        last -= 1;
    }
    (first, last)
}
