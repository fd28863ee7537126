use super::*;
use crate::model::Design;
use crate::tui::export;
use crate::tui::testdata::{archive, simulation_report, snapshot, verdict};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use std::sync::atomic::{AtomicBool, Ordering};

pub(crate) fn press(c: KeyCode) -> Event {
    Event::Key(KeyEvent::new(c, KeyModifiers::NONE))
}

/// Applies `event` and performs the file work it asks for, as the event loop does; returns
/// the other effects.
pub(crate) fn step(a: &mut App, event: Event) -> Vec<Effect> {
    let mut pending = std::collections::VecDeque::from(a.update(event));
    let mut rest = Vec::new();
    while let Some(effect) = pending.pop_front() {
        match effect {
            Effect::File(request) => {
                pending.extend(a.update(Event::File(export::perform(request))))
            }
            other => rest.push(other),
        }
    }
    rest
}

pub(crate) fn app() -> App {
    let mut a = App::new(Scenario::paper(), PathBuf::from("designs"), false);
    a.update(Event::Snapshot(Box::new(snapshot())));
    a
}

fn cost(a: &App) -> [f64; 3] {
    a.archive.selected_member().unwrap().evaluation.objectives()
}

fn ctrl_c() -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL))
}

#[test]
fn first_snapshot_selects_the_first_row() {
    let a = app();
    assert_eq!(a.archive.order.len(), archive().len());
    assert_eq!(cost(&a)[0], 850.0);
}

#[test]
fn release_events_are_ignored() {
    let mut a = app();
    let mut k = KeyEvent::new(KeyCode::Char('s'), KeyModifiers::NONE);
    k.kind = KeyEventKind::Release;
    a.update(Event::Key(k));
    assert_eq!(a.options.sort, SortKey::SensorCost);
}

#[test]
fn arrows_move_to_the_nearest_design_in_that_direction() {
    let mut a = app();
    // Projection 1: sensor cost × communication. Start at the cheapest design.
    assert_eq!(cost(&a)[..2], [850.0, 12.0]);
    a.update(press(KeyCode::Right));
    assert_eq!(cost(&a)[..2], [1000.0, 9.5]);
    a.update(press(KeyCode::Char('l')));
    assert_eq!(cost(&a)[..2], [1200.0, 9.5]);
    a.update(press(KeyCode::Char('j')));
    assert_eq!(cost(&a)[..2], [1200.0, 7.1]);
    a.update(press(KeyCode::Up));
    assert_eq!(cost(&a)[..2], [1200.0, 9.5]);
    a.update(press(KeyCode::Char('h')));
    assert_eq!(cost(&a)[..2], [1000.0, 9.5]);
    a.update(press(KeyCode::Left));
    assert_eq!(cost(&a)[..2], [850.0, 12.0]);
    a.update(press(KeyCode::Left)); // nothing further left: stays
    assert_eq!(cost(&a)[..2], [850.0, 12.0]);
}

#[test]
fn sort_cycles_and_the_table_follows_the_selection() {
    let mut a = app();
    let before = a.archive.selected;
    a.update(press(KeyCode::Char('s')));
    assert_eq!(a.options.sort, SortKey::Communication);
    assert_eq!(
        a.archive.selected, before,
        "sorting keeps the selected design"
    );
    let comm: Vec<f64> = a
        .archive
        .order
        .iter()
        .map(|&k| a.archive.members[k].evaluation.communication_cost)
        .collect();
    assert!(comm.windows(2).all(|w| w[0] <= w[1]), "{comm:?}");
    let row = a
        .archive
        .order
        .iter()
        .position(|&k| Some(k) == before)
        .unwrap();
    a.update(press(KeyCode::Char('n')));
    assert_eq!(
        a.archive.selected,
        Some(a.archive.order[(row + 1).min(a.archive.order.len() - 1)])
    );
    for _ in 0..3 {
        a.update(press(KeyCode::Char('s')));
    }
    assert_eq!(a.options.sort, SortKey::SensorCost);
}

