//! [Archive]: the archive as a sortable, filterable table that follows the selection.

use super::{accent, column, panel};
use crate::eval::Architecture;
use crate::eval::risk::design_risk;
use crate::simulate::{DesignVerdict, Verdict};
use crate::tui::app::{App, worst_ratio};
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, HighlightSpacing, Row, Table, TableState};

/// A two-letter architecture tag.
pub(crate) fn arch_tag(a: Architecture) -> &'static str {
    match a {
        Architecture::FullyCentralized => "FC",
        Architecture::LocallyCentralized => "LC",
        Architecture::LocallyDecentralized => "LD",
        Architecture::FullyDecentralized => "FD",
    }
}

/// Column widths: number (with A/K marks and ! for a flight risk), sensor cost, comm, comp, arch, ratio, sim (they fit
/// the right-hand side of the 80-column layout).
const WIDTHS: [u16; 7] = [5, 5, 5, 5, 4, 5, 5];

/// The simulated worst ratio in four cells (2 decimals below 10, fewer above, then powers of
/// ten), then the verdict of its 95% interval: ✓ met, ✗ missed, ? undecided.
pub(crate) fn sim_cell(v: &DesignVerdict) -> String {
    let r = v.simulated_worst_ratio;
    let number = if !r.is_finite() {
        format!("{r}")
    } else if r < 9.995 {
        format!("{r:.2}")
    } else if r < 99.95 {
        format!("{r:.1}")
    } else if r < 9999.5 {
        format!("{r:.0}")
    } else {
        format!("{r:.0e}")
    };
    let mark = match v.verdict {
        Verdict::Met => '✓',
        Verdict::Missed => '✗',
        Verdict::Undecided => '?',
    };
    format!("{number}{mark}")
}

/// The sim column's cell: blank until validated; green when met, red when missed, yellow
/// when undecided (the mark tells them apart without colour).
fn sim_column(v: Option<&DesignVerdict>) -> Cell<'static> {
    match v {
        None => Cell::from(""),
        Some(v) => {
            let colour = match v.verdict {
                Verdict::Met => Color::Green,
                Verdict::Missed => Color::Red,
                Verdict::Undecided => Color::Yellow,
            };
            Cell::from(Line::from(Span::styled(
                sim_cell(v),
                Style::default().fg(colour),
            )))
        }
    }
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let filter = app
        .archive
        .filter
        .as_ref()
        .map_or_else(String::new, |x| format!(" where {}", x.text));
    let title = format!(
        "[Archive] {} by {} (s){filter}",
        app.archive.order.len(),
        app.options.sort.name()
    );
    let header = Row::new(["#", "cost", "comm", "comp", "arch", "ratio", "sim"]).style(accent());
    let pinned = app.archive.pinned_index();
    let rows = app.archive.order.iter().map(|&k| {
        let m = &app.archive.members[k];
        let e = &m.evaluation;
        let arch = e
            .baselines
            .get(app.options.baseline)
            .map_or("?", |b| arch_tag(b.architecture));
        let mut mark = String::new();
        if pinned == Some(k) {
            mark.push('A');
        }
        if app.archive.knee == Some(k) {
            mark.push('K');
        }
        if design_risk(&app.archive.scenario, &m.design)
            .iter()
            .any(|b| !b.is_empty())
        {
            mark.push('!');
        }
        Row::new([
            Cell::from(format!("{}{mark}", app.archive.number(k))),
            Cell::from(column(e.sensor_cost, 0, WIDTHS[1] as usize)),
            Cell::from(column(e.communication_cost, 2, WIDTHS[2] as usize)),
            Cell::from(column(e.computation_complexity, 0, WIDTHS[3] as usize)),
            Cell::from(arch),
            Cell::from(format!("{:.3}", worst_ratio(m))),
            sim_column(app.verdict(k)),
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
        .archive
        .selected
        .and_then(|k| app.archive.order.iter().position(|&o| o == k));
    let mut state = TableState::default().with_selected(row);
    f.render_stateful_widget(table, area, &mut state);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::views::column;

    fn verdict(simulated_worst_ratio: f64, verdict: Verdict) -> DesignVerdict {
        DesignVerdict {
            verdict,
            ..crate::tui::testdata::verdict(simulated_worst_ratio)
        }
    }

    #[test]
    fn the_sim_cell_fits_five_cells_and_marks_met_missed_and_undecided() {
        use Verdict::*;
        for (r, v, want) in [
            (0.9749, Met, "0.97✓"),
            (0.9749, Undecided, "0.97?"),
            (1.0, Missed, "1.00✗"),
            (9.994, Missed, "9.99✗"),
            (9.996, Missed, "10.0✗"),
            (429.903, Missed, "430✗"),
            (9999.4, Missed, "9999✗"),
            (4.7e17, Missed, "5e17✗"),
            (f64::INFINITY, Missed, "inf✗"),
            (f64::NAN, Undecided, "NaN?"),
        ] {
            let got = sim_cell(&verdict(r, v));
            assert_eq!(got, want, "{r}");
            assert!(got.chars().count() <= WIDTHS[6] as usize, "{got}");
        }
    }

    #[test]
    fn columns_give_up_decimals_before_precision() {
        assert_eq!(column(12.0, 2, 5), "12.00");
        assert_eq!(column(112.5, 2, 5), "112.5");
        assert_eq!(column(1234.6, 2, 5), "1235");
        assert_eq!(column(123456.0, 0, 5), "123k");
        assert_eq!(column(1.5e9, 0, 5), "2e9");
    }
}
