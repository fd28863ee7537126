//! The explorer's state and its `update`: plain Rust, no I/O, unit-tested.
//!
//! [`App`] holds three concerns apart: the [`ArchiveView`] (what the run found and the user's
//! place in it: selection, table order, filter, pin), the [`ViewOptions`] (how it is shown:
//! projection, sort key, baseline, pane) and the [`Jobs`] (the Monte Carlo work in the
//! background and its verdicts); beside them the open [`Popup`] and the hint line's [`Status`].
//! [`App::update`] takes an [`Event`] and returns the [`Effect`]s the event loop performs
//! (worker commands, background threads, files), so nothing here touches the terminal, the
//! file system or a thread.
//!
//! Where to add things:
//! - a key: an `Action` and its binding in `tui/keys.rs`, then its handler in `actions.rs`;
//! - a popup: a [`Popup`] variant, its key handler in `popups.rs`, its view in
//!   `tui/views/popups.rs`;
//! - a background job: its effect and events in `events.rs`, its state in `jobs.rs`, its
//!   thread in `tui/mod.rs`.

mod actions;
mod archive_view;
mod events;
mod jobs;
mod options;
mod popups;
mod restart;
#[cfg(test)]
pub(crate) mod tests;

pub use archive_view::{ArchiveView, Pinned, worst_ratio};
pub use events::{Effect, Event};
pub use jobs::{Jobs, Simulation, SimulationSubject};
pub use options::{Pane, SortKey, TopologyView, ViewOptions};
pub use popups::{Popup, TextPrompt};
pub use restart::RestartPrompt;

use crate::model::Scenario;
use crate::simulate::DesignVerdict;
use crate::worker::{Command, RunState, Snapshot};
use crossterm::event::KeyEventKind;
use std::path::PathBuf;
use std::sync::Arc;

/// Monte Carlo runs per baseline of the `m` simulation, and the first batch of each design
/// validated by `v`.
pub const SIMULATION_RUNS: usize = 100;
/// The cap of `v`'s batches (`simulate --runs auto`'s default `--max-runs`).
pub const SIMULATION_MAX_RUNS: usize = 3200;
/// The seed of the `m` simulation and of `v`.
pub const SIMULATION_SEED: u64 = 1;

/// The three 2-D projections of the objective space: (x objective, y objective), indices into
/// (sensor cost, communication, computation).
pub const PROJECTIONS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Objective names with units, for axes and headers.
pub const OBJECTIVE_NAMES: [&str; 3] = [
    "sensor cost (units)",
    "communication (items/epoch)",
    "computation (ops/epoch)",
];

/// How many hypervolume values the header's sparkline keeps.
pub const HV_HISTORY: usize = 64;

/// A one-line message for the hint line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// What it says.
    pub text: String,
    /// It reports a failure (shown in red).
    pub error: bool,
}

impl Status {
    /// A message that reports something done or under way.
    pub fn info(text: impl Into<String>) -> Self {
        Status {
            text: text.into(),
            error: false,
        }
    }

    /// A message that reports a failure.
    pub fn error(text: impl Into<String>) -> Self {
        Status {
            text: text.into(),
            error: true,
        }
    }
}

/// The explorer's state.
#[derive(Debug, Clone)]
pub struct App {
    /// The archive shown and the user's place in it.
    pub archive: ArchiveView,
    /// How the archive is shown.
    pub options: ViewOptions,
    /// The Monte Carlo work in the background and its verdicts.
    pub jobs: Jobs,
    /// The open popup.
    pub popup: Popup,
    /// The hint line's message.
    pub status: Option<Status>,
    /// Where exports go.
    pub export_dir: PathBuf,
    /// The seed of the run and of the next cold restart.
    pub seed: u64,
    /// Pause was asked (shown until the worker confirms).
    pub pause_requested: bool,
}

/// The effects of quitting: stop the worker, leave.
fn quit() -> Vec<Effect> {
    vec![Effect::Send(Command::Stop), Effect::Quit]
}

impl App {
    /// A fresh explorer for `scenario`, before any snapshot.
    pub fn new(scenario: Scenario, export_dir: PathBuf, dot_marker: bool) -> Self {
        let seed = scenario.optimizer.seed;
        // The time cursor starts where the first requirement is checked.
        let epoch = scenario.first_window_epoch();
        App {
            archive: ArchiveView::new(scenario),
            options: ViewOptions::new(dot_marker, epoch),
            jobs: Jobs::default(),
            popup: Popup::None,
            status: None,
            export_dir,
            seed,
            pause_requested: false,
        }
    }