#[test]
fn next_and_previous_rows_clamp() {
    let mut a = app();
    a.update(press(KeyCode::Char('p')));
    assert_eq!(a.archive.selected, Some(a.archive.order[0]));
    for _ in 0..20 {
        a.update(press(KeyCode::Char('n')));
    }
    assert_eq!(a.archive.selected, a.archive.order.last().copied());
}

#[test]
fn selection_survives_a_new_snapshot() {
    let mut a = app();
    a.update(press(KeyCode::Char('n')));
    let chosen = a.archive.selected_member().unwrap().design.clone();
    let mut s = snapshot();
    let mut members = (*s.archive).clone();
    members.reverse();
    s.archive = Arc::new(members);
    a.update(Event::Snapshot(Box::new(s)));
    assert_eq!(a.archive.selected_member().unwrap().design, chosen);
}

#[test]
fn projection_dominance() {
    let mut a = app();
    a.update(press(KeyCode::Char('1')));
    let dominated = a.archive.dominated_in_projection(a.options.projection);
    // The 1200/9.5 design is beaten by 1000/9.5 in cost × communication.
    let k = a
        .archive
        .members
        .iter()
        .position(|m| m.evaluation.sensor_cost == 1200.0 && m.evaluation.communication_cost == 9.5)
        .unwrap();
    assert!(dominated[k]);
    assert_eq!(dominated.iter().filter(|&&d| d).count(), 1);
    a.update(press(KeyCode::Char('3')));
    assert_eq!(a.options.projection, 2);
}

#[test]
fn space_pauses_and_resumes_q_quits() {
    let mut a = app();
    let fx = a.update(press(KeyCode::Char(' ')));
    assert!(matches!(fx[..], [Effect::Send(Command::Pause)]));
    let mut s = snapshot();
    s.state = RunState::Paused;
    a.update(Event::Snapshot(Box::new(s)));
    let fx = a.update(press(KeyCode::Char(' ')));
    assert!(matches!(fx[..], [Effect::Send(Command::Resume)]));
    let fx = a.update(press(KeyCode::Char('q')));
    assert!(matches!(
        fx[..],
        [Effect::Send(Command::Stop), Effect::Quit]
    ));
}

#[test]
fn tab_cycles_panes_and_b_cycles_baselines() {
    let mut a = app();
    let mut seen = vec![a.options.pane];
    for _ in 0..6 {
        a.update(press(KeyCode::Tab));
        seen.push(a.options.pane);
    }
    assert_eq!(&seen[..6], &Pane::ALL);
    assert_eq!(seen[6], Pane::Archive);
    // From 120×36 on, Tab cycles the four panes under [Details].
    a.options.wide = true;
    let mut seen = Vec::new();
    for _ in 0..5 {
        a.update(press(KeyCode::Tab));
        seen.push(a.options.pane);
    }
    let wide = [Pane::Design, Pane::Baseline, Pane::Topology, Pane::Mission];
    assert_eq!(seen, [&wide[..], &[Pane::Design]].concat());
    a.update(press(KeyCode::Char('b')));
    assert_eq!(a.options.baseline, 1);
    a.update(press(KeyCode::Char('b')));
    assert_eq!(a.options.baseline, 0);
}

#[test]
fn ctrl_c_quits_from_every_popup_and_types_nothing() {
    for open in ['?', 'w', 'e', 'm', 'f', 'r', 'E'] {
        let mut a = app();
        step(&mut a, press(KeyCode::Char(open)));
        assert_ne!(a.popup, Popup::None, "{open}");
        let fx = a.update(ctrl_c());
        assert!(
            matches!(fx[..], [Effect::Send(Command::Stop), Effect::Quit]),
            "{open}: {fx:?}"
        );
    }
    // In the export prompt, Ctrl+other types nothing.
    let mut a = app();
    step(&mut a, press(KeyCode::Char('e')));
    let Popup::Export(before) = a.popup.clone() else {
        panic!()
    };
    a.update(Event::Key(KeyEvent::new(
        KeyCode::Char('x'),
        KeyModifiers::CONTROL,
    )));
    let Popup::Export(after) = &a.popup else {
        panic!()
    };
    assert_eq!(before.name, after.name);
}

