//! coopnav: offline design of the sensor configuration and integration architecture of a
//! multi-UAV cooperative navigation system. The model, file formats and JSON are specified in
//! `docs/spec.md` (cited in comments as "docs/spec.md §N", its sections 1 to 7); coopnav's own
//! choices are in `docs/model.md`.
//!
//! # Layers
//!
//! Each layer depends only on those above it; no arrow points back up.
//!
//! | layer | room for |
//! |---|---|
//! | [`model`] | the problem as data: scenarios, designs, archives, their files |
//! | [`eval`] | the covariance analysis of a design and its objectives (pure) |
//! | [`optimize`] | the search: encoding, moves, archive, annealing and NSGA-II |
//! | [`simulate`] | Monte Carlo validation: flying a design's real filters |
//! | [`worker`] | the optimizer on its own thread, commands in and snapshots out |
//! | [`tui`] | the terminal explorer (Elm style: state, keys as data, views) |
//! | [`cli`] | the `coopnav` commands, thin shells over the layers above |
//!
//! Beside them, used by every layer: [`files`] (safe, atomic writes) and [`sync`] (the lock
//! that survives poisoning, the text of a panic, the one `Cancelled`), and [`signals`] (the
//! names and exit statuses of the signals that end a command).
//!
//! # Where to add things
//!
//! - **A sensor type**: its scenario table and its levels in [`model`] (the scenario's
//!   sensors and the design's sensor configuration), its measurements in
//!   `eval::structure`, its linearisation in `eval::dynamics`, its genes in
//!   `optimize::encoding`, and its simulated reading in [`simulate`].
//! - **A panel of the explorer**: a render function in `tui::views`, the state it shows in
//!   `tui::app`, and its keys in `tui::keys`.
//! - **A pruning rule** (a design or a recursion rejected without its full analysis): in
//!   [`eval`], where the early exit of the feasibility check and the memo of covered failures
//!   live; a candidate the optimizer skips before analysing it is decided in [`optimize`].
//!   Each rule needs its proof in `docs/model.md` and must leave every output the same bits.

pub mod cli;
pub mod eval;
pub mod files;
pub mod model;
pub mod optimize;
pub mod signals;
pub mod simulate;
pub mod sync;
pub mod tui;
pub mod worker;
