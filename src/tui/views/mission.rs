//! \[Mission\]: every UAV's nominal path over the horizon, the UAVs labelled at the time
//! cursor (`<` `>`), the selected design's links fused there in the baseline shown (UWB ranges
//! and vision bearings within range, field of view and separation, as the analysis fuses
//! them: `tui::mission`) and the phase windows, the ones holding the cursor marked.

use super::topology::{arrow, place_labels};
use super::{muted, panel};
use crate::eval::structure::{Measurement, MeasurementKind};
use crate::model::Scenario;
use crate::model::scenario::NominalFlight;
use crate::tui::app::App;
use crate::tui::mission::{fused_at, in_window};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Context, Line as Segment};
use ratatui::widgets::{Paragraph, Wrap};

const PATH: Color = Color::Blue;
const RANGE: Color = Color::Green;
const BEARING: Color = Color::Magenta;

/// Draws the panel.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let scenario = &app.archive.scenario;
    let dt = scenario.dynamics.dt;
    let horizon = scenario.dynamics.horizon_steps;
    let k = app.options.epoch.min(horizon);
    let b = app.options.baseline;
    let name = scenario.baselines.get(b).map_or("", |x| x.name.as_str());
    let title = format!("[Mission] t = {} s k {k}/{horizon} {name}", seconds(k, dt));
    let block = panel(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    let flight = scenario.nominal_flight();
    let member = app.archive.selected_member();
    let fused = member.map_or_else(Vec::new, |m| fused_at(scenario, &m.design, b, &flight, k));
    let [canvas_area, phases_area, legend_area] = inner.layout(&Layout::vertical([
        Constraint::Min(3),
        Constraint::Length(2),
        Constraint::Length(1),
    ]));
    drawing(f, canvas_area, app, &flight, &fused, k);
    f.render_widget(phases(scenario, b, k), phases_area);
    let legend = if member.is_some() {
        Line::from(vec![
            Span::styled("─UWB ", Style::default().fg(RANGE)),
            Span::styled("─vision→ ", Style::default().fg(BEARING)),
            Span::styled("nG: GNSS  < > time", muted()),
        ])
    } else {
        Line::from(Span::styled("no design selected  < > time", muted()))
    };
    f.render_widget(Paragraph::new(legend), legend_area);
}

/// Time `k dt` in seconds, to the millisecond, without trailing zeros (`10`, `12.5`).
fn seconds(k: usize, dt: f64) -> String {
    let text = format!("{:.3}", k as f64 * dt);
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The phase windows: each baseline's name and window (s), `▶` before those holding epoch
/// `k`, the baseline shown reversed.
fn phases(scenario: &Scenario, shown: usize, k: usize) -> Paragraph<'static> {
    let dt = scenario.dynamics.dt;
    let mut spans = vec![Span::styled("phases ", muted())];
    for (b, baseline) in scenario.baselines.iter().enumerate() {
        let (first, last) = scenario.window(b);
        let mark = if in_window(scenario, b, k) {
            "▶"
        } else {
            " "
        };
        let mut style = Style::default();
        if b == shown {
            style = style.add_modifier(Modifier::REVERSED);
        }
        spans.push(Span::raw(mark));
        spans.push(Span::styled(baseline.name.clone(), style));
        spans.push(Span::raw(format!(
            " {}–{} s ",
            seconds(first, dt),
            seconds(last, dt)
        )));
    }
    Paragraph::new(Line::from(spans)).wrap(Wrap { trim: true })
}

/// The plane of the panel: the flight's bounding box, the same metres per dot on both axes
/// (a cell is two dots wide and four high, about twice as high as wide), with a margin of 3
/// columns and 1 row for the labels.
struct Plane {
    /// Metres per column (half a row).
    per_column: f64,
    xb: [f64; 2],
    yb: [f64; 2],
    /// The area's width and height in cells.
    w: f64,
    h: f64,
}