#[test]
fn pin_compare_and_the_knee() {
    let mut a = app();
    a.update(press(KeyCode::Char('a')));
    let Pinned {
        number: n,
        member: pinned,
    } = a.archive.pinned.clone().unwrap();
    assert_eq!(n, a.archive.number(a.archive.selected.unwrap()));
    assert_eq!(pinned.evaluation.objectives(), [850.0, 12.0, 1900.0]);
    a.update(press(KeyCode::Char('K')));
    // The knee by hand (front.rs): 1200 / 7.1 / 1058.4.
    assert_eq!(cost(&a), [1200.0, 7.1, 1058.4]);
    assert_eq!(a.archive.selected, a.archive.knee);
    assert_eq!(
        a.archive.pinned_index().map(|k| a.archive.number(k)),
        Some(n)
    );
    // a on another design pins that one; a on the pinned design unpins.
    a.update(press(KeyCode::Char('a')));
    assert_eq!(
        a.archive
            .pinned
            .as_ref()
            .map(|p| p.member.evaluation.objectives()),
        Some(cost(&a))
    );
    a.update(press(KeyCode::Char('a')));
    assert!(a.archive.pinned.is_none());
}

#[test]
fn numbers_stay_and_a_leaving_design_is_announced() {
    let mut a = app();
    let numbers: Vec<(u64, [f64; 3])> = (0..a.archive.members.len())
        .map(|k| {
            (
                a.archive.number(k),
                a.archive.members[k].evaluation.objectives(),
            )
        })
        .collect();
    a.update(press(KeyCode::Char('n')));
    let chosen = a.archive.number(a.archive.selected.unwrap());
    assert_eq!(cost(&a), [1000.0, 9.5, 1500.0]);
    // The next snapshot drops the selected design and reorders the rest.
    let mut s = snapshot();
    let mut members = (*s.archive).clone();
    members.remove(1);
    members.reverse();
    s.archive = Arc::new(members);
    a.update(Event::Snapshot(Box::new(s)));
    for k in 0..a.archive.members.len() {
        let o = a.archive.members[k].evaluation.objectives();
        let (n, _) = numbers.iter().find(|(_, p)| *p == o).unwrap();
        assert_eq!(a.archive.number(k), *n, "design {o:?} kept its number");
    }
    let Status { text: m, .. } = a.status.clone().unwrap();
    assert!(
        m.starts_with(&format!("design #{chosen} left the archive")),
        "{m}"
    );
}

#[test]
fn the_filter_limits_the_table_rows() {
    let mut a = app();
    a.update(press(KeyCode::Char('f')));
    for c in "cost<=1200".chars() {
        a.update(press(KeyCode::Char(c)));
    }
    a.update(press(KeyCode::Enter));
    assert_eq!(a.popup, Popup::None);
    assert_eq!(a.archive.order.len(), 4);
    assert!(
        a.archive
            .order
            .iter()
            .all(|&k| a.archive.members[k].evaluation.sensor_cost <= 1200.0)
    );
    // A bad filter keeps the prompt open with the message; an empty one clears.
    a.update(press(KeyCode::Char('f')));
    a.update(press(KeyCode::Char('x')));
    a.update(press(KeyCode::Enter));
    assert!(matches!(
        &a.popup,
        Popup::Filter(TextPrompt { error: Some(_), .. })
    ));
    a.update(press(KeyCode::Esc));
    a.update(press(KeyCode::Char('f')));
    for _ in 0..12 {
        a.update(press(KeyCode::Backspace));
    }
    a.update(press(KeyCode::Enter));
    assert_eq!(a.archive.order.len(), archive().len());
}

