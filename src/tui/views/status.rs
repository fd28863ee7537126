//! The status line (temperature, or the nsga2 population, archive, a running front validation's designs and percent,
//! hypervolume, rate) and the hint line (a problem, a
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
    match app.state() {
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
    let sep = || Span::styled(" │ ", muted());
    let mut spans = Vec::new();
    let problem = match app.state() {
        Some(RunState::Infeasible(m) | RunState::Failed(m)) => Some(m.clone()),
        _ => None,
    };
    if let Some(s) = &app.snapshot {
        spans.push(Span::raw(match s.scenario.optimizer.algorithm {
            Algorithm::Annealing => format!("T {}", compact(s.temperature)),
            Algorithm::Nsga2 => format!("nsga2 pop {}", s.scenario.optimizer.population),
        }));
        spans.push(sep());
        let shown = if app.filter.is_some() {
            format!("archive {} ({} shown)", s.archive.len(), app.order.len())
        } else {
            format!("archive {}", s.archive.len())
        };
        spans.push(Span::raw(shown));
        spans.push(sep());
        if let Some(r) = app.front.running() {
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
        spans.push(Span::raw(rate));
        spans.push(sep());
        spans.push(Span::raw(format!("seed {}", app.seed)));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), status_area);

    let hint = if let Some(p) = problem {
        Line::from(Span::styled(p, Style::default().fg(Color::Red)))
    } else if let Some((text, error)) = &app.message {
        let colour = if *error { Color::Red } else { Color::Blue };
        Line::from(Span::styled(text.clone(), Style::default().fg(colour)))
    } else {
        let pause = match app.state() {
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
    };
    f.render_widget(Paragraph::new(hint), hint_area);
}
