//! [Topology]: the UAVs at their initial positions with GNSS, UWB ranges, vision bearings and
//! the filter groups, local and interaction measurements told apart; one measurement type or
//! one filter at a time (`t`, `g`), or a list of the filters (`t`). Labels are placed on a
//! grid of free cells after the lines are drawn, so no line and no other label covers them.

use super::{GROUP_COLOURS, muted, panel};
use crate::eval::baseline_structure;
use crate::eval::structure::{BaselineStructure, Filter, MeasurementKind};
use crate::tui::app::{App, TopologyView};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Context, Line as Segment};
use ratatui::widgets::{Paragraph, Wrap};

const LOCAL: Color = Color::Green;
const INTERACTION: Color = Color::Red;

/// An arrow for a direction on screen (radians, counter-clockwise from +x).
pub(super) fn arrow(angle: f64) -> &'static str {
    const ARROWS: [&str; 8] = ["→", "↗", "↑", "↖", "←", "↙", "↓", "↘"];
    let k = ((angle / std::f64::consts::FRAC_PI_4).round() as i64).rem_euclid(8);
    ARROWS[k as usize]
}

/// Places labels of `lens` cells near their `anchors` (column, row) in a `w`×`h` grid so that
/// no two overlap (one free cell kept between labels on a row): the first free spot among
/// centred on the anchor, to its right, to its left, then rows further and further away.
/// `None` when the grid has no room left for a label.
pub fn place_labels(
    anchors: &[(u16, u16)],
    lens: &[u16],
    w: u16,
    h: u16,
) -> Vec<Option<(u16, u16)>> {
    let (w, h) = (usize::from(w), usize::from(h));
    let mut used = vec![false; w * h];
    let mut out = Vec::with_capacity(anchors.len());
    for (&(ax, ay), &len) in anchors.iter().zip(lens) {
        let len = usize::from(len);
        let (ax, ay) = (
            usize::from(ax).min(w.saturating_sub(1)),
            usize::from(ay).min(h.saturating_sub(1)),
        );
        let free = |x: usize, y: usize, used: &[bool]| {
            x + len <= w && (x.saturating_sub(1)..(x + len + 1).min(w)).all(|c| !used[y * w + c])
        };
        let mut spot = None;
        'search: for dy in 0..h {
            for y in [ay.checked_sub(dy), (dy > 0).then_some(ay + dy)]
                .into_iter()
                .flatten()
            {
                if y >= h {
                    continue;
                }
                let centred = ax.saturating_sub(len / 2);
                let mut xs = vec![centred, ax + 1, ax.saturating_sub(len)];
                // Further along the row, nearest first.
                for d in 1..w {
                    xs.push(centred + d);
                    if let Some(x) = centred.checked_sub(d) {
                        xs.push(x);
                    }
                }
                if let Some(&x) = xs.iter().find(|&&x| free(x, y, &used)) {
                    spot = Some((x, y));
                    break 'search;
                }
            }
        }
        if let Some((x, y)) = spot {
            for c in x..x + len {
                used[y * w + c] = true;
            }
        }
        out.push(spot.map(|(x, y)| (x as u16, y as u16)));
    }
    out
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let name = app
        .archive
        .scenario
        .baselines
        .get(app.options.baseline)
        .map_or("", |b| b.name.as_str());
    let shown = match app.options.topology_filter {
        Some(h) => format!("F{}", h + 1),
        None => "all".to_string(),
    };
    let title = format!(
        "[Topology] {name} · t {} · g {shown}",
        app.options.topology_view.name()
    );
    let block = panel(title);
    let Some(m) = app.archive.selected_member() else {
        f.render_widget(Paragraph::new("no design selected").block(block), area);
        return;
    };
    let Some(t) = m.design.topologies.get(app.options.baseline) else {
        f.render_widget(Paragraph::new("no such baseline").block(block), area);
        return;
    };
    let s = baseline_structure(&app.archive.scenario, &m.design.sc, t);
    if app.options.topology_view == TopologyView::List {
        let p = Paragraph::new(list(app, &s))
            .wrap(Wrap { trim: false })
            .block(block);
        f.render_widget(p, area);
        return;
    }
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [canvas_area, legend_area] = inner.layout(&Layout::vertical([
        Constraint::Min(3),
        Constraint::Length(2),
    ]));
    drawing(f, canvas_area, app, &s, &t.host);
    legend(f, legend_area, &s);
}

