//! `coopnav run` under real signals and contended destinations, with the built binary:
//! SIGINT/SIGTERM save an incomplete but whole archive and exit 130/143; a destination is
//! claimed before the run, so a second run on it, a device or a directory is refused at once.

use crate::util::cli::{BIN, finish, signal, spawn};
use crate::util::{SMALL, SmallScenario};

use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::model::archive_file::archive_from_toml_str;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The small optimizer scenario with a schedule long enough to be interrupted (minutes).
fn long_scenario(dir: &Path) -> PathBuf {
    SmallScenario::new()
        .inner_iterations(200000)
        .write(dir, "long.toml")
}

/// The scenario of [`SmallScenario::slow_start`] in `dir`.
fn slow_check_scenario(dir: &Path) -> PathBuf {
    SmallScenario::new().slow_start().write(dir, "slow.toml")
}

/// Waits until `path` exists (the run has claimed it, so its signal handlers are installed).
fn wait_for(path: &Path) {
    let t = Instant::now();
    while !path.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{path:?} never appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn sigint_and_sigterm_save_a_whole_incomplete_archive() {
    let dir = tempfile::tempdir().unwrap();
    let sc = long_scenario(dir.path());
    let scenario = Scenario::load(&sc).unwrap();
    for (sig, code) in [("TERM", 143), ("INT", 130)] {
        // The signal comes 300 ms after the run has claimed its destination. On a loaded
        // machine the run may still be in its start-up then, with an empty archive: that
        // archive is checked too, and the run is repeated with twice the wait, until one
        // holds solutions to check.
        let mut wait = Duration::from_millis(300);
        while interrupted_run_saves_its_archive(&sc, &scenario, sig, code, wait) == 0 {
            wait *= 2;
            assert!(
                wait <= Duration::from_secs(20),
                "SIG{sig}: no run held a solution when interrupted"
            );
        }
    }
}

/// Runs `sc`, sends `sig` `wait` after the destination is claimed, checks the exit `code` and
/// the whole, incomplete archive saved, and returns its number of solutions.
fn interrupted_run_saves_its_archive(
    sc: &Path,
    scenario: &Scenario,
    sig: &str,
    code: i32,
    wait: Duration,
) -> usize {
    let outdir = tempfile::tempdir().unwrap();
    let out = outdir.path().join("a.toml");
    let child = spawn(&[
        "run",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    wait_for(&out);
    std::thread::sleep(wait);
    signal(&child, sig);
    let o = finish(child);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{stderr}");
    assert!(
        stderr.contains(&format!("interrupted by SIG{sig}")),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["complete"], false);
    // Only the archive is left: no temporary file.
    assert_eq!(names(outdir.path()), vec!["a.toml"]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("complete = false"), "{text}");
    let archive = archive_from_toml_str(&text, "a.toml", scenario).unwrap();
    assert_eq!(
        archive.solutions.len() as u64,
        v["archive_size"].as_u64().unwrap()
    );
    // The saved points are true: feasible, with the evaluator's objective values.
    let mut ev = Evaluator::new(scenario);
    for s in &archive.solutions {
        let e = ev.evaluate(&s.design);
        assert!(e.feasible());
        assert_eq!(
            e.objectives(),
            [
                s.sensor_cost,
                s.communication_cost,
                s.computation_complexity
            ]
        );
    }
    archive.solutions.len()
}

#[test]
fn a_signal_during_the_check_of_the_richest_design_still_saves_an_incomplete_archive() {
    let dir = tempfile::tempdir().unwrap();
    let sc = slow_check_scenario(dir.path());
    let outdir = tempfile::tempdir().unwrap();
    let out = outdir.path().join("a.toml");
    let ckpt = outdir.path().join("a.ckpt");
    let (out_s, ckpt_s) = (out.to_str().unwrap(), ckpt.to_str().unwrap());
    let child = spawn(&[
        "run",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        out_s,
        "--checkpoint",
        ckpt_s,
    ]);
    // The destinations are claimed just before the check starts (it takes seconds).
    wait_for(&ckpt);
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "INT");
    let o = finish(child);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted by SIGINT"), "{stderr}");
    // What any stopped run leaves: a whole, incomplete archive and a checkpoint to resume.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.parse::<toml::Table>().is_ok(), "{text}");
    assert!(text.contains("complete = false"), "{text}");
    let checkpoint = std::fs::read_to_string(&ckpt).unwrap();
    assert!(checkpoint.contains("coopnav-checkpoint"), "{checkpoint}");
    assert_eq!(names(outdir.path()), vec!["a.ckpt", "a.toml"]);
}

#[test]
fn a_second_run_on_the_same_destination_is_refused_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sc = long_scenario(dir.path());
    let out = dir.path().join("a.toml");
    let (sc_s, out_s) = (sc.to_str().unwrap(), out.to_str().unwrap());
    let first = spawn(&["run", "--scenario", sc_s, "--out", out_s]);
    wait_for(&out);
    // With or without --force: the claimed file (still the first run's empty placeholder,
    // which an abandoned one would not be) is locked by the first run.
    for extra in [None, Some("--force")] {
        let second = Command::new(BIN)
            .args(["run", "--scenario", sc_s, "--out", out_s])
            .args(extra)
            .output()
            .unwrap();
        let msg = String::from_utf8_lossy(&second.stderr);
        assert_eq!(second.status.code(), Some(2), "{msg}");
        assert!(
            msg.contains("being written by another coopnav process"),
            "{msg}"
        );
        // Refused before running: no summary was printed.
        assert!(second.stdout.is_empty());
    }
    signal(&first, "TERM");
    let o = finish(first);
    assert_eq!(o.status.code(), Some(143));
    // The first run's archive is whole (it may have no solutions yet: stopped in start-up).
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.parse::<toml::Table>().is_ok(), "{text}");
    assert!(text.contains("complete = false"), "{text}");
    assert_eq!(names(dir.path()), vec!["a.toml", "long.toml"]);
}

