//! Views: render functions of the [`App`] state, no state of their own.
//!
//! A new panel is a module here with a `render(f, area, app)`, placed by the layouts below
//! (`wide`, `narrow`); when `Tab` switches to it, it also needs a [`Pane`] in the app's view
//! options. Screens are pinned by the insta snapshots of the tests below (`snapshots/`).

mod design;
mod details;
mod header;
mod mission;
mod pareto;
mod popups;
mod status;
mod table;
mod topology;

use super::app::{App, Pane};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Wrap};

/// The smallest terminal the explorer draws into.
pub const MIN_SIZE: (u16, u16) = (80, 24);
/// From this size on every panel is visible at once.
pub const WIDE_SIZE: (u16, u16) = (120, 36);

/// Colours for filter groups: named ANSI colours that read on dark and light backgrounds.
pub(crate) const GROUP_COLOURS: [Color; 5] = [
    Color::Blue,
    Color::Magenta,
    Color::Green,
    Color::Red,
    Color::Cyan,
];

pub(crate) use table::arch_tag;

/// The layout with every panel applies to `area`.
pub fn is_wide(area: Rect) -> bool {
    area.width >= WIDE_SIZE.0 && area.height >= WIDE_SIZE.1
}

/// Keys, column heads and labels: magenta reads on dark and light backgrounds.
pub(crate) fn accent() -> Style {
    Style::default()
        .fg(Color::Magenta)
        .add_modifier(Modifier::BOLD)
}

/// Secondary text: the terminal's own foreground, dimmed (no grey that vanishes on white).
pub(crate) fn muted() -> Style {
    Style::default().add_modifier(Modifier::DIM)
}

/// A bordered panel with a bracketed title, in the terminal's own colours (bold title).
pub(crate) fn panel(title: String) -> Block<'static> {
    Block::bordered().title(Span::styled(
        title,
        Style::default().add_modifier(Modifier::BOLD),
    ))
}

/// A compact number for axes and plot labels: at most 3 significant digits after the
/// integer part, exponent form from 10⁶ on.
pub(crate) fn compact(x: f64) -> String {
    let a = x.abs();
    if a >= 1e6 {
        format!("{:.2e}", x)
    } else if a >= 100.0 || x == x.round() {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}

/// A number for table columns: `decimals` places, fewer when that is too wide for `width`,
/// then `k` thousands, then a power of ten.
pub(crate) fn column(x: f64, decimals: usize, width: usize) -> String {
    for d in (0..=decimals).rev() {
        let plain = format!("{x:.d$}");
        if plain.len() <= width {
            return plain;
        }
    }
    let thousands = format!("{:.0}k", x / 1e3);
    if thousands.len() <= width {
        thousands
    } else {
        format!("{:.0e}", x)
    }
}

/// Draws the whole screen.
pub fn render(f: &mut Frame, app: &App) {
    let area = f.area();
    if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
        let text = vec![
            Line::from(Span::styled("Terminal too small", accent())),
            Line::from(format!(
                "{}×{}; the explorer needs at least {}×{}.",
                area.width, area.height, MIN_SIZE.0, MIN_SIZE.1
            )),
            Line::from("Enlarge the window, or press q to quit."),
        ];
        f.render_widget(Paragraph::new(text).wrap(Wrap { trim: true }), area);
        return;
    }
    let [header_area, body, status_area, hint_area] = area.layout(&Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(0),
        Constraint::Length(1),
        Constraint::Length(1),
    ]));
    header::render(f, header_area, app);
    if is_wide(area) {
        wide(f, body, app);
    } else {
        narrow(f, body, app);
    }
    status::render(f, status_area, hint_area, app);
    popups::render(f, area, app);
}

fn wide(f: &mut Frame, body: Rect, app: &App) {
    let [left, right] = body.layout(&Layout::horizontal([
        Constraint::Percentage(55),
        Constraint::Percentage(45),
    ]));
    let [pareto_area, table_area] = left.layout(&Layout::vertical([
        Constraint::Percentage(55),
        Constraint::Min(0),
    ]));
    let details_rows = details::rows(app, right.width);
    let [details_area, tabs_area, pane_area] = right.layout(&Layout::vertical([
        Constraint::Length(details_rows),
        Constraint::Length(1),
        Constraint::Min(0),
    ]));
    pareto::render(f, pareto_area, app);
    table::render(f, table_area, app);
    details::render(f, details_area, app);
    let pane = if Pane::WIDE.contains(&app.options.pane) {
        app.options.pane
    } else {
        Pane::Design
    };
    tabs(f, tabs_area, &Pane::WIDE, pane);
    render_pane(f, pane_area, app, pane);
}