/// Filters and their measurements as text.
fn list(app: &App, s: &BaselineStructure) -> Vec<Line<'static>> {
    let name = |k: usize| -> String {
        match s.measurements[k].kind {
            MeasurementKind::Gnss { uav } => format!("G{}", uav + 1),
            MeasurementKind::Range { a, b } => format!("R{}-{}", a + 1, b + 1),
            MeasurementKind::Bearing { observer, target } => {
                format!("B{}>{}", observer + 1, target + 1)
            }
        }
    };
    let mut lines = vec![Line::from(Span::styled(
        "G GNSS · R range a-b · B bearing by a of b",
        muted(),
    ))];
    for fl in &s.filters {
        if app.options.topology_filter.is_some_and(|h| h != fl.host) {
            continue;
        }
        let members: Vec<String> = fl.members().iter().map(|u| (u + 1).to_string()).collect();
        lines.push(Line::from(vec![
            Span::styled(
                format!("F{} ", fl.host + 1),
                Style::default()
                    .fg(GROUP_COLOURS[fl.host % GROUP_COLOURS.len()])
                    .add_modifier(Modifier::BOLD),
            ),
            Span::raw(format!("estimates UAV {}", members.join(","))),
        ]));
        let local: Vec<String> = fl.local.iter().map(|&k| name(k)).collect();
        let inter: Vec<String> = fl.interaction.iter().map(|&k| name(k)).collect();
        lines.push(Line::from(vec![
            Span::styled("  local ", Style::default().fg(LOCAL)),
            Span::raw(if local.is_empty() {
                "-".to_string()
            } else {
                local.join(" ")
            }),
        ]));
        if !inter.is_empty() {
            lines.push(Line::from(vec![
                Span::styled("  interaction ", Style::default().fg(INTERACTION)),
                Span::raw(inter.join(" ")),
            ]));
        }
    }
    lines
}

fn legend(f: &mut Frame, area: Rect, s: &BaselineStructure) {
    let mut groups = vec![Span::styled("filters ", muted())];
    for fl in &s.filters {
        let names: Vec<String> = fl.members().iter().map(|u| (u + 1).to_string()).collect();
        groups.push(Span::styled(
            format!("F{}{{{}}} ", fl.host + 1, names.join(",")),
            Style::default().fg(GROUP_COLOURS[fl.host % GROUP_COLOURS.len()]),
        ));
    }
    let lines = vec![
        Line::from(vec![
            Span::styled("─local ", Style::default().fg(LOCAL)),
            Span::styled("─interaction ", Style::default().fg(INTERACTION)),
            Span::styled("→bearing nG: GNSS", muted()),
        ]),
        Line::from(groups),
    ];
    f.render_widget(Paragraph::new(lines).wrap(Wrap { trim: true }), area);
}

/// The panel's plane: the UAVs' initial (px, py) filling `area`, each axis over its own
/// range with a margin of 3 cells for labels.
struct Plane {
    /// Each UAV's position.
    pos: Vec<(f64, f64)>,
    xb: [f64; 2],
    yb: [f64; 2],
    /// The area's width and height in cells.
    w: f64,
    h: f64,
    /// Canvas points per metre along x (2 per cell) and y (4 per cell).
    sx: f64,
    sy: f64,
}

