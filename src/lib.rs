//! coopnav: offline design of the sensor configuration and integration architecture of a
//! multi-UAV cooperative navigation system. The model, file formats and JSON are specified in
//! `docs/spec.md` (cited in comments as "docs/spec.md §N", its sections 1 to 7); coopnav's own
//! choices are in `docs/model.md`.
//!
//! Layers, each depending only on those above it: [`model`] (the problem as data, file forms),
//! [`eval`] (covariance analysis and objectives), [`optimize`] (MOSA), [`worker`] (the optimizer
//! on a thread), [`simulate`] (Monte Carlo validation), [`files`] (safe writes), [`sync`] (locks, panics, cancellation), then the shells
//! [`cli`] and [`tui`].

pub mod cli;
pub mod eval;
pub mod files;
pub mod model;
pub mod optimize;
pub mod simulate;
pub mod sync;
pub mod tui;
pub mod worker;
