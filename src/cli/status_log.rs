//! The status lines of a long command whose stderr is not a terminal (a batch job's log, a
//! pipe): `run` and `simulate` write the first after [`LOG_AFTER`] and one every
//! [`LOG_EVERY`] after it; short commands write none.

use crate::model::text::fixed;
use std::time::Duration;

/// When a command without a terminal writes its first status line, and how often after that.
pub const LOG_AFTER: Duration = Duration::from_secs(10);
pub const LOG_EVERY: Duration = Duration::from_secs(60);

/// When the last status line was written.
#[derive(Debug, Default)]
pub struct StatusLog {
    logged: Option<Duration>,
}

impl StatusLog {
    /// The line `coopnav: <seconds> s: <text>` when one is due at `elapsed` (remembered as
    /// written); `text` is only made then.
    pub fn line(&mut self, elapsed: Duration, text: impl FnOnce() -> String) -> Option<String> {
        if !log_due(self.logged, elapsed) {
            return None;
        }
        self.logged = Some(elapsed);
        Some(format!(
            "coopnav: {} s: {}",
            fixed(elapsed.as_secs_f64(), 0),
            text()
        ))
    }

    /// Writes the line due at `elapsed`, if any, on stderr.
    pub fn offer(&mut self, elapsed: Duration, text: impl FnOnce() -> String) {
        if let Some(line) = self.line(elapsed, text) {
            eprintln!("{line}");
        }
    }
}

/// Whether a command last logged at `logged` (None: never) writes a status line at `elapsed`.
fn log_due(logged: Option<Duration>, elapsed: Duration) -> bool {
    match logged {
        None => elapsed >= LOG_AFTER,
        Some(at) => elapsed >= at + LOG_EVERY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_without_terminal_starts_after_ten_seconds_then_every_minute() {
        let s = Duration::from_secs;
        assert!(!log_due(None, s(9)));
        assert!(log_due(None, s(10)));
        assert!(!log_due(Some(s(10)), s(69)));
        assert!(log_due(Some(s(10)), s(70)));
        assert!(log_due(Some(s(70)), s(200)));
    }

    #[test]
    fn lines_name_the_seconds_and_are_made_only_when_due() {
        let mut log = StatusLog::default();
        let s = Duration::from_secs;
        assert_eq!(log.line(s(9), || unreachable!()), None);
        assert_eq!(
            log.line(s(12), || "x".to_string()).as_deref(),
            Some("coopnav: 12 s: x")
        );
        assert_eq!(log.line(s(71), || unreachable!()), None);
        assert!(log.line(s(72), || "y".to_string()).is_some());
    }
}
