//! What goes into the explorer's `update` ([`Event`]) and what comes out ([`Effect`]): the
//! event loop turns terminal input, worker snapshots and the reports of the background jobs
//! into events, and performs the effects (commands, threads, files).

use crate::model::{Design, Scenario};
use crate::simulate::{DesignVerdict, SimulationReport};
use crate::tui::export::{FileRequest, FileResult};
use crate::worker::{Command, Snapshot};
use crossterm::event::KeyEvent;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// What the event loop must do after an update.
// Effects are rare (one per key press at most), like the commands they carry.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Effect {
    /// Send this command to the worker.
    Send(Command),
    /// Simulate `design` on `scenario` in the background ([`SIMULATION_RUNS`] runs,
    /// [`SIMULATION_SEED`]), reporting through [`Event::SimulationProgress`] and
    /// [`Event::SimulationDone`] or [`Event::SimulationFailed`].
    ///
    /// [`SIMULATION_RUNS`]: super::SIMULATION_RUNS
    /// [`SIMULATION_SEED`]: super::SIMULATION_SEED
    Simulate {
        /// The design to simulate.
        design: Design,
        /// The scenario of the current snapshot.
        scenario: Arc<Scenario>,
    },
    /// Validate `designs` on `scenario` one after the other on one background thread
    /// (the same runs and seed), reporting through [`Event::FrontProgress`],
    /// [`Event::FrontVerdict`] and [`Event::FrontEnded`], all carrying `generation`; stop
    /// early when `cancel` is set.
    ValidateFront {
        /// Tags the events of this validation.
        generation: u64,
        /// The designs to validate, in order.
        designs: Vec<Design>,
        /// The scenario of the current snapshot.
        scenario: Arc<Scenario>,
        /// Set by the explorer to stop the validation.
        cancel: Arc<AtomicBool>,
    },
    /// Perform this file work of the export and report with [`Event::File`].
    File(FileRequest),
    /// Leave the explorer.
    Quit,
}

/// An input to `update`.
#[derive(Debug, Clone)]
pub enum Event {
    /// A key from the terminal.
    Key(KeyEvent),
    /// How the file work of an [`Effect::File`] went.
    File(FileResult),
    /// A snapshot from the worker.
    Snapshot(Box<Snapshot>),
    /// The worker's snapshot channel closed.
    WorkerGone,
    /// The running simulation has done `done` of `total` runs.
    SimulationProgress {
        /// Runs done.
        done: usize,
        /// Runs in all.
        total: usize,
    },
    /// The running simulation finished.
    SimulationDone(Box<SimulationReport>),
    /// The running simulation failed (a panic, or its thread ended without a report).
    SimulationFailed(String),
    /// The front validation `generation` has flown `done` of its `total` runs.
    FrontProgress {
        /// The validation reporting.
        generation: u64,
        /// Runs done, over all its designs.
        done: usize,
        /// Runs in all.
        total: usize,
    },
    /// The front validation `generation` has validated `design`.
    FrontVerdict {
        /// The validation reporting.
        generation: u64,
        /// The design validated.
        design: Box<Design>,
        /// Its verdict.
        verdict: Box<DesignVerdict>,
    },
    /// The front validation `generation` ended: finished or cancelled (`None`), or failed.
    FrontEnded {
        /// The validation reporting.
        generation: u64,
        /// What went wrong (a panic, the thread vanished), if anything.
        error: Option<String>,
    },
}
