//! Standard output of every command. A reader that has gone away (`coopnav run | head -c0`)
//! ends the command quietly with exit 0, as `cat` does; any other write error (`> /dev/full`)
//! is a message and exit 1. Never a panic, which `print!` would give.

use super::{CliError, CliResult};
use std::io::Write;

/// Writes `text` to standard output and flushes it.
pub fn print(text: &str) -> CliResult {
    write_to(&mut std::io::stdout().lock(), text)
}

/// Writes `text` to `out` and flushes it, mapping write errors as described above.
pub fn write_to(out: &mut impl Write, text: &str) -> CliResult {
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(CliError::reader_gone()),
        Err(e) => Err(CliError::failure(format!(
            "cannot write to standard output: {e}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails every write with `kind`.
    struct Failing(std::io::ErrorKind);

    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::from(self.0))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn write_errors_become_exit_codes() {
        let mut ok = Vec::new();
        assert!(write_to(&mut ok, "x\n").is_ok());
        assert_eq!(ok, b"x\n");
        let e = write_to(&mut Failing(std::io::ErrorKind::BrokenPipe), "x").unwrap_err();
        assert_eq!((e.code, e.message.as_str()), (0, ""));
        let e = write_to(&mut Failing(std::io::ErrorKind::StorageFull), "x").unwrap_err();
        assert_eq!(e.code, 1);
        assert!(e.message.contains("standard output"), "{}", e.message);
    }
}
