//! The same seed gives the same archive, whatever the snapshot handling.

use crate::util;

use coopnav::model::{Design, Neighbourhood};
use coopnav::optimize::{AnnealOptions, Annealer};
use coopnav::worker::{RunState, Snapshot, WorkerOptions, spawn};
use std::time::Duration;

fn direct(seed: u64, nb: Neighbourhood) -> Vec<(Design, [f64; 3])> {
    let s = util::small_scenario();
    let mut a = Annealer::new(&s, AnnealOptions::new(seed, nb)).unwrap();
    a.run().unwrap();
    assert!(a.finished());
    a.archive()
        .members()
        .iter()
        .map(|m| (m.item.design.clone(), m.objectives))
        .collect()
}

/// Runs the worker to Finished; `eager` reads every snapshot as it comes, otherwise the test
/// sleeps between reads so most snapshots are replaced unread.
fn via_worker(seed: u64, nb: Neighbourhood, eager: bool) -> Vec<(Design, [f64; 3])> {
    let s = util::small_scenario();
    let h = spawn(
        s,
        WorkerOptions {
            seed,
            neighbourhood: nb,
            threads: 0,
        },
    );
    let last: Snapshot = loop {
        if !eager {
            std::thread::sleep(Duration::from_millis(30));
        }
        let snap = h.snapshots.recv_timeout(Duration::from_secs(120)).unwrap();
        match &snap.state {
            RunState::Finished => break snap,
            RunState::Failed(m) | RunState::Infeasible(m) => panic!("{m}"),
            _ => {}
        }
    };
    assert!(h.send(coopnav::worker::Command::Stop));
    h.thread.unwrap().join().unwrap();
    last.archive
        .iter()
        .map(|m| (m.design.clone(), m.evaluation.objectives()))
        .collect()
}

#[test]
fn same_seed_same_archive() {
    for nb in [Neighbourhood::Adaptive, Neighbourhood::Paper] {
        let a = direct(3, nb);
        let b = direct(3, nb);
        assert!(!a.is_empty());
        assert_eq!(a, b);
    }
}

#[test]
fn different_seeds_explore_differently() {
    let a = direct(1, Neighbourhood::Adaptive);
    let b = direct(2, Neighbourhood::Adaptive);
    let c = direct(4, Neighbourhood::Adaptive);
    assert!(a != b || b != c, "three seeds gave the same archive");
}

#[test]
fn worker_archive_does_not_depend_on_snapshot_reading() {
    let reference = direct(5, Neighbourhood::Adaptive);
    assert_eq!(via_worker(5, Neighbourhood::Adaptive, true), reference);
    assert_eq!(via_worker(5, Neighbourhood::Adaptive, false), reference);
}
