//! The explorer's background threads: the Monte Carlo simulation of one design (`m`) and the
//! validation of the whole front (`v`). Each runs on a thread and a rayon pool of its own
//! (apart from the optimizer's) through [`spawn_guarded`], which turns a panic or a failed
//! start into the job's failure event; every report arrives as an [`Event`] on the channel
//! the spawn returns, which closes when the thread ends. A new job goes here, with its
//! [`Effect`](super::app::Effect) in `app/events.rs`.

use super::app::{Event, SIMULATION_MAX_RUNS, SIMULATION_RUNS, SIMULATION_SEED};
use crate::model::{Design, Scenario};
use crate::simulate::{Settings, simulate, validate_front};
use crate::sync::panic_message;
use crossbeam_channel::{Receiver, Sender};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The name (prefix) of the Monte Carlo threads and of their rayon pools' threads: their
/// panics are caught and shown, so the panic hook leaves the terminal alone for them.
const SIMULATION_THREAD: &str = "coopnav-simulate";

/// Wraps the panic hook (ratatui's, which restores the terminal) so that it stays silent for
/// panics of the simulation threads: [`spawn_guarded`] turns those into a message.
pub fn quiet_simulation_panics() {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let simulating = std::thread::current()
            .name()
            .is_some_and(|n| n.starts_with(SIMULATION_THREAD));
        if !simulating {
            hook(info);
        }
    }));
}

/// How a background job says that it could not start.
struct StartFailure {
    /// "cannot start …" when its thread cannot be spawned.
    thread: &'static str,
    /// "cannot start …" when its rayon pool cannot be built.
    pool: &'static str,
}

/// Runs `job` on a thread named `name`, inside the rayon pool `pool` builds there; `job`
/// reports through the sender and returns its last event. A failed start or a panic (on the
/// thread or the pool's, carried back by `install`) becomes the event `failed` makes of the
/// message instead.
fn spawn_guarded(
    name: String,
    start: StartFailure,
    failed: impl Fn(String) -> Event + Clone + Send + 'static,
    pool: impl FnOnce() -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> + Send + 'static,
    job: impl FnOnce(&Sender<Event>) -> Event + Send + 'static,
) -> Receiver<Event> {
    let (tx, rx) = crossbeam_channel::unbounded();
    let spawned = std::thread::Builder::new().name(name).spawn({
        let tx = tx.clone();
        let failed = failed.clone();
        move || {
            let pool = match pool() {
                Ok(pool) => pool,
                Err(e) => {
                    let _ = tx.send(failed(format!("{}: {e}", start.pool)));
                    return;
                }
            };
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                pool.install(|| job(&tx))
            }));
            let _ = tx.send(match result {
                Ok(last) => last,
                Err(payload) => failed(format!(
                    "the simulation panicked: {}",
                    panic_message(payload.as_ref())
                )),
            });
        }
    });
    if let Err(e) = spawned {
        let _ = tx.send(failed(format!("{}: {e}", start.thread)));
    }
    rx
}

/// Simulates `design` ([`SIMULATION_RUNS`] runs per baseline from [`SIMULATION_SEED`]):
/// [`Event::SimulationProgress`], then [`Event::SimulationDone`] or
/// [`Event::SimulationFailed`].
pub fn spawn_simulation(design: Design, scenario: Arc<Scenario>) -> Receiver<Event> {
    let start = StartFailure {
        thread: "cannot start the simulation thread",
        pool: "cannot start the simulation threads",
    };
    let pool = || {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("{SIMULATION_THREAD}-{i}"))
            .build()
    };
    spawn_guarded(
        SIMULATION_THREAD.to_string(),
        start,
        Event::SimulationFailed,
        pool,
        move |tx| {
            let progress = |done: usize, total: usize| {
                let _ = tx.send(Event::SimulationProgress { done, total });
            };
            let report = simulate(
                &scenario,
                &design,
                SIMULATION_RUNS,
                SIMULATION_SEED,
                &progress,
            );
            Event::SimulationDone(Box::new(report))
        },
    )
}

/// The nice value of the front validation's thread: on a busy machine the optimizer's threads
/// (nice 0) get about nine tenths of a core it shares with them (CFS weights 1024 and 110).
const FRONT_NICE: i32 = 10;

