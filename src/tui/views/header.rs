//! The header: scenario, run state, elapsed time, level k of K with a progress bar and the time
//! left, evaluations, and the hypervolume's history as a sparkline.

use super::{accent, muted, status::state_label};
use crate::model::Algorithm;
use crate::tui::app::App;
use crate::worker::RunState;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use std::time::Duration;

/// `m:ss` (or `h:mm:ss`).
pub(crate) fn clock(d: Duration) -> String {
    let s = d.as_secs();
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

/// An evaluation count in at most 5 characters: 950, 12.3k, 4.56M.
pub(crate) fn count(n: u64) -> String {
    let x = n as f64;
    if n < 10_000 {
        n.to_string()
    } else if n < 1_000_000 {
        format!("{:.1}k", x / 1e3)
    } else {
        format!("{:.2}M", x / 1e6)
    }
}

/// The last `width` values as a sparkline of eight levels, scaled between their extremes.
pub(crate) fn sparkline(values: &[f64], width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let tail = &values[values.len().saturating_sub(width)..];
    let lo = tail.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = tail.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    tail.iter()
        .map(|&v| {
            let k = if hi > lo {
                ((v - lo) / (hi - lo) * 7.0).round() as usize
            } else {
                7
            };
            BARS[k.min(7)]
        })
        .collect()
}

/// The time left at the run's pace so far: elapsed / analyses done × analyses to go. In
/// analyses, not levels: the start-up's descents and the polish spend a third of a run's
/// analyses each at most, outside the levels (at N = 20 the polish alone took a third of the
/// wall), so levels done would leave them out.
pub(crate) fn time_left(elapsed: Duration, done: u64, planned: u64) -> Option<Duration> {
    (done > 0 && planned > done).then(|| elapsed.mul_f64((planned - done) as f64 / done as f64))
}

/// Draws the header line.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (label, colour) = state_label(app);
    let name = match &app.archive.opened {
        Some(p) => format!(
            "{} ({})",
            app.archive.scenario.name,
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        ),
        None => app.archive.scenario.name.clone(),
    };
    // A front optimized against a fraction of the requirements says so.
    let name = match app.archive.scenario.analysis.margin_note() {
        Some(m) => format!("{name} margin {m}"),
        None => name,
    };
    let mut spans = vec![
        Span::styled(name, Style::default().add_modifier(Modifier::BOLD)),
        Span::raw(" "),
        Span::styled(
            label,
            Style::default().fg(colour).add_modifier(Modifier::BOLD),
        ),
    ];
    if let Some(s) = &app.archive.snapshot {
        spans.push(Span::raw(format!(" {} ", clock(s.elapsed))));
        // During the polish the bar shows its walks; the levels are all done.
        let (unit, step, total) = match (s.polish, s.scenario.optimizer.algorithm) {
            (Some((done, budget)), _) => ("polish ", done, budget),
            (None, Algorithm::Annealing) => ("level ", s.step as u64, s.total_steps as u64),
            (None, Algorithm::Nsga2) => ("gen ", s.step as u64, s.total_steps as u64),
        };
        spans.push(Span::styled(unit, muted()));
        spans.push(Span::raw(format!("{step}/{total} ")));
        let bar = 10u64;
        let full = (step * bar).checked_div(total).unwrap_or(0).min(bar) as usize;
        spans.push(Span::styled("█".repeat(full), accent()));
        spans.push(Span::styled("░".repeat(bar as usize - full), muted()));
        let going = matches!(s.state, RunState::Running | RunState::Starting);
        if let Some(left) = time_left(s.elapsed, s.evaluated, s.planned)
            && going
        {
            spans.push(Span::raw(format!(" ~{} left", clock(left))));
        }
        spans.push(Span::raw(format!(" {} evals ", count(s.evaluated))));
        if !app.archive.hv_history.is_empty() {
            spans.push(Span::styled("HV ", muted()));
            spans.push(Span::styled(
                sparkline(&app.archive.hv_history, 16),
                accent(),
            ));
        }
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        assert_eq!(clock(Duration::from_secs(75)), "1:15");
        assert_eq!(clock(Duration::from_secs(3725)), "1:02:05");
        assert_eq!(count(950), "950");
        assert_eq!(count(12_345), "12.3k");
        assert_eq!(count(4_560_000), "4.56M");
        assert_eq!(sparkline(&[1.0, 2.0, 3.0], 16), "▁▅█");
        assert_eq!(sparkline(&[5.0; 3], 2), "██");
        assert_eq!(
            time_left(Duration::from_secs(10), 2000, 10_000),
            Some(Duration::from_secs(40))
        );
        assert_eq!(time_left(Duration::from_secs(10), 0, 10_000), None);
        assert_eq!(time_left(Duration::from_secs(10), 10_000, 10_000), None);
    }
}