#[test]
fn a_vanished_worker_is_reported() {
    let mut a = app();
    a.update(Event::WorkerGone);
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.error && s.text.contains("ended"))
    );
    let mut s = snapshot();
    s.state = RunState::Finished;
    let mut b = app();
    b.update(Event::Snapshot(Box::new(s)));
    b.update(Event::WorkerGone);
    assert_eq!(b.status, None);
}

#[test]
fn help_opens_and_esc_closes() {
    let mut a = app();
    a.update(press(KeyCode::Char('?')));
    assert_eq!(a.popup, Popup::Help);
    a.update(press(KeyCode::Char('s')));
    assert_eq!(a.popup, Popup::Help, "keys do not leak through the popup");
    assert_eq!(a.options.sort, SortKey::SensorCost);
    a.update(press(KeyCode::Esc));
    assert_eq!(a.popup, Popup::None);
}

#[test]
fn editor_validates_then_restarts_warm() {
    let mut a = app();
    a.update(press(KeyCode::Char('w')));
    assert!(matches!(a.popup, Popup::Editor(_)));
    for _ in 0..4 {
        a.update(press(KeyCode::Backspace));
    }
    a.update(press(KeyCode::Char('x')));
    let fx = a.update(press(KeyCode::Enter));
    assert!(fx.is_empty());
    let Popup::Editor(e) = &a.popup else {
        panic!("editor closed on a bad value")
    };
    assert!(
        e.error
            .as_deref()
            .unwrap()
            .starts_with("cruise: requirement: empty")
    );
    for c in "0.5".chars() {
        a.update(press(KeyCode::Char(c)));
    }
    let fx = a.update(press(KeyCode::Enter));
    assert_eq!(a.popup, Popup::None);
    match &fx[..] {
        [
            Effect::Send(Command::Restart {
                scenario,
                warm_start,
            }),
        ] => {
            assert_eq!(scenario.baselines[0].requirement, [0.5; 6]);
            assert_eq!(warm_start.len(), archive().len());
        }
        other => panic!("{other:?}"),
    }
    a.update(press(KeyCode::Char('w')));
    a.update(press(KeyCode::Esc));
    assert_eq!(a.popup, Popup::None);
}

#[test]
fn export_names_writes_and_confirms_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = app();
    a.export_dir = dir.path().join("designs");
    step(&mut a, press(KeyCode::Char('e')));
    let Popup::Export(p) = &a.popup else { panic!() };
    assert_eq!(p.name, "design-850-12.00-1900.toml");
    step(&mut a, press(KeyCode::Enter));
    let path = a.export_dir.join("design-850-12.00-1900.toml");
    assert!(
        path.exists(),
        "the directory is created and the file written"
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::paper();
    let back = crate::model::Design::from_toml_str(&text, "x", &sc).unwrap();
    assert_eq!(&back, &a.archive.selected_member().unwrap().design);
    assert!(text.contains("sensor_cost = 850.0"));
    assert!(text.contains("found_for_requirements"));

    // A second export proposes a fresh name.
    step(&mut a, press(KeyCode::Char('e')));
    let Popup::Export(p) = &a.popup else { panic!() };
    assert_eq!(p.name, "design-850-12.00-1900-2.toml");
    // Typing the existing name asks before overwriting; n keeps the file.
    for _ in 0..7 {
        step(&mut a, press(KeyCode::Backspace));
    }
    for c in ".toml".chars() {
        step(&mut a, press(KeyCode::Char(c)));
    }
    std::fs::write(&path, "keep").unwrap();
    step(&mut a, press(KeyCode::Enter));
    let Popup::Export(p) = &a.popup else { panic!() };
    assert!(p.confirm_overwrite);
    step(&mut a, press(KeyCode::Char('n')));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep");
    step(&mut a, press(KeyCode::Enter));
    step(&mut a, press(KeyCode::Char('y')));
    assert_eq!(a.popup, Popup::None);
    assert!(
        std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("scenario")
    );
    // A name with a path separator is refused: nothing leaves the export directory.
    step(&mut a, press(KeyCode::Char('e')));
    for _ in 0..40 {
        step(&mut a, press(KeyCode::Backspace));
    }
    for c in "../x/y.toml".chars() {
        step(&mut a, press(KeyCode::Char(c)));
    }
    step(&mut a, press(KeyCode::Enter));
    let Popup::Export(p) = &a.popup else { panic!() };
    assert!(p.error.as_deref().unwrap().contains("file name only"));
    assert!(!dir.path().join("x").exists());
    step(&mut a, press(KeyCode::Esc));
    // Esc cancels.
    step(&mut a, press(KeyCode::Char('e')));
    step(&mut a, press(KeyCode::Esc));
    assert_eq!(a.popup, Popup::None);
    assert_eq!(std::fs::read_dir(&a.export_dir).unwrap().count(), 1);
}

