//! `coopnav.Archive`: a front of designs with their objectives and, for a run, its `[run]`
//! table (docs/spec.md §7).

use crate::design::PyDesign;
use crate::scenario::PyScenario;
use crate::values::{error, file_error};
use coopnav::eval::Evaluator;
use coopnav::model::archive_file::archive_from_toml_str;
use coopnav::model::{ArchiveFile, ArchivedSolution, RunInfo, Scenario, read_text};
use coopnav::optimize::{Archive, hypervolume, reference_point};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A Pareto front of one scenario: designs and their objectives (sensor cost, communication,
/// computation), in the archive file's order.
#[pyclass(name = "Archive", module = "coopnav", frozen)]
pub struct PyArchive {
    scenario: Arc<Scenario>,
    fingerprint: Arc<str>,
    file: ArchiveFile,
}

impl PyArchive {
    /// The archive `file` of `scenario`.
    pub fn new(scenario: &PyScenario, file: ArchiveFile) -> Self {
        Self {
            scenario: Arc::clone(&scenario.scenario),
            fingerprint: Arc::clone(&scenario.fingerprint),
            file,
        }
    }

    fn design(&self, s: &ArchivedSolution) -> PyDesign {
        PyDesign {
            design: s.design.clone(),
            scenario: Arc::clone(&self.scenario),
            fingerprint: Arc::clone(&self.fingerprint),
        }
    }
}

#[pymethods]
impl PyArchive {
    /// Reads an archive file of `scenario` (every design validated against it; the objective
    /// values as stored).
    #[staticmethod]
    fn load(py: Python<'_>, scenario: &PyScenario, path: PathBuf) -> PyResult<PyArchive> {
        let text = read_text(&path).map_err(|e| file_error(py, &e))?;
        let file = archive_from_toml_str(&text, &path.display().to_string(), &scenario.scenario)
            .map_err(|e| file_error(py, &e))?;
        Ok(PyArchive::new(scenario, file))
    }

    /// The objectives, one row per solution: sensor cost, communication, computation
    /// (a NumPy array of shape (len, 3)).
    #[getter]
    fn objectives<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let rows: Vec<[f64; 3]> = self.file.solutions.iter().map(|s| s.objectives()).collect();
        let array = py.import("numpy")?.getattr("array")?.call1((rows,))?;
        array.call_method1("reshape", (rows_len(&self.file), 3))
    }

    /// The designs, in the order of `objectives`.
    #[getter]
    fn designs(&self) -> Vec<PyDesign> {
        self.file.solutions.iter().map(|s| self.design(s)).collect()
    }

    /// The run's facts (the `[run]` table) as a dict, or None for an archive without one.
    #[getter]
    fn run_info<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(run) = &self.file.run else {
            return Ok(None);
        };
        let json = serde_json::json!({
            "fingerprint": run.fingerprint,
            "complete": run.complete,
            "seed": run.seed,
            "evaluations": run.evaluations,
            "elapsed_s": run.elapsed_s,
            "hypervolume": run.hypervolume,
            "reference_point": run.reference_point,
            "convergence": run.convergence.as_ref().map(|c| c.0.clone()),
        });
        crate::values::to_py(py, &json).map(Some)
    }

    /// The hypervolume of the front against `reference_point` (default: the run's, else
    /// coopnav's own for the scenario).
    #[pyo3(signature = (reference_point=None))]
    fn hypervolume(&self, reference_point: Option<[f64; 3]>) -> PyResult<f64> {
        let rp = match reference_point {
            Some(p) => {
                coopnav::cli::check_reference_point(p).map_err(error)?;
                p
            }
            None => self.reference(),
        };
        let points: Vec<[f64; 3]> = self.file.solutions.iter().map(|s| s.objectives()).collect();
        Ok(hypervolume(&points, rp))
    }

    /// The archive file's text (docs/spec.md §7), or written to `path` (atomically; an
    /// existing file is replaced only with `force`).
    #[pyo3(signature = (path=None, force=false))]
    fn to_toml(&self, path: Option<PathBuf>, force: bool) -> PyResult<Option<String>> {
        let text = self.file.to_toml(&self.scenario);
        match path {
            None => Ok(Some(text)),
            Some(p) => {
                coopnav::files::write_atomic(&p, &text, force).map_err(|e| error(e.to_string()))?;
                Ok(None)
            }
        }
    }

    /// The non-dominated union of this archive and `other` (of the same scenario, by
    /// fingerprint), every solution re-evaluated on the way in as `coopnav merge` does;
    /// ties go to this archive.
    fn merge(&self, py: Python<'_>, other: &PyArchive) -> PyResult<PyArchive> {
        if other.fingerprint != self.fingerprint {
            return Err(error(format!(
                "cannot merge archives of different scenarios (fingerprints {} and {})",
                self.fingerprint, other.fingerprint
            )));
        }
        let scenario = &self.scenario;
        let (file, evaluations) = py.detach(|| {
            let mut evaluator = Evaluator::new(scenario);
            let mut front: Archive<ArchivedSolution> = Archive::new();
            let mut evaluations = 0;
            for s in self.file.solutions.iter().chain(&other.file.solutions) {
                let e = evaluator.evaluate(&s.design);
                evaluations += 1;
                let solution = ArchivedSolution::new(s.design.clone(), e.objectives());
                front.insert(e.objectives(), e.feasible(), solution);
            }
            let solutions = front.members().iter().map(|m| m.item.clone()).collect();
            (
                ArchiveFile::from_front(scenario, solutions, None),
                evaluations,
            )
        });
        let rp = self.reference();
        let points: Vec<[f64; 3]> = file.solutions.iter().map(|s| s.objectives()).collect();
        let run = RunInfo {
            fingerprint: self.fingerprint.to_string(),
            complete: [&self.file, &other.file]
                .iter()
                .all(|f| f.run.as_ref().is_some_and(|r| r.complete)),
            evaluations,
            hypervolume: hypervolume(&points, rp),
            reference_point: rp,
            margin: scenario.analysis.margin_note(),
            ..RunInfo::default()
        };
        Ok(PyArchive {
            scenario: Arc::clone(scenario),
            fingerprint: Arc::clone(&self.fingerprint),
            file: ArchiveFile {
                run: Some(run),
                ..file
            },
        })
    }

    fn __len__(&self) -> usize {
        self.file.solutions.len()
    }

    fn __getitem__(&self, index: isize) -> PyResult<PyDesign> {
        let n = self.file.solutions.len() as isize;
        let k = if index < 0 { index + n } else { index };
        if (0..n).contains(&k) {
            Ok(self.design(&self.file.solutions[k as usize]))
        } else {
            Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "archive index {index} out of range ({n} solutions)"
            )))
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "<coopnav.Archive of scenario `{}`: {} solutions, hypervolume {}>",
            self.scenario.name,
            self.file.solutions.len(),
            hypervolume(
                &self
                    .file
                    .solutions
                    .iter()
                    .map(|s| s.objectives())
                    .collect::<Vec<_>>(),
                self.reference()
            )
        )
    }
}

impl PyArchive {
    /// The run's reference point, else coopnav's own for the scenario.
    fn reference(&self) -> [f64; 3] {
        self.file
            .run
            .as_ref()
            .map_or_else(|| reference_point(&self.scenario), |r| r.reference_point)
    }
}

/// The number of rows of the objectives array.
fn rows_len(file: &ArchiveFile) -> usize {
    file.solutions.len()
}
