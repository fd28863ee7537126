//! `coopnav evaluate` and `coopnav bench` as a user runs them: JSON to the letter, readable
//! reports, and bad files refused with a message naming the file, key and place.

use crate::util::cli::{coopnav, stderr, write};

const PAPER: &str = "scenarios/paper-3uav.toml";

#[test]
fn json_has_the_model_md_shape_and_values() {
    let o = coopnav(&[
        "evaluate",
        "--scenario",
        PAPER,
        "--design",
        "tests/data/paper-ld.toml",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "feasible",
            "sensor_cost",
            "communication_cost",
            "computation_complexity",
            "baselines",
            "at_risk"
        ]
    );
    assert_eq!(v["feasible"], false);
    assert_eq!(v["sensor_cost"].as_f64(), Some(1600.0));
    assert!((v["communication_cost"].as_f64().unwrap() - 4.3).abs() < 1e-12);
    let b = &v["baselines"][1];
    let keys: Vec<&str> = b.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "name",
            "weight",
            "feasible",
            "architecture",
            "communication_cost",
            "computation_complexity",
            "worst_ratio",
            "worst_variance",
            "risk"
        ]
    );
    assert_eq!(b["name"], "approach");
    assert_eq!(b["weight"].as_f64(), Some(0.3));
    assert_eq!(b["architecture"], "locally-decentralized");
    assert_eq!(b["communication_cost"].as_u64(), Some(5));
    assert_eq!(b["computation_complexity"].as_u64(), Some(648));
    assert_eq!(b["worst_variance"].as_array().unwrap().len(), 3);
    assert_eq!(b["worst_variance"][2].as_array().unwrap().len(), 6);
}

#[test]
fn feasible_design_and_report() {
    let o = coopnav(&[
        "evaluate",
        "--scenario",
        PAPER,
        "--design",
        "tests/data/paper-richest.toml",
    ]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("FEASIBLE") && out.contains("fully-centralized"),
        "{out}"
    );
    assert!(
        out.contains("filter on UAV 1 estimates UAV 1, 2, 3"),
        "{out}"
    );
    assert!(out.contains("UAV 3 UAV3") && out.contains("pass"), "{out}");
}

#[test]
fn bad_scenario_values_name_file_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(PAPER)
        .unwrap()
        .replace("reference_variance = 0.05", "reference_variance = -0.05");
    let s = write(&dir, "neg.toml", &text);
    let o = coopnav(&[
        "evaluate",
        "--scenario",
        &s,
        "--design",
        "tests/data/paper-fc.toml",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    let line = text.lines().position(|l| l.contains("-0.05")).unwrap() + 1;
    assert!(e.contains(&format!("neg.toml:{line}:")), "{e}");
    assert!(e.contains("sensors.uwb.reference_variance"), "{e}");
    assert!(o.stdout.is_empty());
}

#[test]
fn design_errors_name_the_entry() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string("tests/data/paper-lc.toml").unwrap();
    // UAV 3 has no UWB: MT(1,3,1) = 1 in the first baseline needs it.
    let bad = good.replacen("mt = [[[1,1,0]", "mt = [[[1,1,1]", 1);
    let d = write(&dir, "d.toml", &bad);
    let o = coopnav(&["evaluate", "--scenario", PAPER, "--design", &d]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("baseline[1].mt[1][1][3]") && e.contains("UWB on UAV 3"),
        "{e}"
    );
    assert!(e.contains("d.toml:"), "{e}");
    for (from, to, key) in [
        (
            "ft = [[1,0,0],[1,0,0],[0,0,1]]",
            "ft = [[1,0,0],[1,1,0],[0,0,1]]",
            "baseline[1].ft[2][2]",
        ),
        (
            "name = \"approach\"",
            "name = \"landing\"",
            "baseline[2].name",
        ),
        ("sc = [[2, 2, 3],", "sc = [[2, 2, 4],", "sc[1][3]"),
        ("      [2, 2, 0],", "      [2, 3, 0],", "sc[2][2]"),
    ] {
        let d = write(&dir, "e.toml", &good.replacen(from, to, 1));
        let o = coopnav(&["evaluate", "--scenario", PAPER, "--design", &d, "--json"]);
        assert_eq!(o.status.code(), Some(2), "{key}");
        assert!(stderr(&o).contains(key), "{key}: {}", stderr(&o));
    }
}

