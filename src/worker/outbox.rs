//! The sending side of the snapshot channel, and the snapshot shown before a run exists.

use super::{RunState, Snapshot};
use crate::model::Scenario;
use crate::optimize::reference_point;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use std::sync::Arc;
use std::time::Duration;

/// A snapshot of no run yet: `scenario`, an empty archive, zero counters, in `state`.
pub(super) fn idle_snapshot(scenario: Arc<Scenario>, state: RunState) -> Snapshot {
    Snapshot {
        reference_point: reference_point(&scenario),
        scenario,
        archive: Arc::new(Vec::new()),
        temperature: 0.0,
        step: 0,
        total_steps: 0,
        polish: None,
        evaluated: 0,
        planned: 0,
        acceptance_rate: 0.0,
        feasible_rate: 0.0,
        insertions: 0,
        hypervolume: 0.0,
        evals_per_sec: 0.0,
        elapsed: Duration::ZERO,
        state,
        effort: (String::new(), 0),
        convergence: None,
    }
}

/// The sending side: replaces an unread snapshot instead of waiting.
pub(super) struct Outbox {
    pub(super) tx: Sender<Snapshot>,
    /// The reader's end, to take an unread snapshot out of the way.
    pub(super) drain: Receiver<Snapshot>,
    /// The snapshot sent last.
    pub(super) last: Snapshot,
}

impl Outbox {
    /// Sends `snapshot`, replacing the previous one when the reader has not taken it.
    pub(super) fn publish(&mut self, snapshot: Snapshot) {
        self.last = snapshot.clone();
        if let Err(TrySendError::Full(s)) = self.tx.try_send(snapshot) {
            let _ = self.drain.try_recv();
            let _ = self.tx.try_send(s);
        }
    }

    /// Sends the last snapshot again with state `Failed(message)`.
    pub(super) fn fail(&mut self, message: String) {
        let mut s = self.last.clone();
        s.state = RunState::Failed(message);
        self.publish(s);
    }
}
