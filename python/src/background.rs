//! Long work off the interpreter: it runs on a thread of its own with the GIL released, while
//! the calling thread checks Python's signals every [`POLL`]. A signal handler that raises
//! (Ctrl+C's `KeyboardInterrupt`) sets the work's cancel flag, waits for the work to stop at
//! its next check (within about one epoch of the analysis in progress, as for the CLI) and
//! raises in the caller.

use coopnav::eval::CancelFlag;
use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often the caller looks at Python's signals.
const POLL: Duration = Duration::from_millis(50);

/// Runs `work` on its own thread and waits for it, raising what a signal handler raises
/// (after `cancel` has stopped the work).
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    cancel: &CancelFlag,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let (tx, mut rx) = mpsc::channel();
        let worker = scope.spawn(move || {
            // The receiver outlives the worker unless the caller has already returned an
            // error, in which case the result is not wanted.
            let _ = tx.send(work());
        });
        let mut raised = None;
        let result = loop {
            // A receiver is not `Sync`: it goes to the released-GIL closure and comes back.
            let (received, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
            rx = back;
            match received {
                Ok(value) => break Some(value),
                Err(mpsc::RecvTimeoutError::Disconnected) => break None,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            if raised.is_none()
                && let Err(e) = py.check_signals()
            {
                cancel.set();
                raised = Some(e);
            }
        };
        let panicked = py.detach(|| worker.join()).is_err();
        match (raised, result) {
            (Some(e), _) => Err(e),
            (None, Some(value)) => Ok(value),
            (None, None) => Err(pyo3::exceptions::PyRuntimeError::new_err(if panicked {
                "coopnav's worker thread panicked"
            } else {
                "coopnav's worker thread ended without a result"
            })),
        }
    })
}
