//! The progress of a headless run on stderr: an indicatif bar on a terminal, a status line
//! now and then in a batch job's log.

use super::super::status_log::StatusLog;
use crate::model::Algorithm;
use crate::model::text::fixed;
use crate::optimize::{Annealer, Phase, Progress, hypervolume};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between progress updates on a terminal.
const PROGRESS_EVERY: Duration = Duration::from_millis(200);

/// The progress bar of a headless run on a terminal (indicatif: elapsed time, analyses of
/// the schedule, the status text, estimated time left). When stderr is not a terminal (a
/// batch job's log) the run writes the plain status lines of [`StatusLog`].
pub(super) struct Bar {
    bar: Option<ProgressBar>,
    last: Option<Instant>,
    log: StatusLog,
    /// The bar shows the schedule (bar and ETA): off before and during the start-up, which
    /// has no share of the schedule to show.
    scheduled: bool,
}

/// The bar's look: the clock and the message, with the bar and the estimated time left once
/// the schedule runs.
fn bar_style(scheduled: bool) -> ProgressStyle {
    let template = if scheduled {
        "{elapsed_precise} [{bar:20}] {msg}  ETA {eta}"
    } else {
        "{elapsed_precise} {msg}"
    };
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

impl Bar {
    /// The bar on a terminal, else the batch log.
    pub(super) fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(0);
            bar.set_style(bar_style(false));
            // The clock keeps ticking while one step takes long (a step of a 60-UAV start-up
            // is one analysis of a 360-state filter, tens of seconds): the run never looks
            // hung.
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        });
        Self {
            bar,
            last: None,
            log: StatusLog::default(),
            scheduled: false,
        }
    }

    /// A message before the run starts.
    pub(super) fn note(&self, text: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(text.to_string());
            bar.tick();
        }
    }

    /// Shows the state (at most every [`PROGRESS_EVERY`] unless `last`); removes the bar at
    /// the end.
    pub(super) fn update(
        &mut self,
        a: &Annealer,
        reference: [f64; 3],
        elapsed: Duration,
        last: bool,
    ) {
        let Some(bar) = &self.bar else {
            if !last {
                self.log
                    .offer(elapsed, || status_text(a, reference, elapsed));
            }
            return;
        };
        if !last && self.last.is_some_and(|t| t.elapsed() < PROGRESS_EVERY) {
            return;
        }
        self.last = Some(Instant::now());
        let p = a.progress();
        let scheduled = p.phase != Phase::Sampling;
        if scheduled != self.scheduled {
            self.scheduled = scheduled;
            bar.set_style(bar_style(scheduled));
        }
        // The bar and its ETA count analyses, the start-up's descents and the polish's
        // included (a level count leaves the polish out: up to a third of the wall at N = 20).
        bar.set_length(p.total_candidates);
        bar.set_position(p.evaluations.min(p.total_candidates));
        bar.set_message(status_text(a, reference, elapsed));
        if last {
            bar.finish_and_clear();
        }
    }

    /// Removes the bar (a run that fails).
    pub(super) fn clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The status text of a run now.
fn status_text(a: &Annealer, reference: [f64; 3], elapsed: Duration) -> String {
    let hv = hypervolume(&a.archive().points(), reference);
    progress_text(&a.progress(), hv, &search_label(a), a.threads(), elapsed)
}

/// How the run searches: `8 chains`, or `nsga2, population 200`.
pub(super) fn search_label(a: &Annealer) -> String {
    match a.algorithm() {
        Algorithm::Annealing => format!("{} chains", a.chain_count()),
        Algorithm::Nsga2 => format!(
            "nsga2, population {}",
            a.scenario().optimizer.population.max(2)
        ),
    }
}

/// The status text of a run (pure: the text only).
fn progress_text(p: &Progress, hv: f64, search: &str, threads: usize, elapsed: Duration) -> String {
    let rate = p.evaluations as f64 / elapsed.as_secs_f64().max(1e-9);
    match p.phase {
        Phase::Sampling => format!(
            "start-up: {}/{} feasible samples, {}{} evaluations",
            p.samples_found,
            p.samples_wanted,
            if p.descents > 0 {
                format!("{}/{} cost descents, ", p.descents_done, p.descents)
            } else {
                String::new()
            },
            p.evaluations + p.evaluations_ahead
        ),
        Phase::Polishing => format!(
            "topology polish {}/{}  {} evals ({}/s, {} threads)  archive {}  HV {:.6e}",
            p.polish_analyses,
            p.polish_budget,
            p.evaluations,
            fixed(rate, 0),
            threads,
            p.archive,
            hv
        ),
        Phase::Annealing | Phase::Finished => format!(
            "{}  {} evals ({}/s, {search}, {} threads)  archive {}  HV {:.6e}",
            if search.starts_with("nsga2") {
                format!("generation {}/{}", p.level, p.total_levels)
            } else {
                format!(
                    "level {}/{}  T {}",
                    p.level,
                    p.total_levels,
                    fixed(p.temperature, 3)
                )
            },
            p.evaluations,
            fixed(rate, 0),
            threads,
            p.archive,
            hv
        ),
    }
}
