//! The status line (run state and figures) and the hint line (message or key reminders).

use super::compact;
use crate::tui::app::App;
use crate::worker::RunState;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

/// Draws both lines.
pub fn render(f: &mut Frame, status_area: Rect, hint_area: Rect, app: &App) {
    let bold = |c: Color| Style::default().fg(c).add_modifier(Modifier::BOLD);
    let sep = || Span::styled(" │ ", Style::default().fg(Color::DarkGray));
    let mut spans = Vec::new();
    let mut problem = None;
    match app.state() {
        None => spans.push(Span::styled("STARTING", bold(Color::Yellow))),
        Some(state) => {
            let (label, colour) = match state {
                RunState::Starting => ("STARTING", Color::Yellow),
                RunState::Running if app.pause_requested => ("PAUSING", Color::Yellow),
                RunState::Running => ("RUNNING", Color::Green),
                RunState::Paused => ("PAUSED", Color::Yellow),
                RunState::Finished => ("FINISHED", Color::Cyan),
                RunState::Infeasible(m) => {
                    problem = Some(m.clone());
                    ("INFEASIBLE", Color::Red)
                }
                RunState::Failed(m) => {
                    problem = Some(m.clone());
                    ("FAILED", Color::Red)
                }
            };
            spans.push(Span::styled(label, bold(colour)));
        }
    }
    if let Some(s) = &app.snapshot {
        spans.push(sep());
        spans.push(Span::raw(format!(
            "T {} step {}/{}",
            compact(s.temperature),
            s.step,
            s.total_steps
        )));
        spans.push(sep());
        spans.push(Span::raw(format!("archive {}", s.archive.len())));
        spans.push(sep());
        spans.push(Span::raw(format!("HV {:.3e}", s.hypervolume)));
        spans.push(sep());
        spans.push(Span::raw(format!("{:.0} eval/s", s.evals_per_sec)));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), status_area);

    let hint = if let Some(p) = problem {
        Line::from(Span::styled(p, Style::default().fg(Color::Red)))
    } else if let Some((text, error)) = &app.message {
        let colour = if *error { Color::Red } else { Color::Cyan };
        Line::from(Span::styled(text.clone(), Style::default().fg(colour)))
    } else {
        let key = |k: &'static str| Span::styled(k, bold(Color::Yellow));
        let txt = |t: &'static str| Span::styled(t, Style::default().fg(Color::Gray));
        Line::from(vec![
            key("?"),
            txt(" help  "),
            key("space"),
            txt(" pause  "),
            key("w"),
            txt(" requirements  "),
            key("e"),
            txt(" export  "),
            key("b"),
            txt(" baseline  "),
            key("q"),
            txt(" quit"),
        ])
    };
    f.render_widget(Paragraph::new(hint), hint_area);
}