/// Lowers the calling thread's scheduling priority to [`FRONT_NICE`] (on Linux the nice value
/// is per thread, and threads it creates inherit it); elsewhere, or on failure, nothing
/// changes, which only costs the optimizer some speed.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority takes plain integers and touches no memory of ours; with
    // PRIO_PROCESS and who = 0 Linux changes the calling thread only.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, FRONT_NICE);
    }
}

/// Validates `designs` one after the other on one thread of its own (a one-thread rayon pool,
/// so that the optimizer keeps the other cores, at a lower priority), as `simulate --runs
/// auto` does: batches from [`SIMULATION_RUNS`] runs per baseline until every verdict is
/// decided or [`SIMULATION_MAX_RUNS`], from [`SIMULATION_SEED`]: [`Event::FrontProgress`]
/// at every whole percent, [`Event::FrontVerdict`] after each design, then
/// [`Event::FrontEnded`] (also after a cancel or a caught panic).
pub fn spawn_front_validation(
    generation: u64,
    designs: Vec<Design>,
    scenario: Arc<Scenario>,
    cancel: Arc<AtomicBool>,
) -> Receiver<Event> {
    let start = StartFailure {
        thread: "cannot start its thread",
        pool: "cannot start its thread",
    };
    let ended = move |error: String| Event::FrontEnded {
        generation,
        error: Some(error),
    };
    let pool = || {
        lower_priority();
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|i| format!("{SIMULATION_THREAD}-front-{i}"))
            .start_handler(|_| lower_priority())
            .build()
    };
    spawn_guarded(
        format!("{SIMULATION_THREAD}-front"),
        start,
        ended,
        pool,
        move |tx| {
            validate_each(tx, generation, &designs, &scenario, &cancel);
            Event::FrontEnded {
                generation,
                error: None,
            }
        },
    )
}

/// The body of the front validation: each design in turn until the end or a cancel.
fn validate_each(
    tx: &Sender<Event>,
    generation: u64,
    designs: &[Design],
    scenario: &Scenario,
    cancel: &AtomicBool,
) {
    let settings = Settings {
        max_runs: Some(SIMULATION_MAX_RUNS),
        ..Settings::new(scenario, SIMULATION_RUNS, SIMULATION_SEED)
    };
    // Progress in first batches: a design's share grows with the runs it has planned.
    let per_design = scenario.baselines.len() * SIMULATION_RUNS;
    let total = designs.len() * per_design;
    let percent = AtomicUsize::new(0);
    for (k, design) in designs.iter().enumerate() {
        let progress = |done: usize, planned: usize| {
            let done = k * per_design + done * per_design / planned.max(1);
            let p = done * 100 / total.max(1);
            if percent.fetch_max(p, Ordering::Relaxed) < p {
                let _ = tx.send(Event::FrontProgress {
                    generation,
                    done,
                    total,
                });
            }
        };
        let one = std::slice::from_ref(design);
        let Ok(mut verdicts) = validate_front(scenario, one, &settings, &progress, cancel) else {
            return; // cancelled
        };
        if let Some(verdict) = verdicts.pop() {
            let _ = tx.send(Event::FrontVerdict {
                generation,
                design: Box::new(design.clone()),
                verdict: Box::new(verdict),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn events(rx: &Receiver<Event>) -> Vec<Event> {
        // The channel closes when the thread ends.
        rx.iter().collect()
    }

    #[test]
    fn the_simulation_thread_reports_progress_then_the_report() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/one-uav-short.toml");
        let scenario = Scenario::load(&path).unwrap();
        let design = Design::richest(&scenario);
        let got = events(&spawn_simulation(design, Arc::new(scenario)));
        let (last, progress) = got.split_last().unwrap();
        assert_eq!(progress.len(), SIMULATION_RUNS);
        assert!(progress.iter().all(|e| matches!(
            e,
            Event::SimulationProgress { total, .. } if *total == SIMULATION_RUNS
        )));
        match last {
            Event::SimulationDone(report) => {
                assert_eq!(
                    (report.runs, report.seed),
                    (SIMULATION_RUNS, SIMULATION_SEED)
                );
                assert_eq!(report.baselines.len(), 1);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_panic_in_the_simulation_becomes_a_message() {
        let scenario = Scenario::paper();
        let mut design = Design::richest(&scenario);
        design.sc.gnss.clear();
        let got = events(&spawn_simulation(design, Arc::new(scenario)));
        match got.last() {
            Some(Event::SimulationFailed(m)) => {
                assert!(m.starts_with("the simulation panicked: "), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }
}
