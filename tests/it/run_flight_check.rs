//! `coopnav run --flight-check`: every front design flown after the run, its verdict in the
//! archive's `[flight_check]` table (docs/spec.md#flight-check); `drop` leaves out the missed.

use crate::util::SMALL;
use crate::util::cli::{coopnav, stderr};

fn run(dir: &tempfile::TempDir, name: &str, extra: &[&str]) -> toml::Table {
    let out = dir.path().join(name);
    let out_s = out.to_str().unwrap();
    let mut args = vec!["run", "--scenario", SMALL, "--seed", "3", "--out", out_s];
    args.extend_from_slice(extra);
    let o = coopnav(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    toml::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

#[test]
fn the_archive_records_a_verdict_per_solution_and_drop_leaves_out_the_missed() {
    let dir = tempfile::tempdir().unwrap();
    let plain = run(&dir, "plain.toml", &[]);
    assert!(!plain.contains_key("flight_check"));
    let marked = run(&dir, "marked.toml", &["--flight-check"]);
    let solutions = |t: &toml::Table| t["solution"].as_array().unwrap().clone();
    // Marking keeps the front: the same solutions as without the check.
    assert_eq!(solutions(&marked), solutions(&plain));
    let check = marked["flight_check"].as_table().unwrap();
    assert_eq!(check["mode"].as_str(), Some("mark"));
    let verdicts: Vec<&str> = check["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(verdicts.len(), solutions(&plain).len());
    let numbers = |key: &str| -> Vec<i64> {
        check[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_integer().unwrap())
            .collect()
    };
    for (key, name) in [("missed", "missed"), ("undecided", "undecided")] {
        let want: Vec<i64> = (1..=verdicts.len() as i64)
            .filter(|&k| verdicts[k as usize - 1] == name)
            .collect();
        assert_eq!(numbers(key), want);
    }
    // The verdicts are simulate's: `simulate --archive` with its default runs and seed.
    let archive = dir.path().join("marked.toml");
    let o = coopnav(&[
        "simulate",
        "--scenario",
        SMALL,
        "--archive",
        archive.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let simulated: Vec<&str> = json["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["verdict"].as_str().unwrap())
        .collect();
    assert_eq!(simulated, verdicts);
    let dropped = run(&dir, "dropped.toml", &["--flight-check", "drop"]);
    let check = dropped["flight_check"].as_table().unwrap();
    let missed = verdicts.iter().filter(|&&v| v == "missed").count();
    assert_eq!(check["dropped"].as_integer(), Some(missed as i64));
    assert_eq!(solutions(&dropped).len(), verdicts.len() - missed);
    let kept: Vec<toml::Value> = solutions(&plain)
        .into_iter()
        .zip(&verdicts)
        .filter(|(_, v)| **v != "missed")
        .map(|(s, _)| s)
        .collect();
    assert_eq!(solutions(&dropped), kept);
    assert!(
        check["verdicts"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.as_str() != Some("missed"))
    );
}
