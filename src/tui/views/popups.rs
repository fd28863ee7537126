//! Popups: [Help] (generated from the bindings), [Requirements], [Export] and [Monte Carlo].

use super::{compact, panel};
use crate::simulate::{BaselineValidation, SimulationReport};
use crate::tui::app::{App, Popup, SIMULATION_RUNS, SIMULATION_SEED, Simulation};
use crate::tui::editor::{Editor, Field};
use crate::tui::export::ExportPrompt;
use crate::tui::keys::{BINDINGS, POPUP_KEYS, binding_keys};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Wrap};

/// A centred rectangle of at most `w`×`h`, clamped to `area`.
fn centred(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

fn key_style() -> Style {
    Style::default()
        .fg(Color::Yellow)
        .add_modifier(Modifier::BOLD)
}

/// Draws the open popup, if any.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    match &app.popup {
        Popup::None => {}
        Popup::Help => help(f, area),
        Popup::Editor(e) => editor(f, area, e),
        Popup::Export(p) => export(f, area, app, p),
        Popup::Simulation => simulation(f, area, app),
    }
}

fn help(f: &mut Frame, area: Rect) {
    let rows = BINDINGS.len().max(POPUP_KEYS.len() + 2) as u16;
    let r = centred(area, 80, rows + 2);
    f.render_widget(Clear, r);
    let block = panel("[Help] Esc closes".to_string());
    let inner = block.inner(r);
    f.render_widget(block, r);
    let [left, right] = inner.layout(&Layout::horizontal([
        Constraint::Length(48),
        Constraint::Min(0),
    ]));
    let main: Vec<Line> = BINDINGS
        .iter()
        .map(|b| {
            Line::from(vec![
                Span::styled(format!("{:<9}", binding_keys(b)), key_style()),
                Span::raw(b.help),
            ])
        })
        .collect();
    f.render_widget(Paragraph::new(main), left);
    let mut popup = vec![Line::from(Span::styled(
        "in popups",
        Style::default().fg(Color::Gray),
    ))];
    popup.extend(POPUP_KEYS.iter().map(|(k, h)| {
        Line::from(vec![
            Span::styled(format!("{k:<8}"), key_style()),
            Span::raw(*h),
        ])
    }));
    f.render_widget(Paragraph::new(popup).wrap(Wrap { trim: false }), right);
}

fn field(text: &str, focused: bool, width: usize) -> Span<'static> {
    let shown = if focused {
        format!("{text}_")
    } else {
        text.to_string()
    };
    let style = if focused {
        Style::default().fg(Color::Black).bg(Color::Cyan)
    } else {
        Style::default()
            .fg(Color::White)
            .add_modifier(Modifier::UNDERLINED)
    };
    Span::styled(format!("{shown:<width$}"), style)
}

fn editor(f: &mut Frame, area: Rect, e: &Editor) {
    let h = e.names.len() as u16 + 7;
    let r = centred(area, 76, h);
    f.render_widget(Clear, r);
    let mut lines = vec![Line::from(Span::styled(
        "requirement: one number r (Req = r·I6) or six (px vx ax py vy ay)",
        Style::default().fg(Color::Gray),
    ))];
    for (b, name) in e.names.iter().enumerate() {
        lines.push(Line::from(vec![
            Span::styled(format!("{name:<10} "), key_style()),
            Span::raw("req "),
            field(&e.requirements[b], e.focus == (b, Field::Requirement), 36),
            Span::raw(" weight "),
            field(&e.weights[b], e.focus == (b, Field::Weight), 8),
        ]));
    }
    lines.push(Line::from(""));
    lines.push(match &e.error {
        Some(err) => Line::from(Span::styled(err.clone(), Style::default().fg(Color::Red))),
        None => Line::from(""),
    });
    lines.push(Line::from(vec![
        Span::styled("Enter", key_style()),
        Span::raw(" apply and restart warm  "),
        Span::styled("↑↓ Tab", key_style()),
        Span::raw(" field  "),
        Span::styled("Esc", key_style()),
        Span::raw(" cancel"),
    ]));
    let p = Paragraph::new(lines).block(panel("[Requirements] and weights".to_string()));
    f.render_widget(p, r);
}

fn export(f: &mut Frame, area: Rect, app: &App, p: &ExportPrompt) {
    let r = centred(area, 76, 8);
    f.render_widget(Clear, r);
    let mut lines = vec![
        Line::from(vec![
            Span::styled("directory ", Style::default().fg(Color::Gray)),
            Span::raw(app.export_dir.display().to_string()),
        ]),
        Line::from(vec![
            Span::styled("file      ", Style::default().fg(Color::Gray)),
            field(&p.name, !p.confirm_overwrite, 0),
        ]),
    ];
    if p.confirm_overwrite {
        lines.push(Line::from(vec![
            Span::styled(
                "The file exists. Overwrite it? ",
                Style::default()
                    .fg(Color::Yellow)
                    .add_modifier(Modifier::BOLD),
            ),
            Span::styled("y", key_style()),
            Span::raw("/"),
            Span::styled("n", key_style()),
        ]));
    } else {
        lines.push(Line::from(""));
    }
    lines.push(match &p.error {
        Some(err) => Line::from(Span::styled(err.clone(), Style::default().fg(Color::Red))),
        None => Line::from(""),
    });
    lines.push(Line::from(vec![
        Span::styled("Enter", key_style()),
        Span::raw(" write  "),
        Span::styled("Esc", key_style()),
        Span::raw(" cancel"),
    ]));
    let block = panel("[Export] selected design".to_string());
    f.render_widget(Paragraph::new(lines).block(block), r);
}

