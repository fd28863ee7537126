//! The explorer's state and its `update`: plain Rust, no terminal I/O, unit-tested.

use super::editor::Editor;
use super::export::{ExportPrompt, PromptOutcome};
use super::front::{Numbering, TableFilter, knee};
use super::keys::{Action, Direction, action_for, is_ctrl_c, typed_char};
use super::validation::{FrontRun, FrontValidation, Verdicts};
use crate::model::{Design, Scenario};
use crate::simulate::{DesignVerdict, SimulationReport};
use crate::worker::{ArchiveMember, Command, RunState, Snapshot};
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Monte Carlo runs per baseline of the `m` simulation and of each design validated by `v`.
pub const SIMULATION_RUNS: usize = 100;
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

/// The table's sort key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SortKey {
    /// Sensor cost, ascending.
    SensorCost,
    /// Weighted communication cost, ascending.
    Communication,
    /// Weighted computation complexity, ascending.
    Computation,
    /// Largest worst ratio over the baselines (least margin first).
    WorstRatio,
}

impl SortKey {
    /// The next key in the cycle.
    pub fn next(self) -> Self {
        match self {
            SortKey::SensorCost => SortKey::Communication,
            SortKey::Communication => SortKey::Computation,
            SortKey::Computation => SortKey::WorstRatio,
            SortKey::WorstRatio => SortKey::SensorCost,
        }
    }

    /// Short name for the table title.
    pub fn name(self) -> &'static str {
        match self {
            SortKey::SensorCost => "sensor cost",
            SortKey::Communication => "communication",
            SortKey::Computation => "computation",
            SortKey::WorstRatio => "worst ratio",
        }
    }

    fn value(self, m: &ArchiveMember) -> f64 {
        match self {
            SortKey::SensorCost => m.evaluation.sensor_cost,
            SortKey::Communication => m.evaluation.communication_cost,
            SortKey::Computation => m.evaluation.computation_complexity,
            SortKey::WorstRatio => worst_ratio(m),
        }
    }
}

/// The largest worst ratio of a member over its baselines.
pub fn worst_ratio(m: &ArchiveMember) -> f64 {
    m.evaluation
        .baselines
        .iter()
        .map(|b| b.worst_ratio)
        .fold(0.0, f64::max)
}

/// The detail pane: beside the Pareto plot below 120×36 (every pane), under \[Details\] from
/// 120×36 on (SC+MT, FT, Topology; the table and details are always shown there).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pane {
    /// The archive table.
    Archive,
    /// The selected design's objectives and margins, or its comparison with the pinned one.
    Details,
    /// The SC and MT panels.
    Design,
    /// The FT panel with the baseline's class, costs and ratios.
    Baseline,
    /// The topology drawing.
    Topology,
}

impl Pane {
    /// Every pane, in Tab order.
    pub const ALL: [Pane; 5] = [
        Pane::Archive,
        Pane::Details,
        Pane::Design,
        Pane::Baseline,
        Pane::Topology,
    ];
    /// The panes of the wide layout's switched area, in Tab order.
    pub const WIDE: [Pane; 3] = [Pane::Design, Pane::Baseline, Pane::Topology];

    /// The tab title.
    pub fn title(self) -> &'static str {
        match self {
            Pane::Archive => "Archive",
            Pane::Details => "Details",
            Pane::Design => "SC+MT",
            Pane::Baseline => "FT",
            Pane::Topology => "Topo",
        }
    }
}

/// The open popup, if any.
#[derive(Debug, Clone, PartialEq)]
pub enum Popup {
    /// No popup.
    None,
    /// The help.
    Help,
    /// The requirements-and-weights editor.
    Editor(Editor),
    /// The export prompt.
    Export(ExportPrompt),
    /// The [Monte Carlo] panel: the state of [`App::simulation`].
    Simulation,
    /// The table filter prompt: the text typed and the last error.
    Filter(String, Option<String>),
    /// The restart question: the seed text typed for a cold restart and the last error.
    Restart(String, Option<String>),
}

/// What \[Topology\] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopologyView {
    /// Every measurement.
    All,
    /// UWB ranges only.
    Uwb,
    /// Vision bearings only.
    Vision,
    /// A list of filters and measurements instead of the drawing.
    List,
}

impl TopologyView {
    /// The next view in the cycle.
    pub fn next(self) -> Self {
        match self {
            TopologyView::All => TopologyView::Uwb,
            TopologyView::Uwb => TopologyView::Vision,
            TopologyView::Vision => TopologyView::List,
            TopologyView::List => TopologyView::All,
        }
    }

    /// Its name, for the panel title.
    pub fn name(self) -> &'static str {
        match self {
            TopologyView::All => "all",
            TopologyView::Uwb => "UWB",
            TopologyView::Vision => "vision",
            TopologyView::List => "list",
        }
    }
}

/// How many hypervolume values the header's sparkline keeps.
pub const HV_HISTORY: usize = 64;

/// The design a Monte Carlo simulation is for.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSubject {
    /// The design simulated.
    pub design: Design,
    /// Its objectives (sensor cost, communication, computation), to label the result.
    pub objectives: [f64; 3],
    /// The scenario it is simulated on (its verdict is remembered only while it is current).
    pub scenario: Arc<Scenario>,
}

/// The Monte Carlo validation started with `m` (one at a time).
#[derive(Debug, Clone, PartialEq)]
pub enum Simulation {
    /// None started yet.
    None,
    /// Running in the background: runs done of the total (runs × baselines).
    Running {
        /// The design simulated.
        subject: SimulationSubject,
        /// Runs done.
        done: usize,
        /// Runs in all.
        total: usize,
    },
    /// Finished.
    Done {
        /// The design simulated.
        subject: SimulationSubject,
        /// The validation.
        report: Box<SimulationReport>,
    },
    /// The simulation panicked or its thread vanished.
    Failed {
        /// The design simulated.
        subject: SimulationSubject,
        /// What went wrong.
        message: String,
    },
}

impl Simulation {
    /// The design simulated, if any.
    pub fn subject(&self) -> Option<&SimulationSubject> {
        match self {
            Simulation::None => None,
            Simulation::Running { subject, .. }
            | Simulation::Done { subject, .. }
            | Simulation::Failed { subject, .. } => Some(subject),
        }
    }
}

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
    Simulate {
        /// The design to simulate.
        design: Design,
        /// The scenario of the current snapshot.
        scenario: Arc<Scenario>,
    },
    /// Validate `designs` on `scenario` one after the other on one background thread
    /// ([`SIMULATION_RUNS`] runs, [`SIMULATION_SEED`]), reporting through
    /// [`Event::FrontProgress`], [`Event::FrontVerdict`] and [`Event::FrontEnded`], all
    /// carrying `generation`; stop early when `cancel` is set.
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
    /// Leave the explorer.
    Quit,
}

