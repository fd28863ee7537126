//! The progress of a headless run on stderr: an indicatif bar on a terminal, a status line
//! now and then in a batch job's log.

use crate::model::Algorithm;
use crate::optimize::{Annealer, Phase, Progress, hypervolume};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between progress updates on a terminal.
const PROGRESS_EVERY: Duration = Duration::from_millis(200);

/// The progress bar of a headless run on a terminal (indicatif: elapsed time, analyses of
/// the schedule, the status text, estimated time left). When stderr is not a terminal (a
/// batch job's log) a run that lasts longer than [`LOG_AFTER`] writes a plain status line
/// then and every [`LOG_EVERY`] after; short runs write nothing.
pub(super) struct Bar {
    bar: Option<ProgressBar>,
    last: Option<Instant>,
    logged: Option<Duration>,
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

/// When a run without a terminal writes its first status line, and how often after that.
const LOG_AFTER: Duration = Duration::from_secs(10);
const LOG_EVERY: Duration = Duration::from_secs(60);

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
            logged: None,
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
            if !last && log_due(self.logged, elapsed) {
                self.logged = Some(elapsed);
                let text = status_text(a, reference, elapsed);
                eprintln!("coopnav: {:.0} s: {text}", elapsed.as_secs_f64());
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

/// Whether a run without a terminal, last logged at `logged` (None: never), writes a status
/// line at `elapsed`.
fn log_due(logged: Option<Duration>, elapsed: Duration) -> bool {
    match logged {
        None => elapsed >= LOG_AFTER,
        Some(at) => elapsed >= at + LOG_EVERY,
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
            "topology polish {}/{}  {} evals ({:.0}/s, {} threads)  archive {}  HV {:.6e}",
            p.polish_analyses, p.polish_budget, p.evaluations, rate, threads, p.archive, hv
        ),
        Phase::Annealing | Phase::Finished => format!(
            "{}  {} evals ({:.0}/s, {search}, {} threads)  archive {}  HV {:.6e}",
            if search.starts_with("nsga2") {
                format!("generation {}/{}", p.level, p.total_levels)
            } else {
                format!(
                    "level {}/{}  T {:.3}",
                    p.level, p.total_levels, p.temperature
                )
            },
            p.evaluations,
            rate,
            threads,
            p.archive,
            hv
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_without_terminal_starts_after_ten_seconds_then_every_minute() {
        let s = Duration::from_secs;
        assert!(!log_due(None, s(9)));
        assert!(log_due(None, s(10)));
        assert!(!log_due(Some(s(10)), s(69)));
        assert!(log_due(Some(s(10)), s(70)));
        assert!(log_due(Some(s(70)), s(200)));
    }
}