#[test]
fn m_simulates_the_selected_design_once_at_a_time() {
    let mut a = app();
    let fx = a.update(press(KeyCode::Char('m')));
    let selected = a.archive.selected_member().unwrap().clone();
    match &fx[..] {
        [Effect::Simulate { design, scenario }] => {
            assert_eq!(design, &selected.design);
            assert!(
                Arc::ptr_eq(scenario, &a.archive.scenario),
                "the snapshot's scenario"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(a.popup, Popup::Simulation);
    assert!(matches!(
        &a.jobs.simulation,
        Simulation::Running { subject, done: 0, total: 200 }
            if subject.objectives == selected.evaluation.objectives()
    ));
    // Esc closes the panel; the simulation goes on.
    a.update(press(KeyCode::Esc));
    assert_eq!(a.popup, Popup::None);
    // A second m while running is ignored, with a message.
    a.update(press(KeyCode::Char('n')));
    let fx = a.update(press(KeyCode::Char('m')));
    assert!(fx.is_empty(), "{fx:?}");
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.text.contains("already running"))
    );
    assert!(
        matches!(&a.jobs.simulation, Simulation::Running { subject, .. }
        if subject.design == selected.design)
    );
    a.update(press(KeyCode::Esc));
    a.update(Event::SimulationProgress {
        done: 57,
        total: 200,
    });
    assert!(matches!(
        a.jobs.simulation,
        Simulation::Running {
            done: 57,
            total: 200,
            ..
        }
    ));
}

#[test]
fn simulation_reports_end_the_run_and_show_the_panel() {
    let mut a = app();
    a.update(press(KeyCode::Char('m')));
    a.update(press(KeyCode::Esc));
    // The selection moves on; the result is still shown, for the design simulated.
    a.update(press(KeyCode::Char('n')));
    a.update(Event::SimulationDone(Box::new(simulation_report())));
    assert_eq!(a.popup, Popup::Simulation, "the result opens the panel");
    let Simulation::Done { subject, report } = &a.jobs.simulation else {
        panic!("{:?}", a.jobs.simulation)
    };
    assert_eq!(subject.objectives, [850.0, 12.0, 1900.0]);
    assert_eq!(**report, simulation_report());
    // Late reports change nothing once done.
    a.update(Event::SimulationFailed("late".to_string()));
    a.update(Event::SimulationProgress { done: 1, total: 2 });
    assert!(matches!(a.jobs.simulation, Simulation::Done { .. }));
    a.update(press(KeyCode::Char('s')));
    assert_eq!(
        a.popup,
        Popup::Simulation,
        "keys do not leak through the panel"
    );
    assert_eq!(a.options.sort, SortKey::SensorCost);
    a.update(press(KeyCode::Esc));
    assert_eq!(a.popup, Popup::None);
    // m on another design starts a new run; a failure does not close another popup.
    let fx = a.update(press(KeyCode::Char('m')));
    assert!(matches!(fx[..], [Effect::Simulate { .. }]));
    a.update(press(KeyCode::Esc));
    a.update(press(KeyCode::Char('w')));
    a.update(Event::SimulationFailed(
        "the simulation panicked: boom".to_string(),
    ));
    assert!(
        matches!(a.popup, Popup::Editor(_)),
        "an open editor stays open"
    );
    assert!(matches!(
        &a.jobs.simulation,
        Simulation::Failed { message, .. } if message.ends_with("boom")
    ));
    a.update(press(KeyCode::Esc));
    let fx = a.update(press(KeyCode::Char('m')));
    assert!(
        matches!(fx[..], [Effect::Simulate { .. }]),
        "a failure can be retried"
    );
}

#[test]
fn m_on_the_simulated_design_shows_its_result_again() {
    let mut a = app();
    a.update(press(KeyCode::Char('m')));
    a.update(Event::SimulationDone(Box::new(simulation_report())));
    a.update(press(KeyCode::Esc));
    let fx = a.update(press(KeyCode::Char('m')));
    assert!(fx.is_empty(), "{fx:?}");
    assert_eq!(a.popup, Popup::Simulation);
    let mut empty = App::new(Scenario::paper(), PathBuf::from("designs"), false);
    assert!(empty.update(press(KeyCode::Char('m'))).is_empty());
    assert_eq!(empty.popup, Popup::None);
    assert!(empty.status.as_ref().is_some_and(|s| s.error));
}

/// Presses `v` and returns the effect's generation, designs and cancel flag.
fn validate(a: &mut App) -> (u64, Vec<Design>, Arc<AtomicBool>) {
    match a.update(press(KeyCode::Char('v'))).as_slice() {
        [
            Effect::ValidateFront {
                generation,
                designs,
                scenario,
                cancel,
            },
        ] => {
            assert!(
                Arc::ptr_eq(scenario, &a.archive.scenario),
                "the snapshot's scenario"
            );
            (*generation, designs.clone(), Arc::clone(cancel))
        }
        other => panic!("{other:?}"),
    }
}

fn arrives(a: &mut App, generation: u64, design: &Design, ratio: f64) {
    a.update(Event::FrontVerdict {
        generation,
        design: Box::new(design.clone()),
        verdict: Box::new(verdict(ratio)),
    });
}

#[test]
fn v_validates_the_front_and_the_verdicts_follow_their_designs() {
    let mut a = app();
    let (generation, designs, cancel) = validate(&mut a);
    let all: Vec<Design> = archive().into_iter().map(|m| m.design).collect();
    assert_eq!(designs, all);
    let Some(r) = a.jobs.front.running() else {
        panic!("{:?}", a.jobs.front)
    };
    // 6 designs x 2 baselines x 100 runs.
    assert_eq!((r.designs, r.validated, r.done, r.total), (6, 0, 0, 1200));
    a.update(Event::FrontProgress {
        generation,
        done: 300,
        total: 1200,
    });
    assert_eq!(a.jobs.front.running().map(|r| r.percent()), Some(25));
    // Blank until validated; then the verdict of that design only.
    assert!((0..6).all(|k| a.verdict(k).is_none()));
    arrives(&mut a, generation, &all[2], 1.25);
    assert_eq!(a.verdict(2), Some(&verdict(1.25)));
    assert!((0..6).filter(|&k| k != 2).all(|k| a.verdict(k).is_none()));
    // An event of another validation changes nothing.
    arrives(&mut a, generation + 1, &all[3], 0.5);
    a.update(Event::FrontProgress {
        generation: generation + 1,
        done: 1,
        total: 2,
    });
    assert_eq!(a.verdict(3), None);
    assert_eq!(a.jobs.front.running().map(|r| r.done), Some(300));
    // A snapshot that reorders the archive: the verdict stays with its design.
    let mut s = snapshot();
    let mut members = (*s.archive).clone();
    members.reverse();
    s.archive = Arc::new(members);
    a.update(Event::Snapshot(Box::new(s)));
    let k = a
        .archive
        .members
        .iter()
        .position(|m| m.design == all[2])
        .unwrap();
    assert_eq!(k, 3);
    assert_eq!(a.verdict(k), Some(&verdict(1.25)));
    assert!(
        a.jobs.front.running().is_some(),
        "a snapshot does not stop it"
    );
    for (i, d) in all.iter().enumerate().filter(|&(i, _)| i != 2) {
        arrives(&mut a, generation, d, 0.5 + 0.1 * i as f64);
    }
    a.update(Event::FrontEnded {
        generation,
        error: None,
    });
    assert!(a.jobs.front.running().is_none());
    assert!(!cancel.load(Ordering::Relaxed));
    // testdata::verdict(r) has the interval 0.98 r to 1.02 r: 0.5, 0.6, 0.8, 0.9 meet,
    // 1.0 is undecided, 1.25 misses.
    let Status { text: m, error } = a.status.clone().unwrap();
    assert!(!error);
    assert!(
        m.contains("verdicts of 6 validated designs: 4 met, 1 missed, 1 undecided"),
        "{m}"
    );
    // It fits the hint line at 80 columns, even with 3-digit counts.
    assert!(m.chars().count() + 4 <= 80, "{m}");
    // Everything is validated: v says so and starts nothing.
    assert!(a.update(press(KeyCode::Char('v'))).is_empty());
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.text.contains("4 met, 1 missed"))
    );
}

