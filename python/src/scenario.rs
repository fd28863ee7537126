//! `coopnav.Scenario` (a validated scenario, its genome and its evaluation) and
//! `coopnav.simulate`.

use crate::background::run_interruptible;
use crate::design::PyDesign;
use crate::values::{error, file_error, to_py};
use coopnav::eval::{CancelFlag, Evaluator};
use coopnav::model::fingerprint::fingerprint;
use coopnav::model::{Design, Scenario};
use coopnav::optimize::Encoding;
use coopnav::simulate::{Settings, validate};
use coopnav::sync::lock;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// A scenario: the swarm, its sensors, its requirements and the optimizer's schedule.
#[pyclass(name = "Scenario", module = "coopnav", frozen)]
pub struct PyScenario {
    pub scenario: Arc<Scenario>,
    pub fingerprint: Arc<str>,
    encoding: Encoding,
    /// One evaluator, its caches cleared for `evaluate` and kept for genomes.
    evaluator: Mutex<Evaluator>,
}

impl PyScenario {
    /// The Python object of `scenario`.
    pub fn new(scenario: Scenario) -> Self {
        Self {
            fingerprint: fingerprint(&scenario).into(),
            encoding: Encoding::new(&scenario),
            evaluator: Mutex::new(Evaluator::new(&scenario)),
            scenario: Arc::new(scenario),
        }
    }

    /// `design` as a `coopnav.Design` of this scenario.
    pub fn design(&self, design: Design) -> PyDesign {
        PyDesign {
            design,
            scenario: Arc::clone(&self.scenario),
            fingerprint: Arc::clone(&self.fingerprint),
        }
    }

