//! From a scenario file's text to a [`Scenario`]: TOML parsing into the raw shapes
//! (`raw.rs`), then validation table by table, in file order, stopping at the first error and
//! collecting warnings for what is accepted but probably not meant.

use super::conditioning::precision_spread_within_limit;
use super::margin::margin_problem;
use super::mission::{FileReader, check_flight, field_of_view, max_range, window};
use super::ranges::{
    ACCEL_NOISE_RANGE, COST_RANGE, DT_RANGE, MAX_AGENTS, MAX_CHAINS, MAX_DESCENTS, MAX_POPULATION,
    MEASUREMENT_VARIANCE_RANGE, SEPARATION_RANGE, VARIANCE_RANGE, WARN_SEPARATION_RANGE,
};
use super::raw::{
    RawAgent, RawBaseline, RawDynamics, RawOptimizer, RawScenario, RawSensorType, RawSensors,
};
use super::types::{
    Agent, Algorithm, AnalysisOptions, Baseline, Criterion, Dynamics, Neighbourhood,
    OptimizerSettings, Scenario, SensorCatalogue, SensorType,
};
use super::values::{
    count, count_at_most, description, finite, finite_in, name, positive, positive_in, requirement,
    state6, unique,
};
use crate::model::location::{ErrorSite, FileError};
use crate::model::text;

impl Scenario {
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
        let dir = std::path::Path::new(path).parent();
        Scenario::from_toml_str_beside(text, path, dir)
    }

    /// Like [`Scenario::from_toml_str_with_warnings`] for a text labelled `label` in messages,
    /// with the files the scenario names (its agents' `path`) read from `dir` (None: the
    /// current directory): a checkpoint's copy of a scenario whose file is elsewhere.
    pub fn from_toml_str_beside(
        text: &str,
        label: &str,
        dir: Option<&std::path::Path>,
    ) -> Result<(Scenario, Vec<FileError>), FileError> {
        let files = |name: &str| {
            let file = dir.map_or_else(|| std::path::PathBuf::from(name), |d| d.join(name));
            crate::files::read_input(&file, crate::files::MAX_INPUT_BYTES)
                .map_err(|e| format!("{}: {e}", file.display()))
        };
        Scenario::from_toml_str_reading(text, label, &files)
    }

    /// Like [`Scenario::from_toml_str_with_warnings`], with the files the scenario names (its
    /// agents' `path`) read by `files` instead of from the scenario's directory.
    pub fn from_toml_str_reading(
        text: &str,
        path: &str,
        files: FileReader,
    ) -> Result<(Scenario, Vec<FileError>), FileError> {
        let site = ErrorSite::new(path, text);
        let raw: RawScenario = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
        let mut warnings = Vec::new();
        let scenario = raw.validate(&site, &mut warnings, files)?;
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
        let text = crate::model::read_text(path)?;
        Scenario::from_toml_str_with_warnings(&text, &shown)
    }
}

impl RawScenario {
    fn validate(
        self,
        site: &ErrorSite,
        warnings: &mut Vec<FileError>,
        files: FileReader,
    ) -> Result<Scenario, FileError> {
        let name = name(site, "name", &self.name, warnings)?;
        let description = match &self.description {
            Some(d) => description(site, d)?,
            None => String::new(),
        };
        let dynamics = self.dynamics.validate(site)?;
        let mut agents = self.agents(site, warnings, &dynamics, files)?;
        let sensors = self.sensors.validate(site, warnings)?;
        for (i, (a, raw)) in agents.iter_mut().zip(&self.agent).enumerate() {
            let key = format!("agent[{}]", i + 1);
            a.max_levels = raw.get_ref().limits(site, &key, sensors.max_level())?;
        }
        precision_spread_within_limit(site, &self, &dynamics, &agents, &sensors, warnings)?;
        if self.baseline.is_empty() {
            return Err(site.nowhere("baseline", "at least one [[baseline]] is required"));
        }
        let baselines = self
            .baseline
            .iter()
            .enumerate()
            .map(|(i, b)| b.get_ref().validate(site, i + 1, warnings, &dynamics))
            .collect::<Result<Vec<_>, _>>()?;
        unique(
            site,
            "baseline",
            self.baseline
                .iter()
                .zip(&baselines)
                .map(|(raw, b)| (b.name.as_str(), raw.get_ref().name.span())),
        )?;
        let optimizer = match &self.optimizer {
            Some(o) => o.validate(site)?,
            None => OptimizerSettings::default(),
        };
        let analysis = self.analysis_options(site)?;
        check_flight(
            site,
            &self.agent,
            &agents,
            &dynamics,
            analysis.warn_separation,
            warnings,
        )?;
        let scenario = Scenario {
            name,
            description,
            dynamics,
            agents,
            sensors,
            baselines,
            optimizer,
            analysis,
        };
        self.check_margin(site, &scenario)?;
        Ok(scenario)
    }