#[test]
fn v_again_cancels_and_an_edited_scenario_drops_the_verdicts() {
    let mut a = app();
    let (first, _, cancel) = validate(&mut a);
    let all: Vec<Design> = archive().into_iter().map(|m| m.design).collect();
    arrives(&mut a, first, &all[0], 0.9);
    // v again: the thread is told to stop, the arrived verdict is kept.
    assert!(a.update(press(KeyCode::Char('v'))).is_empty());
    assert!(cancel.load(Ordering::Relaxed));
    assert!(a.jobs.front.running().is_none());
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.text.contains("cancelled") && s.text.contains("1 verdicts"))
    );
    // Late events of the cancelled validation are ignored.
    arrives(&mut a, first, &all[1], 0.9);
    a.update(Event::FrontEnded {
        generation: first,
        error: Some("late".to_string()),
    });
    assert_eq!(
        (a.jobs.verdicts.len(), a.status.as_ref().map(|s| s.error)),
        (1, Some(false))
    );
    // The next validation skips the validated design.
    let (second, designs, cancel) = validate(&mut a);
    assert!(second > first);
    assert_eq!(designs, all[1..].to_vec());
    // The same scenario in a new snapshot keeps everything.
    a.update(Event::Snapshot(Box::new(snapshot())));
    assert!(a.jobs.front.running().is_some());
    assert_eq!(a.jobs.verdicts.len(), 1);
    // A restart at another effort poses the same problem: everything is kept.
    let mut s = snapshot();
    let mut thorough = (*s.scenario).clone();
    thorough.optimizer.effort = crate::model::Effort::Thorough;
    s.scenario = Arc::new(thorough);
    a.update(Event::Snapshot(Box::new(s)));
    assert!(a.jobs.front.running().is_some());
    assert_eq!(a.jobs.verdicts.len(), 1);
    // Edited requirements (a restart): the validation stops and the verdicts go.
    let mut s = snapshot();
    let mut edited = (*s.scenario).clone();
    edited.baselines[0].requirement = [0.5; 6];
    s.scenario = Arc::new(edited);
    a.update(Event::Snapshot(Box::new(s)));
    assert!(cancel.load(Ordering::Relaxed));
    assert!(a.jobs.front.running().is_none());
    assert!(a.jobs.verdicts.is_empty() && (0..6).all(|k| a.verdict(k).is_none()));
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.text.contains("scenario changed"))
    );
    arrives(&mut a, second, &all[1], 0.9);
    assert!(a.jobs.verdicts.is_empty());
    // Nothing to validate before a front exists.
    let mut empty = App::new(Scenario::paper(), PathBuf::from("designs"), false);
    assert!(empty.update(press(KeyCode::Char('v'))).is_empty());
    assert!(empty.status.as_ref().is_some_and(|s| s.error));
}

