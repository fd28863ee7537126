//! Worker commands: pause, resume, restart with an edited scenario, stop.

use crate::util;

use coopnav::model::{Neighbourhood, Scenario};
use coopnav::worker::{Command, RunState, Snapshot, WorkerHandle, WorkerOptions, spawn};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(120);

/// A long schedule so the run is still going when the test acts.
fn long_scenario() -> Scenario {
    let mut s = util::small_scenario();
    s.optimizer.initial_temperature = 1e6;
    s.optimizer.min_temperature = 1e-6;
    s.optimizer.cooling = 0.999;
    s
}

fn until(h: &WorkerHandle, what: impl Fn(&Snapshot) -> bool) -> Snapshot {
    loop {
        let s = h.snapshots.recv_timeout(WAIT).unwrap();
        if let RunState::Failed(m) = &s.state {
            panic!("worker failed: {m}");
        }
        if what(&s) {
            return s;
        }
    }
}

fn opts() -> WorkerOptions {
    WorkerOptions {
        seed: 1,
        neighbourhood: Neighbourhood::Adaptive,
        threads: 0,
    }
}

#[test]
fn pause_stops_evaluation() {
    let h = spawn(long_scenario(), opts());
    until(&h, |s| s.state == RunState::Running && s.evaluated > 50);
    assert!(h.send(Command::Pause));
    let paused = until(&h, |s| s.state == RunState::Paused);
    // While paused nothing is sent and nothing is evaluated: stopping now reports the count
    // the pause reported.
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        h.snapshots.try_recv().is_err(),
        "a snapshot arrived while paused"
    );
    assert!(h.send(Command::Stop));
    let last = until(&h, |s| s.state == RunState::Finished);
    assert_eq!(last.evaluated, paused.evaluated);
    h.thread.unwrap().join().unwrap();
}

#[test]
fn resume_continues_from_the_pause() {
    let h = spawn(long_scenario(), opts());
    until(&h, |s| s.state == RunState::Running && s.evaluated > 50);
    assert!(h.send(Command::Pause));
    let paused = until(&h, |s| s.state == RunState::Paused);
    assert!(h.send(Command::Resume));
    let resumed = until(&h, |s| s.state == RunState::Running);
    assert!(resumed.evaluated >= paused.evaluated);
    until(&h, |s| s.evaluated > paused.evaluated + 20);
    assert!(h.send(Command::Stop));
    h.thread.unwrap().join().unwrap();
}

#[test]
fn stop_ends_the_thread() {
    let h = spawn(long_scenario(), opts());
    until(&h, |s| s.state == RunState::Running);
    assert!(h.send(Command::Stop));
    let last = until(&h, |s| s.state == RunState::Finished);
    assert!(last.evaluated > 0);
    h.thread.unwrap().join().unwrap();
    // The thread is gone: the channel drains and disconnects.
    while h.snapshots.recv_timeout(WAIT).is_ok() {}
}

#[test]
fn restart_takes_the_edited_scenario() {
    let h = spawn(long_scenario(), opts());
    let before = until(&h, |s| s.state == RunState::Running && s.evaluated > 200);
    assert!(!before.archive.is_empty());
    let mut edited = long_scenario();
    edited.baselines[0].requirement = [0.4; 6];
    edited.baselines[1].weight = 5.0;
    assert!(h.send(Command::Restart {
        scenario: edited.clone(),
        warm_start: vec![],
    }));
    // First the front of stored designs under the edited scenario (state Starting), then the
    // new run; an unread snapshot is replaced by a newer one, so the reader may see either.
    let front = until(&h, |s| *s.scenario == edited);
    assert!(
        matches!(front.state, RunState::Starting | RunState::Running),
        "{:?}",
        front.state
    );
    assert!(!front.archive.is_empty());
    for m in front.archive.iter() {
        assert!(m.evaluation.feasible());
        assert!(m.evaluation.baselines[0].worst_ratio <= 1.0);
    }
    let run = until(&h, |s| s.state == RunState::Running);
    assert_eq!(*run.scenario, edited);
    let w = edited.normalized_weights();
    for m in run.archive.iter() {
        let e = &m.evaluation;
        let comm = w[0] * e.baselines[0].communication_cost as f64
            + w[1] * e.baselines[1].communication_cost as f64;
        assert!((comm - e.communication_cost).abs() < 1e-9);
        assert!(e.feasible());
    }
    assert!(h.send(Command::Stop));
    h.thread.unwrap().join().unwrap();
}

#[test]
fn impossible_requirements_are_reported_not_looped() {
    let mut s = util::small_scenario();
    s.baselines[1].requirement = [1e-7; 6];
    let missed = format!("{} ", s.baselines[1].name);
    let h = spawn(s, opts());
    let snap = until(&h, |s| matches!(s.state, RunState::Infeasible(_)));
    match snap.state {
        // The message names the baseline, not its position.
        RunState::Infeasible(m) => {
            assert!(m.contains(&missed) && m.contains("(missed)"), "{m}");
            assert!(!m.contains("baseline 2"), "{m}");
        }
        _ => unreachable!(),
    }
    // It can still be restarted with a feasible scenario.
    assert!(h.send(Command::Restart {
        scenario: util::small_scenario(),
        warm_start: vec![],
    }));
    until(&h, |s| s.state == RunState::Finished);
    assert!(h.send(Command::Stop));
    h.thread.unwrap().join().unwrap();
}

#[test]
fn a_pause_cancels_the_start_of_a_run_and_resume_starts_it_again() {
    let slow =
        Scenario::from_toml_str(&util::SmallScenario::new().slow_start().text(), "slow.toml")
            .unwrap();
    let h = spawn(slow, opts());
    until(&h, |s| s.state == RunState::Starting);
    assert!(h.send(Command::Pause));
    let paused = until(&h, |s| s.state == RunState::Paused);
    // The check of the richest design was cancelled: the run never began (a run that had
    // begun counts that check as its first evaluation).
    assert_eq!(paused.evaluated, 0);
    assert!(h.send(Command::Resume));
    until(&h, |s| s.state == RunState::Starting);
    // The second start is cancelled too: Stop ends the thread at once, as finished.
    assert!(h.send(Command::Stop));
    let last = until(&h, |s| s.state == RunState::Finished);
    assert_eq!(last.evaluated, 0);
    h.thread.unwrap().join().unwrap();
}
