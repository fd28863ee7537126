//! The terminal explorer: app state + update (plain Rust, no I/O, [`app`]), views (render
//! functions of that state, [`views`]) and the event loop ([`run`]), which selects over
//! terminal input (a thread polling crossterm), worker snapshots, the reports of a Monte Carlo
//! simulation (`m`, on its own thread), those of the front validation (`v`, one low-priority
//! thread) and a frame timer (at most ~30 redraws per second) armed only when the screen is
//! out of date, and performs the effects `update` returns (worker commands, the background
//! threads of `background.rs`, the export's file work in [`export`]).
//!
//! Where to add things: a key or a popup in [`app`] (its module doc says where), a panel in
//! [`views`], a background job in `background.rs` with its effect and events in [`app`].

#![warn(missing_docs)]

pub mod app;
mod background;
pub mod editor;
pub mod export;
pub mod front;
pub mod keys;
pub mod mission;
#[cfg(test)]
pub(crate) mod testdata;
pub mod validation;
pub mod views;

use crate::worker::{Command, Snapshot, WorkerHandle};
use app::{App, Effect, Event};
use background::{quiet_simulation_panics, spawn_front_validation, spawn_simulation};
use crossbeam_channel::{Receiver, RecvError, select};
use crossterm::event::KeyEventKind;
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The fastest redraw rate.
const FRAME: Duration = Duration::from_millis(33);

/// How long quitting waits for the optimizer's thread to end.
const WORKER_EXIT_WAIT: Duration = Duration::from_secs(1);

/// Restores the terminal when dropped, so that every exit path (including `?` on errors)
/// leaves it as it was; the panic hook installed by `ratatui::try_init` covers panics.
///
/// It shows the cursor itself, before leaving the alternate screen: `ratatui::restore` does
/// not, and the `Terminal` shows it only when dropped, after the wait for the worker, right
/// before the process ends, where a pseudo-terminal's reader can miss it and be left with
/// the alternate screen gone and the cursor still hidden.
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

pub use crate::signals::signal_name;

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
    // loops on end-of-file inside `poll` and never returns to look at `stop`, so joining it
    // would hang the explorer at full CPU after SIGHUP. The thread ends with the process.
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

/// When the screen is redrawn: only when something changed, at most once per [`FRAME`].
struct Screen {
    last_draw: Instant,
    dirty: bool,
}

impl Screen {
    /// Draws the first picture.
    fn new(terminal: &mut ratatui::DefaultTerminal, app: &mut App) -> std::io::Result<Self> {
        let mut screen = Screen {
            last_draw: Instant::now(),
            dirty: false,
        };
        screen.draw(terminal, app)?;
        Ok(screen)
    }

    /// Draws `app` and notes the layout it got (wide or not).
    fn draw(
        &mut self,
        terminal: &mut ratatui::DefaultTerminal,
        app: &mut App,
    ) -> std::io::Result<()> {
        let size = terminal.draw(|f| views::render(f, app))?.area;
        app.options.wide = views::is_wide(size);
        self.last_draw = Instant::now();
        self.dirty = false;
        Ok(())
    }

    /// A frame timer only while the screen is out of date: no wake-ups when idle.
    fn timer(&self) -> Receiver<Instant> {
        if self.dirty {
            crossbeam_channel::at(self.last_draw + FRAME)
        } else {
            crossbeam_channel::never()
        }
    }
}

/// What the event loop listens to besides the terminal and the signals: the worker's
/// snapshots and the reports of the background jobs (closed channels become `never`).
struct Sources {
    snapshots: Receiver<Snapshot>,
    simulation: Receiver<Event>,
    front: Receiver<Event>,
    /// The generation of the last front validation started, to end it when its thread
    /// vanishes.
    front_generation: u64,
}

impl Sources {
    /// A snapshot (the latest of those waiting is kept), or the worker is gone.
    fn snapshot(&mut self, app: &mut App, s: Result<Snapshot, RecvError>) -> Vec<Effect> {
        match s {
            Ok(mut latest) => {
                while let Ok(next) = self.snapshots.try_recv() {
                    latest = next;
                }
                app.update(Event::Snapshot(Box::new(latest)))
            }
            // The worker is gone: keep showing the last picture.
            Err(_) => {
                self.snapshots = crossbeam_channel::never();
                app.update(Event::WorkerGone)
            }
        }
    }

