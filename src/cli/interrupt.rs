//! SIGINT, SIGTERM and SIGHUP as a flag the long loops poll (signal-hook): the first signal
//! asks the command to stop at the next candidate and save what it has; the process then exits
//! with 128 + the signal number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP: a closed
//! terminal or a hung-up SSH session stops a run as a time limit does). The signal also sets a
//! [`CancelFlag`], so that an analysis in progress stops at its next epoch.

use super::CliError;
use crate::eval::CancelFlag;
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The signal received so far, if any, and the cancel flag it sets.
#[derive(Debug, Clone)]
pub struct Interrupt(Arc<AtomicUsize>, CancelFlag);

impl Interrupt {
    /// Installs the handlers for SIGINT, SIGTERM and SIGHUP.
    pub fn install() -> Result<Self, CliError> {
        let flag = Arc::new(AtomicUsize::new(0));
        let cancel = CancelFlag::new();
        let failed = |e: std::io::Error| {
            CliError::failure(format!("cannot install the signal handlers: {e}"))
        };
        for sig in [SIGINT, SIGTERM, SIGHUP] {
            signal_hook::flag::register_usize(sig, Arc::clone(&flag), sig as usize)
                .map_err(failed)?;
            signal_hook::flag::register(sig, cancel.shared()).map_err(failed)?;
        }
        Ok(Self(flag, cancel))
    }

    /// The flag a signal sets, for the analyses to stop at.
    pub fn cancel_flag(&self) -> &CancelFlag {
        &self.1
    }

    /// The signal number received, if any.
    pub fn received(&self) -> Option<i32> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            s => i32::try_from(s).ok(),
        }
    }
}

pub use crate::signals::{exit_code, signal_name};