    /// `genome` checked against the encoding: one gene per position, each within its bounds.
    fn genome(&self, genome: &[i64]) -> PyResult<Vec<u8>> {
        if genome.len() != self.encoding.len() {
            return Err(error(format!(
                "a genome of scenario `{}` has {} genes, got {}",
                self.scenario.name,
                self.encoding.len(),
                genome.len()
            )));
        }
        (genome.iter().enumerate())
            .map(|(g, &v)| {
                let card = self.encoding.cardinality(g);
                u8::try_from(v).ok().filter(|&v| v < card).ok_or_else(|| {
                    error(format!(
                        "gene {g} must be from 0 to {}, got {v}",
                        i64::from(card) - 1
                    ))
                })
            })
            .collect()
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file (docs/spec.md §1).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyScenario> {
        let scenario = Scenario::load(&path).map_err(|e| file_error(py, &e))?;
        Ok(PyScenario::new(scenario))
    }

    /// Reads and validates a scenario from TOML text; `path` names it in error messages, and
    /// the files it names (an agent's `path`) are read beside it.
    #[staticmethod]
    #[pyo3(signature = (text, path="<string>"))]
    fn from_toml(py: Python<'_>, text: &str, path: &str) -> PyResult<PyScenario> {
        let scenario = Scenario::from_toml_str(text, path).map_err(|e| file_error(py, &e))?;
        Ok(PyScenario::new(scenario))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The number of UAVs.
    #[getter]
    fn uavs(&self) -> usize {
        self.scenario.n()
    }

    /// The baselines' (flight phases') names, in order.
    #[getter]
    fn baselines(&self) -> Vec<String> {
        self.scenario
            .baselines
            .iter()
            .map(|b| b.name.clone())
            .collect()
    }

    /// The scenario's fingerprint (the one archives record).
    #[getter]
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// The richest design (every sensor at its top level, everything measured, one
    /// centralized filter).
    fn richest(&self) -> PyDesign {
        self.design(Design::richest(&self.scenario))
    }

    /// Evaluates `design` (a `Design` or a design file's path): the dict `coopnav evaluate
    /// --json` prints, number for number.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        design: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let design = PyDesign::from_arg(py, self, design)?;
        let json = py.detach(|| {
            let mut evaluator = lock(&self.evaluator);
            // Cold, as the CLI's: the cost of a design never seen before.
            evaluator.clear_caches();
            let evaluation = evaluator.evaluate(&design);
            coopnav::cli::evaluation_json(&self.scenario, &design, &evaluation)
        });
        to_py(py, &json)
    }

    /// The number of values each gene takes (gene g is an integer from 0 to bounds[g] - 1),
    /// in the genome order of docs/spec.md §6.
    fn genome_bounds(&self) -> Vec<u32> {
        (0..self.encoding.len())
            .map(|g| u32::from(self.encoding.cardinality(g)))
            .collect()
    }

    /// The design of `genome` (the hardware mask applied).
    fn decode(&self, genome: Vec<i64>) -> PyResult<PyDesign> {
        let genome = self.genome(&genome)?;
        Ok(self.design(self.encoding.decode(&genome)))
    }

    /// The genome of `design`.
    fn encode(&self, py: Python<'_>, design: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
        let design = PyDesign::from_arg(py, self, design)?;
        // A list of ints (a `Vec<u8>` would become `bytes`).
        Ok(self
            .encoding
            .encode(&design)
            .into_iter()
            .map(u32::from)
            .collect())
    }

    /// Evaluates many genomes, the caches kept between them: per genome its objectives
    /// (sensor cost, communication, computation) and each baseline's worst ratio (<= 1
    /// meets the requirement; infinity when unobservable).
    #[allow(clippy::type_complexity)]
    fn evaluate_genomes(
        &self,
        py: Python<'_>,
        genomes: Vec<Vec<i64>>,
    ) -> PyResult<(Vec<[f64; 3]>, Vec<Vec<f64>>)> {
        let designs: Vec<Design> = (genomes.iter())
            .map(|g| Ok(self.encoding.decode(&self.genome(g)?)))
            .collect::<PyResult<_>>()?;
        Ok(py.detach(|| {
            let mut evaluator = lock(&self.evaluator);
            designs
                .iter()
                .map(|d| {
                    let e = evaluator.evaluate(d);
                    let ratios = e.baselines.iter().map(|b| b.worst_ratio).collect();
                    (e.objectives(), ratios)
                })
                .unzip()
        }))
    }

    /// Measurement aid (docs/python.md#overhead): evaluates `designs` in turn, each from
    /// empty caches with its `evaluate --json` value built, in Rust alone for `seconds`;
    /// gives the evaluations per second, the figure `evaluate` is compared with.
    fn _rust_evaluate_rate(
        &self,
        py: Python<'_>,
        designs: Vec<Bound<'_, PyAny>>,
        seconds: f64,
    ) -> PyResult<f64> {
        let designs: Vec<Design> = (designs.iter())
            .map(|d| PyDesign::from_arg(py, self, d))
            .collect::<PyResult<_>>()?;
        Ok(py.detach(|| {
            let mut evaluator = lock(&self.evaluator);
            let start = std::time::Instant::now();
            let mut count = 0u64;
            while start.elapsed().as_secs_f64() < seconds {
                for d in &designs {
                    evaluator.clear_caches();
                    let evaluation = evaluator.evaluate(d);
                    let json = coopnav::cli::evaluation_json(&self.scenario, d, &evaluation);
                    std::hint::black_box(json);
                    count += 1;
                }
            }
            count as f64 / start.elapsed().as_secs_f64()
        }))
    }

    fn __repr__(&self) -> String {
        format!(
            "<coopnav.Scenario `{}`: {} UAVs, {} baselines>",
            self.scenario.name,
            self.scenario.n(),
            self.scenario.baselines.len()
        )
    }
}

/// Flies `design` `runs` times per baseline (`"auto"`: batches of 100, 200, ... until every
/// verdict is decided, at most `max_runs`, default 3200) and validates its filters: the dict
/// `coopnav simulate --json` prints. Ctrl+C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (scenario, design, runs=None, seed=1, max_runs=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    design: &Bound<'py, PyAny>,
    runs: Option<&Bound<'py, PyAny>>,
    seed: u64,
    max_runs: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let design = PyDesign::from_arg(py, scenario, design)?;
    let runs: coopnav::cli::RunsArg = match runs {
        None => coopnav::cli::RunsArg::Auto,
        Some(r) => r
            .str()?
            .to_string()
            .parse()
            .map_err(|e: String| error(format!("runs: {e}")))?,
    };
    let (runs, max_runs) =
        coopnav::cli::run_counts(runs, max_runs).map_err(|e| error(e.message))?;
    let s = &scenario.scenario;
    let settings = Settings {
        max_runs,
        ..Settings::new(s, runs, seed)
    };
    let cancel = CancelFlag::new();
    let stop = cancel.shared();
    let validation = run_interruptible(py, &cancel, || {
        validate(s, &design, &settings, &|_, _| {}, &stop)
    })?
    .map_err(|e| error(e.to_string()))?;
    let json =
        coopnav::cli::simulation_json(&validation, max_runs).map_err(|e| error(e.message))?;
    to_py(py, &json)
}
