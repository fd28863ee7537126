//! Running the coopnav binary from the command-line tests, and the files they hand it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant
#![allow(dead_code)]

/// Runs the coopnav binary with `args` and waits for it.
pub fn coopnav(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_coopnav"))
        .args(args)
        .output()
        .expect("run coopnav")
}

/// The standard error of a finished command, as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The standard output of a finished command, as text.
pub fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Writes `text` to the file `name` in `dir` and returns its path.
pub fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}
