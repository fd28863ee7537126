use super::snapshots::{RateWindow, archive_members};
use super::*;
use crate::eval::Evaluator;
use crate::optimize::{AnnealOptions, Annealer};
use std::time::Instant;

#[test]
fn a_panic_becomes_a_failed_snapshot() {
    let (tx, rx) = crossbeam_channel::bounded(1);
    let mut out = Outbox {
        tx,
        drain: rx.clone(),
        last: idle_snapshot(Arc::new(Scenario::paper()), RunState::Starting),
    };
    guarded(&mut out, |_| panic!("boom"));
    match rx.try_recv() {
        Ok(s) => assert_eq!(
            s.state,
            RunState::Failed("the optimizer panicked: boom".to_string())
        ),
        Err(e) => panic!("no snapshot: {e}"),
    }
}

#[test]
fn the_rate_covers_only_running_time_in_its_window() {
    let t0 = Instant::now();
    let at = |ms: u64| t0 + Duration::from_millis(ms);
    let mut w = RateWindow::default();
    // Warm-start work before the first sample is not counted.
    assert_eq!(w.sample(at(0), 50_000, true), 0.0);
    assert_eq!(w.sample(at(250), 50_250, true), 0.0, "under half a second");
    assert_eq!(w.sample(at(1000), 51_000, true), 1000.0);
    // After 2 s the window slides: 3000 evaluations from 1.0 s to 4.0 s.
    w.sample(at(3000), 53_000, true);
    assert_eq!(w.sample(at(4000), 57_000, true), 6000.0 / 3.0);
    assert_eq!(w.sample(at(4500), 57_000, false), 0.0, "paused");
    assert_eq!(
        w.sample(at(9000), 57_000, true),
        0.0,
        "the pause is forgotten"
    );
    assert_eq!(w.sample(at(10_000), 58_000, true), 1000.0);
}

fn opt_2uav() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/opt-2uav.toml");
    Scenario::load(&path).unwrap()
}

/// Snapshots until one in a state `done` accepts (within a minute).
fn until(h: &WorkerHandle, done: impl Fn(&RunState) -> bool) -> Snapshot {
    loop {
        let s = h
            .snapshots
            .recv_timeout(Duration::from_secs(60))
            .expect("a snapshot within a minute");
        if done(&s.state) {
            return s;
        }
    }
}

fn objectives(archive: &[ArchiveMember]) -> Vec<[u64; 3]> {
    let mut v: Vec<[u64; 3]> = archive
        .iter()
        .map(|m| m.evaluation.objectives().map(f64::to_bits))
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn a_cold_restart_is_the_headless_run_with_its_seed() {
    let sc = opt_2uav();
    let mut headless = Annealer::new(&sc, AnnealOptions::new(5, Neighbourhood::Adaptive)).unwrap();
    while headless.step().unwrap() {}
    let want = objectives(&archive_members(headless.archive()));
    let options = WorkerOptions {
        seed: 3,
        neighbourhood: Neighbourhood::Adaptive,
        threads: 0,
    };
    let h = spawn(sc.clone(), options);
    until(&h, |s| *s == RunState::Finished);
    // Warm continue twice, then cold with seed 5, twice: the same archive both times.
    for _ in 0..2 {
        assert!(h.send(Command::Restart {
            scenario: sc.clone(),
            warm_start: Vec::new(),
        }));
        // The previous Finished was taken and the idle worker sends nothing: the next
        // Finished is the new run's.
        until(&h, |s| *s == RunState::Finished);
    }
    for _ in 0..2 {
        assert!(h.send(Command::ColdRestart {
            scenario: sc.clone(),
            seed: 5,
        }));
        let s = until(&h, |s| *s == RunState::Finished);
        assert_eq!(objectives(&s.archive), want);
    }
    assert!(h.send(Command::Stop));
    h.thread.unwrap().join().unwrap();
}

#[test]
fn an_opened_archive_waits_paused_then_continues_warm() {
    let sc = opt_2uav();
    let rich = Design::richest(&sc);
    let mut poor = rich.clone();
    poor.sc.gnss = vec![0; sc.n()];
    poor.apply_hardware_mask();
    let options = WorkerOptions {
        seed: 3,
        neighbourhood: Neighbourhood::Adaptive,
        threads: 0,
    };
    let h = spawn_paused(sc.clone(), options, vec![rich.clone(), poor]);
    let first = h.snapshots.recv_timeout(Duration::from_secs(60)).unwrap();
    assert_eq!(first.state, RunState::Paused);
    // Only the feasible design is kept, evaluated under the scenario.
    let mut evaluator = Evaluator::new(&sc);
    let e = evaluator.evaluate(&rich);
    assert!(e.feasible());
    assert!(
        first
            .archive
            .iter()
            .any(|m| m.design == rich && m.evaluation == e)
    );
    assert!(first.archive.iter().all(|m| m.evaluation.feasible()));
    assert!(first.hypervolume > 0.0 || first.archive.len() == 1);
    assert!(h.send(Command::Resume));
    let s = until(&h, |s| *s == RunState::Finished);
    assert!(!s.archive.is_empty());
    assert!(h.send(Command::Stop));
    h.thread.unwrap().join().unwrap();
}

#[test]
fn a_full_channel_keeps_the_latest_snapshot() {
    let (tx, rx) = crossbeam_channel::bounded(1);
    let base = idle_snapshot(Arc::new(Scenario::paper()), RunState::Starting);
    let mut out = Outbox {
        tx,
        drain: rx.clone(),
        last: base.clone(),
    };
    out.publish(base.clone());
    let mut later = base;
    later.state = RunState::Finished;
    out.publish(later);
    assert_eq!(rx.len(), 1);
    assert!(matches!(
        rx.try_recv().map(|s| s.state),
        Ok(RunState::Finished)
    ));
}
