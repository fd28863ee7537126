//! Popups: [Help] (generated from the bindings), [Requirements], [Export] and [Monte Carlo].

use super::{accent, compact, muted, panel};
use crate::simulate::{BaselineValidation, SimulationReport};
use crate::tui::app::{App, Popup, RestartPrompt, SIMULATION_RUNS, SIMULATION_SEED, Simulation};
use crate::tui::editor::{Editor, Field};
use crate::tui::export::ExportPrompt;
use crate::tui::keys::{BINDINGS, POPUP_KEYS, binding_keys};
use ratatui::Frame;
use ratatui::layout::Rect;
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
    accent()
}

/// Draws the open popup, if any.
pub fn render(f: &mut Frame, area: Rect, app: &App) {
    // Popups keep the status and hint lines visible.
    let area = Rect {
        height: area.height.saturating_sub(2),
        ..area
    };
    match &app.popup {
        Popup::None => {}
        Popup::Help => help(f, area, app),
        Popup::Editor(e) => editor(f, area, e),
        Popup::Export(p) => export(f, area, app, p),
        Popup::Simulation => simulation(f, area, app),
        Popup::Filter(p) => filter(f, area, app, &p.text, p.error.as_deref()),
        Popup::Restart(p) => restart(f, area, app, p),
    }
}

/// The glossary shown in the help: classes, the MT layers, the table's columns.
pub(crate) const GLOSSARY: &[(&str, &str)] = &[
    ("FC", "fully centralized: one filter estimates every UAV"),
    (
        "LC",
        "locally centralized: several filters, no interaction measurement",
    ),
    (
        "LD",
        "locally decentralized: several filters, some with interaction",
    ),
    ("FD", "fully decentralized: every UAV is its own filter"),
    (
        "interaction",
        "a measurement involving a UAV the filter does not estimate",
    ),
    (
        "SC",
        "sensor levels per UAV (GNSS, UWB, vision rows; 0 = not fitted)",
    ),
    (
        "MT L1",
        "row i col j: GNSS of i (i = j) or UWB range i–j, used for j",
    ),
    (
        "MT L2",
        "a<b: bearing by a of b; (a,b) used for b, (b,a) used for a",
    ),
    (
        "MT L3",
        "a<b: bearing by b of a; (a,b) used for b, (b,a) used for a",
    ),
    (
        "FT",
        "row i has one 1, in column k: UAV i is in the filter on UAV k",
    ),
    (
        "comm comp",
        "communication, computation: weighted over the baselines",
    ),
    (
        "arch",
        "the table's class column is the baseline shown's (b)",
    ),
    (
        "ratio",
        "worst ratio to the requirement over baselines (≤ 1 passes)",
    ),
    (
        "#",
        "this session's number, not a file's --index; A pinned, K knee",
    ),
    (
        "knee",
        "least sum of the objectives scaled to [0, 1] over the archive",
    ),
    ("·", "on the plot: dominated within the projection shown"),
];

/// Lines of a scrolled popup: draws `lines` into a centred box of at most `w`×`h` with the
/// offset clamped so that the last line can reach the bottom; "↑↓ more" in the title when
/// the text does not fit.
fn scrolled(
    f: &mut Frame,
    area: Rect,
    title: &str,
    lines: Vec<Line<'static>>,
    w: u16,
    scroll: u16,
) {
    let wanted = u16::try_from(lines.len() + 2).unwrap_or(u16::MAX);
    let r = centred(area, w, wanted);
    let visible = r.height.saturating_sub(2);
    let total = u16::try_from(lines.len()).unwrap_or(u16::MAX);
    let max = total.saturating_sub(visible);
    let offset = scroll.min(max);
    let more = if max > 0 {
        format!(
            " ↑↓ {}–{} of {}",
            offset + 1,
            (offset + visible).min(total),
            total
        )
    } else {
        String::new()
    };
    f.render_widget(Clear, r);
    let block = panel(format!("{title}{more}"));
    f.render_widget(Paragraph::new(lines).block(block).scroll((offset, 0)), r);
}