#[test]
fn a_failed_front_validation_is_reported_and_can_be_retried() {
    let mut a = app();
    let (generation, _, _) = validate(&mut a);
    a.update(Event::FrontEnded {
        generation,
        error: Some("the simulation panicked: boom".to_string()),
    });
    assert!(a.jobs.front.running().is_none());
    assert!(
        a.status
            .as_ref()
            .is_some_and(|s| s.error && s.text.ends_with("boom"))
    );
    let (again, designs, _) = validate(&mut a);
    assert!(again > generation);
    assert_eq!(designs.len(), 6);
}

#[test]
fn an_m_result_is_remembered_with_the_front_verdicts() {
    let mut a = app();
    a.update(press(KeyCode::Char('m')));
    let k = a.archive.selected.unwrap();
    a.update(Event::SimulationDone(Box::new(simulation_report())));
    let want = crate::simulate::DesignVerdict::from(&simulation_report());
    assert_eq!(a.verdict(k), Some(&want));
    assert!((0..6).filter(|&j| j != k).all(|j| a.verdict(j).is_none()));
    // v validates the others only.
    a.update(press(KeyCode::Esc));
    let (_, designs, _) = validate(&mut a);
    assert_eq!(designs.len(), 5);
    assert!(!designs.contains(&a.archive.members[k].design));
    // A result for a scenario that changed meanwhile is shown, not remembered.
    let mut b = app();
    b.update(press(KeyCode::Esc));
    b.update(press(KeyCode::Char('m')));
    let mut s = snapshot();
    let mut edited = (*s.scenario).clone();
    edited.baselines[1].requirement = [0.5; 6];
    s.scenario = Arc::new(edited);
    b.update(Event::Snapshot(Box::new(s)));
    b.update(Event::SimulationDone(Box::new(simulation_report())));
    assert!(matches!(b.jobs.simulation, Simulation::Done { .. }));
    assert!(b.jobs.verdicts.is_empty());
}

