//! The signals that end a command or the explorer: their names in messages and the exit status
//! they give (the shell's convention, 128 + the signal number).

use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};

/// The signal's name (`SIGINT`, `SIGTERM`, `SIGHUP`, `SIGQUIT`), or "a signal".
pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        SIGINT => "SIGINT",
        SIGQUIT => "SIGQUIT",
        _ => "a signal",
    }
}

/// The exit status of a command stopped by `signal`: 128 + its number.
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_statuses_follow_the_shell() {
        assert_eq!((signal_name(2), exit_code(2)), ("SIGINT", 130));
        assert_eq!((signal_name(15), exit_code(15)), ("SIGTERM", 143));
        assert_eq!((signal_name(1), exit_code(1)), ("SIGHUP", 129));
        assert_eq!(signal_name(10), "a signal");
    }
}