fn help(f: &mut Frame, area: Rect, app: &App) {
    let mut lines: Vec<Line> = BINDINGS
        .iter()
        .map(|b| {
            Line::from(vec![
                Span::styled(format!("{:<10}", binding_keys(b)), key_style()),
                Span::raw(b.help),
            ])
        })
        .collect();
    lines.push(Line::from(Span::styled("in popups", muted())));
    lines.extend(POPUP_KEYS.iter().map(|(k, h)| {
        Line::from(vec![
            Span::styled(format!("{k:<14}"), key_style()),
            Span::raw(*h),
        ])
    }));
    lines.push(Line::from(Span::styled("glossary", muted())));
    lines.extend(GLOSSARY.iter().map(|(k, h)| {
        Line::from(vec![
            Span::styled(format!("{k:<12}"), key_style()),
            Span::raw(*h),
        ])
    }));
    scrolled(f, area, "[Help] Esc closes", lines, 92, app.options.scroll);
}

/// What a field shows: numbers in a compact form, the tail kept (with the cursor) when the
/// text is wider than the field.
fn field(text: &str, focused: bool, width: usize) -> Span<'static> {
    let mut shown = if focused {
        format!("{text}_")
    } else {
        text.to_string()
    };
    let chars = shown.chars().count();
    if width > 1 && chars > width {
        let tail: String = shown.chars().skip(chars - (width - 1)).collect();
        shown = format!("…{tail}");
    }
    let style = if focused {
        Style::default().add_modifier(Modifier::REVERSED)
    } else {
        Style::default().add_modifier(Modifier::UNDERLINED)
    };
    Span::styled(format!("{shown:<width$}"), style)
}

fn editor(f: &mut Frame, area: Rect, e: &Editor) {
    let shown_limits = if e.limits.is_empty() {
        0
    } else {
        e.limits.len() + 1
    };
    let h = (e.names.len() + shown_limits) as u16 + 7;
    let r = centred(area, 76, h);
    f.render_widget(Clear, r);
    let mut lines = vec![Line::from(Span::styled(
        "requirement: one number r (Req = r·I6) or six (px vx ax py vy ay)",
        muted(),
    ))];
    for (b, name) in e.names.iter().enumerate() {
        let name: String = name.chars().take(10).collect();
        lines.push(Line::from(vec![
            Span::styled(format!("{name:<10} "), key_style()),
            Span::raw("req "),
            field(&e.requirements[b], e.focus == (b, Field::Requirement), 36),
            Span::raw(" weight "),
            field(&e.weights[b], e.focus == (b, Field::Weight), 10),
        ]));
    }
    if !e.limits.is_empty() {
        lines.push(Line::from(Span::styled(
            "airframes (agent sensors; the optimizer never fits more):",
            muted(),
        )));
        lines.extend(e.limits.iter().map(|l| Line::from(Span::raw(l.clone()))));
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
    let p = Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .block(panel("[Requirements] and weights".to_string()));
    f.render_widget(p, r);
}

fn export(f: &mut Frame, area: Rect, app: &App, p: &ExportPrompt) {
    let r = centred(area, 76, 8);
    f.render_widget(Clear, r);
    let mut lines = vec![
        Line::from(vec![
            Span::styled("directory ", muted()),
            Span::raw(app.export_dir.display().to_string()),
        ]),
        Line::from(vec![
            Span::styled("file      ", muted()),
            field(&p.name, !p.confirm_overwrite, 60),
        ]),
    ];
    if p.confirm_overwrite {
        lines.push(Line::from(Span::styled(
            "The file exists. Overwrite it?",
            Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
        )));
    } else {
        lines.push(Line::from(""));
    }
    lines.push(match &p.error {
        Some(err) => Line::from(Span::styled(err.clone(), Style::default().fg(Color::Red))),
        None => Line::from(""),
    });
    lines.push(if p.confirm_overwrite {
        Line::from(vec![
            Span::styled("y", key_style()),
            Span::raw(" overwrite  "),
            Span::styled("n", key_style()),
            Span::raw(" keep the file  "),
            Span::styled("Esc", key_style()),
            Span::raw(" cancel"),
        ])
    } else {
        Line::from(vec![
            Span::styled("Enter", key_style()),
            Span::raw(" write  "),
            Span::styled("Esc", key_style()),
            Span::raw(" cancel"),
        ])
    });
    let block = panel(format!("[Export] {}", p.what));
    f.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(block),
        r,
    );
}

