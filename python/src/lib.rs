//! coopnav from Python (`coopnav._core`, wrapped by the `coopnav` package): scenarios,
//! designs, evaluation, runs, archives and the Monte Carlo validation, as thin shells over
//! the coopnav library, as its CLI is. The rules (names, defaults, errors) are in
//! docs/python.md.

mod archive;
mod background;
mod design;
mod run;
mod scenario;
mod values;

use pyo3::prelude::*;

pyo3::create_exception!(
    _core,
    CoopnavError,
    pyo3::exceptions::PyValueError,
    "Bad input to coopnav: the message names the file, the key and the line and column, as \
     the CLI's does."
);

/// The compiled part of the `coopnav` package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CoopnavError", m.py().get_type::<CoopnavError>())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<design::PyDesign>()?;
    m.add_class::<archive::PyArchive>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::simulate, m)?)?;
    Ok(())
}