#[test]
fn non_regular_and_unwritable_destinations_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let sc = long_scenario(dir.path());
    let sc_s = sc.to_str().unwrap();
    let cases = [
        ("/dev/full", "is a device, not a regular file"),
        (dir.path().to_str().unwrap(), "is a directory"),
        (
            &format!("{}/newdir/", dir.path().display()),
            "directory name",
        ),
        (
            &format!("{}/missing/a.toml", dir.path().display()),
            "does not exist",
        ),
    ];
    for (out, expected) in cases {
        // The long schedule would take minutes: a quick exit shows the check came first.
        let o = finish(spawn(&["run", "--scenario", sc_s, "--out", out, "--force"]));
        let msg = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{out}: {msg}");
        assert!(msg.contains(expected), "{out}: {msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
    assert_eq!(names(dir.path()), vec!["long.toml"]);
    // A dangling symlink is refused even with --force; its target is not created.
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink(dir.path().join("gone/x.toml"), &link).unwrap();
    let o = finish(spawn(&[
        "run",
        "--scenario",
        sc_s,
        "--out",
        link.to_str().unwrap(),
        "--force",
    ]));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a symlink to"));
}

#[test]
fn plot_leaves_no_file_behind_when_it_cannot_write() {
    let dir = tempfile::tempdir().unwrap();
    let sc = SMALL;
    let archive = dir.path().join("a.toml");
    let o = Command::new(BIN)
        .args(["run", "--scenario", sc, "--out", archive.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    // An SVG path taken by a directory: the write fails, and nothing half-written remains.
    let out = dir.path().join("svg");
    std::fs::create_dir_all(out.join("weighted-cost-comm.svg")).unwrap();
    let o = Command::new(BIN)
        .args([
            "plot",
            "--archive",
            archive.to_str().unwrap(),
            "--scenario",
            sc,
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(names(&out), vec!["weighted-cost-comm.svg"]);
}

/// A mounted tmpfs, unmounted on drop.
struct Tmpfs(PathBuf);

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_found_before_the_run() {
    // A tiny, full filesystem where the platform lets us mount one (root on Linux); elsewhere
    // the same code path is covered by the unit tests of `files` and `run`.
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=64k",
            "tmpfs",
            mnt.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("cannot mount a tmpfs here; full-disk CLI check not run");
        return;
    }
    let _guard = Tmpfs(mnt.clone());
    let fill = std::fs::File::create(mnt.join("fill")).unwrap();
    let mut w = std::io::BufWriter::new(fill);
    while std::io::Write::write_all(&mut w, &[0u8; 4096]).is_ok() {}
    drop(w);
    std::fs::write(mnt.join("old.toml"), "").ok();
    let sc = long_scenario(dir.path());
    let out = mnt.join("a.toml");
    let o = finish(spawn(&[
        "run",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("No space left on device"), "{msg}");
    assert!(!out.exists());
    assert!(!names(&mnt).iter().any(|n| n.contains(".tmp-")));
}
