//! The actions of the main screen's keys (no popup open): [`App::main_key`] maps a key to its
//! [`Action`] (the bindings are data in `tui/keys.rs`) and calls that action's handler.

use super::{App, Effect, PROJECTIONS, Pane, Pinned, Popup, TextPrompt, quit};
use crate::model::Design;
use crate::tui::editor::Editor;
use crate::tui::export::ExportPrompt;
use crate::tui::front::TableFilter;
use crate::tui::keys::{Action, action_for};
use crate::tui::mission::{in_window, phase_at};
use crate::worker::{Command, RunState};
use crossterm::event::KeyEvent;

impl App {
    pub(super) fn main_key(&mut self, key: KeyEvent) -> Vec<Effect> {
        let Some(action) = action_for(&key) else {
            return Vec::new();
        };
        self.status = None;
        match action {
            Action::Quit => return quit(),
            Action::TogglePause => return self.toggle_pause(),
            Action::Export => return self.export_selected(),
            Action::ExportFront => return self.export_front(),
            Action::Simulate => return self.simulate(),
            Action::ValidateFront => return self.toggle_front_validation(),
            Action::Restart => self.open_restart(),
            Action::Help => {
                self.options.scroll = 0;
                self.popup = Popup::Help;
            }
            Action::EditRequirements => {
                self.popup = Popup::Editor(Editor::new(&self.archive.scenario));
            }
            Action::Projection(p) => self.options.projection = p.min(PROJECTIONS.len() - 1),
            Action::Move(d) => self.archive.move_selection(d, self.options.projection),
            Action::NextRow => self.archive.step_row(1),
            Action::PrevRow => self.archive.step_row(-1),
            Action::CycleSort => {
                self.options.sort = self.options.sort.next();
                self.archive.sort_order(self.options.sort);
            }
            Action::CycleBaseline => self.cycle_baseline(),
            Action::CyclePane => self.cycle_pane(),
            Action::Pin => self.toggle_pin(),
            Action::Knee => self.select_knee(),
            Action::Filter => {
                let text = self
                    .archive
                    .filter
                    .as_ref()
                    .map_or_else(String::new, |f| f.text.clone());
                self.popup = Popup::Filter(TextPrompt::new(text));
            }
            Action::TopologyView => self.options.topology_view = self.options.topology_view.next(),
            Action::TopologyFilter => self.cycle_topology_filter(),
            Action::MoveEpoch(delta) => self.move_epoch(delta),
        }
        Vec::new()
    }

    /// `space`: pauses a running run, resumes a paused one.
    fn toggle_pause(&mut self) -> Vec<Effect> {
        let state = self.archive.state();
        if matches!(state, Some(RunState::Paused)) {
            self.pause_requested = false;
            return vec![Effect::Send(Command::Resume)];
        }
        if matches!(state, Some(RunState::Running | RunState::Starting)) {
            self.pause_requested = true;
            return vec![Effect::Send(Command::Pause)];
        }
        self.say("the run is not running: r restarts (cold or warm)");
        Vec::new()
    }

    /// `e`: the export prompt for the selected design.
    fn export_selected(&mut self) -> Vec<Effect> {
        let archive = &self.archive;
        match archive.selected_member() {
            Some(m) => {
                let open = ExportPrompt::design(m, &archive.scenario, &self.export_dir);
                vec![Effect::File(open)]
            }
            None => {
                self.warn("nothing to export yet");
                Vec::new()
            }
        }
    }

    /// `E`: the export prompt for the whole front.
    fn export_front(&mut self) -> Vec<Effect> {
        let archive = &self.archive;
        if archive.members.is_empty() {
            self.warn("nothing to export yet");
            return Vec::new();
        }
        vec![Effect::File(ExportPrompt::front(
            &archive.members,
            &archive.scenario,
            &self.export_dir,
            self.seed,
            archive.snapshot.as_ref(),
        ))]
    }

    /// `m`: starts a simulation of the selected design, or shows the panel (running: ignored
    /// with a message; finished for the selected design: the result again, no new run).
    fn simulate(&mut self) -> Vec<Effect> {
        self.options.scroll = 0;
        if self.jobs.simulating() {
            self.say("a Monte Carlo simulation is already running");
            self.popup = Popup::Simulation;
            return Vec::new();
        }
        let Some(member) = self.archive.selected_member().cloned() else {
            self.warn("nothing to simulate yet");
            return Vec::new();
        };
        self.popup = Popup::Simulation;
        let scenario = &self.archive.scenario;
        self.jobs
            .start_simulation(member, scenario)
            .into_iter()
            .collect()
    }

