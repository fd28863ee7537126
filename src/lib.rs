//! coopnav: offline design of the sensor configuration and integration architecture of a
//! multi-UAV cooperative navigation system (MODEL.md; choices in `docs/model.md`).
//!
//! Layers, each depending only on those above it: [`model`] (the problem as data, file forms),
//! [`eval`] (covariance analysis and objectives), [`optimize`] (MOSA), [`worker`] (the optimizer
//! on a thread), [`simulate`] (Monte Carlo validation), then the shells [`cli`] and [`tui`].

// Lints raised by code outside the explorer's rooms (eval::reference's epoch loop,
// model::design's raw file types, the worker contract's `Command::Restart`), allowed here until
// their owners address them; see the tui branch report.
#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::large_enum_variant
)]

pub mod cli;
pub mod eval;
pub mod model;
pub mod optimize;
pub mod simulate;
pub mod tui;
pub mod worker;