/// An input to `update`.
#[derive(Debug, Clone)]
pub enum Event {
    /// A key from the terminal.
    Key(KeyEvent),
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

/// The explorer's state.
#[derive(Debug, Clone)]
pub struct App {
    /// The scenario of the run shown.
    pub scenario: Arc<Scenario>,
    /// The latest snapshot.
    pub snapshot: Option<Snapshot>,
    /// The archive shown (the latest snapshot's).
    pub archive: Arc<Vec<ArchiveMember>>,
    /// Archive indices in the table's order.
    pub order: Vec<usize>,
    /// The selected archive index.
    pub selected: Option<usize>,
    /// The projection shown (index into [`PROJECTIONS`]).
    pub projection: usize,
    /// The table's sort key.
    pub sort: SortKey,
    /// The baseline shown.
    pub baseline: usize,
    /// The detail pane shown below 120×36.
    pub pane: Pane,
    /// The open popup.
    pub popup: Popup,
    /// A one-line message for the status line: text and whether it is an error.
    pub message: Option<(String, bool)>,
    /// Where exports go.
    pub export_dir: PathBuf,
    /// Draw plots with plain dots instead of Braille.
    pub dot_marker: bool,
    /// Pause was asked (shown until the worker confirms).
    pub pause_requested: bool,
    /// The Monte Carlo validation started with `m`.
    pub simulation: Simulation,
    /// The stable design number of each archive member (same order as `archive`).
    pub ids: Vec<u64>,
    numbering: Numbering,
    /// The pinned design A: its number and a copy (kept when it leaves the archive).
    pub pinned: Option<(u64, ArchiveMember)>,
    /// The table filter (the plot still shows every design).
    pub filter: Option<TableFilter>,
    /// The knee of the front (archive index).
    pub knee: Option<usize>,
    /// The seed of the run and of the next cold restart.
    pub seed: u64,
    /// The hypervolume after each change (latest last, at most [`HV_HISTORY`]).
    pub hv_history: Vec<f64>,
    /// The terminal is at least 120×36 (set by the event loop from the frame size).
    pub wide: bool,
    /// Scroll offset (rows) of the help and Monte Carlo popups.
    pub scroll: u16,
    /// What \[Topology\] draws.
    pub topology_view: TopologyView,
    /// The one filter (host UAV index) \[Topology\] shows, or every filter.
    pub topology_filter: Option<usize>,
    /// The archive file the explorer was opened on (`--archive`).
    pub opened: Option<PathBuf>,
    /// The Monte Carlo verdicts on designs, for the current scenario (from `m` and `v`).
    pub verdicts: Verdicts,
    /// The background validation of the front (`v`).
    pub front: FrontValidation,
    /// The generation of the last front validation started.
    front_generation: u64,
}

impl App {
    /// A fresh explorer for `scenario`, before any snapshot.
    pub fn new(scenario: Scenario, export_dir: PathBuf, dot_marker: bool) -> Self {
        let scenario_seed = scenario.optimizer.seed;
        App {
            scenario: Arc::new(scenario),
            snapshot: None,
            archive: Arc::new(Vec::new()),
            order: Vec::new(),
            selected: None,
            projection: 0,
            sort: SortKey::SensorCost,
            baseline: 0,
            pane: Pane::Archive,
            popup: Popup::None,
            message: None,
            export_dir,
            dot_marker,
            pause_requested: false,
            simulation: Simulation::None,
            ids: Vec::new(),
            numbering: Numbering::default(),
            pinned: None,
            filter: None,
            knee: None,
            seed: scenario_seed,
            hv_history: Vec::new(),
            wide: false,
            scroll: 0,
            topology_view: TopologyView::All,
            topology_filter: None,
            opened: None,
            verdicts: Verdicts::default(),
            front: FrontValidation::Idle,
            front_generation: 0,
        }
    }

    /// The Monte Carlo verdict on archive member `k`, if it was validated.
    pub fn verdict(&self, k: usize) -> Option<&DesignVerdict> {
        self.archive
            .get(k)
            .and_then(|m| self.verdicts.get(&m.design))
    }

    /// Stops the background front validation, if one runs (on leaving the explorer).
    pub fn stop_background(&mut self) {
        self.front.stop();
    }

    /// The stable number of archive member `k`.
    pub fn number(&self, k: usize) -> u64 {
        self.ids.get(k).copied().unwrap_or(0)
    }

    /// The pinned design's archive index, when it is still in the archive.
    pub fn pinned_index(&self) -> Option<usize> {
        let (_, p) = self.pinned.as_ref()?;
        self.archive.iter().position(|m| m.design == p.design)
    }

    /// The selected member.
    pub fn selected_member(&self) -> Option<&ArchiveMember> {
        self.selected.and_then(|k| self.archive.get(k))
    }

    /// The run state of the latest snapshot.
    pub fn state(&self) -> Option<&RunState> {
        self.snapshot.as_ref().map(|s| &s.state)
    }

    /// Applies one event; returns what the event loop must do (commands for the worker, quit).
    pub fn update(&mut self, event: Event) -> Vec<Effect> {
        match event {
            Event::Snapshot(s) => {
                self.apply_snapshot(*s);
                Vec::new()
            }
            Event::WorkerGone => {
                let reported = matches!(
                    self.state(),
                    Some(RunState::Finished | RunState::Failed(_) | RunState::Infeasible(_))
                );
                if !reported {
                    self.message = Some((
                        "the optimizer thread ended without a final report".to_string(),
                        true,
                    ));
                }
                Vec::new()
            }
            Event::SimulationProgress { done, total } => {
                if let Simulation::Running {
                    done: d, total: t, ..
                } = &mut self.simulation
                {
                    (*d, *t) = (done, total);
                }
                Vec::new()
            }
            Event::SimulationDone(report) => {
                if let Simulation::Running { subject, .. } = &self.simulation
                    && (Arc::ptr_eq(&subject.scenario, &self.scenario)
                        || *subject.scenario == *self.scenario)
                {
                    self.verdicts
                        .insert(subject.design.clone(), DesignVerdict::from(&*report));
                }
                self.finish_simulation(|subject| Simulation::Done { subject, report });
                Vec::new()
            }
            Event::FrontProgress {
                generation,
                done,
                total,
            } => {
                if let FrontValidation::Running(r) = &mut self.front
                    && r.generation == generation
                {
                    (r.done, r.total) = (done, total);
                }
                Vec::new()
            }
            Event::FrontVerdict {
                generation,
                design,
                verdict,
            } => {
                if let FrontValidation::Running(r) = &mut self.front
                    && r.generation == generation
                {
                    r.validated += 1;
                    self.verdicts.insert(*design, *verdict);
                }
                Vec::new()
            }
            Event::FrontEnded { generation, error } => {
                self.end_front(generation, error);
                Vec::new()
            }
            Event::SimulationFailed(message) => {
                self.finish_simulation(|subject| Simulation::Failed { subject, message });
                Vec::new()
            }
            Event::Key(key) if key.kind == KeyEventKind::Press => self.key(key),
            Event::Key(_) => Vec::new(),
        }
    }

    /// Ends the running simulation (other states ignore late reports) and shows the panel
    /// unless another popup is open.
    fn finish_simulation(&mut self, end: impl FnOnce(SimulationSubject) -> Simulation) {
        let Simulation::Running { subject, .. } = &self.simulation else {
            return;
        };
        self.simulation = end(subject.clone());
        if self.popup == Popup::None {
            self.popup = Popup::Simulation;
        } else if !matches!(self.popup, Popup::Simulation) {
            self.message = Some(("Monte Carlo simulation finished".to_string(), false));
        }
    }

    /// `m`: starts a simulation of the selected design, or shows the panel (running: ignored
    /// with a message; finished for the selected design: the result again, no new run).
    fn start_simulation(&mut self) -> Vec<Effect> {
        if matches!(self.simulation, Simulation::Running { .. }) {
            self.message = Some((
                "a Monte Carlo simulation is already running".to_string(),
                false,
            ));
            self.popup = Popup::Simulation;
            return Vec::new();
        }
        let Some(member) = self.selected_member().cloned() else {
            self.message = Some(("nothing to simulate yet".to_string(), true));
            return Vec::new();
        };
        self.popup = Popup::Simulation;
        if let Simulation::Done { subject, .. } = &self.simulation
            && subject.design == member.design
        {
            return Vec::new();
        }
        let subject = SimulationSubject {
            objectives: member.evaluation.objectives(),
            design: member.design,
            scenario: Arc::clone(&self.scenario),
        };
        let design = subject.design.clone();
        self.simulation = Simulation::Running {
            subject,
            done: 0,
            total: SIMULATION_RUNS * self.scenario.baselines.len(),
        };
        vec![Effect::Simulate {
            design,
            scenario: Arc::clone(&self.scenario),
        }]
    }

