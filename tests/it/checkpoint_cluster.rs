//! Checkpoint, resume and merge end to end with the built binary: a run interrupted twice and
//! resumed twice ends with exactly the uninterrupted run's archive; bad checkpoints and edited
//! scenarios are refused in one line; several runs at once, one killed and resumed, merge into
//! the non-dominated union of their archives.

use crate::util::SmallScenario;
use crate::util::archives::without_timing;
use crate::util::cli::{coopnav, signal, spawn_quiet};
use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::model::archive_file::archive_from_toml_str;
use coopnav::optimize::archive::dominates;
use coopnav::optimize::{hypervolume, reference_point};
use std::path::{Path, PathBuf};
use std::process::{Child, Output};
use std::time::{Duration, Instant};

/// The small optimizer scenario with `inner` candidates per level (11 levels).
fn scenario(dir: &Path, inner: usize) -> PathBuf {
    SmallScenario::new()
        .inner_iterations(inner)
        .write(dir, &format!("s{inner}.toml"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Waits until the checkpoint at `path` says the run is past level `level`, then sends `sig`.
fn interrupt_after_level(child: &mut Child, path: &Path, level: usize, sig: &str) -> Output {
    let t = Instant::now();
    loop {
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "no checkpoint past level {level}"
        );
        if child.try_wait().unwrap().is_some() {
            panic!("the run ended before it could be interrupted");
        }
        let reached = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["state"]["level"].as_u64())
            .is_some_and(|l| l as usize >= level);
        if reached {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(child, sig);
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "the run did not stop"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    Output {
        status: child.wait().unwrap(),
        stdout: Vec::new(),
        stderr: err.into_bytes(),
    }
}

/// The level a checkpoint file says its run has reached.
fn checkpoint_level(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["state"]["level"].as_u64().unwrap() as usize
}

#[test]
fn a_resumed_resume_ends_with_the_uninterrupted_archive() {
    let dir = tempfile::tempdir().unwrap();
    // About 0.2 s per level in release, so that each interruption lands well before the end
    // of the 11 levels, however fast the annealer steps.
    let sc = scenario(dir.path(), 20000);
    for chains in ["1", "3"] {
        let whole = dir.path().join(format!("whole{chains}.toml"));
        let o = coopnav(&[
            "run",
            "--scenario",
            s(&sc),
            "--chains",
            chains,
            "--out",
            s(&whole),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let parts = dir.path().join(format!("parts{chains}.toml"));
        let ck = dir.path().join(format!("ck{chains}.json"));
        let mut first = spawn_quiet(&[
            "run",
            "--scenario",
            s(&sc),
            "--chains",
            chains,
            "--out",
            s(&parts),
            "--checkpoint",
            s(&ck),
            "--checkpoint-every",
            "0.05",
        ]);
        let o = interrupt_after_level(&mut first, &ck, 2, "INT");
        assert_eq!(
            o.status.code(),
            Some(130),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            std::fs::read_to_string(&parts)
                .unwrap()
                .contains("complete = false")
        );
        // The checkpoint holds the first run's level until the resumed run writes its own, so
        // the second interruption waits for two levels more than that.
        let first_level = checkpoint_level(&ck);
        assert!(
            first_level + 2 < 11,
            "chains {chains}: first stop at level {first_level}"
        );
        let mut second = spawn_quiet(&["run", "--resume", s(&ck), "--checkpoint-every", "0.05"]);
        let o = interrupt_after_level(&mut second, &ck, first_level + 2, "TERM");
        assert_eq!(
            o.status.code(),
            Some(143),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let o = coopnav(&["run", "--resume", s(&ck)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            without_timing(&parts),
            without_timing(&whole),
            "chains {chains}"
        );
        assert!(without_timing(&parts).contains("complete = true"));
    }
}

#[test]
fn bad_checkpoints_and_edited_scenarios_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 20);
    let ck = dir.path().join("ck.json");
    let out = dir.path().join("a.toml");
    let o = coopnav(&[
        "run",
        "--scenario",
        s(&sc),
        "--checkpoint",
        s(&ck),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&ck).unwrap();
    let check = |path: &Path, extra: &[&str], expected: &str| {
        let before = std::fs::read(path).ok();
        let mut args = vec!["run", "--resume", s(path)];
        args.extend_from_slice(extra);
        let o = coopnav(&args);
        let msg = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{msg}");
        assert!(msg.contains(expected), "{msg}");
        assert!(msg.contains(s(path)) || msg.contains("--"), "{msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
        assert_eq!(
            std::fs::read(path).ok(),
            before,
            "the checkpoint was touched"
        );
    };
    let truncated = dir.path().join("truncated.json");
    std::fs::write(&truncated, &text[..text.len() / 2]).unwrap();
    check(&truncated, &[], "truncated");
    let foreign = dir.path().join("foreign.json");
    std::fs::copy(&sc, &foreign).unwrap();
    check(&foreign, &[], "not a coopnav checkpoint");
    // The scenario file edited after the run started.
    let original = std::fs::read_to_string(&sc).unwrap();
    std::fs::write(&sc, original.replace("dt = 0.1", "dt = 0.2")).unwrap();
    check(&ck, &[], "dynamics.dt: 0.1 → 0.2");
    std::fs::write(&sc, &original).unwrap();
    let other = scenario(dir.path(), 30);
    check(
        &ck,
        &["--scenario", s(&other)],
        "optimizer.inner_iterations: 20 → 30",
    );
    check(&ck, &["--seed", "99"], "--seed differs");
    // Unedited, the finished run resumes to the same archive.
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // An unwritable checkpoint is refused before the run.
    let o = coopnav(&[
        "run",
        "--scenario",
        s(&other),
        "--checkpoint",
        "/dev/full",
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/dev/full is a device"));
}

/// Objective vectors of an archive file, each checked feasible and true by the evaluator.
fn verified_points(path: &Path, scenario: &Scenario) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    let a = archive_from_toml_str(&text, s(path), scenario).unwrap();
    let mut ev = Evaluator::new(scenario);
    a.solutions
        .iter()
        .map(|x| {
            let e = ev.evaluate(&x.design);
            assert!(e.feasible());
            let p = [
                x.sensor_cost,
                x.communication_cost,
                x.computation_complexity,
            ];
            assert_eq!(e.objectives(), p);
            p
        })
        .collect()
}

#[test]
fn runs_at_once_one_killed_and_resumed_merge_into_the_union_of_their_fronts() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 1500);
    let scen = Scenario::load(&sc).unwrap();
    let seeds = ["1", "2", "3", "4"];
    let outs: Vec<PathBuf> = seeds
        .iter()
        .map(|k| dir.path().join(format!("r{k}.toml")))
        .collect();
    let ck = dir.path().join("ck2.json");
    let mut children: Vec<Child> = seeds
        .iter()
        .zip(&outs)
        .map(|(k, out)| {
            let mut args = vec!["run", "--scenario", s(&sc), "--seed", k, "--out", s(out)];
            if *k == "2" {
                args.extend_from_slice(&["--checkpoint", s(&ck), "--checkpoint-every", "0.05"]);
            }
            spawn_quiet(&args)
        })
        .collect();
    let killed = interrupt_after_level(&mut children[1], &ck, 3, "TERM");
    assert_eq!(killed.status.code(), Some(143));
    for (k, c) in children.iter_mut().enumerate() {
        if k != 1 {
            assert!(c.wait().unwrap().success());
        }
    }
    let o = coopnav(&["run", "--resume", s(&ck)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged = dir.path().join("merged.toml");
    let mut args = vec!["merge"];
    args.extend(outs.iter().map(|p| s(p)));
    args.extend_from_slice(&["--scenario", s(&sc), "--out", s(&merged), "--json"]);
    let o = coopnav(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The union of the parts, reduced to its non-dominated, distinct points by brute force.
    let union: Vec<[f64; 3]> = outs
        .iter()
        .flat_map(|p| verified_points(p, &scen))
        .collect();
    let mut expected: Vec<[f64; 3]> = Vec::new();
    for p in &union {
        if !union.iter().any(|q| dominates(q, p)) && !expected.contains(p) {
            expected.push(*p);
        }
    }
    let mut got = verified_points(&merged, &scen);
    let key = |a: &[f64; 3], b: &[f64; 3]| a.partial_cmp(b).unwrap();
    got.sort_by(key);
    expected.sort_by(key);
    assert_eq!(got, expected);
    assert_eq!(v["front_size"].as_u64().unwrap() as usize, expected.len());
    let hv = hypervolume(&expected, reference_point(&scen));
    assert_eq!(v["hypervolume"].as_f64().unwrap(), hv);
    let contributed: u64 = v["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["contributed"].as_u64().unwrap())
        .sum();
    assert_eq!(contributed as usize, expected.len());
    assert!(
        std::fs::read_to_string(&merged)
            .unwrap()
            .contains("complete = true")
    );
}

#[test]
fn merge_refuses_other_scenarios_and_corrects_false_points() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 20);
    let a = dir.path().join("a.toml");
    assert!(
        coopnav(&["run", "--scenario", s(&sc), "--out", s(&a)])
            .status
            .success()
    );
    // Another problem (a requirement changed): refused, naming the file.
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&sc)
            .unwrap()
            .replace("requirement = 0.5", "requirement = 0.6"),
    )
    .unwrap();
    let b = dir.path().join("b.toml");
    assert!(
        coopnav(&["run", "--scenario", s(&other), "--out", s(&b)])
            .status
            .success()
    );
    let m = dir.path().join("m.toml");
    let o = coopnav(&["merge", s(&a), s(&b), "--scenario", s(&sc), "--out", s(&m)]);
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains(&format!("{}: made for another scenario", s(&b))),
        "{msg}"
    );
    assert!(!m.exists());
    // A hand-edited point: re-evaluated and corrected, unless --trust.
    let text = std::fs::read_to_string(&a).unwrap();
    let first = text
        .lines()
        .find(|l| l.starts_with("sensor_cost"))
        .unwrap()
        .to_string();
    let forged = dir.path().join("forged.toml");
    std::fs::write(&forged, text.replacen(&first, "sensor_cost = 1.0", 1)).unwrap();
    let o = coopnav(&[
        "merge",
        s(&forged),
        "--scenario",
        s(&sc),
        "--out",
        s(&m),
        "--json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["inputs"][0]["corrected"], 1);
    let scen = Scenario::load(&sc).unwrap();
    assert!(verified_points(&m, &scen).iter().all(|p| p[0] > 1.0));
    let trusted = dir.path().join("t.toml");
    let o = coopnav(&[
        "merge",
        s(&forged),
        "--scenario",
        s(&sc),
        "--out",
        s(&trusted),
        "--trust",
    ]);
    assert!(o.status.success());
    assert!(
        std::fs::read_to_string(&trusted)
            .unwrap()
            .contains("sensor_cost = 1.0")
    );
}

#[test]
fn a_merge_of_interrupted_runs_ends_by_saying_its_front_is_not_final() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 10);
    let finished = dir.path().join("finished.toml");
    let o = coopnav(&["run", "--scenario", s(&sc), "--out", s(&finished)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&finished).unwrap();
    assert!(text.contains("\ncomplete = true\n"), "{text}");
    // An interrupted run's archive differs from a finished one only in its `complete` key.
    let stopped: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let path = dir.path().join(format!("stopped{k}.toml"));
            let edited = text.replace("\ncomplete = true\n", "\ncomplete = false\n");
            std::fs::write(&path, edited).unwrap();
            path
        })
        .collect();
    let last_line = |inputs: &[&Path]| {
        let out = dir.path().join("m.toml");
        let mut args = vec!["merge", "--scenario", s(&sc), "--force", "--out", s(&out)];
        args.extend(inputs.iter().map(|p| s(p)));
        let o = coopnav(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8(o.stdout).unwrap();
        stdout.lines().last().unwrap().to_string()
    };
    assert!(last_line(&[&finished]).starts_with("wrote "));
    assert_eq!(
        last_line(&[&finished, &stopped[0]]),
        "1 of 2 inputs is an interrupted run; this front is not final"
    );
    assert_eq!(
        last_line(&[&stopped[0], &stopped[1], &finished]),
        "2 of 3 inputs are interrupted runs; this front is not final"
    );
}
