//! [Pareto]: the archive in one of three 2-D projections of the objective space.

use super::{compact, muted, panel};
use crate::tui::app::{App, OBJECTIVE_NAMES, PROJECTIONS};
use crate::worker::RunState;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph};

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

/// Colours of the third objective's low, middle and high thirds.
pub(crate) const THIRD_COLOURS: [Color; 3] = [Color::Green, Color::Blue, Color::Magenta];

/// Short objective names, for titles.
const SHORT: [&str; 3] = ["sensor", "comm", "comp"];

/// The empty panel's text: why there is nothing to show yet.
fn empty_text(app: &App) -> String {
    match app.archive.state() {
        Some(RunState::Infeasible(_)) => {
            "no feasible design: the requirements cannot be met (see below); w edits them"
                .to_string()
        }
        Some(RunState::Failed(_)) => "the optimizer failed (see below)".to_string(),
        Some(RunState::Finished) => "the run ended without a feasible design".to_string(),
        _ => "waiting for the first feasible design…".to_string(),
    }
}

/// The panel's frame: the projection in the title, the third objective's colour key on the
/// right and the selected design with the marks' legend at the bottom.
fn block(app: &App, zi: usize) -> Block<'static> {
    let title = format!("[Pareto] {}/3 (1 2 3)", app.options.projection + 1);
    let mut colour_key = vec![Span::styled(format!("{}: ", SHORT[zi]), muted())];
    for (name, c) in ["lo ", "mid ", "hi"].iter().zip(THIRD_COLOURS) {
        colour_key.push(Span::styled(*name, Style::default().fg(c)));
    }
    let cursor = match app.archive.selected {
        Some(k) => {
            let o = app.archive.members[k].evaluation.objectives();
            format!(
                " █#{} {}/{}/{} ",
                app.archive.number(k),
                compact(o[0]),
                compact(o[1]),
                compact(o[2])
            )
        }
        None => " ".to_string(),
    };
    let legend = Line::from(vec![
        Span::raw(cursor),
        Span::styled("K", knee_style()),
        Span::raw(" knee "),
        Span::styled("A", knee_style()),
        Span::raw(" pin "),
    ]);
    panel(title)
        .title_top(Line::from(colour_key).right_aligned())
        .title_bottom(legend)
}

/// The points of the plot, by how they are drawn.
#[derive(Default)]
struct Points {
    /// Dominated within the projection: `·`.
    behind: Vec<(f64, f64)>,
    /// On the projection's front, by the third objective's third (small crosses of dots).
    fronts: [Vec<(f64, f64)>; 3],
    /// The knee, the pinned design and the selected one (each at most one point).
    knee: Vec<(f64, f64)>,
    pinned: Vec<(f64, f64)>,
    selected: Vec<(f64, f64)>,
}

/// Places the archive in projection (`xi`, `yi`), coloured by objective `zi`, on a plot with
/// bounds `xb` × `yb` in `area`.
fn points(
    app: &App,
    area: Rect,
    (xi, yi, zi): (usize, usize, usize),
    xb: [f64; 2],
    yb: [f64; 2],
) -> Points {
    let members = &app.archive.members;
    let dominated = app.archive.dominated_in_projection(app.options.projection);
    let point = |k: usize| {
        let o = members[k].evaluation.objectives();
        (o[xi], o[yi])
    };
    let (zlo, zhi) = members
        .iter()
        .map(|m| m.evaluation.objectives()[zi])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
            (lo.min(z), hi.max(z))
        });
    let third = |k: usize| -> usize {
        let z = members[k].evaluation.objectives()[zi];
        if zhi > zlo {
            (((z - zlo) / (zhi - zlo) * 3.0) as usize).min(2)
        } else {
            0
        }
    };
    // One Braille dot is hard to see: draw each design as a small cross of dots. The plot is
    // about the panel less its borders, the y labels and the x axis rows.
    let w = f64::from(area.width.saturating_sub(8).max(1));
    let h = f64::from(area.height.saturating_sub(5).max(1));
    let dx = (xb[1] - xb[0]) / (2.0 * w);
    let dy = (yb[1] - yb[0]) / (4.0 * h);
    let cross = |(x, y): (f64, f64)| -> Vec<(f64, f64)> {
        if app.options.dot_marker {
            vec![(x, y)]
        } else {
            vec![(x, y), (x - dx, y), (x + dx, y), (x, y - dy), (x, y + dy)]
        }
    };
    let mut p = Points::default();
    for (k, &beaten) in dominated.iter().enumerate() {
        if Some(k) == app.archive.selected {
            continue;
        }
        if beaten {
            p.behind.push(point(k));
        } else {
            p.fronts[third(k)].extend(cross(point(k)));
        }
    }
    p.knee = app.archive.knee.map(point).into_iter().collect();
    p.pinned = app.archive.pinned_index().map(point).into_iter().collect();
    p.selected = app.archive.selected.map(point).into_iter().collect();
    p
}

/// The datasets of `p`, drawn in order: dominated, front (with `marker`), knee, pin,
/// selection on top.
fn datasets(p: &Points, marker: Marker) -> Vec<Dataset<'_>> {
    let mut datasets = vec![
        Dataset::default()
            .marker(Marker::Custom('·'))
            .graph_type(GraphType::Scatter)
            .style(muted())
            .data(&p.behind),
    ];
    for (pts, c) in p.fronts.iter().zip(THIRD_COLOURS) {
        datasets.push(
            Dataset::default()
                .marker(marker)
                .graph_type(GraphType::Scatter)
                .style(Style::default().fg(c))
                .data(pts),
        );
    }
    for (pts, m) in [(&p.knee, 'K'), (&p.pinned, 'A')] {
        datasets.push(
            Dataset::default()
                .marker(Marker::Custom(m))
                .graph_type(GraphType::Scatter)
                .style(knee_style())
                .data(pts),
        );
    }
    datasets.push(
        Dataset::default()
            .marker(Marker::Block)
            .graph_type(GraphType::Scatter)
            .style(Style::default().add_modifier(Modifier::BOLD))
            .data(&p.selected),
    );
    datasets
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (xi, yi) = PROJECTIONS[app.options.projection];
    let zi = 3 - xi - yi;
    let marker = if app.options.dot_marker {
        Marker::Custom('o')
    } else {
        Marker::Braille
    };
    let block = block(app, zi);
    let members = &app.archive.members;
    if members.is_empty() {
        let p = Paragraph::new(empty_text(app))
            .wrap(ratatui::widgets::Wrap { trim: true })
            .block(block);
        f.render_widget(p, area);
        return;
    }
    // The axis titles take the top and bottom rows of the plot: keep the points off them.
    let xb = bounds(
        members.iter().map(|m| m.evaluation.objectives()[xi]),
        0.05,
        0.05,
    );
    let yb = bounds(
        members.iter().map(|m| m.evaluation.objectives()[yi]),
        0.15,
        0.15,
    );
    let p = points(app, area, (xi, yi, zi), xb, yb);
    let chart = Chart::new(datasets(&p, marker))
        .block(block)
        .legend_position(None)
        .x_axis(
            Axis::default()
                .title(OBJECTIVE_NAMES[xi])
                .bounds(xb)
                .labels(labels(xb)),
        )
        .y_axis(
            Axis::default()
                .title(OBJECTIVE_NAMES[yi])
                .bounds(yb)
                .labels(labels(yb)),
        );
    f.render_widget(chart, area);
}

fn knee_style() -> Style {
    Style::default().fg(Color::Red).add_modifier(Modifier::BOLD)
}
