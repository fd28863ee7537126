//! [Topology]: the UAVs at their initial positions, GNSS on/off, UWB ranges, vision bearings
//! with their direction, and the filter groups; local and interaction measurements told apart.

use super::{GROUP_COLOURS, panel};
use crate::eval::baseline_structure;
use crate::eval::structure::MeasurementKind;
use crate::tui::app::App;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::widgets::canvas::{Canvas, Line as Segment};

const LOCAL: Color = Color::Green;
const INTERACTION: Color = Color::Yellow;

/// An arrow for a direction on screen (radians, counter-clockwise from +x).
fn arrow(angle: f64) -> &'static str {
    const ARROWS: [&str; 8] = ["→", "↗", "↑", "↖", "←", "↙", "↓", "↘"];
    let k = ((angle / std::f64::consts::FRAC_PI_4).round() as i64).rem_euclid(8);
    ARROWS[k as usize]
}

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let title = app.scenario.baselines.get(app.baseline).map_or_else(
        || "[Topology]".to_string(),
        |b| format!("[Topology] {}", b.name),
    );
    let block = panel(title);
    let Some(m) = app.selected_member() else {
        f.render_widget(Paragraph::new("no design selected").block(block), area);
        return;
    };
    let Some(t) = m.design.topologies.get(app.baseline) else {
        f.render_widget(Paragraph::new("no such baseline").block(block), area);
        return;
    };
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [canvas_area, legend_area] = inner.layout(&Layout::vertical([
        Constraint::Min(3),
        Constraint::Length(3),
    ]));

    let scenario = &app.scenario;
    let s = baseline_structure(scenario, &m.design.sc, t);
    let pos: Vec<(f64, f64)> = scenario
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
    let span = (x1 - x0).max(y1 - y0).max(1.0);
    let (mx, my) = (0.2 * span, 0.2 * span);
    let xb = [x0 - mx, x1 + mx + 0.15 * span];
    let yb = [y0 - my, y1 + my];
    // World-to-screen scale, cells being about twice as tall as wide.
    let sx = f64::from(canvas_area.width.max(1)) / (xb[1] - xb[0]);
    let sy = 2.0 * f64::from(canvas_area.height.max(1)) / (yb[1] - yb[0]);

    // Per measurement: local to every filter fusing it, or interaction for one of them.
    let interaction: Vec<bool> = (0..s.measurements.len())
        .map(|k| s.filters.iter().any(|fl| fl.interaction.contains(&k)))
        .collect();
    let gnss_used: Vec<bool> = (0..pos.len())
        .map(|i| {
            s.measurements
                .iter()
                .any(|ms| ms.kind == MeasurementKind::Gnss { uav: i })
        })
        .collect();
    let marker = if app.dot_marker {
        Marker::Dot
    } else {
        Marker::Braille
    };
    let offset = 0.04 * span;
    let canvas = Canvas::default()
        .marker(marker)
        .x_bounds(xb)
        .y_bounds(yb)
        .paint(|ctx| {
            let mut arrows = Vec::new();
            for (k, ms) in s.measurements.iter().enumerate() {
                let colour = if interaction[k] { INTERACTION } else { LOCAL };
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
            for (i, &(x, y)) in pos.iter().enumerate() {
                let host = t.host[i];
                let colour = GROUP_COLOURS[host % GROUP_COLOURS.len()];
                let g = if gnss_used[i] { "G" } else { "" };
                ctx.print(
                    x,
                    y,
                    Span::styled(
                        format!("{}{g} F{}", i + 1, host + 1),
                        Style::default().fg(colour).add_modifier(Modifier::BOLD),
                    ),
                );
            }
        });
    f.render_widget(canvas, canvas_area);

    let mut groups = vec![Span::styled("filters ", Style::default().fg(Color::Gray))];
    for fl in &s.filters {
        let names: Vec<String> = fl.members().iter().map(|u| (u + 1).to_string()).collect();
        groups.push(Span::styled(
            format!("F{}{{{}}} ", fl.host + 1, names.join(",")),
            Style::default().fg(GROUP_COLOURS[fl.host % GROUP_COLOURS.len()]),
        ));
    }
    let legend = vec![
        Line::from(vec![
            Span::styled("─ local ", Style::default().fg(LOCAL)),
            Span::styled("─ interaction ", Style::default().fg(INTERACTION)),
            Span::styled("→ bearing", Style::default().fg(Color::Gray)),
        ]),
        Line::from(Span::styled(
            "nG Fk: UAV n, G=GNSS, filter k",
            Style::default().fg(Color::Gray),
        )),
        Line::from(groups),
    ];
    f.render_widget(Paragraph::new(legend), legend_area);
}
