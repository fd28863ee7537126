//! The terminal explorer: app state + update (plain Rust, [`app`]), views (render functions of
//! that state, [`views`]) and the event loop ([`run`]), which selects over terminal input (a
//! thread polling crossterm), worker snapshots, the reports of a Monte Carlo simulation (`m`,
//! on its own thread), those of the front validation (`v`, one low-priority thread) and a frame
//! timer (at most ~30 redraws per second) armed only when the
//! screen is out of date.

#![warn(missing_docs)]

pub mod app;
pub mod editor;
pub mod export;
pub mod front;
pub mod keys;
#[cfg(test)]
pub(crate) mod testdata;
pub mod validation;
pub mod views;

use crate::model::{Design, Scenario};
use crate::simulate::{Settings, simulate, validate_front};
use crate::sync::panic_message;
use crate::worker::{Command, WorkerHandle};
use app::{App, Effect, Event, SIMULATION_RUNS, SIMULATION_SEED};
use crossbeam_channel::{Receiver, select};
use crossterm::event::KeyEventKind;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The fastest redraw rate.
const FRAME: Duration = Duration::from_millis(33);

/// The name (prefix) of the Monte Carlo thread and of its rayon pool's threads: their panics
/// are caught and shown in the panel, so the panic hook leaves the terminal alone for them.
const SIMULATION_THREAD: &str = "coopnav-simulate";
/// How long quitting waits for the optimizer's thread to end.
const WORKER_EXIT_WAIT: Duration = Duration::from_secs(1);

/// Wraps the panic hook (ratatui's, which restores the terminal) so that it stays silent for
/// panics of the simulation threads: `catch_unwind` turns those into a message in the panel.
fn quiet_simulation_panics() {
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

/// Simulates `design` on its own thread and rayon pool (apart from the optimizer's); progress,
/// then the report or the panic message, arrive as [`Event`]s on the returned channel, which
/// closes when the thread ends.
fn spawn_simulation(design: Design, scenario: Arc<Scenario>) -> Receiver<Event> {
    let (tx, rx) = crossbeam_channel::unbounded();
    let spawned = std::thread::Builder::new()
        .name(SIMULATION_THREAD.to_string())
        .spawn({
            let tx = tx.clone();
            move || {
                let progress = |done: usize, total: usize| {
                    let _ = tx.send(Event::SimulationProgress { done, total });
                };
                let pool = match rayon::ThreadPoolBuilder::new()
                    .thread_name(|i| format!("{SIMULATION_THREAD}-{i}"))
                    .build()
                {
                    Ok(pool) => pool,
                    Err(e) => {
                        let _ = tx.send(Event::SimulationFailed(format!(
                            "cannot start the simulation threads: {e}"
                        )));
                        return;
                    }
                };
                // A panic on a pool thread is carried back by `install`.
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    pool.install(|| {
                        simulate(
                            &scenario,
                            &design,
                            SIMULATION_RUNS,
                            SIMULATION_SEED,
                            &progress,
                        )
                    })
                }));
                let _ = tx.send(match result {
                    Ok(report) => Event::SimulationDone(Box::new(report)),
                    Err(payload) => Event::SimulationFailed(format!(
                        "the simulation panicked: {}",
                        panic_message(payload.as_ref())
                    )),
                });
            }
        });
    if let Err(e) = spawned {
        let _ = tx.send(Event::SimulationFailed(format!(
            "cannot start the simulation thread: {e}"
        )));
    }
    rx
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
/// so that the optimizer keeps the other cores, at a lower priority), with [`SIMULATION_RUNS`] runs from
/// [`SIMULATION_SEED`] per baseline: [`Event::FrontProgress`] at every whole percent,
/// [`Event::FrontVerdict`] after each design, then [`Event::FrontEnded`] (also after a cancel
/// or a caught panic) arrive on the returned channel, which closes when the thread ends.
fn spawn_front_validation(
    generation: u64,
    designs: Vec<Design>,
    scenario: Arc<Scenario>,
    cancel: Arc<AtomicBool>,
) -> Receiver<Event> {
    let (tx, rx) = crossbeam_channel::unbounded();
    let ended = move |error: String| Event::FrontEnded {
        generation,
        error: Some(error),
    };
    let spawned = std::thread::Builder::new()
        .name(format!("{SIMULATION_THREAD}-front"))
        .spawn({
            let tx = tx.clone();
            move || {
                lower_priority();
                let pool = match rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .thread_name(|i| format!("{SIMULATION_THREAD}-front-{i}"))
                    .start_handler(|_| lower_priority())
                    .build()
                {
                    Ok(pool) => pool,
                    Err(e) => {
                        let _ = tx.send(ended(format!("cannot start its thread: {e}")));
                        return;
                    }
                };
                let settings = Settings::new(&scenario, SIMULATION_RUNS, SIMULATION_SEED);
                let per_design = scenario.baselines.len() * SIMULATION_RUNS;
                let total = designs.len() * per_design;
                let percent = AtomicUsize::new(0);
                // A panic on the pool thread is carried back by `install`.
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    pool.install(|| {
                        for (k, design) in designs.iter().enumerate() {
                            let progress = |done: usize, _: usize| {
                                let done = k * per_design + done;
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
                            let Ok(mut verdicts) =
                                validate_front(&scenario, one, &settings, &progress, &cancel)
                            else {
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
                    })
                }));
                let _ = tx.send(match result {
                    Ok(()) => Event::FrontEnded {
                        generation,
                        error: None,
                    },
                    Err(payload) => ended(format!(
                        "the simulation panicked: {}",
                        panic_message(payload.as_ref())
                    )),
                });
            }
        });
    if let Err(e) = spawned {
        let _ = tx.send(ended(format!("cannot start its thread: {e}")));
    }
    rx
}

