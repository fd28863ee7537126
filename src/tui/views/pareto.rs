//! [Pareto]: the archive in one of three 2-D projections of the objective space.

use super::{compact, panel};
use crate::tui::app::{App, OBJECTIVE_NAMES, PROJECTIONS};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph};

/// Axis bounds with margins of `below` and `above` times the range (±1 when flat).
fn bounds(values: impl Iterator<Item = f64>, below: f64, above: f64) -> [f64; 2] {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    if !lo.is_finite() {
        return [0.0, 1.0];
    }
    if hi - lo < 1e-9 * hi.abs().max(1.0) {
        return [lo - 1.0, hi + 1.0];
    }
    let range = hi - lo;
    [lo - below * range, hi + above * range]
}

fn labels(b: [f64; 2]) -> Vec<Line<'static>> {
    let mid = 0.5 * (b[0] + b[1]);
    [b[0], mid, b[1]]
        .iter()
        .map(|&x| Line::from(compact(x)))
        .collect()
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (xi, yi) = PROJECTIONS[app.projection];
    let title = format!("[Pareto] {}/3 (1 2 3)", app.projection + 1);
    let marker = if app.dot_marker {
        Marker::Dot
    } else {
        Marker::Braille
    };
    let front_symbol = if app.dot_marker { "•" } else { "⠿" };
    let legend = Line::from(vec![
        Span::styled(
            format!(" {front_symbol} front "),
            Style::default().fg(Color::Cyan),
        ),
        Span::styled("· dominated here ", Style::default().fg(Color::DarkGray)),
        Span::styled("█ selected ", Style::default().fg(Color::Yellow)),
    ]);
    let block = panel(title).title_bottom(legend);
    if app.archive.is_empty() {
        let p = Paragraph::new("waiting for the first feasible design…").block(block);
        f.render_widget(p, area);
        return;
    }
    let dominated = app.dominated_in_projection();
    let point = |k: usize| {
        let o = app.archive[k].evaluation.objectives();
        (o[xi], o[yi])
    };
    let front: Vec<(f64, f64)> = (0..app.archive.len())
        .filter(|&k| !dominated[k] && Some(k) != app.selected)
        .map(point)
        .collect();
    let behind: Vec<(f64, f64)> = (0..app.archive.len())
        .filter(|&k| dominated[k] && Some(k) != app.selected)
        .map(point)
        .collect();
    let selected: Vec<(f64, f64)> = app.selected.map(point).into_iter().collect();
    // The axis titles take the top and bottom rows of the plot: keep the points off them.
    let xb = bounds(
        app.archive.iter().map(|m| m.evaluation.objectives()[xi]),
        0.05,
        0.05,
    );
    let yb = bounds(
        app.archive.iter().map(|m| m.evaluation.objectives()[yi]),
        0.15,
        0.15,
    );
    let front = if app.dot_marker {
        front
    } else {
        // One Braille dot is hard to see: draw each design as a small cross of dots. The
        // plot is about the panel less its borders, the y labels and the x axis rows.
        let w = f64::from(area.width.saturating_sub(8).max(1));
        let h = f64::from(area.height.saturating_sub(5).max(1));
        let dx = (xb[1] - xb[0]) / (2.0 * w);
        let dy = (yb[1] - yb[0]) / (4.0 * h);
        front
            .iter()
            .flat_map(|&(x, y)| [(x, y), (x - dx, y), (x + dx, y), (x, y - dy), (x, y + dy)])
            .collect()
    };
    let datasets = vec![
        Dataset::default()
            .marker(Marker::Custom('·'))
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::DarkGray))
            .data(&behind),
        Dataset::default()
            .marker(marker)
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::Cyan))
            .data(&front),
        Dataset::default()
            .marker(Marker::Block)
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::Yellow))
            .data(&selected),
    ];
    let axis_style = Style::default().fg(Color::Gray);
    let chart = Chart::new(datasets)
        .block(block)
        .legend_position(None)
        .x_axis(
            Axis::default()
                .title(OBJECTIVE_NAMES[xi])
                .style(axis_style)
                .bounds(xb)
                .labels(labels(xb)),
        )
        .y_axis(
            Axis::default()
                .title(OBJECTIVE_NAMES[yi])
                .style(axis_style)
                .bounds(yb)
                .labels(labels(yb)),
        );
    f.render_widget(chart, area);
}
