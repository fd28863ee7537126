//! Running the coopnav binary from the command-line tests, and the files they hand it.

use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The coopnav binary cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_coopnav");

/// Runs the coopnav binary with `args` and waits for it.
pub fn coopnav(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run coopnav")
}

/// Starts the coopnav binary with `args`, its standard output and error piped.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Starts the coopnav binary with `args`, its standard output discarded and its error piped.
pub fn spawn_quiet(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Sends the signal `sig` (a name such as `TERM`) to `child` with `kill`.
pub fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

/// The standard error of a finished command, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The standard output of a finished command, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Writes `text` to the file `name` in `dir` and returns its path.
pub fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Waits for `child`, killing it after a minute: a command that ignores its signals or blocks
/// on an input fails the test instead of hanging it.
pub fn finish(mut child: Child) -> Output {
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("coopnav did not stop within a minute");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}