    /// A report of the simulation; its thread ended, having sent its report unless it
    /// vanished (a late failure is ignored once a report arrived).
    fn simulation(&mut self, app: &mut App, ev: Result<Event, RecvError>) -> Vec<Effect> {
        match ev {
            Ok(ev) => app.update(ev),
            Err(_) => {
                self.simulation = crossbeam_channel::never();
                app.update(Event::SimulationFailed(
                    "the simulation thread ended without a report".to_string(),
                ))
            }
        }
    }

    /// A report of the front validation; its thread ended, its last event having said how
    /// unless it vanished (ignored by the app when the validation already ended).
    fn front(&mut self, app: &mut App, ev: Result<Event, RecvError>) -> Vec<Effect> {
        match ev {
            Ok(ev) => app.update(ev),
            Err(_) => {
                self.front = crossbeam_channel::never();
                app.update(Event::FrontEnded {
                    generation: self.front_generation,
                    error: Some("its thread ended without a report".to_string()),
                })
            }
        }
    }

    /// Performs `effects` in order; file work reports back to `app` at once, before the next
    /// redraw. `Some` when the explorer is to end.
    fn perform(
        &mut self,
        effects: Vec<Effect>,
        app: &mut App,
        worker: &WorkerHandle,
    ) -> Option<Exit> {
        let mut queue = VecDeque::from(effects);
        while let Some(effect) = queue.pop_front() {
            match effect {
                Effect::Send(c) => {
                    let _ = worker.send(c);
                }
                Effect::Simulate { design, scenario } => {
                    self.simulation = spawn_simulation(design, scenario);
                }
                Effect::ValidateFront {
                    generation,
                    designs,
                    scenario,
                    cancel,
                } => {
                    self.front_generation = generation;
                    self.front = spawn_front_validation(generation, designs, scenario, cancel);
                }
                Effect::File(request) => {
                    queue.extend(app.update(Event::File(export::perform(request))));
                }
                Effect::Quit => return Some(Exit::Quit),
            }
        }
        None
    }
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    input: &Receiver<std::io::Result<crossterm::event::Event>>,
    signals: &Receiver<i32>,
    worker: &WorkerHandle,
) -> std::io::Result<Exit> {
    let mut sources = Sources {
        snapshots: worker.snapshots.clone(),
        simulation: crossbeam_channel::never(),
        front: crossbeam_channel::never(),
        front_generation: 0,
    };
    let mut signals = signals.clone();
    let mut screen = Screen::new(terminal, app)?;
    loop {
        let frame = screen.timer();
        let effects = select! {
            recv(input) -> ev => match ev {
                Ok(Ok(crossterm::event::Event::Key(key))) => {
                    screen.dirty |= key.kind == KeyEventKind::Press;
                    app.update(Event::Key(key))
                }
                Ok(Ok(crossterm::event::Event::Resize(..))) => {
                    screen.dirty = true;
                    Vec::new()
                }
                Ok(Ok(_)) => Vec::new(),
                Ok(Err(e)) => return Err(e),
                Err(_) => return Ok(Exit::Quit),
            },
            recv(signals) -> sig => match sig {
                Ok(sig) => return Ok(Exit::Signal(sig)),
                Err(_) => {
                    signals = crossbeam_channel::never();
                    Vec::new()
                }
            },
            recv(sources.snapshots) -> s => {
                screen.dirty = true;
                sources.snapshot(app, s)
            },
            recv(sources.simulation) -> ev => {
                screen.dirty = true;
                sources.simulation(app, ev)
            },
            recv(sources.front) -> ev => {
                screen.dirty = true;
                sources.front(app, ev)
            },
            recv(frame) -> _ => {
                screen.draw(terminal, app)?;
                Vec::new()
            },
        };
        if let Some(exit) = sources.perform(effects, app, worker) {
            return Ok(exit);
        }
    }
}