#[test]
fn the_export_asks_the_event_loop_for_its_file_work() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = app();
    a.export_dir = dir.path().join("designs");
    // e: the prompt opens only when the free name comes back.
    let fx = a.update(press(KeyCode::Char('e')));
    assert_eq!(a.popup, Popup::None);
    let [Effect::File(open @ export::FileRequest::Open { .. })] = &fx[..] else {
        panic!("{fx:?}")
    };
    a.update(Event::File(export::perform(open.clone())));
    assert!(matches!(&a.popup, Popup::Export(p) if p.name == "design-850-12.00-1900.toml"));
    // Enter: the write is asked for, nothing is written by `update` itself.
    let fx = a.update(press(KeyCode::Enter));
    let [
        Effect::File(export::FileRequest::Write {
            path, overwrite, ..
        }),
    ] = &fx[..]
    else {
        panic!("{fx:?}")
    };
    assert_eq!(path, &a.export_dir.join("design-850-12.00-1900.toml"));
    assert!(!overwrite && !a.export_dir.exists());
    assert!(matches!(a.popup, Popup::Export(_)));
    // A failed write keeps the prompt open with the reason.
    a.update(Event::File(export::FileResult::Failed(
        "disk full".to_string(),
    )));
    assert!(matches!(&a.popup, Popup::Export(p) if p.error.as_deref() == Some("disk full")));
}