    /// `v`: validates, in the background, every design of the front without a verdict yet;
    /// `v` while it runs cancels it (the verdicts that arrived are kept).
    fn toggle_front_validation(&mut self) -> Vec<Effect> {
        if let FrontValidation::Running(r) = &self.front {
            let validated = r.validated;
            self.front.stop();
            self.message = Some((
                format!(
                    "front validation cancelled; the {validated} verdicts that arrived are kept"
                ),
                false,
            ));
            return Vec::new();
        }
        if self.archive.is_empty() {
            self.message = Some(("nothing to validate yet".to_string(), true));
            return Vec::new();
        }
        let designs: Vec<Design> = self
            .archive
            .iter()
            .filter(|m| self.verdicts.get(&m.design).is_none())
            .map(|m| m.design.clone())
            .collect();
        if designs.is_empty() {
            self.message = Some((self.front_summary(), false));
            return Vec::new();
        }
        self.front_generation += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        self.front = FrontValidation::Running(FrontRun {
            generation: self.front_generation,
            designs: designs.len(),
            validated: 0,
            done: 0,
            total: designs.len() * self.scenario.baselines.len() * SIMULATION_RUNS,
            cancel: Arc::clone(&cancel),
        });
        self.message = Some((
            format!(
                "validating {} designs in the background ({SIMULATION_RUNS} runs each); v cancels",
                designs.len()
            ),
            false,
        ));
        vec![Effect::ValidateFront {
            generation: self.front_generation,
            designs,
            scenario: Arc::clone(&self.scenario),
            cancel,
        }]
    }

    /// How many designs of the archive meet their requirements in simulation, of those
    /// validated (for the hint line).
    pub fn front_summary(&self) -> String {
        let known: Vec<&DesignVerdict> = (0..self.archive.len())
            .filter_map(|k| self.verdict(k))
            .collect();
        let met = known.iter().filter(|v| v.requirement_met).count();
        // At most 76 characters up to 3-digit counts: the hint line of an 80-column terminal.
        format!(
            "{met} of {} validated designs meet their requirements in simulation ({SIMULATION_RUNS} runs)",
            known.len()
        )
    }

    /// The front validation `generation` ended (events of a cancelled one are ignored).
    fn end_front(&mut self, generation: u64, error: Option<String>) {
        let Some(r) = self.front.running() else {
            return;
        };
        if r.generation != generation {
            return;
        }
        let complete = r.validated == r.designs;
        self.front = FrontValidation::Idle;
        self.message = Some(match error {
            Some(e) => (format!("front validation failed: {e}"), true),
            None if complete => (self.front_summary(), false),
            None => (
                "front validation ended early; the verdicts that arrived are kept".to_string(),
                false,
            ),
        });
    }

    fn apply_snapshot(&mut self, s: Snapshot) {
        let previous = self.selected_member().cloned();
        let previous_number = self.selected.map(|k| self.number(k));
        if !Arc::ptr_eq(&self.scenario, &s.scenario) && *self.scenario != *s.scenario {
            // Edited requirements or weights: the verdicts were for the old scenario.
            let stopped = self.front.stop();
            if stopped || !self.verdicts.is_empty() {
                self.message = Some((
                    "the scenario changed: Monte Carlo verdicts dropped (v validates again)"
                        .to_string(),
                    false,
                ));
            }
            self.verdicts.clear();
        }
        self.scenario = Arc::clone(&s.scenario);
        if !Arc::ptr_eq(&self.archive, &s.archive) {
            self.archive = Arc::clone(&s.archive);
            let numbering = &mut self.numbering;
            self.ids = self.archive.iter().map(|m| numbering.number(m)).collect();
            self.knee = knee(&self.archive);
        }
        if self.hv_history.last() != Some(&s.hypervolume) && s.hypervolume > 0.0 {
            self.hv_history.push(s.hypervolume);
            if self.hv_history.len() > HV_HISTORY {
                self.hv_history.remove(0);
            }
        }
        if !matches!(s.state, RunState::Running) {
            self.pause_requested = false;
        }
        self.snapshot = Some(s);
        self.baseline = self
            .baseline
            .min(self.scenario.baselines.len().saturating_sub(1));
        self.sort_order();
        self.selected = match previous {
            _ if self.archive.is_empty() => None,
            None => self.order.first().copied().or(Some(0)),
            Some(p) => match self.archive.iter().position(|m| m.design == p.design) {
                Some(k) => Some(k),
                None => {
                    let k = self.nearest_to(&p.evaluation.objectives());
                    // Said unless another message is showing (the user's action comes first).
                    if let (Some(k), Some(n), None) = (k, previous_number, &self.message) {
                        self.message = Some((
                            format!(
                                "design #{n} left the archive (dominated); selected #{}, the nearest",
                                self.number(k)
                            ),
                            false,
                        ));
                    }
                    k
                }
            },
        };
    }