fn filter(f: &mut Frame, area: Rect, app: &App, text: &str, error: Option<&str>) {
    let r = centred(area, 76, 8);
    f.render_widget(Clear, r);
    let base = app
        .archive
        .scenario
        .baselines
        .get(app.options.baseline)
        .map_or("?", |b| b.name.as_str());
    let lines = vec![
        Line::from(Span::styled(
            format!("class FC LC LD FD (in {base}) or limits cost<= comm<= comp<= ratio<="),
            muted(),
        )),
        Line::from(Span::styled(
            "comma-separated, all must hold; empty clears",
            muted(),
        )),
        Line::from(vec![
            Span::styled("filter ", muted()),
            field(text, true, 60),
        ]),
        match error {
            Some(e) => Line::from(Span::styled(e.to_string(), Style::default().fg(Color::Red))),
            None => Line::from(""),
        },
        Line::from(vec![
            Span::styled("Enter", key_style()),
            Span::raw(" apply  "),
            Span::styled("Esc", key_style()),
            Span::raw(" cancel"),
        ]),
    ];
    f.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(panel("[Filter] the archive table".to_string())),
        r,
    );
}

fn restart(f: &mut Frame, area: Rect, app: &App, p: &RestartPrompt) {
    let (seed, error) = (p.seed.text.as_str(), p.seed.error.as_deref());
    let r = centred(area, 76, 10);
    f.render_widget(Clear, r);
    let lines = vec![
        Line::from(vec![
            Span::raw("effort of the run that follows: "),
            Span::styled(p.effort.key(), key_style()),
        ]),
        Line::from(vec![
            Span::styled("c", key_style()),
            Span::raw(" cold restart: from nothing, with seed "),
            field(seed, true, 12),
        ]),
        Line::from(Span::styled(
            "  the archive `coopnav run --seed N` gives on this scenario",
            muted(),
        )),
        Line::from(vec![
            Span::styled("w", key_style()),
            Span::raw(format!(
                " warm continue: from the {} archived designs and every design",
                app.archive.members.len()
            )),
        ]),
        Line::from(Span::styled(
            "  evaluated so far (the archive only improves; seed unchanged)",
            muted(),
        )),
        match error {
            Some(e) => Line::from(Span::styled(e.to_string(), Style::default().fg(Color::Red))),
            None => Line::from(""),
        },
        Line::from(vec![
            Span::styled("0-9", key_style()),
            Span::raw(" seed  "),
            Span::styled("e", key_style()),
            Span::raw(" quick/default/thorough/schedule  "),
            Span::styled("+ -", key_style()),
            Span::raw(" ×2 ÷2  "),
            Span::styled("Esc", key_style()),
            Span::raw(" cancel"),
        ]),
    ];
    f.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(panel("[Restart] the optimizer".to_string())),
        r,
    );
}

fn gray(text: String) -> Span<'static> {
    Span::styled(text, muted())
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
    if let Some(subject) = app.jobs.simulation.subject() {
        let [s, c, p] = subject.objectives;
        let selected = app
            .archive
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
    match &app.jobs.simulation {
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
                Span::styled("█".repeat(full), accent()),
                Span::styled("░".repeat(bar - full), muted()),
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
    scrolled(
        f,
        area,
        "[Monte Carlo] Esc closes",
        lines,
        78,
        app.options.scroll,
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
            Style::default().add_modifier(Modifier::BOLD),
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
        muted(),
    )));
    for (i, u) in b.uavs.iter().enumerate() {
        let name = app
            .archive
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
            Span::styled(format!("{:<8}", nees(u.nees_mean)), ok(u.consistent)),
            Span::raw(format!(
                "{:<18}",
                format!("[{:.2}, {:.2}]", report.nees_lower, report.nees_upper)
            )),
            Span::styled(format!("{:.2}", u.sample_ratio), ok(u.sample_ratio <= 1.0)),
            Span::raw(format!(" / {:.2}", u.predicted_ratio)),
        ]));
    }
}

/// A NEES value in at most 6 characters (exponent form from 1000 on).
fn nees(x: f64) -> String {
    if x.abs() < 1000.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.1e}")
    }
}
