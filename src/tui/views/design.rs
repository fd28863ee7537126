//! The selected design: [SC] the level matrix, [MT] the three measurement layers and [FT] the
//! fusion matrix with the shown baseline's class, costs and per-UAV worst ratios.

use super::{compact, panel};
use crate::tui::app::App;
use crate::worker::ArchiveMember;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

fn head() -> Style {
    Style::default().fg(Color::Yellow)
}

fn cell(on: bool, text: String) -> Span<'static> {
    if on {
        Span::styled(
            text,
            Style::default()
                .fg(Color::Green)
                .add_modifier(Modifier::BOLD),
        )
    } else {
        Span::styled(text, Style::default().fg(Color::DarkGray))
    }
}

fn nothing(f: &mut Frame, area: Rect, title: String) {
    f.render_widget(
        Paragraph::new("no design selected").block(panel(title)),
        area,
    );
}

/// The baseline's name, for titles.
fn baseline_name(app: &App) -> String {
    app.scenario
        .baselines
        .get(app.baseline)
        .map_or_else(String::new, |b| {
            format!(
                "{} {}/{} (b)",
                b.name,
                app.baseline + 1,
                app.scenario.baselines.len()
            )
        })
}

/// [SC].
pub fn render_sc(f: &mut Frame, area: Rect, app: &App) {
    let Some(m) = app.selected_member() else {
        return nothing(f, area, "[SC]".to_string());
    };
    let sc = &m.design.sc;
    let n = sc.n();
    let mut lines = Vec::new();
    let mut header = vec![Span::raw("       ")];
    for i in 0..n {
        header.push(Span::styled(
            format!("{:>3}", format!("U{}", i + 1)),
            head(),
        ));
    }
    lines.push(Line::from(header));
    for (name, row) in [("GNSS", &sc.gnss), ("UWB", &sc.uwb), ("vision", &sc.vision)] {
        let mut spans = vec![Span::styled(format!("{name:<7}"), head())];
        for &level in row.iter() {
            spans.push(cell(level > 0, format!("{level:>3}")));
        }
        lines.push(Line::from(spans));
    }
    lines.push(Line::from(format!(
        "sensor cost {}",
        compact(m.evaluation.sensor_cost)
    )));
    let title = "[SC]".to_string();
    f.render_widget(Paragraph::new(lines).block(panel(title)), area);
}

/// [MT] of the shown baseline.
pub fn render_mt(f: &mut Frame, area: Rect, app: &App) {
    let title = format!("[MT] {}", baseline_name(app));
    let Some((m, b)) = shown(app) else {
        return nothing(f, area, title);
    };
    let t = &m.design.topologies[b];
    let n = t.n();
    // Spaced bits when they fit, packed bits otherwise.
    let spaced = 2 + 3 * 2 * n + 2 * 2 <= area.width.saturating_sub(2) as usize;
    let (one, zero, sep) = if spaced {
        ("1 ", "· ", "│ ")
    } else {
        ("1", "·", "│")
    };
    let mut header = vec![Span::raw("  ")];
    for layer in 0..3 {
        let w = if spaced { 2 * n + 2 } else { n + 1 };
        header.push(Span::styled(
            format!("{:<w$}", format!("L{}", layer + 1)),
            head(),
        ));
    }
    let mut lines = vec![Line::from(header)];
    for i in 0..n {
        let mut spans = vec![Span::styled(format!("{:<2}", i + 1), head())];
        for layer in 0..3 {
            for j in 0..n {
                let on = t.mt(layer, i, j);
                spans.push(cell(on, if on { one.into() } else { zero.into() }));
            }
            if layer < 2 {
                spans.push(Span::styled(sep, Style::default().fg(Color::DarkGray)));
            }
        }
        lines.push(Line::from(spans));
    }
    f.render_widget(Paragraph::new(lines).block(panel(title)), area);
}

fn shown(app: &App) -> Option<(&ArchiveMember, usize)> {
    let m = app.selected_member()?;
    (app.baseline < m.design.topologies.len()).then_some((m, app.baseline))
}

/// [FT] of the shown baseline, with its class, costs and per-UAV worst-ratio bars.
pub fn render_ft(f: &mut Frame, area: Rect, app: &App) {
    let title = format!("[FT] {}", baseline_name(app));
    let Some((m, b)) = shown(app) else {
        return nothing(f, area, title);
    };
    let t = &m.design.topologies[b];
    let n = t.n();
    let mut header = vec![Span::styled("FT ", head())];
    for j in 0..n {
        header.push(Span::styled(
            format!("{:>3}", format!("F{}", j + 1)),
            head(),
        ));
    }
    let mut lines = vec![Line::from(header)];
    for i in 0..n {
        let mut spans = vec![Span::styled(format!("U{:<2}", i + 1), head())];
        for j in 0..n {
            let on = t.ft(i, j);
            spans.push(cell(on, if on { "  1".into() } else { "  ·".into() }));
        }
        lines.push(Line::from(spans));
    }
    if let Some(be) = m.evaluation.baselines.get(b) {
        lines.push(Line::from(Span::styled(
            be.architecture.name(),
            Style::default()
                .fg(Color::Cyan)
                .add_modifier(Modifier::BOLD),
        )));
        lines.push(Line::from(format!(
            "comm {}  comp {}",
            be.communication_cost, be.computation_complexity
        )));
        let inner = area.width.saturating_sub(2) as usize;
        let bar_width = inner.saturating_sub(12).max(4);
        for (i, &r) in be.uav_ratio.iter().enumerate() {
            let filled = ((r.min(1.0) * bar_width as f64).floor() as usize).min(bar_width);
            let colour = if r <= 1.0 { Color::Green } else { Color::Red };
            lines.push(Line::from(vec![
                Span::styled(format!("U{:<2}", i + 1), head()),
                Span::styled("█".repeat(filled), Style::default().fg(colour)),
                Span::styled(
                    "░".repeat(bar_width - filled),
                    Style::default().fg(Color::DarkGray),
                ),
                Span::raw(format!(" {r:.3}")),
                Span::styled(
                    if r > 1.0 { "!" } else { "" },
                    Style::default().fg(Color::Red),
                ),
            ]));
        }
        lines.push(Line::from(Span::styled(
            "bar: ratio to requirement",
            Style::default().fg(Color::DarkGray),
        )));
    }
    f.render_widget(Paragraph::new(lines).block(panel(title)), area);
}