impl Plane {
    fn new(flight: &NominalFlight, area: Rect) -> Self {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in flight.positions.iter().flatten() {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let (w, h) = (f64::from(area.width.max(8)), f64::from(area.height.max(4)));
        // Metres per column; a row is two columns high.
        let per_column = ((x1 - x0) / (w - 6.0))
            .max((y1 - y0) / (2.0 * (h - 2.0)))
            .max(1e-6);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (half_w, half_h) = (per_column * w / 2.0, per_column * h);
        Plane {
            per_column,
            xb: [cx - half_w, cx + half_w],
            yb: [cy - half_h, cy + half_h],
            w,
            h,
        }
    }

    /// The cell (column, row) of point `p` in the area.
    fn cell(&self, p: [f64; 2]) -> (u16, u16) {
        let (xb, yb, w, h) = (self.xb, self.yb, self.w, self.h);
        let c = ((p[0] - xb[0]) / (xb[1] - xb[0]) * (w - 1.0)).round();
        let r = ((yb[1] - p[1]) / (yb[1] - yb[0]) * (h - 1.0)).round();
        (c.clamp(0.0, w - 1.0) as u16, r.clamp(0.0, h - 1.0) as u16)
    }
}

/// The paths (epoch to epoch), then the links fused at the cursor: ranges as lines, bearings
/// as lines offset to the left of their direction with an arrow.
fn paint(
    ctx: &mut Context<'_>,
    plane: &Plane,
    flight: &NominalFlight,
    fused: &[Measurement],
    k: usize,
) {
    for pair in flight.positions.windows(2) {
        for (a, b) in pair[0].iter().zip(&pair[1]) {
            ctx.draw(&Segment::new(a[0], a[1], b[0], b[1], PATH));
        }
    }
    ctx.layer();
    let Some(pos) = flight.positions.get(k) else {
        return;
    };
    let mut arrows = Vec::new();
    for m in fused {
        match m.kind {
            MeasurementKind::Gnss { .. } => {}
            MeasurementKind::Range { a, b } => {
                let (p, q) = (pos[a], pos[b]);
                ctx.draw(&Segment::new(p[0], p[1], q[0], q[1], RANGE));
            }
            MeasurementKind::Bearing { observer, target } => {
                let (p, q) = (pos[observer], pos[target]);
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                // Half a column to the left, so that a->b and b->a differ.
                let offset = 0.5 * plane.per_column / dx.hypot(dy).max(1e-12);
                let (ox, oy) = (-dy * offset, dx * offset);
                let (x1, y1) = (p[0] + ox, p[1] + oy);
                ctx.draw(&Segment::new(x1, y1, q[0] + ox, q[1] + oy, BEARING));
                let angle = dy.atan2(dx);
                arrows.push((x1 + 0.6 * dx, y1 + 0.6 * dy, angle));
            }
        }
    }
    ctx.layer();
    for (x, y, angle) in arrows {
        ctx.print(
            x,
            y,
            Span::styled(arrow(angle), Style::default().fg(BEARING)),
        );
    }
}

fn drawing(
    f: &mut Frame,
    area: Rect,
    app: &App,
    flight: &NominalFlight,
    fused: &[Measurement],
    k: usize,
) {
    let plane = Plane::new(flight, area);
    let marker = if app.options.dot_marker {
        Marker::Dot
    } else {
        Marker::Braille
    };
    let canvas = Canvas::default()
        .marker(marker)
        .x_bounds(plane.xb)
        .y_bounds(plane.yb)
        .paint(|ctx| paint(ctx, &plane, flight, fused, k));
    f.render_widget(canvas, area);
    // Labels last, on free cells near the UAVs at the cursor.
    let Some(pos) = flight.positions.get(k) else {
        return;
    };
    let texts: Vec<String> = (0..pos.len())
        .map(|i| {
            let fix = fused
                .iter()
                .any(|m| m.kind == MeasurementKind::Gnss { uav: i });
            format!("{}{}", i + 1, if fix { "G" } else { "" })
        })
        .collect();
    let anchors: Vec<(u16, u16)> = pos.iter().map(|&p| plane.cell(p)).collect();
    let lens: Vec<u16> = texts.iter().map(|t| t.len() as u16).collect();
    let spots = place_labels(&anchors, &lens, area.width, area.height);
    let style = Style::default().add_modifier(Modifier::BOLD);
    let buf = f.buffer_mut();
    for (text, spot) in texts.iter().zip(spots) {
        if let Some((cx, cy)) = spot {
            buf.set_string(area.x + cx, area.y + cy, text, style);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::model::{Design, Scenario};
    use crate::tui::app::tests::press;
    use crate::tui::app::{App, Event, Pane};
    use crate::tui::testdata::{one_design_snapshot, snapshot, two_uav_mission};
    use crossterm::event::KeyCode;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use ratatui::buffer::Buffer;
    use ratatui::style::Color;
    use std::path::PathBuf;

    /// The two-UAV mission with the richest design without cameras (ranges and fixes only),
    /// the [Mission] pane shown.
    fn mission_app() -> App {
        let s = two_uav_mission();
        let mut design = Design::richest(&s);
        design.sc.vision = vec![0; 2];
        design.apply_hardware_mask();
        let mut a = App::new(s.clone(), PathBuf::from("designs"), false);
        a.update(Event::Snapshot(Box::new(one_design_snapshot(s, design))));
        a.options.pane = Pane::Mission;
        a
    }

    fn draw(app: &App) -> Buffer {
        let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
        t.draw(|f| super::super::render(f, app)).unwrap();
        t.backend().buffer().clone()
    }

    fn text(buf: &Buffer) -> String {
        let area = buf.area;
        (0..area.height)
            .map(|y| {
                (0..area.width)
                    .map(|x| buf[(x, y)].symbol())
                    .collect::<String>()
                    + "\n"
            })
            .collect()
    }

    /// Braille cells drawn in `colour`: the canvas's lines of that kind.
    fn braille_in(buf: &Buffer, colour: Color) -> usize {
        let is_braille = |s: &str| s.chars().any(|c| ('\u{2801}'..='\u{28FF}').contains(&c));
        buf.content()
            .iter()
            .filter(|c| c.fg == colour && is_braille(c.symbol()))
            .count()
    }

    #[test]
    fn the_cursor_time_the_labels_the_phases_and_the_range_while_in_range() {
        let mut a = mission_app();
        // The cursor starts at the first epoch checked: cruise's t = 1 s; 10 m apart.
        let buf = draw(&a);
        let s = text(&buf);
        for wanted in [
            "[Mission] t = 1 s k 1/4 cruise",
            "1G",
            "2G",
            "▶cruise 1–2 s",
        ] {
            assert!(s.contains(wanted), "{wanted} missing:\n{s}");
        }
        assert!(
            s.contains(" approach 2–4 s"),
            "approach not marked at k 1:\n{s}"
        );
        assert!(
            braille_in(&buf, super::RANGE) > 0,
            "the range is drawn:\n{s}"
        );
        assert!(
            braille_in(&buf, super::PATH) > 0,
            "the paths are drawn:\n{s}"
        );
        // Epoch 3: 20 m apart, beyond the 17 m range; the cursor entered approach's window.
        a.update(press(KeyCode::Char('>')));
        a.update(press(KeyCode::Char('>')));
        let buf = draw(&a);
        let s = text(&buf);
        for wanted in [
            "t = 3 s k 3/4 approach",
            "1G",
            "2G",
            " cruise 1–2 s ▶approach",
        ] {
            assert!(s.contains(wanted), "{wanted} missing:\n{s}");
        }
        assert_eq!(braille_in(&buf, super::RANGE), 0, "out of range:\n{s}");
        insta::assert_snapshot!("mission_80x24", s);
    }

    #[test]
    fn the_survey_fits_80x24_with_every_label() {
        let text_of = std::fs::read_to_string("scenarios/survey-6uav.toml").unwrap();
        let s = Scenario::from_toml_str(&text_of, "survey-6uav.toml").unwrap();
        let design = Design::richest(&s);
        let mut a = App::new(s.clone(), PathBuf::from("designs"), false);
        a.update(Event::Snapshot(Box::new(one_design_snapshot(s, design))));
        a.options.pane = Pane::Mission;
        // t = 15 s: the outbound leg, the echelon 18 m between neighbours.
        for _ in 0..10 {
            a.update(press(KeyCode::Char('>')));
        }
        let buf = draw(&a);
        let s = text(&buf);
        assert!(s.contains("t = 15 s k 30/144 survey"), "{s}");
        for i in 1..=6 {
            assert!(s.contains(&format!("{i}G")), "label {i}G missing:\n{s}");
        }
        assert!(braille_in(&buf, super::RANGE) > 0, "{s}");
        insta::assert_snapshot!("survey_80x24", s);
    }

    #[test]
    fn the_cursor_keys_step_through_the_epochs_within_the_flight() {
        let mut a = mission_app();
        assert_eq!(a.options.epoch, 1);
        a.update(press(KeyCode::Char('<')));
        a.update(press(KeyCode::Char('<')));
        // Bounded at the start; no phase holds epoch 0, so the baseline stays.
        assert_eq!((a.options.epoch, a.options.baseline), (0, 0));
        for _ in 0..3 {
            a.update(press(KeyCode::Char('>')));
        }
        // Epoch 3 is approach's alone: it is shown.
        assert_eq!((a.options.epoch, a.options.baseline), (3, 1));
        // b still picks a baseline; the next move outside its window returns to the phase.
        a.update(press(KeyCode::Char('b')));
        assert_eq!((a.options.epoch, a.options.baseline), (3, 0));
        for _ in 0..3 {
            a.update(press(KeyCode::Char('>')));
        }
        // Bounded at the horizon.
        assert_eq!((a.options.epoch, a.options.baseline), (4, 1));
        a.update(press(KeyCode::Char('<')));
        assert_eq!(a.options.epoch, 3);
    }

    #[test]
    fn without_windows_the_cursor_keeps_the_baseline_chosen() {
        let mut a = App::new(Scenario::paper(), PathBuf::from("designs"), false);
        a.update(Event::Snapshot(Box::new(snapshot())));
        // Every baseline is checked on settle_steps..=horizon_steps: the cursor starts at 100.
        assert_eq!(a.options.epoch, 100);
        a.update(press(KeyCode::Char('b')));
        a.update(press(KeyCode::Char('>')));
        assert_eq!((a.options.epoch, a.options.baseline), (101, 1));
    }
}