fn gray(text: String) -> Span<'static> {
    Span::styled(text, Style::default().fg(Color::Gray))
}

fn verdict(text: &'static str, good: bool) -> Span<'static> {
    let colour = if good { Color::Green } else { Color::Red };
    Span::styled(
        text,
        Style::default().fg(colour).add_modifier(Modifier::BOLD),
    )
}

/// The [Monte Carlo] panel: progress, the report or the failure of the `m` simulation.
fn simulation(f: &mut Frame, area: Rect, app: &App) {
    let mut lines = Vec::new();
    if let Some(subject) = app.simulation.subject() {
        let [s, c, p] = subject.objectives;
        let selected = app
            .selected_member()
            .is_some_and(|m| m.design == subject.design);
        lines.push(Line::from(vec![
            gray("design ".to_string()),
            Span::styled(
                format!("{} / {} / {}", compact(s), compact(c), compact(p)),
                key_style(),
            ),
            gray(if selected {
                " (selected)".to_string()
            } else {
                " (no longer selected)".to_string()
            }),
        ]));
    }
    match &app.simulation {
        Simulation::None => lines.push(Line::from(
            "no simulation yet: m simulates the selected design",
        )),
        Simulation::Running { done, total, .. } => {
            lines.push(
                gray(format!(
                    "{SIMULATION_RUNS} runs per baseline, seed {SIMULATION_SEED}"
                ))
                .into(),
            );
            lines.push(Line::from(""));
            let bar = 40;
            let full = (done * bar).checked_div(*total).unwrap_or(0).min(bar);
            lines.push(Line::from(vec![
                Span::raw("running  "),
                Span::styled("█".repeat(full), Style::default().fg(Color::Cyan)),
                Span::styled("░".repeat(bar - full), Style::default().fg(Color::DarkGray)),
                Span::raw(format!("  {done}/{total} runs")),
            ]));
        }
        Simulation::Done { report, .. } => report_lines(&mut lines, app, report),
        Simulation::Failed { message, .. } => {
            lines.push(Line::from(""));
            lines.push(Line::from(Span::styled(
                message.clone(),
                Style::default().fg(Color::Red),
            )));
        }
    }
    // Rows after wrapping (by characters: close enough for these short lines).
    let width = area.width.min(78).saturating_sub(2).max(1) as usize;
    let rows: usize = lines.iter().map(|l| l.width().max(1).div_ceil(width)).sum();
    let r = centred(area, 78, u16::try_from(rows + 2).unwrap_or(u16::MAX));
    f.render_widget(Clear, r);
    let block = panel("[Monte Carlo] Esc closes".to_string());
    f.render_widget(
        Paragraph::new(lines)
            .block(block)
            .wrap(Wrap { trim: false }),
        r,
    );
}

fn report_lines(lines: &mut Vec<Line<'static>>, app: &App, report: &SimulationReport) {
    lines.push(
        gray(format!(
            "{} runs per baseline, seed {}, window epochs {}..{}",
            report.runs, report.seed, report.first_epoch, report.last_epoch
        ))
        .into(),
    );
    for b in &report.baselines {
        lines.push(Line::from(""));
        baseline_lines(lines, app, report, b);
    }
}

fn baseline_lines(
    lines: &mut Vec<Line<'static>>,
    app: &App,
    report: &SimulationReport,
    b: &BaselineValidation,
) {
    let yes_no = |v: bool| if v { "yes" } else { "no" };
    lines.push(Line::from(vec![
        Span::styled(
            format!("{}  ", b.name),
            Style::default()
                .fg(Color::White)
                .add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!("{}  ", b.architecture.name())),
        gray("filters consistent: ".to_string()),
        verdict(yes_no(b.consistent), b.consistent),
    ]));
    lines.push(Line::from(vec![
        gray("  requirement in simulation: ".to_string()),
        verdict(
            if b.requirement_met { "met" } else { "NOT met" },
            b.requirement_met,
        ),
        gray(" (predicted: ".to_string()),
        Span::raw(if b.predicted_requirement_met {
            "met"
        } else {
            "not"
        }),
        gray(")".to_string()),
    ]));
    lines.push(Line::from(Span::styled(
        format!(
            "  {:<8}{:<22}{:<24}{}",
            "UAV", "RMS pos / pred σ (m)", "NEES mean [95% bounds]", "ratio sim / pred"
        ),
        Style::default().fg(Color::DarkGray),
    )));
    for (i, u) in b.uavs.iter().enumerate() {
        let name = app
            .scenario
            .agents
            .get(i)
            .map_or_else(|| format!("UAV{}", i + 1), |a| a.name.clone());
        let ok = |good: bool| Style::default().fg(if good { Color::Green } else { Color::Red });
        lines.push(Line::from(vec![
            Span::styled(format!("  {name:<8}"), key_style()),
            Span::raw(format!(
                "{:<22}",
                format!("{:.3} / {:.3}", u.rms_position, u.predicted_position_std)
            )),
            Span::styled(format!("{:<6.2}", u.nees_mean), ok(u.consistent)),
            Span::raw(format!(
                "{:<18}",
                format!("[{:.2}, {:.2}]", report.nees_lower, report.nees_upper)
            )),
            Span::styled(format!("{:.2}", u.sample_ratio), ok(u.sample_ratio <= 1.0)),
            Span::raw(format!(" / {:.2}", u.predicted_ratio)),
        ]));
    }
}
