//! `coopnav simulate` on the command line: bad files and the JSON output.

use crate::util::cli::{coopnav, stderr};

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

fn simulate_one_uav(extra: &[&str]) -> std::process::Output {
    let scenario = format!("{DATA}/one-uav-short.toml");
    let design = format!("{DATA}/one-uav-gnss.toml");
    let mut args = vec!["simulate", "--scenario", &scenario, "--design", &design];
    args.extend_from_slice(extra);
    coopnav(&args)
}

#[test]
fn json_report_has_truth_and_flight() {
    let out = simulate_one_uav(&["--runs", "10", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["truth"]["truth"], "formation-keeping");
    assert_eq!(v["truth"]["gains"].as_array().map(Vec::len), Some(3));
    let flight = &v["baselines"][0]["flight"];
    assert!(flight["uavs"][0]["rms"].as_f64().is_some_and(|x| x > 0.0));
    assert_eq!(flight["pairs"].as_array().map(Vec::len), Some(0));

    let out = simulate_one_uav(&["--runs", "10", "--json", "--truth", "open-loop"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["truth"]["truth"], "open-loop");
}

#[test]
fn text_report_shows_the_flight() {
    let scenario = format!("{DATA}/../../scenarios/paper-3uav.toml");
    let design = format!("{DATA}/../../docs/designs/fully-centralized.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        &scenario,
        "--design",
        &design,
        "--runs",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("truth formation-keeping, gains K = ["),
        "{text}"
    );
    assert!(text.contains("Flight vs nominal trajectory"), "{text}");
    assert!(text.contains("     1-2 "), "{text}");
    assert!(text.contains("     2-3 "), "{text}");
}

#[test]
fn bad_controller_settings_are_refused_with_exit_2() {
    for (gains, needle) in [
        ("0,0,0", "unstable"),
        ("400,0,0", "unstable"),
        ("1,2", "three numbers"),
        ("1,x,3", "three numbers"),
        ("inf,1,1", "finite"),
    ] {
        let out = simulate_one_uav(&["--runs", "2", "--gains", gains]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "--gains {gains}: {}",
            stderr(&out)
        );
        assert!(
            stderr(&out).contains(needle),
            "--gains {gains}: {}",
            stderr(&out)
        );
    }
    let out = simulate_one_uav(&["--runs", "2", "--truth", "open-loop", "--gains", "1,1,1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--gains needs"), "{}", stderr(&out));
    let out = simulate_one_uav(&["--runs", "2", "--truth", "sideways"]);
    assert_eq!(out.status.code(), Some(2));
    // A stable hand-set gain is flown.
    let out = simulate_one_uav(&["--runs", "2", "--gains", "5,3,0.7", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["truth"]["gains"][1], 3.0);
}

#[test]
fn zero_runs_exit_2() {
    let out = simulate_one_uav(&["--runs", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let archive = format!("{DATA}/one-uav-archive.toml");
    let scenario = format!("{DATA}/one-uav-short.toml");
    let out = coopnav(&[
        "simulate",
        "--scenario",
        &scenario,
        "--archive",
        &archive,
        "--runs",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--runs"));
}

fn simulate_archive(extra: &[&str]) -> std::process::Output {
    let scenario = format!("{DATA}/one-uav-short.toml");
    let archive = format!("{DATA}/one-uav-archive.toml");
    let mut args = vec!["simulate", "--scenario", &scenario, "--archive", &archive];
    args.extend_from_slice(extra);
    coopnav(&args)
}

#[test]
fn archive_one_row_per_solution() {
    let out = simulate_archive(&["--runs", "20", "--seed", "3", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "no progress bar off a terminal");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["runs"], 20);
    assert_eq!(v["seed"], 3);
    let sols = v["solutions"].as_array().expect("solutions");
    assert_eq!(sols.len(), 2);
    for (k, s) in sols.iter().enumerate() {
        assert_eq!(s["index"], k + 1);
        let b = &s["baselines"][0];
        assert_eq!(b["name"], "cruise");
        let (pred, sim) = (
            b["predicted_ratio"].as_f64().expect("number"),
            b["simulated_ratio"].as_f64().expect("number"),
        );
        assert_eq!(s["requirement_met"], sim <= 1.0);
        // GNSS only: a linear filter, simulated within sampling error of predicted.
        assert!((sim / pred - 1.0).abs() < 0.3, "{pred} {sim}");
        assert!(s["consistent"].is_boolean());
    }
    // Level 3 GNSS is more accurate than level 2.
    assert!(sols[1]["predicted_worst_ratio"].as_f64() < sols[0]["predicted_worst_ratio"].as_f64());
    // --index picks one solution, with the same verdict (same run seeds).
    let out = simulate_archive(&["--runs", "20", "--seed", "3", "--json", "--index", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let one: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(one["solutions"].as_array().map(Vec::len), Some(1));
    assert_eq!(one["solutions"][0], sols[1]);
    // The text table.
    let out = simulate_archive(&["--runs", "5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("cruise pred/sim"), "{text}");
    assert!(
        text.lines()
            .filter(|l| l.starts_with("   1  ") || l.starts_with("   2  "))
            .count()
            == 2,
        "{text}"
    );
    assert!(
        text.contains("of 2 solutions meet their requirements"),
        "{text}"
    );
}

#[test]
fn archive_bad_input_exit_2() {
    for k in ["0", "3"] {
        let out = simulate_archive(&["--runs", "2", "--index", k]);
        assert_eq!(out.status.code(), Some(2), "--index {k}");
        assert!(stderr(&out).contains("out of range"), "{}", stderr(&out));
        assert!(
            stderr(&out).contains("one-uav-archive.toml"),
            "{}",
            stderr(&out)
        );
    }
    // An archive of another scenario.
    let dir = tempfile::tempdir().expect("temp dir");
    let other = dir.path().join("other.toml");
    let text = std::fs::read_to_string(format!("{DATA}/one-uav-archive.toml")).expect("read");
    std::fs::write(&other, text.replace("\"one-uav-short\"", "\"paper-3uav\"")).expect("write");
    let scenario = format!("{DATA}/one-uav-short.toml");
    let fly = |archive: &std::path::Path| {
        coopnav(&[
            "simulate",
            "--scenario",
            &scenario,
            "--archive",
            archive.to_str().expect("utf-8"),
            "--runs",
            "2",
        ])
    };
    let out = fly(&other);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("other.toml") && err.contains("paper-3uav"),
        "{err}"
    );
    // The same scenario's name with another fingerprint (an edited file): a warning, and the
    // designs are flown; with the scenario's own fingerprint, no warning.
    let short = coopnav::model::Scenario::load(std::path::Path::new(&scenario))
        .expect("the test scenario loads");
    let own = coopnav::model::fingerprint::fingerprint(&short);
    for (print, warned) in [("0123456789abcdef", true), (own.as_str(), false)] {
        let edited = dir.path().join("edited.toml");
        let run = format!(
            "[run]\nfingerprint = \"{print}\"\ncomplete = true\nseed = 1\nevaluations = 2\n\
             elapsed_s = 0.1\nhypervolume = 1.0\nreference_point = [1.0, 1.0, 1.0]\n\
             neighbourhood = \"adaptive\"\n\n"
        );
        std::fs::write(
            &edited,
            text.replacen("[[solution]]", &(run + "[[solution]]"), 1),
        )
        .expect("write");
        let out = fly(&edited);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert_eq!(
            err.contains("edited.toml") && err.contains("another version") && err.contains(print),
            warned,
            "{err}"
        );
    }
    // Both --design and --archive, or neither.
    let archive = format!("{DATA}/one-uav-archive.toml");
    let out = simulate_one_uav(&["--archive", &archive]);
    assert_eq!(out.status.code(), Some(2));
    let out = coopnav(&["simulate", "--scenario", &scenario]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_min_separation_exit_2() {
    for m in ["-1", "nan", "inf"] {
        let arg = format!("--min-separation={m}");
        let out = simulate_one_uav(&["--runs", "2", &arg]);
        assert_eq!(out.status.code(), Some(2), "--min-separation {m}");
        assert!(
            stderr(&out).contains("--min-separation"),
            "{}",
            stderr(&out)
        );
    }
    let out = simulate_one_uav(&["--runs", "2", "--min-separation", "1.5", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["min_separation"], 1.5);
}

#[test]
fn filter_option_reports_itself_and_refuses_unknown_values() {
    let out = simulate_one_uav(&["--runs", "2", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["filter"], "iterated");
    let out = simulate_one_uav(&["--runs", "2", "--json", "--filter", "ekf"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["filter"], "ekf");
    let out = simulate_one_uav(&["--runs", "2", "--filter", "ukf"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--filter"), "{}", stderr(&out));
}

/// GNSS only: the measurements are linear, so relinearising changes nothing but rounding.
#[test]
fn relinearising_a_linear_filter_changes_nothing() {
    let ratios = |extra: &[&str]| -> Vec<f64> {
        let mut args = vec!["--runs", "50", "--json"];
        args.extend_from_slice(extra);
        let out = simulate_one_uav(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let mut r = Vec::new();
        for b in v["baselines"].as_array().expect("baselines") {
            for u in b["uavs"].as_array().expect("uavs") {
                r.push(u["sample_ratio"].as_f64().expect("ratio"));
                r.push(u["nees_mean"].as_f64().expect("nees"));
            }
        }
        r
    };
    let (ekf, iterated) = (ratios(&["--filter", "ekf"]), ratios(&[]));
    assert_eq!(ekf.len(), iterated.len());
    for (a, b) in ekf.iter().zip(&iterated) {
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{a} vs {b}");
    }
}

/// relay-6uav with the 2 m analysis gate, front design 52 (docs/validation.md): the plain
/// EKF on B2 and B3 (GNSS and one bearing 3.6 m long) linearises that bearing at estimates
/// 1.5 to 2 m off during the start-up transient and loses track in some runs; relinearised,
/// the same runs meet the `relay` requirement and the filters are consistent.
#[test]
fn relinearising_recovers_the_filters_the_ekf_loses() {
    let dir = format!("{DATA}/../../docs/validation");
    let scenario = format!("{dir}/relay-6uav-min-separation-2.scenario.toml");
    let archive = format!("{dir}/relay-6uav-min-separation-2.toml");
    let relay = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--scenario",
            &scenario,
            "--archive",
            &archive,
            "--index",
            "52",
            "--runs",
            "100",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = coopnav(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let b = v["solutions"][0]["baselines"][1].clone();
        assert_eq!(b["name"], "relay");
        let ratio = |k: &str| b[k].as_f64().expect("ratio");
        (
            ratio("predicted_ratio"),
            ratio("simulated_ratio"),
            b["consistent"].as_bool(),
        )
    };
    let (predicted, ekf, ekf_consistent) = relay(&["--filter", "ekf"]);
    let (_, iterated, iterated_consistent) = relay(&[]);
    assert!(predicted < 0.85, "{predicted}");
    assert!(ekf > 1.5 && ekf_consistent == Some(false), "ekf {ekf}");
    assert!(
        iterated < 0.9 && iterated_consistent == Some(true),
        "iterated {iterated}"
    );
}

#[test]
fn max_runs_outside_the_first_batch_to_100000_exit_2() {
    for cap in ["99", "100001"] {
        let out = simulate_one_uav(&["--max-runs", cap]);
        assert_eq!(out.status.code(), Some(2), "{cap}");
        assert!(
            stderr(&out).contains(&format!(
                "--max-runs must be from 100 (the first batch of --runs auto) to 100000, got {cap}"
            )),
            "{}",
            stderr(&out)
        );
    }
    let out = simulate_one_uav(&["--runs", "20", "--max-runs", "400"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--max-runs needs --runs auto"),
        "{}",
        stderr(&out)
    );
}

/// `--runs auto` reports every phase's verdict and, for one still undecided, how close it is
/// after the runs it flew; a phase decided stops at its batch.
#[test]
fn auto_runs_report_verdicts_and_runs() {
    let out = simulate_one_uav(&["--max-runs", "200", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["max_runs"], 200);
    for b in v["baselines"].as_array().unwrap() {
        let runs = b["runs"].as_u64().unwrap();
        let verdict = b["verdict"].as_str().unwrap();
        assert!(
            ["met", "missed", "undecided"].contains(&verdict),
            "{verdict}"
        );
        // Undecided after the first batch means a second one, up to the cap.
        assert!(
            runs == 200 || (runs == 100 && verdict != "undecided"),
            "{b}"
        );
        let i = &b["ratio_interval"];
        assert!(i["lower"].as_f64().unwrap() <= i["upper"].as_f64().unwrap());
    }
}
