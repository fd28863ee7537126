//! The commands the worker thread serves between and around runs: what a command asks of
//! the run loop ([`Next`]), and the waits while idle, paused or after a cancelled start.

use super::outbox::Outbox;
use super::{Command, RunState, WorkerOptions};
use crate::eval::CancelFlag;
use crate::model::{Design, Scenario};
use crossbeam_channel::Receiver;

/// What a command asks of the run loop.
pub(super) enum Next {
    Stop,
    /// The same run again (its start was cancelled by a pause, then resumed).
    Again,
    Restart(Box<Scenario>, Vec<Design>),
    Cold(Box<Scenario>),
}

/// The thread's state between runs.
pub(super) struct Worker<'a> {
    pub(super) out: &'a mut Outbox,
    pub(super) commands: Receiver<Command>,
    pub(super) options: WorkerOptions,
    /// Set by the handle before a command that interrupts the run; cleared here when a run
    /// starts or resumes.
    pub(super) cancel: CancelFlag,
}

impl Worker<'_> {
    /// The next step a restart command asks for (the seed of a cold restart is kept).
    pub(super) fn restart(&mut self, command: Command) -> Option<Next> {
        match command {
            Command::Restart {
                scenario,
                warm_start,
            } => Some(Next::Restart(Box::new(scenario), warm_start)),
            Command::ColdRestart { scenario, seed } => {
                self.options.seed = seed;
                Some(Next::Cold(Box::new(scenario)))
            }
            _ => None,
        }
    }

    /// Waits for a command that starts something new (after a finished or impossible run).
    pub(super) fn wait_idle(&mut self) -> Next {
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => return Next::Stop,
                Ok(Command::Pause | Command::Resume) => {}
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return next;
                    }
                }
            }
        }
    }

    /// A command cancelled the start of a run (the front a restart shows, the check of the
    /// requirements or the warm start): Stop and restarts are served at once; a pause shows
    /// what was shown before as paused, and Resume then starts the same run again.
    pub(super) fn cancelled_start(&mut self) -> Next {
        let shown = |out: &mut Outbox, state| {
            let mut s = out.last.clone();
            s.state = state;
            s.evals_per_sec = 0.0;
            out.publish(s);
        };
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => {
                    shown(self.out, RunState::Finished);
                    return Next::Stop;
                }
                Ok(Command::Resume) => return Next::Again,
                Ok(Command::Pause) => {
                    shown(self.out, RunState::Paused);
                    return match self.wait_paused() {
                        // The run's own first snapshot says Starting, sent after it has
                        // cleared the flag: a command sent after that one cancels again.
                        None => Next::Again,
                        Some(Next::Stop) => {
                            shown(self.out, RunState::Finished);
                            Next::Stop
                        }
                        Some(next) => next,
                    };
                }
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return next;
                    }
                }
            }
        }
    }

    /// Blocks while paused: `None` on Resume, the next step on Stop or Restart.
    pub(super) fn wait_paused(&mut self) -> Option<Next> {
        loop {
            match self.commands.recv() {
                Ok(Command::Resume) => return None,
                Ok(Command::Pause) => {}
                Ok(Command::Stop) | Err(_) => return Some(Next::Stop),
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return Some(next);
                    }
                }
            }
        }
    }
}
