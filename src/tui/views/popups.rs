//! Popups: [Help] (generated from the bindings), [Requirements] and [Export].

use super::panel;
use crate::tui::app::{App, Popup};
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