    fn nearest_to(&self, o: &[f64; 3]) -> Option<usize> {
        let scale = self.scales();
        self.archive
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let p = m.evaluation.objectives();
                let d: f64 = (0..3).map(|i| ((p[i] - o[i]) / scale[i]).powi(2)).sum();
                (k, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }

    /// The spread of each objective over the archive (1 when flat), for distances.
    fn scales(&self) -> [f64; 3] {
        let mut s = [1.0; 3];
        for (i, scale) in s.iter_mut().enumerate() {
            let (lo, hi) = self
                .archive
                .iter()
                .map(|m| m.evaluation.objectives()[i])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
            if hi > lo {
                *scale = hi - lo;
            }
        }
        s
    }

    fn sort_order(&mut self) {
        let key = self.sort;
        let archive = &self.archive;
        let filter = self.filter.as_ref();
        let mut order: Vec<usize> = (0..archive.len())
            .filter(|&k| filter.is_none_or(|f| f.accepts(&archive[k])))
            .collect();
        order.sort_by(|&a, &b| {
            let (ma, mb) = (&archive[a], &archive[b]);
            key.value(ma)
                .total_cmp(&key.value(mb))
                .then_with(|| {
                    ma.evaluation
                        .objectives()
                        .partial_cmp(&mb.evaluation.objectives())
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .then(a.cmp(&b))
        });
        self.order = order;
    }

    fn key(&mut self, key: KeyEvent) -> Vec<Effect> {
        if is_ctrl_c(&key) {
            return vec![Effect::Send(Command::Stop), Effect::Quit];
        }
        match std::mem::replace(&mut self.popup, Popup::None) {
            Popup::None => self.main_key(key),
            Popup::Help => {
                self.scroll_key(&key);
                if !matches!(key.code, KeyCode::Esc | KeyCode::Char('?' | 'q')) {
                    self.popup = Popup::Help;
                }
                Vec::new()
            }
            Popup::Editor(editor) => self.editor_key(editor, key),
            Popup::Export(prompt) => {
                self.export_key(prompt, key);
                Vec::new()
            }
            Popup::Simulation => {
                self.scroll_key(&key);
                if !matches!(key.code, KeyCode::Esc | KeyCode::Char('q')) {
                    self.popup = Popup::Simulation;
                }
                Vec::new()
            }
            Popup::Filter(text, error) => {
                self.filter_key(text, error, key);
                Vec::new()
            }
            Popup::Restart(seed, error) => self.restart_key(seed, error, key),
        }
    }

    /// Scrolls a popup on ↑ ↓ PgUp PgDn; true when the key was one of them.
    fn scroll_key(&mut self, key: &KeyEvent) -> bool {
        let delta: i32 = match key.code {
            KeyCode::Up | KeyCode::Char('k') => -1,
            KeyCode::Down | KeyCode::Char('j') => 1,
            KeyCode::PageUp => -10,
            KeyCode::PageDown => 10,
            _ => return false,
        };
        // The view clamps the offset to the text.
        self.scroll = u16::try_from((i32::from(self.scroll) + delta).max(0)).unwrap_or(0);
        true
    }

    fn filter_key(&mut self, mut text: String, mut error: Option<String>, key: KeyEvent) {
        match key.code {
            KeyCode::Esc => return,
            KeyCode::Enter => match TableFilter::parse(&text, self.baseline) {
                Ok(filter) => {
                    self.message = Some(match &filter {
                        Some(f) => (format!("table filter: {}", f.text), false),
                        None => ("table filter cleared".to_string(), false),
                    });
                    self.filter = filter;
                    self.sort_order();
                    return;
                }
                Err(e) => error = Some(e),
            },
            KeyCode::Backspace => {
                text.pop();
                error = None;
            }
            _ => {
                if let Some(c) = typed_char(&key) {
                    text.push(c);
                    error = None;
                }
            }
        }
        self.popup = Popup::Filter(text, error);
    }

    fn restart_key(
        &mut self,
        mut seed: String,
        mut error: Option<String>,
        key: KeyEvent,
    ) -> Vec<Effect> {
        match key.code {
            KeyCode::Esc => return Vec::new(),
            KeyCode::Char('c') => match seed.trim().parse::<u64>() {
                Ok(n) => {
                    self.seed = n;
                    self.pause_requested = false;
                    self.hv_history.clear();
                    self.message = Some((
                        format!("cold restart, seed {n}: the run `coopnav run --seed {n}` makes"),
                        false,
                    ));
                    return vec![Effect::Send(Command::ColdRestart {
                        scenario: (*self.scenario).clone(),
                        seed: n,
                    })];
                }
                Err(_) => error = Some("the seed must be a whole number ≥ 0".to_string()),
            },
            KeyCode::Char('w') => {
                self.pause_requested = false;
                self.message = Some((
                    format!(
                        "warm continue from the {} archived designs and every design evaluated (seed {})",
                        self.archive.len(),
                        self.seed
                    ),
                    false,
                ));
                return vec![Effect::Send(Command::Restart {
                    scenario: (*self.scenario).clone(),
                    warm_start: self.archive.iter().map(|m| m.design.clone()).collect(),
                })];
            }
            KeyCode::Backspace => {
                seed.pop();
                error = None;
            }
            KeyCode::Char(c) if c.is_ascii_digit() && seed.len() < 20 => {
                seed.push(c);
                error = None;
            }
            _ => {}
        }
        self.popup = Popup::Restart(seed, error);
        Vec::new()
    }

    fn main_key(&mut self, key: KeyEvent) -> Vec<Effect> {
        let Some(action) = action_for(&key) else {
            return Vec::new();
        };
        self.message = None;
        match action {
            Action::Quit => return vec![Effect::Send(Command::Stop), Effect::Quit],
            Action::TogglePause => {
                let paused = matches!(self.state(), Some(RunState::Paused));
                if paused {
                    self.pause_requested = false;
                    return vec![Effect::Send(Command::Resume)];
                }
                if matches!(self.state(), Some(RunState::Running | RunState::Starting)) {
                    self.pause_requested = true;
                    return vec![Effect::Send(Command::Pause)];
                }
                self.message = Some((
                    "the run is not running: r restarts (cold or warm)".to_string(),
                    false,
                ));
            }
            Action::Restart => self.popup = Popup::Restart(self.seed.to_string(), None),
            Action::Help => {
                self.scroll = 0;
                self.popup = Popup::Help;
            }
            Action::EditRequirements => self.popup = Popup::Editor(Editor::new(&self.scenario)),
            Action::Export => match self.selected_member() {
                Some(m) => {
                    self.popup =
                        Popup::Export(ExportPrompt::new(m, &self.scenario, &self.export_dir))
                }
                None => self.message = Some(("nothing to export yet".to_string(), true)),
            },
            Action::ExportFront => {
                if self.archive.is_empty() {
                    self.message = Some(("nothing to export yet".to_string(), true));
                } else {
                    let info = self.snapshot.as_ref().map(|s| {
                        (
                            s.evaluated,
                            s.elapsed,
                            s.hypervolume,
                            s.reference_point,
                            s.state == RunState::Finished,
                        )
                    });
                    self.popup = Popup::Export(ExportPrompt::front(
                        &self.archive,
                        &self.scenario,
                        &self.export_dir,
                        self.seed,
                        info,
                    ));
                }
            }
            Action::Simulate => {
                self.scroll = 0;
                return self.start_simulation();
            }
            Action::ValidateFront => return self.toggle_front_validation(),
            Action::Projection(p) => self.projection = p.min(PROJECTIONS.len() - 1),
            Action::Move(d) => self.move_selection(d),
            Action::NextRow => self.step_row(1),
            Action::PrevRow => self.step_row(-1),
            Action::CycleSort => {
                self.sort = self.sort.next();
                self.sort_order();
            }
            Action::CycleBaseline => {
                let nb = self.scenario.baselines.len().max(1);
                self.baseline = (self.baseline + 1) % nb;
                // A class filter follows the baseline shown.
                if let Some(f) = &self.filter
                    && let Ok(next) = TableFilter::parse(&f.text, self.baseline)
                {
                    self.filter = next;
                    self.sort_order();
                }
            }
            Action::CyclePane => {
                let panes: &[Pane] = if self.wide { &Pane::WIDE } else { &Pane::ALL };
                self.pane = match panes.iter().position(|&p| p == self.pane) {
                    Some(k) => panes[(k + 1) % panes.len()],
                    None => panes[0],
                };
            }
            Action::Pin => self.toggle_pin(),
            Action::Knee => match self.knee {
                Some(k) => {
                    self.selected = Some(k);
                    self.message = Some((format!("selected the knee, #{}", self.number(k)), false));
                }
                None => self.message = Some(("no front yet".to_string(), true)),
            },
            Action::Filter => {
                let text = self
                    .filter
                    .as_ref()
                    .map_or_else(String::new, |f| f.text.clone());
                self.popup = Popup::Filter(text, None);
            }
            Action::TopologyView => self.topology_view = self.topology_view.next(),
            Action::TopologyFilter => {
                let hosts = self.filter_hosts();
                self.topology_filter = match self.topology_filter {
                    None => hosts.first().copied(),
                    Some(h) => hosts
                        .iter()
                        .position(|&x| x == h)
                        .and_then(|k| hosts.get(k + 1).copied()),
                };
            }
        }
        Vec::new()
    }

    /// The filter hosts of the selected design in the baseline shown.
    pub fn filter_hosts(&self) -> Vec<usize> {
        let Some(t) = self
            .selected_member()
            .and_then(|m| m.design.topologies.get(self.baseline))
        else {
            return Vec::new();
        };
        let mut hosts = t.host.clone();
        hosts.sort_unstable();
        hosts.dedup();
        hosts
    }

    /// `a`: pins the selected design as A, or unpins it when it is A.
    fn toggle_pin(&mut self) {
        let Some(k) = self.selected else {
            self.message = Some(("nothing to pin yet".to_string(), true));
            return;
        };
        if self.pinned_index() == Some(k) {
            self.pinned = None;
            self.message = Some(("unpinned".to_string(), false));
            return;
        }
        let n = self.number(k);
        self.pinned = Some((n, self.archive[k].clone()));
        self.message = Some((
            format!("pinned #{n} as A: select another design to compare (a again unpins)"),
            false,
        ));
    }

    fn editor_key(&mut self, mut editor: Editor, key: KeyEvent) -> Vec<Effect> {
        match key.code {
            KeyCode::Esc => return Vec::new(),
            KeyCode::Enter => match editor.apply(&self.scenario) {
                Ok(edited) => {
                    let warm_start = self.archive.iter().map(|m| m.design.clone()).collect();
                    self.message = Some((
                        "requirements applied; restarting from the current archive".to_string(),
                        false,
                    ));
                    return vec![Effect::Send(Command::Restart {
                        scenario: edited,
                        warm_start,
                    })];
                }
                Err(e) => editor.error = Some(e),
            },
            KeyCode::Down | KeyCode::Tab => editor.next_field(),
            KeyCode::Up => editor.prev_field(),
            KeyCode::Backspace => editor.backspace(),
            _ => {
                if let Some(c) = typed_char(&key) {
                    editor.type_char(c);
                }
            }
        }
        self.popup = Popup::Editor(editor);
        Vec::new()
    }

    fn export_key(&mut self, mut prompt: ExportPrompt, key: KeyEvent) {
        let dir = self.export_dir.clone();
        let outcome = if prompt.confirm_overwrite {
            match key.code {
                KeyCode::Char('y') => prompt.confirm(true, &dir),
                KeyCode::Char('n') => prompt.confirm(false, &dir),
                KeyCode::Esc => PromptOutcome::Cancelled,
                _ => PromptOutcome::Open,
            }
        } else {
            match key.code {
                KeyCode::Esc => PromptOutcome::Cancelled,
                KeyCode::Enter => prompt.submit(&dir),
                KeyCode::Backspace => {
                    prompt.name.pop();
                    prompt.error = None;
                    PromptOutcome::Open
                }
                _ => {
                    if let Some(c) = typed_char(&key) {
                        prompt.name.push(c);
                        prompt.error = None;
                    }
                    PromptOutcome::Open
                }
            }
        };
        match outcome {
            PromptOutcome::Open => self.popup = Popup::Export(prompt),
            PromptOutcome::Cancelled => {
                self.message = Some(("export cancelled".to_string(), false))
            }
            PromptOutcome::Written(path) => {
                self.message = Some((format!("wrote {}", path.display()), false));
            }
        }
    }

    fn step_row(&mut self, delta: isize) {
        if self.order.is_empty() {
            return;
        }
        let row = self
            .selected
            .and_then(|k| self.order.iter().position(|&o| o == k))
            .unwrap_or(0) as isize;
        let n = self.order.len() as isize;
        self.selected = Some(self.order[(row + delta).clamp(0, n - 1) as usize]);
    }

    /// Moves the selection to the nearest design in direction `d` of the current projection:
    /// among designs strictly on that side, the one with the smallest distance along `d` plus
    /// twice the sideways distance (both scaled by the archive's spread).
    pub fn move_selection(&mut self, d: Direction) {
        let Some(current) = self.selected_member() else {
            self.selected = self.order.first().copied();
            return;
        };
        let (xi, yi) = PROJECTIONS[self.projection];
        let scale = self.scales();
        let c = current.evaluation.objectives();
        let (cx, cy) = (c[xi] / scale[xi], c[yi] / scale[yi]);
        let best = self
            .archive
            .iter()
            .enumerate()
            .filter_map(|(k, m)| {
                let o = m.evaluation.objectives();
                let (dx, dy) = (o[xi] / scale[xi] - cx, o[yi] / scale[yi] - cy);
                let (along, across) = match d {
                    Direction::Right => (dx, dy),
                    Direction::Left => (-dx, dy),
                    Direction::Up => (dy, dx),
                    Direction::Down => (-dy, dx),
                };
                (along > 1e-12).then_some((k, along + 2.0 * across.abs()))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, _)) = best {
            self.selected = Some(k);
        }
    }

    /// Archive indices dominated within the current projection (another design is no worse in
    /// both shown objectives and better in one, beyond 1e-9 relative).
    pub fn dominated_in_projection(&self) -> Vec<bool> {
        let (xi, yi) = PROJECTIONS[self.projection];
        let pts: Vec<(f64, f64)> = self
            .archive
            .iter()
            .map(|m| {
                let o = m.evaluation.objectives();
                (o[xi], o[yi])
            })
            .collect();
        let less = |a: f64, b: f64| a < b - 1e-9 * a.abs().max(b.abs());
        let leq = |a: f64, b: f64| !less(b, a);
        pts.iter()
            .map(|&(x, y)| {
                pts.iter()
                    .any(|&(qx, qy)| leq(qx, x) && leq(qy, y) && (less(qx, x) || less(qy, y)))
            })
            .collect()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::tui::testdata::{archive, simulation_report, snapshot, verdict};
    use crossterm::event::KeyModifiers;
    use std::sync::atomic::Ordering;

    pub(crate) fn press(c: KeyCode) -> Event {
        Event::Key(KeyEvent::new(c, KeyModifiers::NONE))
    }

    fn app() -> App {
        let mut a = App::new(Scenario::paper(), PathBuf::from("designs"), false);
        a.update(Event::Snapshot(Box::new(snapshot())));
        a
    }

    fn cost(a: &App) -> [f64; 3] {
        a.selected_member().unwrap().evaluation.objectives()
    }

    #[test]
    fn first_snapshot_selects_the_first_row() {
        let a = app();
        assert_eq!(a.order.len(), archive().len());
        assert_eq!(cost(&a)[0], 850.0);
    }

    #[test]
    fn release_events_are_ignored() {
        let mut a = app();
        let mut k = KeyEvent::new(KeyCode::Char('s'), KeyModifiers::NONE);
        k.kind = KeyEventKind::Release;
        a.update(Event::Key(k));
        assert_eq!(a.sort, SortKey::SensorCost);
    }

    #[test]
    fn arrows_move_to_the_nearest_design_in_that_direction() {
        let mut a = app();
        // Projection 1: sensor cost × communication. Start at the cheapest design.
        assert_eq!(cost(&a)[..2], [850.0, 12.0]);
        a.update(press(KeyCode::Right));
        assert_eq!(cost(&a)[..2], [1000.0, 9.5]);
        a.update(press(KeyCode::Char('l')));
        assert_eq!(cost(&a)[..2], [1200.0, 9.5]);
        a.update(press(KeyCode::Char('j')));
        assert_eq!(cost(&a)[..2], [1200.0, 7.1]);
        a.update(press(KeyCode::Up));
        assert_eq!(cost(&a)[..2], [1200.0, 9.5]);
        a.update(press(KeyCode::Char('h')));
        assert_eq!(cost(&a)[..2], [1000.0, 9.5]);
        a.update(press(KeyCode::Left));
        assert_eq!(cost(&a)[..2], [850.0, 12.0]);
        a.update(press(KeyCode::Left)); // nothing further left: stays
        assert_eq!(cost(&a)[..2], [850.0, 12.0]);
    }

    #[test]
    fn sort_cycles_and_the_table_follows_the_selection() {
        let mut a = app();
        let before = a.selected;
        a.update(press(KeyCode::Char('s')));
        assert_eq!(a.sort, SortKey::Communication);
        assert_eq!(a.selected, before, "sorting keeps the selected design");
        let comm: Vec<f64> = a
            .order
            .iter()
            .map(|&k| a.archive[k].evaluation.communication_cost)
            .collect();
        assert!(comm.windows(2).all(|w| w[0] <= w[1]), "{comm:?}");
        let row = a.order.iter().position(|&k| Some(k) == before).unwrap();
        a.update(press(KeyCode::Char('n')));
        assert_eq!(a.selected, Some(a.order[(row + 1).min(a.order.len() - 1)]));
        for _ in 0..3 {
            a.update(press(KeyCode::Char('s')));
        }
        assert_eq!(a.sort, SortKey::SensorCost);
    }

    #[test]
    fn next_and_previous_rows_clamp() {
        let mut a = app();
        a.update(press(KeyCode::Char('p')));
        assert_eq!(a.selected, Some(a.order[0]));
        for _ in 0..20 {
            a.update(press(KeyCode::Char('n')));
        }
        assert_eq!(a.selected, a.order.last().copied());
    }

    #[test]
    fn selection_survives_a_new_snapshot() {
        let mut a = app();
        a.update(press(KeyCode::Char('n')));
        let chosen = a.selected_member().unwrap().design.clone();
        let mut s = snapshot();
        let mut members = (*s.archive).clone();
        members.reverse();
        s.archive = Arc::new(members);
        a.update(Event::Snapshot(Box::new(s)));
        assert_eq!(a.selected_member().unwrap().design, chosen);
    }

    #[test]
    fn projection_dominance() {
        let mut a = app();
        a.update(press(KeyCode::Char('1')));
        let dominated = a.dominated_in_projection();
        // The 1200/9.5 design is beaten by 1000/9.5 in cost × communication.
        let k = a
            .archive
            .iter()
            .position(|m| {
                m.evaluation.sensor_cost == 1200.0 && m.evaluation.communication_cost == 9.5
            })
            .unwrap();
        assert!(dominated[k]);
        assert_eq!(dominated.iter().filter(|&&d| d).count(), 1);
        a.update(press(KeyCode::Char('3')));
        assert_eq!(a.projection, 2);
    }

    #[test]
    fn space_pauses_and_resumes_q_quits() {
        let mut a = app();
        let fx = a.update(press(KeyCode::Char(' ')));
        assert!(matches!(fx[..], [Effect::Send(Command::Pause)]));
        let mut s = snapshot();
        s.state = RunState::Paused;
        a.update(Event::Snapshot(Box::new(s)));
        let fx = a.update(press(KeyCode::Char(' ')));
        assert!(matches!(fx[..], [Effect::Send(Command::Resume)]));
        let fx = a.update(press(KeyCode::Char('q')));
        assert!(matches!(
            fx[..],
            [Effect::Send(Command::Stop), Effect::Quit]
        ));
    }

    #[test]
    fn tab_cycles_panes_and_b_cycles_baselines() {
        let mut a = app();
        let mut seen = vec![a.pane];
        for _ in 0..5 {
            a.update(press(KeyCode::Tab));
            seen.push(a.pane);
        }
        assert_eq!(&seen[..5], &Pane::ALL);
        assert_eq!(seen[5], Pane::Archive);
        // From 120×36 on, Tab cycles the three panes under [Details].
        a.wide = true;
        let mut seen = Vec::new();
        for _ in 0..4 {
            a.update(press(KeyCode::Tab));
            seen.push(a.pane);
        }
        assert_eq!(
            seen,
            vec![Pane::Design, Pane::Baseline, Pane::Topology, Pane::Design]
        );
        a.update(press(KeyCode::Char('b')));
        assert_eq!(a.baseline, 1);
        a.update(press(KeyCode::Char('b')));
        assert_eq!(a.baseline, 0);
    }

    #[test]
    fn restart_asks_cold_or_warm_and_takes_a_seed() {
        let mut a = app();
        a.seed = 7;
        assert!(a.update(press(KeyCode::Char('r'))).is_empty());
        assert_eq!(a.popup, Popup::Restart("7".to_string(), None));
        let fx = a.update(press(KeyCode::Char('c')));
        assert!(
            matches!(&fx[..], [Effect::Send(Command::ColdRestart { seed: 7, scenario })] if scenario.name == a.scenario.name),
            "{fx:?}"
        );
        assert_eq!(a.popup, Popup::None);
        // A new seed, typed.
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Backspace));
        for c in "42".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        a.update(press(KeyCode::Char('x'))); // ignored
        let fx = a.update(press(KeyCode::Char('c')));
        assert!(matches!(
            &fx[..],
            [Effect::Send(Command::ColdRestart { seed: 42, .. })]
        ));
        assert_eq!(a.seed, 42);
        // An empty seed is refused with a message.
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Backspace));
        assert!(a.update(press(KeyCode::Char('c'))).is_empty());
        assert!(
            matches!(&a.popup, Popup::Restart(s, Some(e)) if s.is_empty() && e.contains("whole number"))
        );
        // Warm continue: from the archive's designs.
        let fx = a.update(press(KeyCode::Char('w')));
        match &fx[..] {
            [Effect::Send(Command::Restart { warm_start, .. })] => {
                assert_eq!(warm_start.len(), archive().len())
            }
            other => panic!("{other:?}"),
        }
    }