impl Plane {
    fn new(app: &App, area: Rect) -> Self {
        let pos: Vec<(f64, f64)> = app
            .archive
            .scenario
            .agents
            .iter()
            .map(|a| (a.state[0], a.state[3]))
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in &pos {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let (w, h) = (f64::from(area.width.max(8)), f64::from(area.height.max(4)));
        let xr = (x1 - x0).max(1.0);
        let yr = (y1 - y0).max(1.0);
        let xb = [x0 - xr * 3.0 / (w - 6.0), x1 + xr * 3.0 / (w - 6.0)];
        let yb = [y0 - yr * 0.7 / (h - 1.4), y1 + yr * 0.7 / (h - 1.4)];
        let sx = w / (xb[1] - xb[0]);
        let sy = 2.0 * h / (yb[1] - yb[0]);
        Plane {
            pos,
            xb,
            yb,
            w,
            h,
            sx,
            sy,
        }
    }

    /// The cell (column, row) of point (x, y) in the area.
    fn cell(&self, (x, y): (f64, f64)) -> (u16, u16) {
        let (xb, yb, w, h) = (self.xb, self.yb, self.w, self.h);
        let c = ((x - xb[0]) / (xb[1] - xb[0]) * (w - 1.0)).round();
        let r = ((yb[1] - y) / (yb[1] - yb[0]) * (h - 1.0)).round();
        (c.clamp(0.0, w - 1.0) as u16, r.clamp(0.0, h - 1.0) as u16)
    }
}

/// The colour of measurement `k` (local or interaction), or `None` when the view or the one
/// filter shown (`filter`) leaves it out.
fn role(app: &App, s: &BaselineStructure, filter: Option<&Filter>, k: usize) -> Option<Color> {
    let kind = s.measurements[k].kind;
    let type_shown = match app.options.topology_view {
        TopologyView::Uwb => matches!(kind, MeasurementKind::Range { .. }),
        TopologyView::Vision => matches!(kind, MeasurementKind::Bearing { .. }),
        _ => true,
    };
    if !type_shown {
        return None;
    }
    match filter {
        Some(fl) if fl.interaction.contains(&k) => Some(INTERACTION),
        Some(fl) if fl.local.contains(&k) => Some(LOCAL),
        Some(_) => None,
        None if s.filters.iter().any(|fl| fl.interaction.contains(&k)) => Some(INTERACTION),
        None => Some(LOCAL),
    }
}

/// Draws the measurements shown: UWB ranges as lines, vision bearings as lines offset to the
/// left of their direction with an arrow.
fn paint_measurements(
    ctx: &mut Context<'_>,
    plane: &Plane,
    s: &BaselineStructure,
    colour_of: impl Fn(usize) -> Option<Color>,
) {
    let (pos, sx, sy) = (&plane.pos, plane.sx, plane.sy);
    let offset = 0.5 / sy.min(sx);
    let mut arrows = Vec::new();
    for (k, ms) in s.measurements.iter().enumerate() {
        let Some(colour) = colour_of(k) else { continue };
        match ms.kind {
            MeasurementKind::Gnss { .. } => {}
            MeasurementKind::Range { a, b } => ctx.draw(&Segment {
                x1: pos[a].0,
                y1: pos[a].1,
                x2: pos[b].0,
                y2: pos[b].1,
                color: colour,
            }),
            MeasurementKind::Bearing { observer, target } => {
                let (ax, ay) = pos[observer];
                let (bx, by) = pos[target];
                let (dx, dy) = (bx - ax, by - ay);
                let len = dx.hypot(dy).max(1e-12);
                // Offset to the left of the direction so that a->b and b->a differ.
                let (ox, oy) = (-dy / len * offset, dx / len * offset);
                ctx.draw(&Segment {
                    x1: ax + ox,
                    y1: ay + oy,
                    x2: bx + ox,
                    y2: by + oy,
                    color: colour,
                });
                let angle = (dy * sy).atan2(dx * sx);
                arrows.push((ax + ox + 0.6 * dx, ay + oy + 0.6 * dy, angle, colour));
            }
        }
    }
    ctx.layer();
    for (x, y, angle, colour) in arrows {
        ctx.print(
            x,
            y,
            Span::styled(arrow(angle), Style::default().fg(colour)),
        );
    }
}

/// Writes the UAV labels (`n`, `nG` with a GNSS fix fused) on free cells near their UAVs, in
/// the colour of their filter (`host`), dimmed outside the one filter shown.
fn draw_labels(
    f: &mut Frame,
    area: Rect,
    plane: &Plane,
    s: &BaselineStructure,
    host: &[usize],
    filter: Option<&Filter>,
) {
    let pos = &plane.pos;
    let gnss_used: Vec<bool> = (0..pos.len())
        .map(|i| {
            s.measurements
                .iter()
                .any(|ms| ms.kind == MeasurementKind::Gnss { uav: i })
        })
        .collect();
    let texts: Vec<String> = (0..pos.len())
        .map(|i| format!("{}{}", i + 1, if gnss_used[i] { "G" } else { "" }))
        .collect();
    let anchors: Vec<(u16, u16)> = pos.iter().map(|&p| plane.cell(p)).collect();
    let lens: Vec<u16> = texts.iter().map(|t| t.len() as u16).collect();
    let spots = place_labels(&anchors, &lens, area.width, area.height);
    let buf = f.buffer_mut();
    for (i, spot) in spots.iter().enumerate() {
        let Some((cx, cy)) = *spot else { continue };
        let colour = GROUP_COLOURS[host[i] % GROUP_COLOURS.len()];
        let mut style = Style::default().fg(colour).add_modifier(Modifier::BOLD);
        if filter.is_some_and(|fl| fl.mask & (1 << i) == 0) {
            style = muted();
        }
        buf.set_string(area.x + cx, area.y + cy, &texts[i], style);
    }
}

fn drawing(f: &mut Frame, area: Rect, app: &App, s: &BaselineStructure, host: &[usize]) {
    let plane = Plane::new(app, area);
    let filter = app
        .options
        .topology_filter
        .and_then(|h| s.filters.iter().find(|fl| fl.host == h));
    let marker = if app.options.dot_marker {
        Marker::Dot
    } else {
        Marker::Braille
    };
    let canvas = Canvas::default()
        .marker(marker)
        .x_bounds(plane.xb)
        .y_bounds(plane.yb)
        .paint(|ctx| paint_measurements(ctx, &plane, s, |k| role(app, s, filter, k)));
    f.render_widget(canvas, area);
    // Labels last, on free cells.
    draw_labels(f, area, &plane, s, host, filter);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_never_overlap_even_when_anchors_coincide() {
        let anchors = vec![(10, 5); 20];
        let lens = vec![3; 20];
        let spots = place_labels(&anchors, &lens, 40, 12);
        let mut cells = std::collections::HashSet::new();
        for (s, len) in spots.iter().zip(&lens) {
            let (x, y) = s.expect("room for 20 labels");
            assert!(x + len <= 40 && y < 12);
            for c in x..x + len {
                assert!(cells.insert((c, y)), "overlap at {c},{y}");
            }
        }
        // A free anchor keeps its label centred on it.
        assert_eq!(place_labels(&[(10, 5)], &[3], 40, 12), vec![Some((9, 5))]);
        // No room: None, not an overlap.
        assert_eq!(
            place_labels(&[(0, 0), (0, 0)], &[3, 3], 3, 1),
            vec![Some((0, 0)), None]
        );
    }
}
