//! The problem as data: scenarios, designs and archives, their file forms and validation.
//! No maths and no terminal here; the only I/O is reading a named file's text (through
//! [`crate::files::read_input`]).
//!
//! - [`scenario`]: the problem (dynamics, agents, sensor catalogue, baselines, options), by
//!   layer: types, file form, validation, ranges, conditioning, the shipped scenarios;
//! - [`design`]: one solution (the sensor configuration and a topology per baseline);
//! - [`archive_file`]: a front of designs with their objectives and the run's facts;
//! - [`fingerprint`]: the hash that keeps archives of different problems apart;
//! - [`location`]: errors that point at a file, a key and a line; [`text`]: numbers and names
//!   as shown to people.
//!
//! Every layer above reads the problem from here (model → eval → optimize/simulate → worker
//! → tui → cli). Where to add a key or a sensor type, and what follows in the other layers:
//! the [`scenario`] module documentation.

pub mod archive_file;
pub mod design;
pub mod fingerprint;
pub mod location;
pub mod scenario;
pub mod text;

pub use archive_file::{ArchiveFile, ArchivedSolution, RunInfo, SeedFront, objective_order};
pub use design::{Design, SensorConfig, Topology};
pub use location::FileError;
pub use scenario::{
    Algorithm, AnalysisOptions, Baseline, Criterion, Effort, Neighbourhood, Scenario, SensorKind,
};

/// Reads an input file's text ([`crate::files::read_input`]: a regular file of at most
/// [`crate::files::MAX_INPUT_BYTES`]), turning every failure into a [`FileError`].
pub fn read_text(path: &std::path::Path) -> Result<String, FileError> {
    crate::files::read_input(path, crate::files::MAX_INPUT_BYTES).map_err(|e| FileError {
        path: path.display().to_string(),
        key: String::new(),
        position: None,
        message: e.to_string(),
    })
}
