//! The files a resumed run touches, with the built binary: it writes the archive recorded in
//! its checkpoint only when that file is the run's own (or with `--force`), finds its files by
//! the absolute paths the checkpoint records from whatever directory it is resumed in, and
//! tells the empty placeholders a killed run leaves from truncated checkpoints and archives.

use crate::util::cli::{BIN, coopnav, finish, signal, spawn_quiet, stderr};
use crate::util::{SMALL, SmallScenario};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs coopnav with `args` in the directory `dir`.
fn coopnav_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// A run of the small scenario (`inner` candidates per level) stopped by SIGTERM once its
/// checkpoint has been written: its incomplete checkpoint and archive in `dir`.
fn interrupted_run(dir: &Path, inner: usize) -> (PathBuf, PathBuf) {
    let sc = SmallScenario::new()
        .inner_iterations(inner)
        .write(dir, "s.toml");
    let (out, ck) = (dir.join("q.toml"), dir.join("q.ckpt"));
    let child = spawn_quiet(&[
        "run",
        "--scenario",
        s(&sc),
        "--out",
        s(&out),
        "--checkpoint",
        s(&ck),
        "--checkpoint-every",
        "0.05",
    ]);
    let t = Instant::now();
    while std::fs::metadata(&ck).map_or(true, |m| m.len() == 0) {
        assert!(t.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(&child, "TERM");
    let o = finish(child);
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("complete = false"), "{text}");
    (out, ck)
}

#[test]
fn a_resume_replaces_only_the_runs_own_incomplete_archive() {
    let dir = tempfile::tempdir().unwrap();
    // About 0.2 s per level of 11: stopped early, the resume would take seconds to finish.
    let (out, ck) = interrupted_run(dir.path(), 20000);
    let own = std::fs::read_to_string(&out).unwrap();
    let seed = |text: &str| {
        let t: toml::Table = text.parse().unwrap();
        t["run"]["seed"].as_integer().unwrap()
    };
    // Complete archives of the same scenario (the fingerprint ignores [optimizer]): one with
    // another seed, one with this run's seed.
    let complete = |extra: &[&str], name: &str| {
        let p = dir.path().join(name);
        let mut args = vec!["run", "--scenario", SMALL, "--out", s(&p)];
        args.extend_from_slice(extra);
        assert!(coopnav(&args).status.success());
        std::fs::read_to_string(p).unwrap()
    };
    let other_seed = complete(&["--seed", "99"], "other.toml");
    let same_seed = complete(&[], "same.toml");
    assert_eq!(seed(&same_seed), seed(&own));
    let cases = [
        ("by hand\n".to_string(), "not a coopnav archive"),
        ("x = 1\n".to_string(), "no [run] table"),
        (other_seed, "an archive of another run (seed 99"),
        (
            same_seed,
            "a complete archive, but this run is not finished",
        ),
    ];
    for (text, expected) in cases {
        std::fs::write(&out, &text).unwrap();
        let o = finish(spawn_quiet(&["run", "--resume", s(&ck)]));
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{msg}");
        assert!(msg.contains(expected), "{msg}");
        assert!(msg.contains(s(&out)) && msg.contains("--force"), "{msg}");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    }
    // With --force the file is replaced, and so is the run's own incomplete archive without.
    std::fs::write(&out, "by hand\n").unwrap();
    let o = coopnav(&["run", "--resume", s(&ck), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("complete = true")
    );
    let again = dir.path().join("again");
    std::fs::create_dir(&again).unwrap();
    let (out, ck) = interrupted_run(&again, 20000);
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("complete = true")
    );
}

#[test]
fn a_resume_from_another_directory_uses_the_runs_own_files() {
    let dir = tempfile::tempdir().unwrap();
    let top = dir.path().canonicalize().unwrap();
    std::fs::copy(SMALL, top.join("s.toml")).unwrap();
    let o = coopnav_in(
        &top,
        &[
            "run",
            "--scenario",
            "s.toml",
            "--out",
            "q.toml",
            "--checkpoint",
            "q.ckpt",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(top.join("q.ckpt")).unwrap()).unwrap();
    assert_eq!(ck["scenario_path"], s(&top.join("s.toml")));
    assert_eq!(ck["out"], s(&top.join("q.toml")));
    // Elsewhere, files with the run's relative names: an unrelated scenario and archive.
    let sub = top.join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(sub.join("s.toml"), "name = \"unrelated\"\n").unwrap();
    std::fs::write(sub.join("q.toml"), "mine\n").unwrap();
    // Gone from its place, the run's archive must be written there again.
    std::fs::remove_file(top.join("q.toml")).unwrap();
    let o = coopnav_in(&sub, &["run", "--resume", "../q.ckpt"]);
    let msg = stderr(&o);
    assert!(o.status.success(), "{msg}");
    assert!(
        msg.contains(&format!(
            "the archive goes to {}",
            top.join("q.toml").display()
        )),
        "{msg}"
    );
    assert_eq!(
        std::fs::read_to_string(sub.join("q.toml")).unwrap(),
        "mine\n"
    );
    assert!(
        std::fs::read_to_string(top.join("q.toml"))
            .unwrap()
            .contains("complete = true")
    );
}

#[test]
fn empty_placeholders_of_a_dead_run_are_not_taken_for_files() {
    let dir = tempfile::tempdir().unwrap();
    let (out, ck) = (dir.path().join("r.toml"), dir.path().join("r.ckpt"));
    // What a run killed before its first write leaves: both files empty and unlocked.
    File::create(&out).unwrap();
    File::create(&ck).unwrap();
    let o = coopnav(&["run", "--resume", s(&ck)]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("is empty: the placeholder of a run that died"),
        "{msg}"
    );
    assert!(!msg.contains("truncated"), "{msg}");
    let o = coopnav(&[
        "merge",
        s(&out),
        "--scenario",
        SMALL,
        "--out",
        s(&dir.path().join("m")),
    ]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains(&format!("{} is empty (0 bytes): the placeholder", s(&out))),
        "{msg}"
    );
    // A fresh start replaces them without --force: they hold nothing.
    let fresh = [
        "run",
        "--scenario",
        SMALL,
        "--out",
        s(&out),
        "--checkpoint",
        s(&ck),
    ];
    let o = coopnav(&fresh);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("[[solution]]")
    );
    assert!(std::fs::metadata(&ck).unwrap().len() > 0);
    // A placeholder that a live process holds is busy, not abandoned.
    let held = dir.path().join("held.ckpt");
    let lock = File::create(&held).unwrap();
    lock.try_lock().unwrap();
    let o = coopnav(&["run", "--resume", s(&held)]);
    assert!(
        stderr(&o).contains("held by a coopnav run"),
        "{}",
        stderr(&o)
    );
    let o = coopnav(&["run", "--scenario", SMALL, "--checkpoint", s(&held)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("being written by another coopnav process"));
}

#[test]
fn a_resume_from_another_directory_reads_the_path_files_beside_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let top = dir.path().canonicalize().unwrap();
    SmallScenario::new()
        .replace("state = [4.0, 0.0, 0.0, 3.0, 1.0, 0.5]", "path = \"b.csv\"")
        .write(&top, "s.toml");
    std::fs::write(top.join("b.csv"), "t,x,y\n0,4,3\n3,6,6\n6,4,12\n").unwrap();
    let o = coopnav_in(
        &top,
        &[
            "run",
            "--scenario",
            "s.toml",
            "--out",
            "q.toml",
            "--checkpoint",
            "q.ckpt",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read_to_string(top.join("q.toml")).unwrap();
    // Elsewhere, a path file of the same name with other points must not be read.
    let sub = top.join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(sub.join("b.csv"), "t,x,y\n0,0,0\n6,1,1\n").unwrap();
    let o = coopnav_in(&sub, &["run", "--resume", "../q.ckpt"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = std::fs::read_to_string(top.join("q.toml")).unwrap();
    let timeless = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with("elapsed_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(timeless(&again), timeless(&whole));
    // A path file changed beside the scenario is named, not taken for damage alone.
    std::fs::write(top.join("b.csv"), "t,x,y\n0,4,3\n6,4,9\n").unwrap();
    let o = coopnav_in(&sub, &["run", "--resume", "../q.ckpt"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("an agent's `path`"), "{}", stderr(&o));
}
