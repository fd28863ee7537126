//! `coopnav exact`: the archive it writes is read by `evaluate`, `--check` re-verifies it and
//! catches a tampered count or point, parts merge into the whole front, a missing part is
//! named, and a scenario too large is refused before any work (docs/model.md#exact-search).

use crate::util::cli::{coopnav, stderr, stdout};
use coopnav::model::Scenario;
use coopnav::model::archive_file::archive_from_toml_str;

const TINY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny-2uav.toml");

/// Runs `exact` on the tiny scenario (a part when given) into `out`.
fn exact(out: &str, part: Option<&str>) {
    let mut args = vec!["exact", "--scenario", TINY, "--out", out];
    if let Some(p) = part {
        args.extend(["--part", p]);
    }
    let o = coopnav(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// The objective vectors of an archive file.
fn points(path: &str) -> Vec<[f64; 3]> {
    let s = Scenario::load(std::path::Path::new(TINY)).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let a = archive_from_toml_str(&text, path, &s).unwrap();
    a.solutions.iter().map(|x| x.objectives()).collect()
}

fn check(path: &str) -> std::process::Output {
    coopnav(&["exact", "--check", path, "--scenario", TINY])
}

#[test]
fn the_archive_is_checked_and_a_tampered_one_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("front.toml").display().to_string();
    exact(&out, None);
    let o = check(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("complete: the front is exact"),
        "{}",
        stdout(&o)
    );
    let e = coopnav(&[
        "evaluate",
        "--scenario",
        TINY,
        "--design",
        &out,
        "--index",
        "1",
        "--json",
    ]);
    assert!(e.status.success(), "{}", stderr(&e));
    let text = std::fs::read_to_string(&out).unwrap();
    // A count and an objective value, each raised by one.
    let raised = |key: &str| {
        let line = text.lines().find(|l| l.starts_with(key)).unwrap();
        let value = line[key.len()..].split_whitespace().next().unwrap();
        let more = value.parse::<f64>().unwrap() + 1.0;
        let more = if value.contains('.') {
            format!("{more:?}")
        } else {
            format!("{more}")
        };
        (format!("{key}{value}"), format!("{key}{more}"))
    };
    for (from, to) in [raised("phase_bound = "), raised("sensor_cost = ")] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, text.replacen(&from, &to, 1)).unwrap();
        let o = check(&bad.display().to_string());
        assert_eq!(o.status.code(), Some(1), "{from}: {}", stdout(&o));
        assert!(
            stderr(&o).contains("certificate not verified"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn parts_merge_into_the_front_and_a_missing_part_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).display().to_string();
    exact(&path("whole.toml"), None);
    for k in 1..=3 {
        exact(&path(&format!("p{k}.toml")), Some(&format!("{k}/3")));
    }
    let merge = |inputs: &[&str], out: &str| {
        let mut args = vec!["merge", "--scenario", TINY, "--out", out];
        args.extend(inputs);
        coopnav(&args)
    };
    let (p1, p2, p3) = (path("p1.toml"), path("p2.toml"), path("p3.toml"));
    let o = merge(&[&p1, &p2, &p3], &path("all.toml"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("all 3 parts present"), "{}", stdout(&o));
    assert_eq!(points(&path("all.toml")), points(&path("whole.toml")));
    assert!(check(&path("all.toml")).status.success());
    let o = merge(&[&p1, &p3], &path("some.toml"));
    assert!(
        stdout(&o).contains("parts missing [2] of 3"),
        "{}",
        stdout(&o)
    );
    let c = check(&path("some.toml"));
    assert!(
        stdout(&c).contains("incomplete: parts missing [2]"),
        "{}",
        stdout(&c)
    );
    let text = std::fs::read_to_string(path("some.toml")).unwrap();
    assert!(text.contains("complete = false"));
    let o = merge(&[&p1, &p1], &path("twice.toml"));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("both hold part 1 of 3"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_scenario_too_large_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.toml");
    let wedge = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/wedge-5uav.toml");
    let o = coopnav(&[
        "exact",
        "--scenario",
        wedge,
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    // docs/spec.md §6: (L+1)^(2N+1) 2^N SC genomes, 2^(3N^2-2N) N^N per phase.
    let s = Scenario::load(std::path::Path::new(wedge)).unwrap();
    let (n, levels) = (s.n() as i32, f64::from(s.sensors.max_level()) + 1.0);
    let phase = 2f64.powi(3 * n * n - 2 * n) * f64::from(n).powi(n);
    let genomes = levels.powi(2 * n + 1) * 2f64.powi(n) * phase.powi(s.baselines.len() as i32);
    let limit = 2f64.powi(40) * 256.0;
    assert!(err.contains(&format!("{genomes:.3e} genomes")), "{err}");
    assert!(
        err.contains(&format!("({phase:.3e} topologies per phase)")),
        "{err}"
    );
    assert!(err.contains(&format!("at most {limit:.3e}")), "{err}");
    assert!(!out.exists());
}

const TINY3: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny-3uav.toml");

/// An archive's lines without the keys that time the search.
fn untimed(path: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let timing = ["wall_s =", "cpu_s =", "elapsed_s ="];
    text.lines()
        .filter(|l| !timing.iter().any(|k| l.starts_with(k)))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_search_stopped_by_sigterm_resumes_to_the_front_of_one_never_stopped() {
    use crate::util::cli::{signal, spawn_quiet};
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).display().to_string();
    let (whole, out, ckpt) = (path("whole.toml"), path("r.toml"), path("r.ckpt"));
    let o = coopnav(&[
        "exact",
        "--scenario",
        TINY3,
        "--out",
        &whole,
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let args = [
        "exact",
        "--scenario",
        TINY3,
        "--out",
        &out,
        "--checkpoint",
        &ckpt,
        "--threads",
        "1",
    ];
    let mut child = spawn_quiet(&args);
    // The first checkpoint is written after the raised SCs, before the other batches.
    while std::fs::metadata(&ckpt).map_or(0, |m| m.len()) == 0 {
        let ended = child.try_wait().unwrap();
        assert!(
            ended.is_none(),
            "exact ended before its first checkpoint: {ended:?}"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let partial = std::fs::read_to_string(&out).unwrap();
    assert!(partial.contains("complete = false"), "{partial}");
    // Refused in one line, exit 2, nothing touched: another part, another scenario, damage.
    let text = std::fs::read_to_string(&ckpt).unwrap();
    let damaged = path("damaged.ckpt");
    std::fs::write(&damaged, text.replacen("\"decided\":", "\"decided\":1", 1)).unwrap();
    for (args, says) in [
        (
            vec!["--resume", &ckpt, "--part", "2/3"],
            "a checkpoint of part 1/1",
        ),
        (
            vec!["--resume", &ckpt, "--scenario", TINY],
            "another scenario",
        ),
        (vec!["--resume", &damaged], "damaged"),
    ] {
        let o = coopnav(&[&["exact"], &args[..]].concat());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read_to_string(&out).unwrap(), partial);
    let o = coopnav(&["exact", "--resume", &ckpt, "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        untimed(dir.path().join("r.toml").as_path()),
        untimed(dir.path().join("whole.toml").as_path())
    );
    let o = coopnav(&["exact", "--check", &out, "--scenario", TINY3]);
    assert!(
        stdout(&o).contains("complete: the front is exact"),
        "{}",
        stdout(&o)
    );
    // Another search's archive at the recorded place is not replaced without --force.
    std::fs::copy(TINY3, &out).unwrap();
    let o = coopnav(&["exact", "--resume", &ckpt]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to replace it"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(TINY3).unwrap()
    );
}