/// Restores the terminal when dropped, so that every exit path (including `?` on errors)
/// leaves it as it was; the panic hook installed by `ratatui::try_init` covers panics.
///
/// It shows the cursor itself, before leaving the alternate screen: `ratatui::restore` does
/// not, and the `Terminal` shows it only when dropped, after the wait for the worker, right
/// before the process ends, where a pseudo-terminal's reader can miss it (a CI run of
/// `tests/tui_pty.rs` once saw the alternate screen left and the cursor still hidden).
struct TerminalGuard;

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        let _ = crossterm::execute!(std::io::stdout(), crossterm::cursor::Show);
        ratatui::restore();
    }
}

/// Polls crossterm on its own thread and forwards terminal events until `stop` is set or the
/// receiver is gone.
fn spawn_input(
    stop: Arc<AtomicBool>,
) -> (
    Receiver<std::io::Result<crossterm::event::Event>>,
    std::thread::JoinHandle<()>,
) {
    let (tx, rx) = crossbeam_channel::unbounded();
    let handle = std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            match crossterm::event::poll(Duration::from_millis(50)) {
                Ok(true) => {
                    if tx.send(crossterm::event::read()).is_err() {
                        return;
                    }
                }
                Ok(false) => {}
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return;
                }
            }
        }
    });
    (rx, handle)
}

/// How the explorer ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The user quit (`q`, Ctrl+C).
    Quit,
    /// A signal (SIGTERM, SIGHUP, SIGINT, SIGQUIT) ended it, after the terminal was restored
    /// and the worker stopped.
    Signal(i32),
}

/// The signals that end the explorer cleanly (an SSH drop is a SIGHUP).
const ENDING_SIGNALS: [i32; 4] = [
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGQUIT,
];

/// The name of a signal that ends the explorer (SIGTERM, SIGHUP, SIGINT, SIGQUIT).
pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGQUIT => "SIGQUIT",
        _ => "a signal",
    }
}

/// Forwards the ending signals to a channel from a thread of their own; the handle stops it.
fn spawn_signals() -> std::io::Result<(Receiver<i32>, signal_hook::iterator::Handle)> {
    let mut signals = signal_hook::iterator::Signals::new(ENDING_SIGNALS)?;
    let handle = signals.handle();
    let (tx, rx) = crossbeam_channel::unbounded();
    std::thread::Builder::new()
        .name("coopnav-signals".to_string())
        .spawn(move || {
            for signal in signals.forever() {
                if tx.send(signal).is_err() {
                    return;
                }
            }
        })?;
    Ok((rx, handle))
}

