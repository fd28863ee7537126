//! `coopnav.Design`: one design of a scenario (a design file, a solution of an archive, or a
//! decoded genome), validated against the scenario it came with.

use crate::scenario::PyScenario;
use crate::values::{error, file_error};
use coopnav::model::archive_file::design_or_solution_from_toml_str;
use coopnav::model::{Design, Scenario, read_text};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A design: sensor configuration and, per baseline, measurement and fusion topology.
#[pyclass(name = "Design", module = "coopnav", frozen)]
#[derive(Clone)]
pub struct PyDesign {
    pub design: Design,
    /// The scenario it was validated against.
    pub scenario: Arc<Scenario>,
    /// That scenario's fingerprint.
    pub fingerprint: Arc<str>,
}

impl PyDesign {
    /// The design checked against `target`: as it is when it was validated against the same
    /// scenario (by fingerprint), otherwise read again from its TOML under `target`, so that
    /// a design of another scenario is refused with the file format's message.
    pub fn for_scenario(&self, py: Python<'_>, target: &PyScenario) -> PyResult<Design> {
        if Arc::ptr_eq(&self.scenario, &target.scenario) || self.fingerprint == target.fingerprint {
            return Ok(self.design.clone());
        }
        let text = self.design.to_toml(&self.scenario, "");
        Design::from_toml_str(&text, "<design>", &target.scenario).map_err(|e| file_error(py, &e))
    }

    /// A design given to a function: a `Design`, or the path of a design file (or of an
    /// archive of one solution).
    pub fn from_arg(
        py: Python<'_>,
        scenario: &PyScenario,
        design: &Bound<'_, PyAny>,
    ) -> PyResult<Design> {
        if let Ok(d) = design.cast::<PyDesign>() {
            return d.get().for_scenario(py, scenario);
        }
        match design.extract::<PathBuf>() {
            Ok(path) => Ok(load(py, scenario, &path, None)?.design),
            Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(
                "a design is a coopnav.Design or the path of a design file (str or os.PathLike); \
                 for TOML text use coopnav.Design.from_toml(scenario, text)",
            )),
        }
    }
}

/// Reads design file `path` (or solution `index`, 1-based, of an archive) against `scenario`.
fn load(
    py: Python<'_>,
    scenario: &PyScenario,
    path: &std::path::Path,
    index: Option<usize>,
) -> PyResult<PyDesign> {
    let text = read_text(path).map_err(|e| file_error(py, &e))?;
    let shown = path.display().to_string();
    let design = design_or_solution_from_toml_str(&text, &shown, &scenario.scenario, index)
        .map_err(|e| file_error(py, &e))?;
    Ok(scenario.design(design))
}

#[pymethods]
impl PyDesign {
    /// Reads a design file, or solution `index` (1-based) of an archive file, of `scenario`.
    #[staticmethod]
    #[pyo3(signature = (scenario, path, index=None))]
    fn load(
        py: Python<'_>,
        scenario: &PyScenario,
        path: PathBuf,
        index: Option<usize>,
    ) -> PyResult<PyDesign> {
        load(py, scenario, &path, index)
    }

    /// Reads a design from the TOML text of a design file (docs/spec.md §2); `path` names it
    /// in error messages.
    #[staticmethod]
    #[pyo3(signature = (scenario, text, path="<string>"))]
    fn from_toml(
        py: Python<'_>,
        scenario: &PyScenario,
        text: &str,
        path: &str,
    ) -> PyResult<PyDesign> {
        let design = design_or_solution_from_toml_str(text, path, &scenario.scenario, None)
            .map_err(|e| file_error(py, &e))?;
        Ok(scenario.design(design))
    }

    /// The design as the TOML text of a design file, or written to `path` (atomically;
    /// an existing file is replaced only with `force`).
    #[pyo3(signature = (path=None, force=false))]
    fn to_toml(&self, path: Option<PathBuf>, force: bool) -> PyResult<Option<String>> {
        let text = self.design.to_toml(&self.scenario, "");
        match path {
            None => Ok(Some(text)),
            Some(p) => {
                coopnav::files::write_atomic(&p, &text, force).map_err(|e| error(e.to_string()))?;
                Ok(None)
            }
        }
    }

    /// The number of UAVs.
    #[getter]
    fn uavs(&self) -> usize {
        self.design.sc.n()
    }

    /// The sensor cost of the design.
    #[getter]
    fn sensor_cost(&self) -> f64 {
        self.design.sc.cost(&self.scenario)
    }

    fn __repr__(&self) -> String {
        format!(
            "<coopnav.Design of scenario `{}`, {} UAVs, sensor cost {}>",
            self.scenario.name,
            self.design.sc.n(),
            self.design.sc.cost(&self.scenario)
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyDesign>()
            .is_ok_and(|o| o.get().design == self.design && o.get().fingerprint == self.fingerprint)
    }
}
