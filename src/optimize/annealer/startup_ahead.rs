//! The start-up's tasks of a multi-chain or `nsga2` run, taken ahead of the run in parallel.
//! The tasks are independent, so each may run up to a few steps ahead of the run; a call
//! computes ahead for about [`super::AnnealOptions::step_time`] and commits a step only once
//! every pending task has one, so a step stays short at any N and what is committed never
//! depends on timing.

use super::parallel::OnThread;
use super::startup::{Evaluated, Startup, StartupTask};
use super::{AnnealError, Annealer};
use crate::eval::{CancelFlag, is_cancelled};
use crate::model::Scenario;
use crate::optimize::encoding::Encoding;
use crate::sync::{lock, panic_message};
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A start-up task's share of [`tasks_ahead`]: its state after the steps it has ahead (`ahead`
/// of them before this call, `taken` in it), and whether a thread is taking a step of it.
pub(super) struct TaskWork {
    pub(super) task: StartupTask,
    pub(super) ahead: usize,
    pub(super) taken: Vec<(StartupTask, Evaluated)>,
    pub(super) busy: bool,
}

impl TaskWork {
    fn open(&self) -> bool {
        !self.busy && !self.task.done() && self.ahead + self.taken.len() < self.task.ahead_limit()
    }
}

/// Start-up steps ahead of the run: each thread repeatedly takes a step of the open task with
/// the fewest steps ahead (lowest index first) until `time` has passed, and after that while
/// another thread is still in a step, up to 10 x `time` (so that one thread does not idle
/// while the other finishes a long analysis); the first step is always taken. A panic becomes
/// `Err((task, message))` of the lowest task index among the steps that panicked (no new
/// step starts after a panic).
pub(super) fn tasks_ahead(
    pool: &rayon::ThreadPool,
    scenario: &Scenario,
    encoding: &Encoding,
    on: &OnThread<'_>,
    work: Vec<TaskWork>,
    time: Duration,
) -> Result<Vec<TaskWork>, (usize, String)> {
    let begun = Instant::now();
    let work = Mutex::new(work);
    let busy = AtomicUsize::new(0);
    let stepped = AtomicUsize::new(0);
    let panics = Mutex::new(Vec::new());
    let cancelled = AtomicBool::new(false);
    pool.scope(|s| {
        for _ in 0..pool.current_num_threads() {
            s.spawn(|_| {
                loop {
                    let (k, mut task) = {
                        let mut w = lock(&work);
                        let t = begun.elapsed();
                        let may = t < time
                            || stepped.load(Ordering::SeqCst) == 0
                            || (busy.load(Ordering::SeqCst) > 0 && t < 10 * time);
                        if !may || !lock(&panics).is_empty() || cancelled.load(Ordering::SeqCst) {
                            return;
                        }
                        let Some(k) = (0..w.len())
                            .filter(|&k| w[k].open())
                            .min_by_key(|&k| w[k].ahead + w[k].taken.len())
                        else {
                            return;
                        };
                        w[k].busy = true;
                        busy.fetch_add(1, Ordering::SeqCst);
                        stepped.fetch_add(1, Ordering::SeqCst);
                        (k, w[k].task.clone())
                    };
                    let r = catch_unwind(AssertUnwindSafe(|| task.step(scenario, encoding, on)));
                    let mut w = lock(&work);
                    w[k].busy = false;
                    busy.fetch_sub(1, Ordering::SeqCst);
                    match r {
                        Ok(out) => {
                            w[k].taken.push((task.clone(), out));
                            w[k].task = task;
                        }
                        // A cancelled step is dropped (the task is as before it).
                        Err(p) if is_cancelled(p.as_ref()) => {
                            cancelled.store(true, Ordering::SeqCst);
                            return;
                        }
                        Err(p) => {
                            lock(&panics).push((k, panic_message(p.as_ref())));
                            return;
                        }
                    }
                }
            });
        }
    });
    let mut panics = std::mem::take(&mut *lock(&panics));
    panics.sort_by_key(|(k, _)| *k);
    match panics.into_iter().next() {
        Some(p) => Err(p),
        None => Ok(work.into_inner().unwrap_or_else(|e| e.into_inner())),
    }
}

impl Annealer {
    /// One repair step of every pending task of `startup` (task state committed), what each
    /// evaluated; `None` when the time of a step ran out first. The tasks are independent, so
    /// they step ahead of the run ([`tasks_ahead`]); the steps are committed only once every
    /// pending task has one, so how many are taken per call depends on timing, what is
    /// committed not.
    pub(super) fn take_repair_step(
        &mut self,
        startup: &mut Startup,
    ) -> Result<Option<Vec<Evaluated>>, AnnealError> {
        let dry = |(task, ahead): (&StartupTask, &VecDeque<_>)| !task.done() && ahead.is_empty();
        if startup.tasks.iter().zip(&startup.ahead).any(dry) {
            let work: Vec<TaskWork> = startup
                .tasks
                .iter()
                .zip(&startup.ahead)
                .map(|(task, ahead)| TaskWork {
                    task: ahead.back().map_or(task, |(s, _)| s).clone(),
                    ahead: ahead.len(),
                    taken: Vec::new(),
                    busy: false,
                })
                .collect();
            let on = OnThread(&self.per_thread);
            match tasks_ahead(
                &self.pool,
                &self.scenario,
                &self.encoding,
                &on,
                work,
                self.step_time,
            ) {
                Ok(work) => {
                    for (ahead, w) in startup.ahead.iter_mut().zip(work) {
                        ahead.extend(w.taken);
                    }
                }
                Err((k, m)) => return Err(self.fail(k, m)),
            }
        }
        if startup.tasks.iter().zip(&startup.ahead).any(dry) {
            if self.cancel.as_ref().is_some_and(CancelFlag::is_set) {
                return Err(AnnealError::Cancelled);
            }
            return Ok(None);
        }
        let mut results = Vec::with_capacity(startup.tasks.len());
        for (task, ahead) in startup.tasks.iter_mut().zip(&mut startup.ahead) {
            results.push(ahead.pop_front().map_or_else(Vec::new, |(s, out)| {
                *task = s;
                out
            }));
        }
        Ok(Some(results))
    }
}