/// Runs the explorer on the terminal until the user quits or a signal ends it; the worker is
/// told to stop and the terminal is restored in every case.
pub fn run(mut app: App, worker: WorkerHandle) -> std::io::Result<Exit> {
    // Before the terminal changes: a signal from here on restores it.
    let (signals, signal_handle) = match spawn_signals() {
        Ok(s) => s,
        Err(e) => {
            let _ = worker.send(Command::Stop);
            return Err(e);
        }
    };
    let mut terminal = match ratatui::try_init() {
        Ok(t) => t,
        Err(e) => {
            // Undo whatever part of the set-up succeeded.
            ratatui::restore();
            let _ = worker.send(Command::Stop);
            return Err(e);
        }
    };
    let guard = TerminalGuard;
    quiet_simulation_panics();
    let stop = Arc::new(AtomicBool::new(false));
    let (input, input_thread) = spawn_input(Arc::clone(&stop));
    let result = event_loop(&mut terminal, &mut app, &input, &signals, &worker);
    app.stop_background();
    signal_handle.close();
    // A blank alternate screen before leaving it: some multiplexers (tmux 3.3 after the
    // window grew) otherwise leak its last picture into the main screen.
    let _ = terminal.clear();
    let _ = worker.send(Command::Stop);
    stop.store(true, Ordering::Relaxed);
    // Not joined: when the terminal is gone (an SSH drop, a killed tmux) crossterm's read
    // loops on end-of-file inside `poll` and never returns to look at `stop`; joining it
    // hung the explorer at full CPU after SIGHUP. The thread ends with the process.
    drop(input_thread);
    drop(guard);
    if let Some(t) = worker.thread {
        // Stop cancels the analyses in progress, so the worker usually ends at once. It does
        // not cancel re-ranking the store after an edit (every stored design analysed again;
        // long at large N): wait a little, never longer. The worker holds no file, so the
        // process may end under it.
        let until = Instant::now() + WORKER_EXIT_WAIT;
        while !t.is_finished() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        if t.is_finished() {
            let _ = t.join();
        }
    }
    result
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    input: &Receiver<std::io::Result<crossterm::event::Event>>,
    signals: &Receiver<i32>,
    worker: &WorkerHandle,
) -> std::io::Result<Exit> {
    let never = crossbeam_channel::never();
    let mut snapshots = worker.snapshots.clone();
    let mut simulation = crossbeam_channel::never();
    let mut front = crossbeam_channel::never();
    let mut front_generation = 0;
    let mut signals = signals.clone();
    let size = terminal.draw(|f| views::render(f, app))?.area;
    app.wide = views::is_wide(size);
    let mut last_draw = Instant::now();
    let mut dirty = false;
    loop {
        let mut effects = Vec::new();
        // A frame timer only while the screen is out of date: no wake-ups when idle, at most
        // one redraw per FRAME.
        let frame = if dirty {
            crossbeam_channel::at(last_draw + FRAME)
        } else {
            crossbeam_channel::never()
        };
        select! {
            recv(input) -> ev => match ev {
                Ok(Ok(crossterm::event::Event::Key(key))) => {
                    effects = app.update(Event::Key(key));
                    dirty |= key.kind == KeyEventKind::Press;
                }
                Ok(Ok(crossterm::event::Event::Resize(..))) => dirty = true,
                Ok(Ok(_)) => {}
                Ok(Err(e)) => return Err(e),
                Err(_) => return Ok(Exit::Quit),
            },
            recv(signals) -> sig => match sig {
                Ok(sig) => return Ok(Exit::Signal(sig)),
                Err(_) => signals = crossbeam_channel::never(),
            },
            recv(snapshots) -> s => match s {
                Ok(mut latest) => {
                    // Keep the latest snapshot only.
                    while let Ok(next) = snapshots.try_recv() {
                        latest = next;
                    }
                    app.update(Event::Snapshot(Box::new(latest)));
                    dirty = true;
                }
                // The worker is gone: keep showing the last picture.
                Err(_) => {
                    snapshots = never.clone();
                    app.update(Event::WorkerGone);
                    dirty = true;
                }
            },
            recv(simulation) -> ev => {
                match ev {
                    Ok(ev) => effects = app.update(ev),
                    // The thread ended; a report was sent before unless it vanished (a
                    // late failure is ignored once a report arrived).
                    Err(_) => {
                        simulation = crossbeam_channel::never();
                        effects = app.update(Event::SimulationFailed(
                            "the simulation thread ended without a report".to_string(),
                        ));
                    }
                }
                dirty = true;
            },
            recv(front) -> ev => {
                match ev {
                    Ok(ev) => effects = app.update(ev),
                    // The thread ended; its last event said how unless it vanished (ignored
                    // by the app when the validation already ended).
                    Err(_) => {
                        front = crossbeam_channel::never();
                        effects = app.update(Event::FrontEnded {
                            generation: front_generation,
                            error: Some("its thread ended without a report".to_string()),
                        });
                    }
                }
                dirty = true;
            },
            recv(frame) -> _ => {
                let size = terminal.draw(|f| views::render(f, app))?.area;
                app.wide = views::is_wide(size);
                last_draw = Instant::now();
                dirty = false;
            },
        }
        for effect in effects {
            match effect {
                Effect::Send(c) => {
                    let _ = worker.send(c);
                }
                Effect::Simulate { design, scenario } => {
                    simulation = spawn_simulation(design, scenario);
                }
                Effect::ValidateFront {
                    generation,
                    designs,
                    scenario,
                    cancel,
                } => {
                    front_generation = generation;
                    front = spawn_front_validation(generation, designs, scenario, cancel);
                }
                Effect::Quit => return Ok(Exit::Quit),
            }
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
