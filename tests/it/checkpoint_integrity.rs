//! Checkpoints that nothing can corrupt, with the built binary: a changed digit is refused by
//! the checksum, a value no run writes is refused even under a valid checksum, SIGHUP saves
//! like SIGTERM, a run killed at once leaves a checkpoint to resume from, a periodic checkpoint
//! on a full disk still saves the archive, and the level cap is announced and recorded.

use crate::util::SmallScenario;
use crate::util::archives::{fnv1a, without_timing};
use crate::util::cli::{coopnav, finish, signal, spawn, stderr};
use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::model::archive_file::archive_from_toml_str;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The small optimizer scenario with `inner` candidates per level (11 levels).
fn scenario(dir: &Path, inner: usize) -> PathBuf {
    SmallScenario::new()
        .inner_iterations(inner)
        .write(dir, &format!("s{inner}.toml"))
}

/// Waits (at most a minute) until `ready` holds for the text of `path`.
fn wait_for_text(path: &Path, ready: impl Fn(&str) -> bool) {
    let t = Instant::now();
    while !std::fs::read_to_string(path).is_ok_and(|t| ready(&t)) {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{path:?} never became ready"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Whether a checkpoint's text holds a run's state (not a start-up checkpoint).
fn has_state(text: &str) -> bool {
    serde_json::from_str::<Value>(text).is_ok_and(|v| v["state"].is_object())
}

/// The checkpoint `v` as a file sealed with a valid checksum (docs/cluster.md: FNV-1a of the
/// text before the `checksum` key, closed by a brace): what a hand edit that recomputes the
/// checksum, or a faulty writer, would leave.
fn sealed(v: &Value) -> String {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("checksum");
    let content = serde_json::to_string(&v).unwrap();
    let open = content.strip_suffix('}').unwrap();
    format!(
        "{open},\"checksum\":\"fnv1a64:{:016x}\"}}",
        fnv1a(content.as_bytes())
    )
}

/// `text` with the last digit of the first number after `key` changed (to the next digit).
fn flip_digit_after(text: &str, key: &str) -> String {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("{key} not in the checkpoint"))
        + key.len();
    let start = at + text[at..].find(|c: char| c.is_ascii_digit()).unwrap();
    let len = text[start..]
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len() - start);
    let last = start + len - 1;
    let d = text.as_bytes()[last] - b'0';
    let mut bytes = text.as_bytes().to_vec();
    bytes[last] = b'0' + (d + 1) % 10;
    String::from_utf8(bytes).unwrap()
}

