//! Inputs and destinations named in hostile ways, with the built binary: inputs that never end
//! (named pipes, devices), directories, empty files and files past the size limit are refused
//! at once; `--out` and `--checkpoint` are compared as files, not as spellings; legal long
//! names work; `plot --out` refuses a file.

use crate::util::SMALL;
use crate::util::cli::{BIN, coopnav, finish, stderr};
use std::path::Path;
use std::process::{Command, Output, Stdio};

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper-3uav.toml");
const DESIGN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/paper-ld.toml");

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs coopnav with `args` in `dir`, killed after a minute: a command blocked on an input
/// fails the test instead of hanging it.
fn bounded(dir: &Path, args: &[&str]) -> Output {
    let child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    finish(child)
}

/// Asserts that `o` is a refusal in one line (exit 2) saying `expected`.
fn refused(o: &Output, expected: &str) {
    let msg = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains(expected), "{msg}");
    assert_eq!(msg.lines().count(), 1, "{msg}");
}

#[test]
fn inputs_that_are_not_regular_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("ff");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let archive = d.join("a.toml");
    assert!(
        coopnav(&["run", "--scenario", SMALL, "--out", s(&archive)])
            .status
            .success()
    );
    let pipe = "ff: a named pipe, not a regular file";
    let dirname = s(d);
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["merge", "ff", s(&archive), "--out", "m.toml"],
            pipe.into(),
        ),
        (vec!["run", "--resume", "ff"], pipe.into()),
        (vec!["run", "--scenario", "ff"], pipe.into()),
        (
            vec!["evaluate", "--scenario", "ff", "--design", DESIGN],
            pipe.into(),
        ),
        (
            vec!["evaluate", "--scenario", PAPER, "--design", "ff"],
            pipe.into(),
        ),
        (vec!["plot", "--archive", "ff", "--out", "svg"], pipe.into()),
        (vec!["tui", "--scenario", "ff"], pipe.into()),
        (
            vec!["tui", "--scenario", SMALL, "--archive", "ff"],
            pipe.into(),
        ),
        (
            vec!["merge", "/dev/zero", "--out", "m.toml"],
            "/dev/zero: a device, not a regular file".into(),
        ),
        (
            vec!["merge", "/dev/null", "--out", "m.toml"],
            "/dev/null: a device, not a regular file".into(),
        ),
        (
            vec!["evaluate", "--scenario", dirname, "--design", DESIGN],
            format!("{dirname}: a directory, not a regular file"),
        ),
    ];
    for (args, expected) in cases {
        refused(&bounded(d, &args), &expected);
    }
    // Nothing was written or left behind.
    let mut names: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["a.toml", "ff"]);
}

#[test]
fn an_input_past_the_size_limit_is_refused_unread() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    // Sparse: no disk space, and refused on its length before a byte is read.
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(coopnav::files::MAX_INPUT_BYTES + 1).unwrap();
    let o = bounded(dir.path(), &["merge", s(&big), "--out", "m.toml"]);
    refused(
        &o,
        &format!(
            "big.toml: the file is larger than {} bytes",
            coopnav::files::MAX_INPUT_BYTES
        ),
    );
}

#[test]
fn merge_refuses_empty_files_and_files_that_are_not_archives() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = d.join("a.toml");
    assert!(
        coopnav(&["run", "--scenario", SMALL, "--out", s(&good)])
            .status
            .success()
    );
    let cases = [
        (
            "empty.toml",
            "",
            "empty.toml is empty (0 bytes): the placeholder of a run",
        ),
        ("blank.toml", "\n  \n", "blank.toml: not an archive file"),
        ("other.toml", "x = 1\n", "other.toml: not an archive file"),
    ];
    for (name, text, expected) in cases {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        let m = d.join("m.toml");
        let o = coopnav(&[
            "merge",
            s(&good),
            s(&p),
            "--scenario",
            SMALL,
            "--out",
            s(&m),
        ]);
        refused(&o, expected);
        assert!(!m.exists());
    }
}

#[test]
fn the_archive_and_the_checkpoint_are_compared_as_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().canonicalize().unwrap();
    let same = "the checkpoint and the archive are the same file";
    let run = |out: &str, ck: &str, force: bool| {
        let mut args = vec!["run", "--scenario", SMALL, "--out", out, "--checkpoint", ck];
        if force {
            args.push("--force");
        }
        bounded(&d, &args)
    };
    let abs = d.join("z.toml");
    std::os::unix::fs::symlink("z.toml", d.join("link.toml")).unwrap();
    for (ck, force) in [("./z.toml", false), (s(&abs), false), ("link.toml", false)] {
        refused(&run("z.toml", ck, force), same);
        assert!(!abs.exists(), "{ck}");
    }
    // Existing files: a hard link, and the same file through a symlink, with --force.
    std::fs::write(&abs, "kept\n").unwrap();
    std::fs::hard_link(&abs, d.join("hard.toml")).unwrap();
    for ck in ["hard.toml", "link.toml", "./z.toml"] {
        refused(&run("z.toml", ck, true), same);
    }
    assert_eq!(std::fs::read_to_string(&abs).unwrap(), "kept\n");
}

#[test]
fn a_legal_long_name_can_be_written() {
    let dir = tempfile::tempdir().unwrap();
    // 245 bytes, under the 255-byte limit of a name; `.NAME.tmp-PID` would pass it.
    let name = format!("{}.toml", "a".repeat(240));
    let ck = format!("{}.ckpt", "b".repeat(240));
    let o = bounded(
        dir.path(),
        &[
            "run",
            "--scenario",
            SMALL,
            "--out",
            &name,
            "--checkpoint",
            &ck,
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join(&name)).unwrap();
    assert!(text.contains("[[solution]]"));
    let mut names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, [name, ck]);
}

#[test]
fn plot_refuses_an_existing_file_as_its_directory() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("a.toml");
    assert!(
        coopnav(&["run", "--scenario", SMALL, "--out", s(&archive)])
            .status
            .success()
    );
    let file = dir.path().join("plots");
    std::fs::write(&file, "mine\n").unwrap();
    let o = coopnav(&[
        "plot",
        "--archive",
        s(&archive),
        "--scenario",
        SMALL,
        "--out",
        s(&file),
    ]);
    refused(&o, "not a directory");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine\n");
}
