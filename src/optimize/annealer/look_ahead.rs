//! Look-ahead: how several chains use the threads, with the result of the rounds bit for bit.
//!
//! A step reads the archive only through one question, whether its candidate's objectives
//! would enter ([`Outcome::holds_for`]), and the archive changes only when a candidate enters,
//! which is rare. So at the start of a level every chain takes all its steps of the level at
//! once against the archive as it is, the chains in parallel; the rounds then apply them in
//! order, and a step whose question the archive now answers differently is taken again; when
//! that leaves the chain in the state it had reached (an infeasible candidate, or one the
//! Metropolis draw accepts either way) the chain's later steps stand, otherwise they are
//! dropped and taken again from there. One synchronisation per level instead of one per round,
//! or one per 50 ms of look-ahead where a level takes longer (large swarms), so that a step
//! stays short. While the last chains of a level are still working, a thread with nothing
//! left to start takes finished chains into the next level (restarted against the same
//! archive); those steps stand when the real restart gives the same chain state, so the wait
//! at the end of a level is used.

use super::parallel::OnThread;
use crate::eval::{Evaluator, is_cancelled};
use crate::optimize::chain::{Chain, Outcome, StepContext};
use crate::sync::{lock, panic_message};
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long one look-ahead takes steps at most by default
/// ([`super::AnnealOptions::step_time`]): it bounds how long an annealer step can take, so
/// that pause, stop and snapshots stay prompt at any N. Only how far ahead the chains get
/// depends on it, never a step.
pub const LOOK_AHEAD_TIME: Duration = Duration::from_millis(50);

/// A step a chain took ahead of the run: the chain after it (its counters not yet merged
/// with those of the run's chain) and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct ChainStep {
    pub(super) chain: Chain,
    pub(super) outcome: Outcome,
}

/// Steps of the next level a chain took while a thread was otherwise idle: the chain after
/// the restart they assume, and the steps from there.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct NextLevelSteps {
    pub(super) start: Chain,
    pub(super) steps: VecDeque<ChainStep>,
}

/// A chain's look-ahead: from `chain` (chain number `c`), `steps` steps to the end of the
/// level, and then, if a thread has nothing else to do, up to `next_steps` of the next level.
/// `stale` holds the steps the chain had taken from `chain` before the first of them stopped
/// holding for the archive: when that step, taken again, leaves the chain in the same state,
/// the others follow from it as before and are kept (each is checked against the archive
/// when its round comes, as every step is).
pub(super) struct Job {
    pub(super) c: usize,
    pub(super) chain: Chain,
    pub(super) steps: usize,
    pub(super) next_steps: usize,
    pub(super) stale: VecDeque<ChainStep>,
}

/// Where a look-ahead runs: the pool, one evaluator per pool thread, and how long it may take
/// steps ([`super::AnnealOptions::step_time`]).
#[derive(Clone, Copy)]
pub(super) struct Workers<'a> {
    pub(super) pool: &'a rayon::ThreadPool,
    pub(super) per_thread: &'a [Mutex<Evaluator>],
    pub(super) time: Duration,
}

/// What the jobs took, by job index, in job order.
pub(super) struct LookAheadSteps {
    /// This level's steps of each job, or the panic message of a job.
    pub(super) level: Vec<(usize, Result<VecDeque<ChainStep>, String>)>,
    /// The next level's steps some jobs took.
    pub(super) next_level: Vec<(usize, NextLevelSteps)>,
}

impl Job {
    /// The job's steps of this level (stopping early, after at least one, at `deadline`) and
    /// the chain after the last of them.
    fn run(
        &self,
        ctx: &StepContext<'_>,
        per_thread: &[Mutex<Evaluator>],
        deadline: Instant,
    ) -> (VecDeque<ChainStep>, Chain) {
        let mut chain = self.chain.clone();
        let mut steps = VecDeque::with_capacity(self.steps);
        if let Some(first) = self.stale.front() {
            let outcome = chain.propose(ctx, &mut OnThread(per_thread));
            let same = chain.same_state(&first.chain);
            steps.push_back(ChainStep {
                chain: chain.clone(),
                outcome,
            });
            if same && self.stale.len() > 1 {
                steps.extend(self.stale.iter().skip(1).cloned());
                chain = self.stale.back().map_or(chain, |a| a.chain.clone());
            }
        }
        while steps.len() < self.steps && (steps.is_empty() || Instant::now() < deadline) {
            let outcome = chain.propose(ctx, &mut OnThread(per_thread));
            steps.push_back(ChainStep {
                chain: chain.clone(),
                outcome,
            });
        }
        (steps, chain)
    }
}