/// Resumes from checkpoint `path` and checks the refusal: exit 2, one line naming the file
/// and containing `expected`, the checkpoint and the archive `out` untouched.
fn refused(path: &Path, out: &Path, expected: &str) {
    let (before, out_before) = (std::fs::read(path).unwrap(), std::fs::read(out).ok());
    let o = coopnav(&["run", "--resume", s(path), "--out", s(out), "--force"]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{expected}: {msg}");
    assert!(msg.contains(s(path)), "{msg}");
    assert!(msg.contains(expected), "{expected}: {msg}");
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert_eq!(
        std::fs::read(path).unwrap(),
        before,
        "the checkpoint was touched"
    );
    assert_eq!(
        std::fs::read(out).ok(),
        out_before,
        "the archive was touched"
    );
}

/// A finished three-chain run of the small scenario in `dir`: its checkpoint and archive.
fn finished_run(dir: &Path) -> (PathBuf, PathBuf) {
    let sc = scenario(dir, 20);
    let (ck, out) = (dir.join("ck.json"), dir.join("a.toml"));
    let o = coopnav(&[
        "run",
        "--scenario",
        s(&sc),
        "--chains",
        "3",
        "--checkpoint",
        s(&ck),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (ck, out)
}

#[test]
fn a_checkpoint_with_one_digit_changed_is_refused_as_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let text = std::fs::read_to_string(&ck).unwrap();
    // A random stream's position, a gene of an archive member, the temperature.
    for key in [
        "\"stream\":2,\"word_pos\":",
        "\"archive\":[[",
        "\"temperature\":",
    ] {
        let damaged = dir.path().join("damaged.json");
        std::fs::write(&damaged, flip_digit_after(&text, key)).unwrap();
        refused(&damaged, &out, "the checkpoint is damaged");
    }
    // Undamaged, it resumes.
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// An edit of a checkpoint's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

#[test]
fn values_no_run_writes_are_refused_under_a_valid_checksum() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    // The sealing of this test is the file's: the unedited state resealed resumes.
    let same = dir.path().join("same.json");
    std::fs::write(&same, sealed(&v)).unwrap();
    let o = coopnav(&["run", "--resume", s(&same), "--out", s(&out), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 10 · 0.8³ as the run multiplies it: the temperature of level 3.
    let t3 = 10.0f64 * 0.8 * 0.8 * 0.8;
    let cases: [(&str, Edit); 7] = [
        (
            "`state.temperature` is -1",
            Box::new(|v| v["state"]["temperature"] = (-1.0).into()),
        ),
        (
            "`state.temperature` is 0",
            Box::new(|v| v["state"]["temperature"] = 0.0.into()),
        ),
        (
            "`state.temperature` is 0.86, not the temperature of level 11",
            Box::new(|v| v["state"]["temperature"] = 0.86.into()),
        ),
        (
            "`state.level` is 100000, beyond the schedule's 11 levels",
            Box::new(|v| v["state"]["level"] = 100000.into()),
        ),
        (
            "`state.finished` is true at level 3 of 11",
            Box::new(move |v| {
                v["state"]["level"] = 3.into();
                v["state"]["temperature"] = t3.into();
            }),
        ),
        (
            "`seed` (4) is not the seed of its random streams (`state.chains[0].rng`)",
            Box::new(|v| v["seed"] = 4.into()),
        ),
        (
            "`elapsed_s` is 1e308",
            Box::new(|v| v["elapsed_s"] = 1e308.into()),
        ),
    ];
    for (expected, edit) in cases {
        let mut edited = v.clone();
        edit(&mut edited);
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, sealed(&edited)).unwrap();
        refused(&bad, &out, expected);
    }
    // A start-up checkpoint (no state) with an impossible time.
    let mut startup = v.clone();
    startup["state"] = Value::Null;
    startup["elapsed_s"] = 1e308.into();
    let bad = dir.path().join("startup.json");
    std::fs::write(&bad, sealed(&startup)).unwrap();
    refused(&bad, &out, "`elapsed_s` is 1e308, not a run's time");
}

#[test]
fn a_checkpoint_of_an_older_build_resumes_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (ck, out) = finished_run(dir.path());
    let whole = std::fs::read_to_string(&out).unwrap();
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("checksum");
    v["version"] = 1.into();
    std::fs::write(&ck, serde_json::to_string(&v).unwrap()).unwrap();
    let o = coopnav(&["run", "--resume", s(&ck)]);
    let msg = stderr(&o);
    assert!(o.status.success(), "{msg}");
    assert!(
        msg.contains("an older coopnav (version 1, without a checksum)"),
        "{msg}"
    );
    let timing = |t: &str| -> String {
        t.lines()
            .filter(|l| !l.starts_with("elapsed_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        timing(&std::fs::read_to_string(&out).unwrap()),
        timing(&whole)
    );
}

#[test]
fn a_checkpoint_period_beyond_any_run_is_taken_as_never() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 20);
    let (ck, out) = (dir.path().join("c.json"), dir.path().join("a.toml"));
    let o = coopnav(&[
        "run",
        "--scenario",
        s(&sc),
        "--checkpoint",
        s(&ck),
        "--checkpoint-every",
        "1e20",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(has_state(&std::fs::read_to_string(&ck).unwrap()));
}

/// The uninterrupted run of `sc` (release-speed levels of 0.2 s) into `dir/whole.toml`.
fn uninterrupted(dir: &Path, sc: &Path) -> PathBuf {
    let whole = dir.join("whole.toml");
    let o = coopnav(&["run", "--scenario", s(sc), "--out", s(&whole)]);
    assert!(o.status.success(), "{}", stderr(&o));
    whole
}

#[test]
fn sighup_saves_and_exits_129_like_sigterm_and_the_run_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 20000);
    let whole = uninterrupted(dir.path(), &sc);
    let (ck, out) = (dir.path().join("h.json"), dir.path().join("h.toml"));
    let child = spawn(&[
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
    wait_for_text(&ck, has_state);
    signal(&child, "HUP");
    let o = finish(child);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(129), "{msg}");
    assert!(msg.contains("interrupted by SIGHUP"), "{msg}");
    assert!(msg.contains(&format!("continue with `coopnav run --resume {}`", s(&ck))));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("complete = false")
    );
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(without_timing(&out), without_timing(&whole));
}

#[test]
fn a_run_killed_at_once_leaves_a_checkpoint_that_resumes_to_the_uninterrupted_archive() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 20000);
    let whole = uninterrupted(dir.path(), &sc);
    for sig in ["KILL", "TERM"] {
        let (ck, out) = (
            dir.path().join(format!("{sig}.json")),
            dir.path().join(format!("{sig}.toml")),
        );
        // The default period (300 s) is far beyond the time the run is given.
        let child = spawn(&[
            "run",
            "--scenario",
            s(&sc),
            "--out",
            s(&out),
            "--checkpoint",
            s(&ck),
        ]);
        let first = Mutex::new(String::new());
        wait_for_text(&ck, |t| {
            *first.lock().unwrap() = t.to_string();
            !t.is_empty()
        });
        signal(&child, sig);
        let o = finish(child);
        assert_ne!(
            o.status.code(),
            Some(0),
            "{sig}: the run ended before the signal"
        );
        // The first text of the file is a whole checkpoint of the start-up (no state), not
        // the final one of a run that ended.
        let v: Value = serde_json::from_str(&first.into_inner().unwrap()).unwrap();
        assert_eq!(v["format"], "coopnav-checkpoint", "{sig}");
        assert!(v["state"].is_null(), "{sig}: {v}");
        let o = coopnav(&["run", "--resume", s(&ck)]);
        assert!(o.status.success(), "{sig}: {}", stderr(&o));
        assert_eq!(without_timing(&out), without_timing(&whole), "{sig}");
    }
}

