//! `run --from ARCHIVE` with the built binary (docs/spec.md#starting-from-an-archive): the
//! archive's designs seed the run and are re-evaluated, so the run's front weakly dominates
//! that archive's true front and holds no stored value that is not the evaluator's; an archive
//! of another scenario or a bad file is refused naming it; the run is the same on one thread
//! and on two; a checkpoint of such a run resumes to the uninterrupted run's archive.

use crate::util::SMALL;
use crate::util::archives::{fnv1a, without_timing};
use crate::util::cli::{coopnav, finish, signal, spawn_quiet, stderr};
use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::model::archive_file::archive_from_toml_str;
use coopnav::optimize::checkpoint::Checkpoint;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `coopnav run` on the small scenario with `args`, writing `out`; panics unless it
/// succeeds.
fn run(out: &Path, args: &[&str]) {
    let mut all = vec!["run", "--scenario", SMALL, "--out", s(out), "--force"];
    all.extend_from_slice(args);
    let o = coopnav(&all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

/// The front of the small scenario's seeds 1 to 3, merged (re-evaluated) into `dir/front.toml`.
fn merged_front(dir: &Path) -> PathBuf {
    let mut inputs = Vec::new();
    for seed in ["1", "2", "3"] {
        let p = dir.join(format!("seed{seed}.toml"));
        run(&p, &["--seed", seed]);
        inputs.push(p);
    }
    let front = dir.join("front.toml");
    let mut args = vec!["merge", "--scenario", SMALL, "--out", s(&front), "--force"];
    args.extend(inputs.iter().map(|p| s(p)));
    let o = coopnav(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    front
}

/// The objective vectors stored in archive file `path`, with their designs' objectives as
/// the evaluator computes them now.
fn stored_and_true(path: &Path) -> Vec<([f64; 3], [f64; 3])> {
    let scenario = Scenario::load(Path::new(SMALL)).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let archive = archive_from_toml_str(&text, s(path), &scenario).unwrap();
    let mut evaluator = Evaluator::new(&scenario);
    archive
        .solutions
        .iter()
        .map(|x| (x.objectives(), evaluator.evaluate(&x.design).objectives()))
        .collect()
}

/// `a` is no worse than `b` in every objective (within a relative 1e-9).
fn weakly_dominates(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (0..3).all(|k| a[k] <= b[k] + 1e-9 * b[k].abs().max(1.0))
}

/// Every point of `front` is weakly dominated by one of `by`.
fn covers(by: &[[f64; 3]], front: &[[f64; 3]]) -> bool {
    front
        .iter()
        .all(|p| by.iter().any(|q| weakly_dominates(q, p)))
}

/// The value of key `key` in the `[run]` table of archive file `path`.
fn run_key(path: &Path, key: &str) -> Option<toml::Value> {
    let t: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    t["run"].get(key).cloned()
}

#[test]
fn a_run_from_a_tampered_front_re_evaluates_it_and_keeps_its_true_points() {
    let dir = tempfile::tempdir().unwrap();
    let front = merged_front(dir.path());
    let truth: Vec<[f64; 3]> = stored_and_true(&front).iter().map(|p| p.1).collect();
    // A hand edit: the first solution claims a sensor cost of 0, which no design has.
    let text = std::fs::read_to_string(&front).unwrap();
    let (head, tail) = text.split_once("sensor_cost = ").unwrap();
    let (_, rest) = tail.split_once('\n').unwrap();
    let tampered_text = format!("{head}sensor_cost = 0.0\n{rest}");
    let tampered = dir.path().join("tampered.toml");
    std::fs::write(&tampered, &tampered_text).unwrap();

    // Not a vacuous check: a run of seed 4 alone does not reach the merged front.
    let alone = dir.path().join("alone.toml");
    run(&alone, &["--seed", "4"]);
    let alone_points: Vec<[f64; 3]> = stored_and_true(&alone).iter().map(|p| p.0).collect();
    assert!(
        !covers(&alone_points, &truth),
        "seed 4 alone finds the front"
    );

    let out = dir.path().join("from.toml");
    run(&out, &["--seed", "4", "--from", s(&tampered)]);
    let points = stored_and_true(&out);
    for (stored, evaluated) in &points {
        assert_eq!(stored, evaluated, "a stored value is not the evaluator's");
    }
    let stored: Vec<[f64; 3]> = points.iter().map(|p| p.0).collect();
    assert!(
        covers(&stored, &truth),
        "{stored:?} does not cover {truth:?}"
    );

    let text_of = |k: &str| run_key(&out, k).and_then(|v| v.as_str().map(str::to_string));
    assert_eq!(text_of("from").as_deref(), Some(s(&tampered)));
    assert_eq!(
        text_of("from_checksum"),
        Some(format!("fnv1a64:{:016x}", fnv1a(tampered_text.as_bytes())))
    );
    assert_eq!(text_of("from_fingerprint"), text_of("fingerprint"));
    let designs = run_key(&out, "from_designs").and_then(|v| v.as_integer());
    assert_eq!(designs, Some(truth.len() as i64));
    // A run without --from names no archive.
    assert_eq!(run_key(&alone, "from"), None);
}

#[test]
fn an_archive_of_another_scenario_or_a_bad_file_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.toml");
    run(&good, &["--seed", "1"]);
    let good_text = std::fs::read_to_string(&good).unwrap();
    let other = crate::util::SmallScenario::new()
        .replace("accel_noise = 0.01", "accel_noise = 0.02")
        .write(dir.path(), "other.toml");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let no_solutions = good_text.split("\n[[solution]]").next().unwrap();
    let cases = [
        (write("empty.toml", ""), "is empty"),
        (
            write("garbled.toml", "scenario = \"opt-2uav\"\n[run\n"),
            ":2:",
        ),
        (write("none.toml", no_solutions), "holds no solutions"),
        (
            write("scenario.toml", "name = \"x\"\n"),
            "not an archive file",
        ),
        (dir.path().join("missing.toml"), "missing.toml"),
    ];
    let out = dir.path().join("out.toml");
    let refused = |scenario: &Path, from: &Path, expected: &str| {
        let o = coopnav(&[
            "run",
            "--scenario",
            s(scenario),
            "--from",
            s(from),
            "--out",
            s(&out),
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{from:?}: {e}");
        assert!(e.contains(s(from)), "{from:?} not named: {e}");
        assert!(e.contains(expected), "{expected}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(!out.exists(), "{from:?}: the archive was claimed");
    };
    for (from, expected) in &cases {
        refused(Path::new(SMALL), from, expected);
    }
    refused(&other, &good, "made for another scenario");

    let ck = dir.path().join("q.ckpt");
    run(&dir.path().join("q.toml"), &["--checkpoint", s(&ck)]);
    let o = coopnav(&["run", "--resume", s(&ck), "--from", s(&good)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--from"), "{}", stderr(&o));
}

#[test]
fn a_run_from_an_archive_is_the_same_on_one_thread_and_on_two() {
    let dir = tempfile::tempdir().unwrap();
    let front = merged_front(dir.path());
    let archives: Vec<String> = ["1", "2"]
        .iter()
        .map(|threads| {
            let out = dir.path().join(format!("t{threads}.toml"));
            run(
                &out,
                &["--seed", "5", "--from", s(&front), "--threads", threads],
            );
            without_timing(&out)
        })
        .collect();
    assert_eq!(archives[0], archives[1]);
    assert!(archives[0].contains("from_designs"), "{}", archives[0]);
}

/// Waits (at most a minute) until the file at `path` is not empty.
fn wait_for_file(path: &Path) {
    let t = Instant::now();
    while std::fs::metadata(path).map_or(true, |m| m.len() == 0) {
        assert!(t.elapsed() < Duration::from_secs(60), "no {path:?}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_checkpoint_of_a_run_from_an_archive_resumes_to_its_archive() {
    let dir = tempfile::tempdir().unwrap();
    let front = merged_front(dir.path());
    let from = ["--seed", "6", "--from", s(&front)];
    let whole = dir.path().join("whole.toml");
    let whole_ck = dir.path().join("whole.ckpt");
    run(
        &whole,
        &[&from[..], &["--checkpoint", s(&whole_ck)]].concat(),
    );

    // Stopped wherever SIGTERM lands (start-up or annealing), then resumed.
    let (out, ck) = (dir.path().join("q.toml"), dir.path().join("q.ckpt"));
    let mut args = vec!["run", "--scenario", SMALL, "--out", s(&out)];
    args.extend_from_slice(&from);
    args.extend_from_slice(&["--checkpoint", s(&ck), "--checkpoint-every", "0.05"]);
    let child = spawn_quiet(&args);
    wait_for_file(&ck);
    signal(&child, "TERM");
    let o = finish(child);
    assert!(matches!(o.status.code(), Some(0 | 143)), "{}", stderr(&o));
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(without_timing(&out), without_timing(&whole));

    // The start-up checkpoint (no state: the run redoes its start-up) of the same run.
    let text = std::fs::read_to_string(&whole_ck).unwrap();
    let (mut startup, _) = Checkpoint::from_json(&text).unwrap();
    assert!(startup.from.is_some(), "the checkpoint keeps no archive");
    startup.state = None;
    startup.elapsed_s = 0.0;
    let again = dir.path().join("again.toml");
    startup.out = Some(s(&again).to_string());
    let startup_ck = dir.path().join("startup.ckpt");
    std::fs::write(&startup_ck, startup.to_json()).unwrap();
    let o = coopnav(&["run", "--resume", s(&startup_ck)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(without_timing(&again), without_timing(&whole));
}