/// Takes `chain`, at the end of its level, into the next one (context `next`): the restart
/// against the same archive, then up to `steps` steps while some job is still `running`.
fn into_next_level(
    mut chain: Chain,
    next: &StepContext<'_>,
    per_thread: &[Mutex<Evaluator>],
    steps: usize,
    running: &AtomicUsize,
) -> NextLevelSteps {
    chain.restart(next.encoding, next.archive);
    let start = chain.clone();
    let mut taken = VecDeque::new();
    while taken.len() < steps && running.load(Ordering::SeqCst) > 0 {
        let outcome = chain.propose(next, &mut OnThread(per_thread));
        taken.push_back(ChainStep {
            chain: chain.clone(),
            outcome,
        });
    }
    NextLevelSteps {
        start,
        steps: taken,
    }
}

/// Runs the look-ahead `jobs` on the pool, each thread taking the next job when it is free;
/// a job stops early, after at least one step, once `time` has passed.
/// A thread with no job left to start, while another still works, takes a finished chain
/// into the next level (context `next`, after the level's restart against the same archive),
/// one step at a time until every job is done: otherwise idle time. Those steps stand only if
/// the real restart ends in the same chain state ([`Chain::same_state`]) and their archive
/// questions get the same answers; how many there are depends on timing, the steps not.
pub(super) fn look_ahead(
    workers: &Workers<'_>,
    ctx: &StepContext<'_>,
    next: Option<StepContext<'_>>,
    jobs: &[Job],
) -> LookAheadSteps {
    let Workers {
        pool,
        per_thread,
        time,
    } = *workers;
    let deadline = Instant::now() + time;
    let queue = AtomicUsize::new(0);
    let running = AtomicUsize::new(jobs.len());
    let taken = Mutex::new(Vec::with_capacity(jobs.len()));
    let finished = Mutex::new(Vec::new());
    let extended = Mutex::new(Vec::new());
    pool.scope(|s| {
        for _ in 0..pool.current_num_threads() {
            s.spawn(|_| {
                loop {
                    let j = queue.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(j) else { break };
                    let r = catch_unwind(AssertUnwindSafe(|| job.run(ctx, per_thread, deadline)));
                    match r {
                        Ok((steps, end)) => {
                            // Only a chain at the end of its level can go on into the next.
                            if steps.len() == job.steps {
                                lock(&finished).push((j, end));
                            }
                            lock(&taken).push((j, Ok(steps)));
                        }
                        // A cancelled job took no step: the round is not committed.
                        Err(p) if is_cancelled(p.as_ref()) => {
                            lock(&taken).push((j, Ok(VecDeque::new())));
                        }
                        Err(p) => lock(&taken).push((j, Err(panic_message(p.as_ref())))),
                    }
                    running.fetch_sub(1, Ordering::SeqCst);
                }
                let Some(next) = &next else { return };
                while running.load(Ordering::SeqCst) > 0 {
                    let Some((j, chain)) = lock(&finished).pop() else {
                        return;
                    };
                    // A panic (or a cancellation) here is dropped: the step is taken again when
                    // it is due.
                    let r = catch_unwind(AssertUnwindSafe(|| {
                        into_next_level(chain, next, per_thread, jobs[j].next_steps, &running)
                    }));
                    if let Ok(x) = r {
                        lock(&extended).push((j, x));
                    }
                }
            });
        }
    });
    let mut level = std::mem::take(&mut *lock(&taken));
    let mut next_level = std::mem::take(&mut *lock(&extended));
    level.sort_by_key(|(j, _)| *j);
    next_level.sort_by_key(|(j, _)| *j);
    LookAheadSteps { level, next_level }
}
