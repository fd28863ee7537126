//! The selected design: [SC] the level matrix, [MT] the three measurement layers and [FT] the
//! fusion matrix with the shown baseline's class, costs and per-UAV worst ratios.

use super::{accent, compact, muted, panel};
use crate::tui::app::App;
use crate::worker::ArchiveMember;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

fn head() -> Style {
    accent()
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
        Span::styled(text, muted())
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
    app.archive
        .scenario
        .baselines
        .get(app.options.baseline)
        .map_or_else(String::new, |b| {
            format!(
                "{} {}/{} (b)",
                b.name,
                app.options.baseline + 1,
                app.archive.scenario.baselines.len()
            )
        })
}

/// [SC].
pub fn render_sc(f: &mut Frame, area: Rect, app: &App) {
    let Some(m) = app.archive.selected_member() else {
        return nothing(f, area, "[SC]".to_string());
    };
    let sc = &m.design.sc;
    let n = sc.n();
    // Three cells per UAV while they fit, else two (the UAV number alone above its level).
    let w = if 7 + 3 * n <= usize::from(area.width.saturating_sub(2)) {
        3
    } else {
        2
    };
    let mut lines = Vec::new();
    let mut header = vec![Span::raw("       ")];
    for i in 0..n {
        let label = if w == 3 {
            format!("U{}", i + 1)
        } else {
            (i + 1).to_string()
        };
        header.push(Span::styled(format!("{label:>w$}"), head()));
    }
    lines.push(Line::from(header));
    for (name, row) in [("GNSS", &sc.gnss), ("UWB", &sc.uwb), ("vision", &sc.vision)] {
        let mut spans = vec![Span::styled(format!("{name:<7}"), head())];
        for &level in row.iter() {
            spans.push(cell(level > 0, format!("{level:>w$}")));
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
    let spaced = 3 + 3 * 2 * n + 2 * 2 <= area.width.saturating_sub(2) as usize;
    let (one, zero, sep) = if spaced {
        ("1 ", "· ", "│ ")
    } else {
        ("1", "·", "│")
    };
    let mut header = vec![Span::raw("   ")];
    for layer in 0..3 {
        let w = if spaced { 2 * n + 2 } else { n + 1 };
        header.push(Span::styled(
            format!("{:<w$}", format!("L{}", layer + 1)),
            head(),
        ));
    }
    let mut lines = vec![Line::from(header)];
    for i in 0..n {
        let mut spans = vec![Span::styled(format!("{:<3}", i + 1), head())];
        for layer in 0..3 {
            for j in 0..n {
                let on = t.mt(layer, i, j);
                spans.push(cell(on, if on { one.into() } else { zero.into() }));
            }
            if layer < 2 {
                spans.push(Span::styled(sep, muted()));
            }
        }
        lines.push(Line::from(spans));
    }
    f.render_widget(Paragraph::new(lines).block(panel(title)), area);
}

fn shown(app: &App) -> Option<(&ArchiveMember, usize)> {
    let m = app.archive.selected_member()?;
    (app.options.baseline < m.design.topologies.len()).then_some((m, app.options.baseline))
}

/// [FT] of the shown baseline, with its class, costs and per-UAV worst-ratio bars.
pub fn render_ft(f: &mut Frame, area: Rect, app: &App) {
    let title = format!("[FT] {}", baseline_name(app));
    let Some((m, b)) = shown(app) else {
        return nothing(f, area, title);
    };
    let t = &m.design.topologies[b];
    let n = t.n();
    let mut lines = Vec::new();
    // The matrix while it fits with the bars; otherwise its rows as "UAV→filter" (each row
    // of FT has one 1: the same information).
    if 2 * n + 5 <= usize::from(area.height.saturating_sub(2)) {
        let mut header = vec![Span::styled("FT ", head())];
        for j in 0..n {
            header.push(Span::styled(
                format!("{:>3}", format!("F{}", j + 1)),
                head(),
            ));
        }
        lines.push(Line::from(header));
        for i in 0..n {
            let mut spans = vec![Span::styled(format!("U{:<2}", i + 1), head())];
            for j in 0..n {
                let on = t.ft(i, j);
                spans.push(cell(on, if on { "  1".into() } else { "  ·".into() }));
            }
            lines.push(Line::from(spans));
        }
    } else {
        let mut spans = vec![Span::styled("FT UAV→filter ", head())];
        for (i, h) in t.host.iter().enumerate() {
            spans.push(Span::raw(format!("{}→F{} ", i + 1, h + 1)));
        }
        lines.push(Line::from(spans));
    }
    if let Some(be) = m.evaluation.baselines.get(b) {
        lines.push(Line::from(vec![
            Span::styled(
                format!("{} ", crate::tui::views::arch_tag(be.architecture)),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw(be.architecture.name()),
        ]));
        lines.push(Line::from(vec![
            Span::styled("comm ", muted()),
            Span::raw(be.communication_cost.to_string()),
            Span::styled("  comp ", muted()),
            Span::raw(be.computation_complexity.to_string()),
            Span::styled(" (this baseline)", muted()),
        ]));
        let inner = area.width.saturating_sub(2) as usize;
        let bar_width = inner.saturating_sub(12).max(6);
        for (i, &r) in be.uav_ratio.iter().enumerate() {
            lines.push(ratio_bar(i, r, bar_width));
        }
        lines.push(Line::from(Span::styled(
            format!("bar: ratio, │ = 1, full = {BAR_SCALE}"),
            muted(),
        )));
    }
    f.render_widget(
        Paragraph::new(lines)
            .wrap(ratatui::widgets::Wrap { trim: false })
            .block(panel(title)),
        area,
    );
}

/// The ratio a full bar stands for.
const BAR_SCALE: f64 = 1.5;

/// One UAV's ratio as a bar with the requirement (ratio 1) marked `│`: green up to 1, red
/// beyond (and `!`).
fn ratio_bar(i: usize, r: f64, width: usize) -> Line<'static> {
    let at = |x: f64| ((x / BAR_SCALE * width as f64).round() as usize).min(width);
    let filled = at(r.max(0.0));
    let line = at(1.0).min(width.saturating_sub(1));
    let colour = if r <= 1.0 { Color::Green } else { Color::Red };
    let mut spans = vec![Span::styled(format!("U{:<3}", i + 1), head())];
    for c in 0..width {
        let span = if c == line {
            Span::styled("│", Style::default().add_modifier(Modifier::BOLD))
        } else if c < filled {
            Span::styled("█", Style::default().fg(colour))
        } else {
            Span::styled("░", muted())
        };
        spans.push(span);
    }
    spans.push(Span::raw(format!(" {r:.3}")));
    spans.push(Span::styled(
        if r > 1.0 { "!" } else { "" },
        Style::default().fg(Color::Red),
    ));
    Line::from(spans)
}
