//! [Archive]: the archive as a sortable table that follows the selection.

use super::{compact, panel};
use crate::eval::Architecture;
use crate::tui::app::{App, worst_ratio};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::widgets::{Row, Table, TableState};

/// A two-letter architecture tag.
pub(crate) fn arch_tag(a: Architecture) -> &'static str {
    match a {
        Architecture::FullyCentralized => "FC",
        Architecture::LocallyCentralized => "LC",
        Architecture::LocallyDecentralized => "LD",
        Architecture::FullyDecentralized => "FD",
    }
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let title = format!("[Archive] {} by {} (s)", app.archive.len(), app.sort.name());
    let header = Row::new(["#", "sensor", "comm", "comp", "arch", "ratio"]).style(
        Style::default()
            .fg(Color::Yellow)
            .add_modifier(Modifier::BOLD),
    );
    let rows = app.order.iter().map(|&k| {
        let m = &app.archive[k];
        let e = &m.evaluation;
        let arch = e
            .baselines
            .get(app.baseline)
            .map_or("?", |b| arch_tag(b.architecture));
        Row::new([
            (k + 1).to_string(),
            compact(e.sensor_cost),
            compact(e.communication_cost),
            compact(e.computation_complexity),
            arch.to_string(),
            format!("{:.3}", worst_ratio(m)),
        ])
    });
    let widths = [
        Constraint::Length(3),
        Constraint::Length(6),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Length(4),
        Constraint::Length(5),
    ];
    let table = Table::new(rows, widths)
        .header(header)
        .block(panel(title))
        .row_highlight_style(Style::default().fg(Color::Black).bg(Color::Yellow))
        .highlight_symbol("▶");
    let row = app
        .selected
        .and_then(|k| app.order.iter().position(|&o| o == k));
    let mut state = TableState::default().with_selected(row);
    f.render_stateful_widget(table, area, &mut state);
}
