//! The status line (temperature, or the nsga2 population, archive, a running front
//! validation's designs and percent, hypervolume, rate) and the hint line (a problem, a
//! message, or the keys that apply now).

use super::{accent, compact, muted};
use crate::model::Algorithm;
use crate::tui::app::App;
use crate::worker::RunState;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

/// The run state's label and colour.
pub(crate) fn state_label(app: &App) -> (&'static str, Color) {
    match app.archive.state() {
        None | Some(RunState::Starting) => ("STARTING", Color::Blue),
        Some(RunState::Running) if app.pause_requested => ("PAUSING", Color::Blue),
        Some(RunState::Running) => ("RUNNING", Color::Green),
        Some(RunState::Paused) => ("PAUSED", Color::Magenta),
        Some(RunState::Finished) => ("FINISHED", Color::Green),
        Some(RunState::Infeasible(_)) => ("INFEASIBLE", Color::Red),
        Some(RunState::Failed(_)) => ("FAILED", Color::Red),
    }
}

/// Draws both lines.
pub fn render(f: &mut Frame, status_area: Rect, hint_area: Rect, app: &App) {
    let mut line = status_line(app, false);
    if line.width() > usize::from(status_area.width) {
        line = status_line(app, true);
    }
    f.render_widget(Paragraph::new(line), status_area);
    f.render_widget(Paragraph::new(hint_line(app)), hint_area);
}

/// The status line: nothing before the first snapshot; `brief` leaves out the effort's
/// candidates per level, for a narrow terminal.
fn status_line(app: &App, brief: bool) -> Line<'static> {
    let sep = || Span::styled(" │ ", muted());
    let mut spans = Vec::new();
    if let Some(s) = &app.archive.snapshot {
        // A finished run's temperature and rate say nothing; its verdict needs the room at 80
        // columns.
        let finished = s.state == RunState::Finished;
        if !finished {
            spans.push(Span::raw(match s.scenario.optimizer.algorithm {
                Algorithm::Annealing => format!("T {}", compact(s.temperature)),
                Algorithm::Nsga2 => format!("nsga2 pop {}", s.scenario.optimizer.population),
            }));
            spans.push(sep());
        }
        let shown = if app.archive.filter.is_some() {
            format!(
                "archive {} ({} shown)",
                s.archive.len(),
                app.archive.order.len()
            )
        } else {
            format!("archive {}", s.archive.len())
        };
        spans.push(Span::raw(shown));
        spans.push(sep());
        if let Some(r) = app.jobs.front.running() {
            spans.push(Span::styled(
                format!("MC {}/{} {}%", r.validated, r.designs, r.percent()),
                Style::default().fg(Color::Blue),
            ));
            spans.push(sep());
        }
        spans.push(Span::raw(format!("HV {:.3e}", s.hypervolume)));
        spans.push(sep());
        let rate = match s.state {
            RunState::Running | RunState::Starting if s.evals_per_sec > 0.0 => {
                format!("{:.0} eval/s", s.evals_per_sec)
            }
            RunState::Running | RunState::Starting => "measuring eval/s".to_string(),
            _ => "0 eval/s".to_string(),
        };
        if !finished {
            spans.push(Span::raw(rate));
            spans.push(sep());
        }
        spans.push(Span::raw(format!("seed {}", app.seed)));
        spans.extend(effort_spans(s, brief));
    }
    Line::from(spans)
}

/// The run's effort and, once it has finished, whether its front was still improving
/// (docs/model.md#convergence-verdict); nothing before a run has an effort. A running run
/// shows its candidates per level unless `brief`.
fn effort_spans(s: &crate::worker::Snapshot, brief: bool) -> Vec<Span<'static>> {
    use crate::optimize::convergence::{CONVERGED_GAIN, Verdict};
    let (name, inner) = &s.effort;
    if name.is_empty() {
        return Vec::new();
    }
    let effort = match s.convergence {
        None if !brief => format!("effort {name} ({inner}/level)"),
        _ => format!("effort {name}"),
    };
    let mut spans = vec![Span::styled(" │ ", muted()), Span::raw(effort)];
    let pct = |g: f64| format!("{:.2} %", 100.0 * g);
    let verdict = match s.convergence {
        Some(Verdict::Converged { gain, .. }) => {
            Some((format!("converged +{}", pct(gain)), Color::Green))
        }
        Some(Verdict::Improving { gain, .. }) if gain >= CONVERGED_GAIN => {
            Some((format!("NOT converged +{}", pct(gain)), Color::Yellow))
        }
        Some(Verdict::Improving { per_gene, .. }) => {
            Some((format!("NOT converged, {per_gene:.0}/gene"), Color::Yellow))
        }
        Some(Verdict::Unknown) => Some(("convergence not judged".to_string(), Color::Blue)),
        None => None,
    };
    if let Some((text, colour)) = verdict {
        spans.push(Span::styled(" │ ", muted()));
        spans.push(Span::styled(text, Style::default().fg(colour)));
    }
    spans
}

/// The hint line: the problem of an infeasible or failed run, the last message, or the keys.
fn hint_line(app: &App) -> Line<'static> {
    let problem = match app.archive.state() {
        Some(RunState::Infeasible(m) | RunState::Failed(m)) => Some(m.clone()),
        _ => None,
    };
    if let Some(p) = problem {
        Line::from(Span::styled(p, Style::default().fg(Color::Red)))
    } else if let Some(status) = &app.status {
        let colour = if status.error {
            Color::Red
        } else {
            Color::Blue
        };
        Line::from(Span::styled(
            status.text.clone(),
            Style::default().fg(colour),
        ))
    } else {
        let pause = match app.archive.state() {
            Some(RunState::Paused) => " resume  ",
            Some(RunState::Running | RunState::Starting) | None => " pause  ",
            _ => " (done)  ",
        };
        let mut spans = Vec::new();
        for (k, t) in [
            ("?", " help  "),
            ("space", pause),
            ("r", " restart  "),
            ("a", " pin  "),
            ("K", " knee  "),
            ("f", " filter  "),
            ("e", " export  "),
            ("q", " quit"),
        ] {
            spans.push(Span::styled(k, accent()));
            spans.push(Span::raw(t));
        }
        Line::from(spans)
    }
}