/// The pane tabs; the active one reversed and in brackets (marked without colour too).
fn tabs(f: &mut Frame, area: Rect, panes: &[Pane], active: Pane) {
    let mut spans = vec![Span::styled("Tab", accent())];
    for &p in panes {
        if p == active {
            spans.push(Span::styled(
                format!("[{}]", p.title()),
                Style::default().add_modifier(Modifier::REVERSED | Modifier::BOLD),
            ));
        } else {
            spans.push(Span::raw(format!(" {} ", p.title())));
        }
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}

fn render_pane(f: &mut Frame, area: Rect, app: &App, pane: Pane) {
    match pane {
        Pane::Archive => table::render(f, area, app),
        Pane::Details => details::render(f, area, app),
        Pane::Design => {
            let sc_rows = 6.min(area.height);
            let [sc_area, mt_area] = area.layout(&Layout::vertical([
                Constraint::Length(sc_rows),
                Constraint::Min(0),
            ]));
            design::render_sc(f, sc_area, app);
            design::render_mt(f, mt_area, app);
        }
        Pane::Baseline => design::render_ft(f, area, app),
        Pane::Topology => topology::render(f, area, app),
        Pane::Mission => mission::render(f, area, app),
    }
}

fn narrow(f: &mut Frame, body: Rect, app: &App) {
    // 46%: the archive table's seven columns fit the right-hand side at 80 columns.
    let [left, right] = body.layout(&Layout::horizontal([
        Constraint::Percentage(46),
        Constraint::Min(0),
    ]));
    pareto::render(f, left, app);
    let [tabs_area, pane_area] = right.layout(&Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(0),
    ]));
    tabs(f, tabs_area, &Pane::ALL, app.options.pane);
    render_pane(f, pane_area, app, app.options.pane);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;
    use crate::tui::app::tests::{press, step};
    use crate::tui::testdata::snapshot;
    use crossterm::event::KeyCode;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use std::path::PathBuf;

    fn app() -> App {
        let mut a = App::new(Scenario::paper(), PathBuf::from("designs"), true);
        a.update(crate::tui::app::Event::Snapshot(Box::new(snapshot())));
        a
    }

    fn screen(app: &App, w: u16, h: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        t.draw(|f| render(f, app)).unwrap();
        let buf = t.backend().buffer();
        let mut out = String::new();
        for y in 0..h {
            for x in 0..w {
                out.push_str(buf[(x, y)].symbol());
            }
            out.push('\n');
        }
        out
    }

    #[test]
    fn wide_shows_every_panel() {
        let mut a = app();
        a.update(press(KeyCode::Char('n')));
        a.update(press(KeyCode::Char('n')));
        let s = screen(&a, 120, 36);
        for title in [
            "[Pareto]",
            "[Archive]",
            "[Details]",
            "[SC]",
            "[MT]",
            "[SC+MT]",
            " FT ",
            " Topo ",
        ] {
            assert!(s.contains(title), "{title} missing:\n{s}");
        }
        insta::assert_snapshot!("wide_120x36", s);
    }

    #[test]
    fn narrow_panes() {
        let mut a = app();
        insta::assert_snapshot!("narrow_80x24_archive", screen(&a, 80, 24));
        a.update(press(KeyCode::Tab));
        insta::assert_snapshot!("narrow_80x24_details", screen(&a, 80, 24));
        a.update(press(KeyCode::Char('a')));
        a.update(press(KeyCode::Char('K')));
        let s = screen(&a, 80, 24);
        assert!(s.contains("[Compare] A #1") && s.contains("B #3"), "{s}");
        insta::assert_snapshot!("narrow_80x24_compare", s);
        a.update(press(KeyCode::Tab));
        insta::assert_snapshot!("narrow_80x24_design", screen(&a, 80, 24));
        a.update(press(KeyCode::Tab));
        a.update(press(KeyCode::Tab));
        a.update(press(KeyCode::Char('b')));
        insta::assert_snapshot!("narrow_80x24_ft_second_baseline", screen(&a, 80, 24));
        a.update(press(KeyCode::Tab));
        a.update(press(KeyCode::Tab));
        a.update(press(KeyCode::Char('2')));
        for _ in 0..5 {
            a.update(press(KeyCode::Char('n')));
        }
        insta::assert_snapshot!("narrow_80x24_topology", screen(&a, 80, 24));
    }

    #[test]
    fn validated_designs_show_their_simulated_ratio_and_the_progress() {
        use crate::tui::app::{Effect, Event};
        use crate::tui::testdata::verdict;
        let mut a = app();
        let fx = a.update(press(KeyCode::Char('v')));
        let [
            Effect::ValidateFront {
                generation,
                designs,
                ..
            },
        ] = fx.as_slice()
        else {
            panic!("{fx:?}")
        };
        for (d, r) in designs.iter().zip([0.974, 1.052]) {
            a.update(Event::FrontVerdict {
                generation: *generation,
                design: Box::new(d.clone()),
                verdict: Box::new(verdict(r)),
            });
        }
        a.update(Event::FrontProgress {
            generation: *generation,
            done: 400,
            total: 1200,
        });
        let s = screen(&a, 80, 24);
        assert!(
            s.contains("0.97✓") && s.contains("1.05✗") && s.contains("MC 2/6 33%"),
            "{s}"
        );
        insta::assert_snapshot!("front_validation_80x24", s);
    }

    #[test]
    fn the_editor_lists_the_airframes_limits() {
        let mut limited = Scenario::paper();
        limited.agents[2].max_levels = [1, 3, 0];
        let mut a = app();
        a.popup = crate::tui::app::Popup::Editor(crate::tui::editor::Editor::new(&limited));
        let s = screen(&a, 80, 24);
        assert!(
            s.contains("UAV 3 UAV3: GNSS <= 1, UWB <= 3, vision none"),
            "{s}"
        );
        // Without limits the popup has no such line.
        let mut plain = app();
        plain.update(press(KeyCode::Char('w')));
        assert!(!screen(&plain, 80, 24).contains("airframes"));
    }

    #[test]
    fn popups() {
        let mut a = app();
        a.update(press(KeyCode::Char('?')));
        let s = screen(&a, 80, 24);
        assert!(s.contains("[Help]"));
        insta::assert_snapshot!("help_80x24", s);
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('w')));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Enter));
        insta::assert_snapshot!("editor_error_80x24", screen(&a, 80, 24));
        a.update(press(KeyCode::Esc));
        step(&mut a, press(KeyCode::Char('e')));
        insta::assert_snapshot!("export_120x36", screen(&a, 120, 36));
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Char('e')));
        let s = screen(&a, 80, 24);
        assert!(
            s.contains("effort of the run that follows: thorough"),
            "{s}"
        );
        insta::assert_snapshot!("restart_80x24", s);
    }

    #[test]
    fn monte_carlo_panel() {
        use crate::tui::app::Event;
        let mut a = app();
        a.update(press(KeyCode::Char('m')));
        a.update(Event::SimulationProgress {
            done: 57,
            total: 200,
        });
        let s = screen(&a, 80, 24);
        assert!(
            s.contains("[Monte Carlo]") && s.contains("57/200 runs"),
            "{s}"
        );
        a.update(Event::SimulationDone(Box::new(
            crate::tui::testdata::simulation_report(),
        )));
        let s = screen(&a, 80, 24);
        for text in [
            "850 / 12 / 1900 (selected)",
            "fully-decentralized",
            "filters consistent: yes",
            "filters consistent: no",
            "requirement in simulation: met (predicted: met)",
            "requirement in simulation: NOT met (predicted: met)",
            "9.84    [5.35, 6.73]",
            "1.31 / 0.79",
        ] {
            assert!(s.contains(text), "{text} missing:\n{s}");
        }
        insta::assert_snapshot!("monte_carlo_80x24", s);
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('n')));
        a.update(press(KeyCode::Char('m')));
        a.update(Event::SimulationFailed(
            "the simulation panicked: boom".to_string(),
        ));
        let s = screen(&a, 120, 36);
        assert!(s.contains("(selected)") && s.contains("boom"), "{s}");
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('p')));
        a.update(press(KeyCode::Char('m')));
        a.update(Event::SimulationDone(Box::new(
            crate::tui::testdata::simulation_report(),
        )));
        a.update(press(KeyCode::Esc));
        a.update(press(KeyCode::Char('n')));
        a.popup = crate::tui::app::Popup::Simulation;
        let s = screen(&a, 120, 36);
        assert!(
            s.contains("(no longer selected)") && s.contains("UAV3"),
            "{s}"
        );
    }

    #[test]
    fn monte_carlo_scrolls_at_80x24_with_three_baselines() {
        use crate::tui::app::Event;
        let mut report = crate::tui::testdata::simulation_report();
        let mut third = report.baselines[1].clone();
        third.name = "landing".to_string();
        third.uavs[2].nees_mean = 123.456;
        report.baselines.push(third);
        let mut a = app();
        a.update(press(KeyCode::Char('m')));
        a.update(Event::SimulationDone(Box::new(report)));
        let s = screen(&a, 80, 24);
        assert!(s.contains("[Monte Carlo] Esc closes ↑↓ 1–20 of"), "{s}");
        assert!(!s.contains("123.46"), "the last rows need scrolling:\n{s}");
        // The status and hint lines stay visible under the popup.
        assert!(s.lines().nth(22).unwrap().starts_with("T 123"), "{s}");
        for _ in 0..3 {
            a.update(press(KeyCode::PageDown));
        }
        let s = screen(&a, 80, 24);
        assert!(s.contains("↑↓ 4–23 of 23"), "scrolled to the end:\n{s}");
        // A NEES of 123.46 keeps a space before the bounds column.
        assert!(s.contains("123.46  [5.35, 6.73]"), "{s}");
    }

    #[test]
    fn help_lists_every_binding() {
        let mut a = app();
        a.update(press(KeyCode::Char('?')));
        let s = screen(&a, 120, 36);
        for b in crate::tui::keys::BINDINGS {
            assert!(s.contains(b.help), "{} missing from the help:\n{s}", b.help);
            let keys = crate::tui::keys::binding_keys(b);
            assert!(s.contains(&keys), "{keys} missing from the help:\n{s}");
        }
    }

    #[test]
    fn dot_marker_is_braille_free() {
        let is_braille = |c: char| ('\u{2800}'..='\u{28FF}').contains(&c);
        let mut a = app();
        for _ in 0..5 {
            a.update(press(KeyCode::Char('n')));
        }
        assert!(!screen(&a, 120, 36).chars().any(is_braille));
        a.options.dot_marker = false;
        assert!(screen(&a, 120, 36).chars().any(is_braille));
        insta::assert_snapshot!("braille_80x24", screen(&a, 80, 24));
    }

    #[test]
    fn status_tells_the_run_state_and_its_message() {
        let mut a = app();
        let mut s = snapshot();
        s.state = crate::worker::RunState::Infeasible(
            "the richest design misses cruise by 1.42".to_string(),
        );
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        let text = screen(&a, 80, 24);
        assert!(text.contains("INFEASIBLE"), "{text}");
        assert!(
            text.contains("the richest design misses cruise by 1.42"),
            "{text}"
        );
        let mut s = snapshot();
        s.state = crate::worker::RunState::Failed("worker panicked: boom".to_string());
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        let text = screen(&a, 80, 24);
        assert!(
            text.contains("FAILED") && text.contains("worker panicked: boom"),
            "{text}"
        );
        let mut s = snapshot();
        s.state = crate::worker::RunState::Paused;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        assert!(screen(&a, 80, 24).contains("PAUSED"));
    }

    #[test]
    fn the_start_up_shows_its_rate() {
        let mut a = app();
        let mut s = snapshot();
        s.state = crate::worker::RunState::Starting;
        s.evals_per_sec = 37.0;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        assert!(screen(&a, 80, 24).contains("37 eval/s"));
        s.evals_per_sec = 0.0;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        assert!(screen(&a, 80, 24).contains("measuring eval/s"));
        s.state = crate::worker::RunState::Paused;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        assert!(screen(&a, 80, 24).contains("0 eval/s"));
    }

    #[test]
    fn the_status_line_shows_the_effort_and_once_finished_the_verdict() {
        use crate::optimize::convergence::Verdict;
        let mut a = app();
        let mut s = snapshot();
        s.effort = ("thorough".into(), 400);
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        let text = screen(&a, 200, 24);
        assert!(text.contains("effort thorough (400/level)"), "{text}");
        assert!(!text.contains("converged"), "{text}");
        // At 80 columns the running line keeps the effort's name whole, without the count.
        s.evaluated = 4_439;
        s.evals_per_sec = 4_439.0;
        s.temperature = 35.6;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        let text = screen(&a, 80, 24);
        assert!(text.contains("│ effort thorough"), "{text}");
        assert!(!text.contains("400/l"), "{text}");
        s.state = crate::worker::RunState::Finished;
        s.convergence = Some(Verdict::Improving {
            gain: 0.1312,
            per_gene: 400.0,
        });
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        // Once finished the verdict fits an 80-column terminal.
        let text = screen(&a, 80, 24);
        assert!(
            text.contains("effort thorough │ NOT converged +13.12 %"),
            "{text}"
        );
        s.convergence = Some(Verdict::Converged {
            gain: 0.0004,
            per_gene: 400.0,
        });
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        assert!(screen(&a, 80, 24).contains("converged +0.04 %"));
        // Too little work: the verdict names it rather than the small gain.
        s.convergence = Some(Verdict::Improving {
            gain: 0.0004,
            per_gene: 56.4,
        });
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        let text = screen(&a, 80, 24);
        assert!(text.contains("NOT converged, 56/gene"), "{text}");
    }

    #[test]
    fn the_header_shows_the_polish_after_the_levels() {
        let mut a = app();
        a.update(crate::tui::app::Event::Snapshot(Box::new(snapshot())));
        let text = screen(&a, 80, 24);
        assert!(text.contains("level 42/148"), "{text}");
        let mut s = snapshot();
        s.step = 148;
        s.polish = Some((300, 1241));
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        let text = screen(&a, 80, 24);
        assert!(
            text.contains("polish 300/1241 ██░░░░░░░░") && !text.contains("level 148/148"),
            "{text}"
        );
    }

    #[test]
    fn the_time_left_counts_the_polish_and_ends_with_the_run() {
        // 10,000 of 14,800 analyses in 100 s: 4,800 more at that pace take 48 s, although
        // every level is done.
        let mut a = app();
        let mut s = snapshot();
        s.step = 148;
        s.polish = Some((300, 1241));
        s.evaluated = 10_000;
        s.elapsed = std::time::Duration::from_secs(100);
        a.update(crate::tui::app::Event::Snapshot(Box::new(s.clone())));
        let text = screen(&a, 80, 24);
        assert!(text.contains("~0:48 left"), "{text}");
        s.state = crate::worker::RunState::Finished;
        a.update(crate::tui::app::Event::Snapshot(Box::new(s)));
        let text = screen(&a, 80, 24);
        assert!(!text.contains("left"), "{text}");
    }

    #[test]
    fn five_uavs_render_at_both_sizes() {
        use crate::eval::{BaselineEvaluation, Evaluation, baseline_structure};
        use crate::model::Design;
        use crate::worker::ArchiveMember;
        let mut sc = Scenario::paper();
        for k in 0..2 {
            let mut agent = sc.agents[k].clone();
            agent.name = format!("UAV{}", 4 + k);
            agent.state[0] += 4.0;
            sc.agents.push(agent);
        }
        let design = Design::richest(&sc);
        let baselines = design
            .topologies
            .iter()
            .map(|t| {
                let s = baseline_structure(&sc, &design.sc, t);
                BaselineEvaluation {
                    architecture: s.architecture,
                    communication_cost: s.communication_cost,
                    computation_complexity: s.computation_complexity,
                    worst_ratio: 1.2,
                    uav_ratio: vec![0.5, 0.7, 0.9, 1.1, 1.2],
                    worst_variance: vec![[0.1; 6]; 5],
                }
            })
            .collect();
        let member = ArchiveMember {
            evaluation: Evaluation {
                sensor_cost: design.sc.cost(&sc),
                communication_cost: 20.0,
                computation_complexity: 90000.0,
                baselines,
            },
            design,
        };
        let mut snap = snapshot();
        snap.scenario = std::sync::Arc::new(sc.clone());
        snap.archive = std::sync::Arc::new(vec![member]);
        let mut a = App::new(sc, PathBuf::from("designs"), false);
        a.update(crate::tui::app::Event::Snapshot(Box::new(snap)));
        let wide = screen(&a, 120, 36);
        assert!(wide.contains("[MT]") && wide.contains("1.200"), "{wide}");
        for _ in 0..4 {
            a.update(press(KeyCode::Tab));
            let s = screen(&a, 80, 24);
            assert!(s.contains("RUNNING"), "{s}");
        }
    }

    /// The label tokens (`n` or `nG`) of UAVs found on the screen's rows.
    fn labels_on(screen: &str) -> std::collections::BTreeSet<String> {
        screen
            .split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|t| {
                let digits = t.trim_end_matches('G');
                !digits.is_empty()
                    && digits.len() <= 2
                    && digits.chars().all(|c| c.is_ascii_digit())
            })
            .map(str::to_string)
            .collect()
    }

    #[test]
    fn twelve_uavs_render_with_every_label_clear() {
        use crate::tui::testdata::{twelve_uav_scenario, twelve_uav_snapshot};
        let mut a = App::new(twelve_uav_scenario(), PathBuf::from("designs"), true);
        a.update(crate::tui::app::Event::Snapshot(Box::new(
            twelve_uav_snapshot(),
        )));
        // The grouped design (third by sensor cost), every measurement drawn.
        a.update(press(KeyCode::Char('n')));
        a.update(press(KeyCode::Char('n')));
        assert_eq!(
            a.archive
                .selected_member()
                .unwrap()
                .evaluation
                .communication_cost,
            60.0
        );
        let wanted: std::collections::BTreeSet<String> =
            (1..=12).map(|i| format!("{i}G")).collect();
        a.options.wide = true;
        a.options.pane = Pane::Topology;
        let wide = screen(&a, 120, 36);
        // Only the topology pane: the lower part of the right column.
        let pane: String = wide
            .lines()
            .skip(12)
            .map(|l| l.chars().skip(66).collect::<String>() + "\n")
            .collect();
        assert!(
            labels_on(&pane).is_superset(&wanted),
            "{:?}\n{wide}",
            labels_on(&pane)
        );
        insta::assert_snapshot!("twelve_uav_topology_120x36", wide);
        a.options.wide = false;
        let narrow = screen(&a, 80, 24);
        let pane: String = narrow
            .lines()
            .skip(3)
            .take(16)
            .map(|l| l.chars().skip(38).collect::<String>() + "\n")
            .collect();
        assert!(
            labels_on(&pane).is_superset(&wanted),
            "{:?}\n{narrow}",
            labels_on(&pane)
        );
        insta::assert_snapshot!("twelve_uav_topology_80x24", narrow);
        // The other panes fit too: SC and MT of 12 UAVs, FT with 12 bars, the list.
        a.options.pane = Pane::Design;
        insta::assert_snapshot!("twelve_uav_design_80x24", screen(&a, 80, 24));
        a.options.wide = true;
        a.options.pane = Pane::Baseline;
        let ft = screen(&a, 120, 36);
        assert!(ft.contains("U12") && ft.contains("│ = 1"), "{ft}");
        insta::assert_snapshot!("twelve_uav_ft_120x36", ft);
        a.options.pane = Pane::Topology;
        a.update(press(KeyCode::Char('t')));
        a.update(press(KeyCode::Char('t')));
        a.update(press(KeyCode::Char('t')));
        // g: one filter at a time (F1, F4, F7, F10).
        for _ in 0..4 {
            a.update(press(KeyCode::Char('g')));
        }
        let list = screen(&a, 120, 36);
        assert!(
            list.contains("g F10") && list.contains("F10 estimates UAV 10,11,12"),
            "{list}"
        );
        assert!(!list.contains("F1 estimates"), "{list}");
    }

    #[test]
    fn too_small_and_empty() {
        let a = app();
        let s = screen(&a, 60, 20);
        assert!(s.contains("Terminal too small"));
        let empty = App::new(Scenario::paper(), PathBuf::from("designs"), false);
        insta::assert_snapshot!("empty_80x24", screen(&empty, 80, 24));
    }
}
