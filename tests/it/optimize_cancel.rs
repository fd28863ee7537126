//! Cancelling the analyses in progress (`AnnealOptions::cancel`): a cancelled step leaves the
//! run exactly as it was before it, so a run cancelled many times, at any point of any phase,
//! ends with the archive, chains and counters of a run never cancelled.

use crate::util;

use coopnav::eval::CancelFlag;
use coopnav::model::{Algorithm, Design, Neighbourhood, Scenario};
use coopnav::optimize::{AnnealError, AnnealOptions, Annealer, Chain, Stats};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

#[derive(Debug, PartialEq)]
struct Outcome {
    archive: Vec<(Design, [f64; 3])>,
    chains: Vec<Chain>,
    stats: Stats,
}

fn outcome(a: &Annealer) -> Outcome {
    Outcome {
        archive: util::archive_points(a),
        chains: a.chains().to_vec(),
        stats: a.stats(),
    }
}

fn options(cancel: Option<CancelFlag>) -> AnnealOptions {
    AnnealOptions {
        threads: 2,
        // Short steps, so that the run goes on between the cancellations.
        step_time: Duration::from_millis(2),
        cancel,
        ..AnnealOptions::new(6, Neighbourhood::Adaptive)
    }
}

/// The scenarios of the test: several chains with descents, one chain (the paper's
/// algorithm), nsga2.
fn scenarios() -> Vec<(&'static str, Scenario)> {
    let mut chains = Scenario::paper();
    chains.optimizer.chains = 4;
    chains.optimizer.inner_iterations = 8;
    chains.optimizer.descents = 3;
    let mut one = util::small_scenario();
    one.optimizer.chains = 1;
    let mut genetic = util::small_scenario();
    genetic.optimizer.algorithm = Algorithm::Nsga2;
    genetic.optimizer.population = 12;
    // A run long enough (about a hundred steps) for the canceller's random moments to fall
    // inside it.
    genetic.optimizer.inner_iterations = 100;
    vec![
        ("four chains", chains),
        ("one chain", one),
        ("nsga2", genetic),
    ]
}

#[test]
fn a_run_cancelled_again_and_again_ends_as_one_never_cancelled() {
    for (name, s) in scenarios() {
        let mut plain = Annealer::new(&s, options(None)).unwrap();
        plain.run().unwrap();
        let expected = outcome(&plain);
        assert!(!expected.archive.is_empty(), "{name}");

        let flag = CancelFlag::new();
        let mut a = Annealer::new(&s, options(Some(flag.clone()))).unwrap();
        // Cancelled before a step begins: every step that needs an analysis is abandoned.
        let mut before = 0;
        for _ in 0..5 {
            flag.set();
            if a.step() == Err(AnnealError::Cancelled) {
                before += 1;
            }
            flag.clear();
            assert!(a.step().unwrap(), "{name}");
        }
        assert!(before > 0, "{name}: no step was cancelled");
        // Cancelled at random moments, inside analyses too, by another thread.
        let done = Arc::new(AtomicBool::new(false));
        let canceller = {
            let (flag, done) = (flag.clone(), Arc::clone(&done));
            std::thread::spawn(move || {
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                let mut sets = 0;
                while !done.load(Ordering::SeqCst) && sets < 60 {
                    std::thread::sleep(Duration::from_micros(rng.random_range(200..6000)));
                    if !flag.is_set() {
                        flag.set();
                        sets += 1;
                    }
                }
            })
        };
        let mut during = 0;
        loop {
            match a.step() {
                Ok(true) => {}
                Ok(false) => break,
                Err(AnnealError::Cancelled) => {
                    during += 1;
                    flag.clear();
                }
                Err(e) => panic!("{name}: {e}"),
            }
        }
        done.store(true, Ordering::SeqCst);
        canceller.join().unwrap();
        assert!(a.finished(), "{name}");
        assert!(during > 0, "{name}: no step was cancelled while running");
        assert_eq!(
            outcome(&a),
            expected,
            "{name}: {before} + {during} cancellations"
        );
    }
}

#[test]
fn a_cancelled_start_is_an_error_and_a_clear_flag_starts() {
    let s = util::small_scenario();
    let flag = CancelFlag::new();
    flag.set();
    // The check of the richest design is an analysis: it is cancelled.
    assert_eq!(
        Annealer::new(&s, options(Some(flag.clone()))).err(),
        Some(AnnealError::Cancelled)
    );
    flag.clear();
    assert!(Annealer::new(&s, options(Some(flag))).is_ok());
}