    /// The Monte Carlo verdict on archive member `k`, if it was validated.
    pub fn verdict(&self, k: usize) -> Option<&DesignVerdict> {
        self.archive
            .members
            .get(k)
            .and_then(|m| self.jobs.verdicts.get(&m.design))
    }

    /// Stops the background front validation, if one runs (on leaving the explorer).
    pub fn stop_background(&mut self) {
        self.jobs.front.stop();
    }

    /// Shows `text` on the hint line.
    fn say(&mut self, text: impl Into<String>) {
        self.status = Some(Status::info(text));
    }

    /// Shows the failure `text` on the hint line.
    fn warn(&mut self, text: impl Into<String>) {
        self.status = Some(Status::error(text));
    }

    /// Applies one event; returns what the event loop must do (commands for the worker,
    /// threads to start, files to write, quit).
    pub fn update(&mut self, event: Event) -> Vec<Effect> {
        match event {
            Event::Key(key) if key.kind == KeyEventKind::Press => return self.key(key),
            Event::Key(_) => {}
            Event::File(result) => self.file_done(result),
            Event::Snapshot(s) => self.apply_snapshot(*s),
            Event::WorkerGone => self.worker_gone(),
            Event::SimulationProgress { done, total } => {
                self.jobs.simulation_progress(done, total);
            }
            Event::SimulationDone(report) => {
                let ended = self.jobs.simulation_done(report, &self.archive.scenario);
                self.simulation_ended(ended);
            }
            Event::SimulationFailed(message) => {
                let ended = self
                    .jobs
                    .finish_simulation(|subject| Simulation::Failed { subject, message });
                self.simulation_ended(ended);
            }
            Event::FrontProgress {
                generation,
                done,
                total,
            } => self.jobs.front_progress(generation, done, total),
            Event::FrontVerdict {
                generation,
                design,
                verdict,
            } => self.jobs.front_verdict(generation, *design, *verdict),
            Event::FrontEnded { generation, error } => self.end_front(generation, error),
        }
        Vec::new()
    }

    fn worker_gone(&mut self) {
        let reported = matches!(
            self.archive.state(),
            Some(RunState::Finished | RunState::Failed(_) | RunState::Infeasible(_))
        );
        if !reported {
            self.warn("the optimizer thread ended without a final report");
        }
    }

    /// A simulation report arrived; when it `ended` the running simulation, shows the panel
    /// unless another popup is open.
    fn simulation_ended(&mut self, ended: bool) {
        if !ended {
            return;
        }
        if self.popup == Popup::None {
            self.popup = Popup::Simulation;
        } else if !matches!(self.popup, Popup::Simulation) {
            self.say("Monte Carlo simulation finished");
        }
    }

    /// The front validation `generation` ended (events of a cancelled one are ignored).
    fn end_front(&mut self, generation: u64, error: Option<String>) {
        let Some(complete) = self.jobs.end_front(generation) else {
            return;
        };
        self.status = Some(match error {
            Some(e) => Status::error(format!("front validation failed: {e}")),
            None if complete => Status::info(self.jobs.front_summary(&self.archive.members)),
            None => {
                Status::info("front validation ended early; the verdicts that arrived are kept")
            }
        });
    }

    fn apply_snapshot(&mut self, s: Snapshot) {
        let previous = self.archive.selected_member().cloned();
        let previous_number = self.archive.selected.map(|k| self.archive.number(k));
        let scenario = &self.archive.scenario;
        if !Arc::ptr_eq(scenario, &s.scenario)
            && !same_problem(scenario, &s.scenario)
            && self.jobs.scenario_changed()
        {
            self.say("the scenario changed: Monte Carlo verdicts dropped (v validates again)");
        }
        if !matches!(s.state, RunState::Running) {
            self.pause_requested = false;
        }
        self.archive.receive(s);
        let baselines = self.archive.scenario.baselines.len();
        self.options.baseline = self.options.baseline.min(baselines.saturating_sub(1));
        self.archive.sort_order(self.options.sort);
        let left = self.archive.reselect(previous, previous_number);
        // Said unless another message is showing (the user's action comes first).
        if let (Some(text), None) = (left, &self.status) {
            self.say(text);
        }
    }
}

/// Whether two scenarios pose the same problem: they differ at most in their `[optimizer]`
/// (a restart at another effort), so every Monte Carlo verdict stays valid.
fn same_problem(a: &Scenario, b: &Scenario) -> bool {
    if a.optimizer == b.optimizer {
        return a == b;
    }
    let mut b = b.clone();
    b.optimizer = a.optimizer.clone();
    *a == b
}