    fn ctrl_c() -> Event {
        Event::Key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL))
    }

    #[test]
    fn ctrl_c_quits_from_every_popup_and_types_nothing() {
        for open in ['?', 'w', 'e', 'm', 'f', 'r', 'E'] {
            let mut a = app();
            a.update(press(KeyCode::Char(open)));
            assert_ne!(a.popup, Popup::None, "{open}");
            let fx = a.update(ctrl_c());
            assert!(
                matches!(fx[..], [Effect::Send(Command::Stop), Effect::Quit]),
                "{open}: {fx:?}"
            );
        }
        // In the export prompt, Ctrl+other types nothing.
        let mut a = app();
        a.update(press(KeyCode::Char('e')));
        let Popup::Export(before) = a.popup.clone() else {
            panic!()
        };
        a.update(Event::Key(KeyEvent::new(
            KeyCode::Char('x'),
            KeyModifiers::CONTROL,
        )));
        let Popup::Export(after) = &a.popup else {
            panic!()
        };
        assert_eq!(before.name, after.name);
    }

    #[test]
    fn pin_compare_and_the_knee() {
        let mut a = app();
        a.update(press(KeyCode::Char('a')));
        let (n, pinned) = a.pinned.clone().unwrap();
        assert_eq!(n, a.number(a.selected.unwrap()));
        assert_eq!(pinned.evaluation.objectives(), [850.0, 12.0, 1900.0]);
        a.update(press(KeyCode::Char('K')));
        // The knee by hand (front.rs): 1200 / 7.1 / 1058.4.
        assert_eq!(cost(&a), [1200.0, 7.1, 1058.4]);
        assert_eq!(a.selected, a.knee);
        assert_eq!(a.pinned_index().map(|k| a.number(k)), Some(n));
        // a on another design pins that one; a on the pinned design unpins.
        a.update(press(KeyCode::Char('a')));
        assert_eq!(
            a.pinned.as_ref().map(|p| p.1.evaluation.objectives()),
            Some(cost(&a))
        );
        a.update(press(KeyCode::Char('a')));
        assert!(a.pinned.is_none());
    }

    #[test]
    fn numbers_stay_and_a_leaving_design_is_announced() {
        let mut a = app();
        let numbers: Vec<(u64, [f64; 3])> = (0..a.archive.len())
            .map(|k| (a.number(k), a.archive[k].evaluation.objectives()))
            .collect();
        a.update(press(KeyCode::Char('n')));
        let chosen = a.number(a.selected.unwrap());
        assert_eq!(cost(&a), [1000.0, 9.5, 1500.0]);
        // The next snapshot drops the selected design and reorders the rest.
        let mut s = snapshot();
        let mut members = (*s.archive).clone();
        members.remove(1);
        members.reverse();
        s.archive = Arc::new(members);
        a.update(Event::Snapshot(Box::new(s)));
        for k in 0..a.archive.len() {
            let o = a.archive[k].evaluation.objectives();
            let (n, _) = numbers.iter().find(|(_, p)| *p == o).unwrap();
            assert_eq!(a.number(k), *n, "design {o:?} kept its number");
        }
        let (m, _) = a.message.clone().unwrap();
        assert!(
            m.starts_with(&format!("design #{chosen} left the archive")),
            "{m}"
        );
    }

    #[test]
    fn the_filter_limits_the_table_rows() {
        let mut a = app();
        a.update(press(KeyCode::Char('f')));
        for c in "cost<=1200".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        a.update(press(KeyCode::Enter));
        assert_eq!(a.popup, Popup::None);
        assert_eq!(a.order.len(), 4);
        assert!(
            a.order
                .iter()
                .all(|&k| a.archive[k].evaluation.sensor_cost <= 1200.0)
        );
        // A bad filter keeps the prompt open with the message; an empty one clears.
        a.update(press(KeyCode::Char('f')));
        a.update(press(KeyCode::Char('x')));
        a.update(press(KeyCode::Enter));
        assert!(matches!(&a.popup, Popup::Filter(_, Some(_))));
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('f')));
        for _ in 0..12 {
            a.update(press(KeyCode::Backspace));
        }
        a.update(press(KeyCode::Enter));
        assert_eq!(a.order.len(), archive().len());
    }

    #[test]
    fn a_vanished_worker_is_reported() {
        let mut a = app();
        a.update(Event::WorkerGone);
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, error)| *error && m.contains("ended"))
        );
        let mut s = snapshot();
        s.state = RunState::Finished;
        let mut b = app();
        b.update(Event::Snapshot(Box::new(s)));
        b.update(Event::WorkerGone);
        assert_eq!(b.message, None);
    }

    #[test]
    fn help_opens_and_esc_closes() {
        let mut a = app();
        a.update(press(KeyCode::Char('?')));
        assert_eq!(a.popup, Popup::Help);
        a.update(press(KeyCode::Char('s')));
        assert_eq!(a.popup, Popup::Help, "keys do not leak through the popup");
        assert_eq!(a.sort, SortKey::SensorCost);
        a.update(press(KeyCode::Esc));
        assert_eq!(a.popup, Popup::None);
    }

    #[test]
    fn editor_validates_then_restarts_warm() {
        let mut a = app();
        a.update(press(KeyCode::Char('w')));
        assert!(matches!(a.popup, Popup::Editor(_)));
        for _ in 0..4 {
            a.update(press(KeyCode::Backspace));
        }
        a.update(press(KeyCode::Char('x')));
        let fx = a.update(press(KeyCode::Enter));
        assert!(fx.is_empty());
        let Popup::Editor(e) = &a.popup else {
            panic!("editor closed on a bad value")
        };
        assert!(
            e.error
                .as_deref()
                .unwrap()
                .starts_with("cruise: requirement: empty")
        );
        for c in "0.5".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        let fx = a.update(press(KeyCode::Enter));
        assert_eq!(a.popup, Popup::None);
        match &fx[..] {
            [
                Effect::Send(Command::Restart {
                    scenario,
                    warm_start,
                }),
            ] => {
                assert_eq!(scenario.baselines[0].requirement, [0.5; 6]);
                assert_eq!(warm_start.len(), archive().len());
            }
            other => panic!("{other:?}"),
        }
        a.update(press(KeyCode::Char('w')));
        a.update(press(KeyCode::Esc));
        assert_eq!(a.popup, Popup::None);
    }

    #[test]
    fn export_names_writes_and_confirms_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let mut a = app();
        a.export_dir = dir.path().join("designs");
        a.update(press(KeyCode::Char('e')));
        let Popup::Export(p) = &a.popup else { panic!() };
        assert_eq!(p.name, "design-850-12.00-1900.toml");
        a.update(press(KeyCode::Enter));
        let path = a.export_dir.join("design-850-12.00-1900.toml");
        assert!(
            path.exists(),
            "the directory is created and the file written"
        );
        let text = std::fs::read_to_string(&path).unwrap();
        let sc = Scenario::paper();
        let back = crate::model::Design::from_toml_str(&text, "x", &sc).unwrap();
        assert_eq!(&back, &a.selected_member().unwrap().design);
        assert!(text.contains("sensor_cost = 850.0"));
        assert!(text.contains("found_for_requirements"));

        // A second export proposes a fresh name.
        a.update(press(KeyCode::Char('e')));
        let Popup::Export(p) = &a.popup else { panic!() };
        assert_eq!(p.name, "design-850-12.00-1900-2.toml");
        // Typing the existing name asks before overwriting; n keeps the file.
        for _ in 0..7 {
            a.update(press(KeyCode::Backspace));
        }
        for c in ".toml".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        std::fs::write(&path, "keep").unwrap();
        a.update(press(KeyCode::Enter));
        let Popup::Export(p) = &a.popup else { panic!() };
        assert!(p.confirm_overwrite);
        a.update(press(KeyCode::Char('n')));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep");
        a.update(press(KeyCode::Enter));
        a.update(press(KeyCode::Char('y')));
        assert_eq!(a.popup, Popup::None);
        assert!(
            std::fs::read_to_string(&path)
                .unwrap()
                .starts_with("scenario")
        );
        // A name with a path separator is refused: nothing leaves the export directory.
        a.update(press(KeyCode::Char('e')));
        for _ in 0..40 {
            a.update(press(KeyCode::Backspace));
        }
        for c in "../x/y.toml".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        a.update(press(KeyCode::Enter));
        let Popup::Export(p) = &a.popup else { panic!() };
        assert!(p.error.as_deref().unwrap().contains("file name only"));
        assert!(!dir.path().join("x").exists());
        a.update(press(KeyCode::Esc));
        // Esc cancels.
        a.update(press(KeyCode::Char('e')));
        a.update(press(KeyCode::Esc));
        assert_eq!(a.popup, Popup::None);
        assert_eq!(std::fs::read_dir(&a.export_dir).unwrap().count(), 1);
    }

    #[test]
    fn m_simulates_the_selected_design_once_at_a_time() {
        let mut a = app();
        let fx = a.update(press(KeyCode::Char('m')));
        let selected = a.selected_member().unwrap().clone();
        match &fx[..] {
            [Effect::Simulate { design, scenario }] => {
                assert_eq!(design, &selected.design);
                assert!(
                    Arc::ptr_eq(scenario, &a.scenario),
                    "the snapshot's scenario"
                );
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(a.popup, Popup::Simulation);
        assert!(matches!(
            &a.simulation,
            Simulation::Running { subject, done: 0, total: 200 }
                if subject.objectives == selected.evaluation.objectives()
        ));
        // Esc closes the panel; the simulation goes on.
        a.update(press(KeyCode::Esc));
        assert_eq!(a.popup, Popup::None);
        // A second m while running is ignored, with a message.
        a.update(press(KeyCode::Char('n')));
        let fx = a.update(press(KeyCode::Char('m')));
        assert!(fx.is_empty(), "{fx:?}");
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, _)| m.contains("already running"))
        );
        assert!(matches!(&a.simulation, Simulation::Running { subject, .. }
            if subject.design == selected.design));
        a.update(press(KeyCode::Esc));
        a.update(Event::SimulationProgress {
            done: 57,
            total: 200,
        });
        assert!(matches!(
            a.simulation,
            Simulation::Running {
                done: 57,
                total: 200,
                ..
            }
        ));
    }

    #[test]
    fn simulation_reports_end_the_run_and_show_the_panel() {
        let mut a = app();
        a.update(press(KeyCode::Char('m')));
        a.update(press(KeyCode::Esc));
        // The selection moves on; the result is still shown, for the design simulated.
        a.update(press(KeyCode::Char('n')));
        a.update(Event::SimulationDone(Box::new(simulation_report())));
        assert_eq!(a.popup, Popup::Simulation, "the result opens the panel");
        let Simulation::Done { subject, report } = &a.simulation else {
            panic!("{:?}", a.simulation)
        };
        assert_eq!(subject.objectives, [850.0, 12.0, 1900.0]);
        assert_eq!(**report, simulation_report());
        // Late reports change nothing once done.
        a.update(Event::SimulationFailed("late".to_string()));
        a.update(Event::SimulationProgress { done: 1, total: 2 });
        assert!(matches!(a.simulation, Simulation::Done { .. }));
        a.update(press(KeyCode::Char('s')));
        assert_eq!(
            a.popup,
            Popup::Simulation,
            "keys do not leak through the panel"
        );
        assert_eq!(a.sort, SortKey::SensorCost);
        a.update(press(KeyCode::Esc));
        assert_eq!(a.popup, Popup::None);
        // m on another design starts a new run; a failure does not close another popup.
        let fx = a.update(press(KeyCode::Char('m')));
        assert!(matches!(fx[..], [Effect::Simulate { .. }]));
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('w')));
        a.update(Event::SimulationFailed(
            "the simulation panicked: boom".to_string(),
        ));
        assert!(
            matches!(a.popup, Popup::Editor(_)),
            "an open editor stays open"
        );
        assert!(matches!(
            &a.simulation,
            Simulation::Failed { message, .. } if message.ends_with("boom")
        ));
        a.update(press(KeyCode::Esc));
        let fx = a.update(press(KeyCode::Char('m')));
        assert!(
            matches!(fx[..], [Effect::Simulate { .. }]),
            "a failure can be retried"
        );
    }

    #[test]
    fn m_on_the_simulated_design_shows_its_result_again() {
        let mut a = app();
        a.update(press(KeyCode::Char('m')));
        a.update(Event::SimulationDone(Box::new(simulation_report())));
        a.update(press(KeyCode::Esc));
        let fx = a.update(press(KeyCode::Char('m')));
        assert!(fx.is_empty(), "{fx:?}");
        assert_eq!(a.popup, Popup::Simulation);
        let mut empty = App::new(Scenario::paper(), PathBuf::from("designs"), false);
        assert!(empty.update(press(KeyCode::Char('m'))).is_empty());
        assert_eq!(empty.popup, Popup::None);
        assert!(empty.message.as_ref().is_some_and(|(_, error)| *error));
    }

    /// Presses `v` and returns the effect's generation, designs and cancel flag.
    fn validate(a: &mut App) -> (u64, Vec<Design>, Arc<AtomicBool>) {
        match a.update(press(KeyCode::Char('v'))).as_slice() {
            [
                Effect::ValidateFront {
                    generation,
                    designs,
                    scenario,
                    cancel,
                },
            ] => {
                assert!(
                    Arc::ptr_eq(scenario, &a.scenario),
                    "the snapshot's scenario"
                );
                (*generation, designs.clone(), Arc::clone(cancel))
            }
            other => panic!("{other:?}"),
        }
    }

    fn arrives(a: &mut App, generation: u64, design: &Design, ratio: f64) {
        a.update(Event::FrontVerdict {
            generation,
            design: Box::new(design.clone()),
            verdict: Box::new(verdict(ratio)),
        });
    }

    #[test]
    fn v_validates_the_front_and_the_verdicts_follow_their_designs() {
        let mut a = app();
        let (generation, designs, cancel) = validate(&mut a);
        let all: Vec<Design> = archive().into_iter().map(|m| m.design).collect();
        assert_eq!(designs, all);
        let Some(r) = a.front.running() else {
            panic!("{:?}", a.front)
        };
        // 6 designs x 2 baselines x 100 runs.
        assert_eq!((r.designs, r.validated, r.done, r.total), (6, 0, 0, 1200));
        a.update(Event::FrontProgress {
            generation,
            done: 300,
            total: 1200,
        });
        assert_eq!(a.front.running().map(|r| r.percent()), Some(25));
        // Blank until validated; then the verdict of that design only.
        assert!((0..6).all(|k| a.verdict(k).is_none()));
        arrives(&mut a, generation, &all[2], 1.25);
        assert_eq!(a.verdict(2), Some(&verdict(1.25)));
        assert!((0..6).filter(|&k| k != 2).all(|k| a.verdict(k).is_none()));
        // An event of another validation changes nothing.
        arrives(&mut a, generation + 1, &all[3], 0.5);
        a.update(Event::FrontProgress {
            generation: generation + 1,
            done: 1,
            total: 2,
        });
        assert_eq!(a.verdict(3), None);
        assert_eq!(a.front.running().map(|r| r.done), Some(300));
        // A snapshot that reorders the archive: the verdict stays with its design.
        let mut s = snapshot();
        let mut members = (*s.archive).clone();
        members.reverse();
        s.archive = Arc::new(members);
        a.update(Event::Snapshot(Box::new(s)));
        let k = a.archive.iter().position(|m| m.design == all[2]).unwrap();
        assert_eq!(k, 3);
        assert_eq!(a.verdict(k), Some(&verdict(1.25)));
        assert!(a.front.running().is_some(), "a snapshot does not stop it");
        for (i, d) in all.iter().enumerate().filter(|&(i, _)| i != 2) {
            arrives(&mut a, generation, d, 0.5 + 0.1 * i as f64);
        }
        a.update(Event::FrontEnded {
            generation,
            error: None,
        });
        assert!(a.front.running().is_none());
        assert!(!cancel.load(Ordering::Relaxed));
        // 0.5, 0.6, 0.8, 0.9, 1.0 meet; 1.25 misses.
        let (m, error) = a.message.clone().unwrap();
        assert!(!error);
        assert!(
            m.contains("5 of 6 validated designs meet their requirements"),
            "{m}"
        );
        // It fits the hint line at 80 columns, even with 3-digit counts.
        assert!(m.chars().count() + 4 <= 80, "{m}");
        // Everything is validated: v says so and starts nothing.
        assert!(a.update(press(KeyCode::Char('v'))).is_empty());
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, _)| m.contains("5 of 6"))
        );
    }

    #[test]
    fn v_again_cancels_and_an_edited_scenario_drops_the_verdicts() {
        let mut a = app();
        let (first, _, cancel) = validate(&mut a);
        let all: Vec<Design> = archive().into_iter().map(|m| m.design).collect();
        arrives(&mut a, first, &all[0], 0.9);
        // v again: the thread is told to stop, the arrived verdict is kept.
        assert!(a.update(press(KeyCode::Char('v'))).is_empty());
        assert!(cancel.load(Ordering::Relaxed));
        assert!(a.front.running().is_none());
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, _)| m.contains("cancelled") && m.contains("1 verdicts"))
        );
        // Late events of the cancelled validation are ignored.
        arrives(&mut a, first, &all[1], 0.9);
        a.update(Event::FrontEnded {
            generation: first,
            error: Some("late".to_string()),
        });
        assert_eq!(
            (a.verdicts.len(), a.message.as_ref().map(|m| m.1)),
            (1, Some(false))
        );
        // The next validation skips the validated design.
        let (second, designs, cancel) = validate(&mut a);
        assert!(second > first);
        assert_eq!(designs, all[1..].to_vec());
        // The same scenario in a new snapshot keeps everything.
        a.update(Event::Snapshot(Box::new(snapshot())));
        assert!(a.front.running().is_some());
        assert_eq!(a.verdicts.len(), 1);
        // Edited requirements (a restart): the validation stops and the verdicts go.
        let mut s = snapshot();
        let mut edited = (*s.scenario).clone();
        edited.baselines[0].requirement = [0.5; 6];
        s.scenario = Arc::new(edited);
        a.update(Event::Snapshot(Box::new(s)));
        assert!(cancel.load(Ordering::Relaxed));
        assert!(a.front.running().is_none());
        assert!(a.verdicts.is_empty() && (0..6).all(|k| a.verdict(k).is_none()));
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, _)| m.contains("scenario changed"))
        );
        arrives(&mut a, second, &all[1], 0.9);
        assert!(a.verdicts.is_empty());
        // Nothing to validate before a front exists.
        let mut empty = App::new(Scenario::paper(), PathBuf::from("designs"), false);
        assert!(empty.update(press(KeyCode::Char('v'))).is_empty());
        assert!(empty.message.as_ref().is_some_and(|(_, error)| *error));
    }

    #[test]
    fn a_failed_front_validation_is_reported_and_can_be_retried() {
        let mut a = app();
        let (generation, _, _) = validate(&mut a);
        a.update(Event::FrontEnded {
            generation,
            error: Some("the simulation panicked: boom".to_string()),
        });
        assert!(a.front.running().is_none());
        assert!(
            a.message
                .as_ref()
                .is_some_and(|(m, error)| *error && m.ends_with("boom"))
        );
        let (again, designs, _) = validate(&mut a);
        assert!(again > generation);
        assert_eq!(designs.len(), 6);
    }

    #[test]
    fn an_m_result_is_remembered_with_the_front_verdicts() {
        let mut a = app();
        a.update(press(KeyCode::Char('m')));
        let k = a.selected.unwrap();
        a.update(Event::SimulationDone(Box::new(simulation_report())));
        let want = crate::simulate::DesignVerdict::from(&simulation_report());
        assert_eq!(a.verdict(k), Some(&want));
        assert!((0..6).filter(|&j| j != k).all(|j| a.verdict(j).is_none()));
        // v validates the others only.
        a.update(press(KeyCode::Esc));
        let (_, designs, _) = validate(&mut a);
        assert_eq!(designs.len(), 5);
        assert!(!designs.contains(&a.archive[k].design));
        // A result for a scenario that changed meanwhile is shown, not remembered.
        let mut b = app();
        b.update(press(KeyCode::Esc));
        b.update(press(KeyCode::Char('m')));
        let mut s = snapshot();
        let mut edited = (*s.scenario).clone();
        edited.baselines[1].requirement = [0.5; 6];
        s.scenario = Arc::new(edited);
        b.update(Event::Snapshot(Box::new(s)));
        b.update(Event::SimulationDone(Box::new(simulation_report())));
        assert!(matches!(b.simulation, Simulation::Done { .. }));
        assert!(b.verdicts.is_empty());
    }
}
