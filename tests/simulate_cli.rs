//! `coopnav simulate` on the command line: bad files and the JSON output.
#![allow(clippy::expect_used)] // tests may fail loudly

use std::process::Command;

fn coopnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coopnav"))
        .args(args)
        .output()
        .expect("run coopnav")
}

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

#[test]
fn missing_scenario_file_is_named() {
    let design = format!("{DATA}/one-uav-gnss.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        "no-such-scenario.toml",
        "--design",
        &design,
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such-scenario.toml"), "{err}");
}

#[test]
fn bad_design_file_is_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("broken-design.toml");
    std::fs::write(&bad, "scenario = \"one-uav-short\"\nsc = [[9], [0]\n").expect("write");
    let scenario = format!("{DATA}/one-uav-short.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        &scenario,
        "--design",
        bad.to_str().expect("utf-8 path"),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("broken-design.toml"), "{err}");
}

#[test]
fn json_report() {
    let scenario = format!("{DATA}/one-uav-short.toml");
    let design = format!("{DATA}/one-uav-gnss.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        &scenario,
        "--design",
        &design,
        "--runs",
        "20",
        "--seed",
        "4",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "no progress bar when stderr is not a terminal"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["runs"], 20);
    assert_eq!(v["seed"], 4);
    let b = &v["baselines"][0];
    assert_eq!(b["architecture"], "fully-centralized");
    assert!(b["uavs"][0]["nees_mean"].as_f64().is_some());
    assert!(b["consistent"].is_boolean());
}

#[test]
fn zero_runs_is_refused() {
    let scenario = format!("{DATA}/one-uav-short.toml");
    let design = format!("{DATA}/one-uav-gnss.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        &scenario,
        "--design",
        &design,
        "--runs",
        "0",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--runs"));
}