#[test]
fn garbage_and_missing_files_are_refused_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin.toml");
    std::fs::write(&bin, [0u8, 159, 146, 150, 255, 10, 61]).unwrap();
    let bin = bin.display().to_string();
    let trunc = write(
        &dir,
        "t.toml",
        &std::fs::read_to_string(PAPER).unwrap()[..700],
    );
    for args in [
        vec![
            "evaluate",
            "--scenario",
            &bin,
            "--design",
            "tests/data/paper-fc.toml",
        ],
        vec!["evaluate", "--scenario", PAPER, "--design", &bin],
        vec![
            "evaluate",
            "--scenario",
            &trunc,
            "--design",
            "tests/data/paper-fc.toml",
        ],
        vec![
            "evaluate",
            "--scenario",
            "nope.toml",
            "--design",
            "tests/data/paper-fc.toml",
        ],
        vec![
            "evaluate",
            "--scenario",
            PAPER,
            "--design",
            "tests/data/paper-fc.toml",
            "--index",
            "2",
        ],
        vec![
            "bench",
            "--scenario",
            PAPER,
            "--designs",
            "tests/data/paper-fc.toml",
            "--seconds",
            "-1",
        ],
        vec!["evaluate", "--scenario", PAPER],
    ] {
        let o = coopnav(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}");
        assert!(!stderr(&o).is_empty());
    }
}

#[test]
fn archive_solutions_are_picked_by_index() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("scenario = \"paper-3uav\"\n");
    for f in ["paper-fc", "paper-fd"] {
        let d = std::fs::read_to_string(format!("tests/data/{f}.toml")).unwrap();
        let body: String = d
            .lines()
            .filter(|l| !l.starts_with("scenario") && !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        text.push_str(
            "\n[[solution]]\nsensor_cost = 1.0\ncommunication_cost = 1.0\n\
             computation_complexity = 1.0\n",
        );
        text.push_str(&body.replace("[[baseline]]", "[[solution.baseline]]"));
        text.push('\n');
    }
    let a = write(&dir, "a.toml", &text);
    let o = coopnav(&[
        "evaluate",
        "--scenario",
        PAPER,
        "--design",
        &a,
        "--index",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["baselines"][0]["architecture"], "fully-decentralized");
    let o = coopnav(&["evaluate", "--scenario", PAPER, "--design", &a, "--json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--index"), "{}", stderr(&o));
    let o = coopnav(&[
        "evaluate",
        "--scenario",
        PAPER,
        "--design",
        &a,
        "--index",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("out of range"));
}

#[test]
fn bench_prints_evaluations_per_second_last() {
    let o = coopnav(&[
        "bench",
        "--scenario",
        PAPER,
        "--designs",
        "tests/data/paper-fc.toml",
        "tests/data/paper-fd.toml",
        "--seconds",
        "0.2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let last = out.lines().last().unwrap();
    let rate: f64 = last
        .strip_prefix("evaluations/s: ")
        .unwrap()
        .parse()
        .unwrap();
    assert!(rate > 0.0);
}

/// `coopnav bench` on the paper scenario with one design file, for `seconds`, and `flags`.
fn bench_paper(design: &str, seconds: &str, flags: &[&str]) -> std::process::Output {
    let mut args = vec![
        "bench",
        "--scenario",
        PAPER,
        "--designs",
        design,
        "--seconds",
        seconds,
    ];
    args.extend_from_slice(flags);
    coopnav(&args)
}

fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The line before the rate names the analysis code: `portable` when asked for, and on this
/// CPU otherwise what it has.
#[test]
fn bench_names_the_analysis_code() {
    for (flags, expected) in [
        (&["--portable"][..], "portable"),
        (&[][..], if has_avx2() { "AVX2" } else { "portable" }),
    ] {
        let o = bench_paper("tests/data/paper-fc.toml", "0.1", flags);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(
            lines[lines.len() - 2],
            format!("analysis code: {expected}"),
            "{flags:?}: {out}"
        );
    }
}

#[test]
fn bench_walks_and_checks_feasibility() {
    for flags in [
        &["--walk"][..],
        &["--feasibility"][..],
        &["--walk", "--feasibility"][..],
    ] {
        let o = bench_paper("tests/data/paper-richest.toml", "0.2", flags);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        // The richest design is feasible: a walk from it or the check of it finds feasible ones.
        let feasible: u64 = out
            .split("feasible: ")
            .nth(1)
            .and_then(|t| t.split_whitespace().next())
            .unwrap()
            .parse()
            .unwrap();
        assert!(feasible > 0, "{flags:?}: {out}");
        assert!(out.lines().last().unwrap().starts_with("evaluations/s: "));
    }
}