    /// Refuses an `[analysis] margin` outside (0, 1], or one that takes a requirement below
    /// the analysis' range ([`margin_problem`]).
    fn check_margin(&self, site: &ErrorSite, scenario: &Scenario) -> Result<(), FileError> {
        let Some(d) = self.analysis.as_ref().and_then(|a| a.margin.as_ref()) else {
            return Ok(());
        };
        match margin_problem(scenario, scenario.analysis.margin) {
            Some(why) => Err(site.at("analysis.margin", d.span(), why)),
            None => Ok(()),
        }
    }

    /// The agents, validated, with distinct names.
    fn agents(
        &self,
        site: &ErrorSite,
        warnings: &mut Vec<FileError>,
        dynamics: &Dynamics,
        files: FileReader,
    ) -> Result<Vec<Agent>, FileError> {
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
            .map(|(i, a)| a.get_ref().validate(site, i + 1, warnings, dynamics, files))
            .collect::<Result<Vec<_>, _>>()?;
        unique(
            site,
            "agent",
            self.agent
                .iter()
                .zip(&agents)
                .map(|(raw, a)| (a.name.as_str(), raw.get_ref().name.span())),
        )?;
        Ok(agents)
    }

    /// The `[analysis]` table's options (the pinned analysis without one).
    fn analysis_options(&self, site: &ErrorSite) -> Result<AnalysisOptions, FileError> {
        let mut analysis = AnalysisOptions::default();
        if let Some(d) = self
            .analysis
            .as_ref()
            .and_then(|a| a.min_separation.as_ref())
        {
            analysis.min_separation =
                finite_in(site, "analysis.min_separation", d, SEPARATION_RANGE)?;
        }
        if let Some(d) = self
            .analysis
            .as_ref()
            .and_then(|a| a.warn_separation.as_ref())
        {
            analysis.warn_separation =
                finite_in(site, "analysis.warn_separation", d, WARN_SEPARATION_RANGE)?;
        }
        if let Some(d) = self.analysis.as_ref().and_then(|a| a.margin.as_ref()) {
            analysis.margin = finite(site, "analysis.margin", d)?;
        }
        Ok(analysis)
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
        dynamics: &Dynamics,
        files: FileReader,
    ) -> Result<Agent, FileError> {
        let key = format!("agent[{index}]");
        let name = name(site, &format!("{key}.name"), &self.name, warnings)?;
        let (state, path) = self.flight(site, &key, dynamics, files)?;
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
        let heading = self.heading(site, &key)?;
        Ok(Agent {
            name,
            state,
            estimate,
            initial_variance,
            heading,
            path,
            // The catalogue's levels, set once it is read (RawScenario::validate).
            max_levels: [0; 3],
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
                        "every level list must have the same length: sensors.gnss.cost has {}, \
                         this has {}",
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
                        "level 0 means \"not fitted\", yet it costs {}: every UAV pays it \
                         whatever the design",
                        text::number(x)
                    ),
                ));
            }
            if l >= 2 && x < cost[l - 1] {
                warnings.push(site.at(
                    &k,
                    c.span(),
                    format!(
                        "level {l} costs less than level {} ({} < {}) although it is more \
                         accurate: level {} will never be worth choosing",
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
            max_range: max_range(site, key, &self.max_range)?,
            field_of_view: field_of_view(site, key, &self.field_of_view)?,
        })
    }
}

impl RawBaseline {
    fn validate(
        &self,
        site: &ErrorSite,
        index: usize,
        warnings: &mut Vec<FileError>,
        dynamics: &Dynamics,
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
            window: window(site, &key, &self.window, dynamics)?,
        })
    }
}

impl RawOptimizer {
    /// The settings: the defaults, overridden by every key the table gives.
    fn validate(&self, site: &ErrorSite) -> Result<OptimizerSettings, FileError> {
        let mut o = OptimizerSettings::default();
        self.read_schedule(site, &mut o)?;
        self.read_own_keys(site, &mut o)?;
        Ok(o)
    }

    /// The keys of the paper's Algorithm 1: the neighbourhood probability, the cooling
    /// schedule, the sample counts and the seed.
    fn read_schedule(&self, site: &ErrorSite, o: &mut OptimizerSettings) -> Result<(), FileError> {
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
        Ok(())
    }

    /// coopnav's own keys: the chains, the neighbourhood operator, the algorithm and its
    /// population, the start-up descents and the polish.
    fn read_own_keys(&self, site: &ErrorSite, o: &mut OptimizerSettings) -> Result<(), FileError> {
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
        if let Some(e) = &self.effort {
            let text = match e.get_ref() {
                toml::Value::String(t) => t.clone(),
                toml::Value::Integer(x) => x.to_string(),
                toml::Value::Float(x) => x.to_string(),
                other => other.to_string(),
            };
            o.effort = super::Effort::parse(&text)
                .map_err(|m| site.at("optimizer.effort", e.span(), m))?;
        }
        Ok(())
    }
}