/// A tmpfs mounted for the test, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// A tmpfs of `size` at `dir/mnt`, where the platform lets us mount one (root on Linux).
    fn mount(dir: &Path, size: &str) -> Option<Tmpfs> {
        let mnt = dir.join("mnt");
        std::fs::create_dir(&mnt).unwrap();
        let opts = format!("size={size}");
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &opts, "tmpfs", s(&mnt)])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|st| st.success());
        mounted.then_some(Tmpfs(mnt))
    }

    /// Writes a file until the file system is full.
    fn fill(&self) {
        let f = std::fs::File::create(self.0.join("fill")).unwrap();
        let mut w = std::io::BufWriter::new(f);
        while std::io::Write::write_all(&mut w, &[0u8; 4096]).is_ok() {}
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_periodic_checkpoint_on_a_full_disk_saves_the_archive_before_it_stops() {
    let dir = tempfile::tempdir().unwrap();
    let Some(disk) = Tmpfs::mount(dir.path(), "256k") else {
        eprintln!("cannot mount a tmpfs here; full-disk checkpoint check not run");
        return;
    };
    let sc = scenario(dir.path(), 20000);
    let scen = Scenario::load(&sc).unwrap();
    let (ck, out) = (disk.0.join("c.json"), dir.path().join("a.toml"));
    let child = spawn(&[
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
    wait_for_text(&ck, has_state);
    disk.fill();
    let o = finish(child);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("No space left on device"), "{msg}");
    assert!(
        msg.contains(&format!("marked incomplete) is in {}", s(&out))),
        "{msg}"
    );
    // The checkpoint that could not be written was rescued, whole.
    let rescued = msg
        .split("the checkpoint was saved to ")
        .nth(1)
        .and_then(|r| r.split(" instead").next())
        .map(PathBuf::from)
        .unwrap_or_else(|| panic!("{msg}"));
    assert!(has_state(&std::fs::read_to_string(&rescued).unwrap()));
    std::fs::remove_file(&rescued).unwrap();
    // The archive so far: whole, incomplete, every point true.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("complete = false"), "{text}");
    let archive = archive_from_toml_str(&text, "a.toml", &scen).unwrap();
    assert!(!archive.solutions.is_empty());
    let mut ev = Evaluator::new(&scen);
    for x in &archive.solutions {
        let e = ev.evaluate(&x.design);
        assert!(e.feasible());
        let p = [
            x.sensor_cost,
            x.communication_cost,
            x.computation_complexity,
        ];
        assert_eq!(e.objectives(), p);
    }
}

#[test]
fn a_schedule_cut_by_the_level_cap_is_announced_and_its_archive_is_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    // From 10 to 1 at cooling 1 - 1e-6: about 2.3 million levels, past the cap of a million.
    let cooling = 0.999999f64;
    let sc = SmallScenario::new()
        .replace("cooling = 0.8", &format!("cooling = {cooling}"))
        .inner_iterations(1)
        .write(dir.path(), "capped.toml");
    let (ck, out) = (dir.path().join("c.json"), dir.path().join("a.toml"));
    let child = spawn(&[
        "run",
        "--scenario",
        s(&sc),
        "--chains",
        "1",
        "--out",
        s(&out),
        "--checkpoint",
        s(&ck),
        "--checkpoint-every",
        "0.05",
    ]);
    wait_for_text(&ck, has_state);
    signal(&child, "TERM");
    let o = finish(child);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(143), "{msg}");
    assert!(
        msg.contains("takes more than 1000000 levels; the run stops at 1000000"),
        "{msg}"
    );
    // The run moved on to its last level (the temperature as the run multiplies it): one
    // step ends the schedule at the cap.
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    let last = 999_999;
    let t = (0..last).fold(10.0f64, |t, _| t * cooling);
    v["state"]["level"] = last.into();
    v["state"]["round"] = 0.into();
    v["state"]["temperature"] = t.into();
    std::fs::write(&ck, sealed(&v)).unwrap();
    let o = coopnav(&["run", "--resume", s(&ck), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["complete"], false);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("complete = false"), "{text}");
    let state: Value = serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    assert_eq!(state["state"]["finished"], true);
    assert_eq!(state["state"]["level"], 1_000_000);
}