    /// `v`: validates, in the background, every design of the front without a verdict yet;
    /// `v` while it runs cancels it (the verdicts that arrived are kept).
    fn toggle_front_validation(&mut self) -> Vec<Effect> {
        if let Some(r) = self.jobs.front.running() {
            let validated = r.validated;
            self.jobs.front.stop();
            self.say(format!(
                "front validation cancelled; the {validated} verdicts that arrived are kept"
            ));
            return Vec::new();
        }
        if self.archive.members.is_empty() {
            self.warn("nothing to validate yet");
            return Vec::new();
        }
        let designs: Vec<Design> = self.jobs.unvalidated(&self.archive.members);
        if designs.is_empty() {
            self.say(self.jobs.front_summary(&self.archive.members));
            return Vec::new();
        }
        let count = designs.len();
        let effect = self.jobs.start_front(designs, &self.archive.scenario);
        self.say(format!(
            "validating {count} designs in the background (runs until decided); v cancels"
        ));
        vec![effect]
    }

    /// `b`: the next baseline.
    fn cycle_baseline(&mut self) {
        let nb = self.archive.scenario.baselines.len().max(1);
        self.show_baseline((self.options.baseline + 1) % nb);
    }

    /// Shows `baseline`; a class filter follows it.
    fn show_baseline(&mut self, baseline: usize) {
        self.options.baseline = baseline;
        if let Some(f) = &self.archive.filter
            && let Ok(next) = TableFilter::parse(&f.text, baseline)
        {
            self.archive.filter = next;
            self.archive.sort_order(self.options.sort);
        }
    }

    /// `Tab`: the next pane of the layout shown.
    fn cycle_pane(&mut self) {
        let options = &mut self.options;
        let panes: &[Pane] = if options.wide {
            &Pane::WIDE
        } else {
            &Pane::ALL
        };
        options.pane = match panes.iter().position(|&p| p == options.pane) {
            Some(k) => panes[(k + 1) % panes.len()],
            None => panes[0],
        };
    }

    /// `a`: pins the selected design as A, or unpins it when it is A.
    fn toggle_pin(&mut self) {
        let Some(k) = self.archive.selected else {
            self.warn("nothing to pin yet");
            return;
        };
        if self.archive.pinned_index() == Some(k) {
            self.archive.pinned = None;
            self.say("unpinned");
            return;
        }
        let number = self.archive.number(k);
        let member = self.archive.members[k].clone();
        self.archive.pinned = Some(Pinned { number, member });
        self.say(format!(
            "pinned #{number} as A: select another design to compare (a again unpins)"
        ));
    }

    /// `K`: selects the knee.
    fn select_knee(&mut self) {
        match self.archive.knee {
            Some(k) => {
                self.archive.selected = Some(k);
                self.say(format!("selected the knee, #{}", self.archive.number(k)));
            }
            None => self.warn("no front yet"),
        }
    }

    /// `<` `>`: moves \[Mission\]'s time cursor within 0..=horizon_steps. When it leaves the
    /// window of the baseline shown, the phase it enters (the first baseline whose window
    /// holds it) is shown instead, as `b` would.
    fn move_epoch(&mut self, delta: isize) {
        let scenario = &self.archive.scenario;
        let horizon = scenario.dynamics.horizon_steps;
        let k = self.options.epoch.saturating_add_signed(delta).min(horizon);
        self.options.epoch = k;
        if !in_window(scenario, self.options.baseline, k)
            && let Some(b) = phase_at(scenario, k)
        {
            self.show_baseline(b);
        }
    }

    /// `g`: \[Topology\] shows the next filter alone, then every filter.
    fn cycle_topology_filter(&mut self) {
        let hosts = self.archive.filter_hosts(self.options.baseline);
        self.options.topology_filter = match self.options.topology_filter {
            None => hosts.first().copied(),
            Some(h) => hosts
                .iter()
                .position(|&x| x == h)
                .and_then(|k| hosts.get(k + 1).copied()),
        };
    }
}
