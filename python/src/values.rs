//! Values crossing into Python: JSON values as dicts and lists, coopnav's errors as
//! [`CoopnavError`](crate::CoopnavError).

use coopnav::model::FileError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// `value` as Python objects: objects as dicts (keys in order), arrays as lists, numbers as
/// int or float (the same f64, so every float round-trips), null as None.
pub fn to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                // A serde_json number is an integer or an f64.
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, to_py(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// A file error as a `CoopnavError` whose message is the CLI's (`file:line:col: key ...:
/// what`), with `path`, `key`, `line` and `column` attributes.
pub fn file_error(py: Python<'_>, e: &FileError) -> PyErr {
    let err = crate::CoopnavError::new_err(e.to_string());
    let value = err.value(py);
    let (line, column) = match e.position {
        Some((l, c)) => (Some(l), Some(c)),
        None => (None, None),
    };
    // Setting attributes on a fresh exception instance cannot fail but for memory; the
    // message is what matters, so a failure here only loses the attributes.
    let _ = value.setattr("path", &e.path);
    let _ = value.setattr("key", &e.key);
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    err
}

/// A `CoopnavError` with `message` (no file behind it).
pub fn error(message: impl Into<String>) -> PyErr {
    crate::CoopnavError::new_err(message.into())
}
