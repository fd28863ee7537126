//! [Archive]: the archive as a sortable, filterable table that follows the selection.

use super::{accent, column, panel};
use crate::eval::Architecture;
use crate::tui::app::{App, worst_ratio};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::widgets::{HighlightSpacing, Row, Table, TableState};

/// A two-letter architecture tag.
pub(crate) fn arch_tag(a: Architecture) -> &'static str {
    match a {
        Architecture::FullyCentralized => "FC",
        Architecture::LocallyCentralized => "LC",
        Architecture::LocallyDecentralized => "LD",
        Architecture::FullyDecentralized => "FD",
    }
}

/// Column widths: number (with A/K marks), sensor, comm, comp, arch, ratio.
const WIDTHS: [u16; 6] = [5, 6, 6, 7, 4, 5];

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let filter = app
        .filter
        .as_ref()
        .map_or_else(String::new, |x| format!(" where {}", x.text));
    let title = format!(
        "[Archive] {} by {} (s){filter}",
        app.order.len(),
        app.sort.name()
    );
    let header = Row::new(["#", "sensor", "comm", "comp", "arch", "ratio"]).style(accent());
    let pinned = app.pinned_index();
    let rows = app.order.iter().map(|&k| {
        let m = &app.archive[k];
        let e = &m.evaluation;
        let arch = e
            .baselines
            .get(app.baseline)
            .map_or("?", |b| arch_tag(b.architecture));
        let mut mark = String::new();
        if pinned == Some(k) {
            mark.push('A');
        }
        if app.knee == Some(k) {
            mark.push('K');
        }
        Row::new([
            format!("{}{mark}", app.number(k)),
            column(e.sensor_cost, 0, WIDTHS[1] as usize),
            column(e.communication_cost, 2, WIDTHS[2] as usize),
            column(e.computation_complexity, 0, WIDTHS[3] as usize),
            arch.to_string(),
            format!("{:.3}", worst_ratio(m)),
        ])
    });
    let widths = WIDTHS.map(Constraint::Length);
    let table = Table::new(rows, widths)
        .header(header)
        .block(panel(title))
        .row_highlight_style(Style::default().add_modifier(Modifier::REVERSED))
        .highlight_symbol("▶")
        .highlight_spacing(HighlightSpacing::Always);
    let row = app
        .selected
        .and_then(|k| app.order.iter().position(|&o| o == k));
    let mut state = TableState::default().with_selected(row);
    f.render_stateful_widget(table, area, &mut state);
}
