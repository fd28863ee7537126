//! The commands as a hostile user runs them: values that cannot give finite numbers,
//! names that cannot be meant, files made for another scenario, closed pipes and full disks.
//! Every test runs the real binary on real files.

use coopnav::model::{ArchiveFile, ArchivedSolution, Design, Scenario};
use std::process::{Command, Output, Stdio};

use crate::util::cli::{BIN, coopnav, stderr, stdout, write};

const PAPER: &str = "scenarios/paper-3uav.toml";
const SMALL: &str = "tests/data/opt-2uav.toml";

fn paper_with(replace: &str, by: &str) -> String {
    let text = std::fs::read_to_string(PAPER).unwrap();
    assert!(text.contains(replace), "{replace}");
    text.replacen(replace, by, 1)
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    nth_line_of(text, needle, 0)
}

/// 1-based line of the `n`-th (0-based) occurrence of `needle` in `text`.
fn nth_line_of(text: &str, needle: &str, n: usize) -> usize {
    let at = text.match_indices(needle).nth(n).unwrap().0;
    text[..at].matches('\n').count() + 1
}

fn evaluate(scenario: &str, design: &str, json: bool) -> Output {
    let mut args = vec!["evaluate", "--scenario", scenario, "--design", design];
    if json {
        args.push("--json");
    }
    coopnav(&args)
}

/// Refused as input: exit 2, nothing on stdout, a message on stderr that names the key and
/// the file's line, and no panic.
fn assert_refused(o: &Output, file: &str, line: usize, key: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(o.stdout.is_empty(), "{}", stdout(o));
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains(&format!("{file}:{line}:")), "{e}");
    assert!(e.contains(&format!("key `{key}`")), "{e}");
}

#[test]
fn values_that_cannot_give_finite_numbers_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, key) in [
        ("dt = 0.1", "dt = 1e308", "dynamics.dt"),
        ("dt = 0.1", "dt = 1e30", "dynamics.dt"),
        (
            "initial_variance = 5.0",
            "initial_variance = 1e308",
            "agent[1].initial_variance",
        ),
        (
            "reference_variance = 0.05",
            "reference_variance = 1e-300",
            "sensors.uwb.reference_variance",
        ),
        (
            "accel_noise = 0.01",
            "accel_noise = 1e200",
            "dynamics.accel_noise",
        ),
        (
            "requirement = 0.17",
            "requirement = 1e-200",
            "baseline[2].requirement",
        ),
        (
            "state = [1.0, 0.0, 1.0, 1.5, 1.0, 1.0]",
            "state = [1.0, 0.0, 1e300, 1.5, 1.0, 1.0]",
            "agent[1].state[3]",
        ),
        (
            "cost = [0, 250, 350, 450]",
            "cost = [0, 250, 350, 1e300]",
            "sensors.gnss.cost[4]",
        ),
    ] {
        let text = paper_with(from, to);
        let s = write(&dir, "s.toml", &text);
        let o = evaluate(&s, "tests/data/paper-fc.toml", true);
        assert_refused(&o, "s.toml", line_of(&text, to), key);
        let e = stderr(&o);
        assert!(e.contains("docs/spec.md"), "{e}");
        // The number is shown in exponent notation, not with hundreds of digits.
        assert!(!e.contains("000000000"), "{e}");
    }
}

#[test]
fn numbers_whose_spread_float64_cannot_resolve_are_refused_naming_every_key() {
    // Each value is inside its own accepted range; together they exceed the precision spread
    // (docs/spec.md §1): 1e12 * max(1, 1e5 * 0.1^4) / (1e-9 / 3) = 3e22, and
    // 1e5 * 1e3 * 100^4 / (0.001 / 3) = 3e19 (the prior's 5 * 1e5 * 100^4 / r only 1.5e17).
    let dir = tempfile::tempdir().unwrap();
    let prior = paper_with("initial_variance = 5.0", "initial_variance = 1e12").replacen(
        "reference_variance = 0.05",
        "reference_variance = 1e-9",
        1,
    );
    let noise =
        paper_with("dt = 0.1", "dt = 100").replacen("accel_noise = 0.01", "accel_noise = 1e3", 1);
    for (text, at, key, others) in [
        (
            &prior,
            "initial_variance = 1e12",
            "agent[1].initial_variance",
            [
                "dynamics.dt = 0.1",
                "sensors.uwb.reference_variance = 1e-9",
                "is 3.0e22",
            ],
        ),
        (
            &noise,
            "accel_noise = 1e3",
            "dynamics.accel_noise",
            [
                "dynamics.dt = 100",
                "sensors.vision.reference_variance = 0.001",
                "is 3.0e19",
            ],
        ),
    ] {
        let s = write(&dir, "s.toml", text);
        let o = evaluate(&s, "tests/data/paper-fc.toml", false);
        assert_refused(&o, "s.toml", line_of(text, at), key);
        let e = stderr(&o);
        for part in others.iter().chain(&["float64", "docs/spec.md"]) {
            assert!(e.contains(part), "{part}: {e}");
        }
    }
    // Up to 1e7 it is accepted without a word: 300 * 10 / (0.001 / 3) = 9e6. Above it, up to
    // 1e11, with a warning that names the key and says how far the numbers can be trusted
    // (400: 1.2e7; dt = 1, the paper's own numbers: 5 * 1e5 / (0.001 / 3) = 1.5e9). Above
    // 1e11 it is refused (4e6: 1.2e11).
    let inside = paper_with("initial_variance = 5.0", "initial_variance = 300");
    let s = write(&dir, "s.toml", &inside);
    let o = evaluate(&s, "tests/data/paper-fc.toml", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let dt_one = paper_with("dt = 0.1", "dt = 1.0");
    for (text, at, spread, trusted) in [
        (
            paper_with("initial_variance = 5.0", "initial_variance = 400"),
            "initial_variance = 400",
            "is 1.2e7",
            "2e-5 relative",
        ),
        (
            dt_one.clone(),
            "initial_variance = 5.0",
            "is 1.5e9",
            "1e-3 relative",
        ),
    ] {
        let s = write(&dir, "s.toml", &text);
        let o = evaluate(&s, "tests/data/paper-fc.toml", true);
        assert!(o.status.success(), "{}", stderr(&o));
        let e = stderr(&o);
        let line = line_of(&text, at);
        for part in [
            &format!("warning: {s}:{line}:"),
            "key `agent[1].initial_variance`",
            spread,
            trusted,
        ] {
            assert!(e.contains(part), "{part}: {e}");
        }
    }
    let outside = paper_with("initial_variance = 5.0", "initial_variance = 4e6");
    let s = write(&dir, "s.toml", &outside);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    assert_refused(
        &o,
        "s.toml",
        line_of(&outside, "initial_variance = 4e6"),
        "agent[1].initial_variance",
    );
    assert!(stderr(&o).contains("is 1.2e11"), "{}", stderr(&o));
}

#[test]
fn huge_equal_weights_normalise_to_halves() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        paper_with("weight = 0.7", "weight = 1e308").replacen("weight = 0.3", "weight = 1e308", 1);
    let s = write(&dir, "w.toml", &text);
    let o = evaluate(&s, "tests/data/paper-ld.toml", true);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = v["baselines"].as_array().unwrap();
    assert_eq!(b[0]["weight"].as_f64(), Some(0.5));
    assert_eq!(b[1]["weight"].as_f64(), Some(0.5));
    let comm: Vec<f64> = b
        .iter()
        .map(|x| x["communication_cost"].as_f64().unwrap())
        .collect();
    assert_eq!(
        v["communication_cost"].as_f64(),
        Some(0.5 * comm[0] + 0.5 * comm[1])
    );
    assert!(v["communication_cost"].as_f64().unwrap() > 0.0);
}

#[test]
fn duplicate_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_with("name = \"UAV2\"", "name = \"UAV1\"");
    let s = write(&dir, "d.toml", &text);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    assert_refused(
        &o,
        "d.toml",
        nth_line_of(&text, "name = \"UAV1\"", 1),
        "agent[2].name",
    );
    assert!(stderr(&o).contains("agent[1]"), "{}", stderr(&o));
    let text = paper_with("name = \"approach\"", "name = \"cruise\"");
    let s = write(&dir, "b.toml", &text);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    let line = nth_line_of(&text, "name = \"cruise\"", 1);
    assert_refused(&o, "b.toml", line, "baseline[2].name");
}

#[test]
fn doubtful_values_are_accepted_with_warnings_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let long = "L".repeat(1 << 20);
    let text = paper_with("cost = [0, 250, 350, 450]", "cost = [10, 250, 200, 450]").replacen(
        "name = \"UAV3\"",
        &format!("name = \"{long}\""),
        1,
    );
    let s = write(&dir, "w.toml", &text);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let cost_line = line_of(&text, "cost = [10, 250, 200, 450]");
    for (key, what) in [
        ("sensors.gnss.cost[1]", "level 0"),
        ("sensors.gnss.cost[3]", "costs less than level 1"),
        ("agent[3].name", "1048576 characters"),
    ] {
        let found = e.lines().find(|l| l.contains(&format!("key `{key}`")));
        let found = found.unwrap_or_else(|| panic!("{key}: {e}"));
        assert!(found.starts_with("coopnav: warning: "), "{found}");
        assert!(found.contains(what), "{found}");
        if key.starts_with("sensors") {
            assert!(found.contains(&format!("w.toml:{cost_line}:")), "{found}");
        }
    }
    // Reports show the long name cut, not a megabyte of it.
    assert!(o.stdout.len() < 10_000, "{} bytes", o.stdout.len());
    // The JSON keeps working with the same scenario.
    let o = evaluate(&s, "tests/data/paper-fc.toml", true);
    assert!(o.status.success());
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap();
}

#[test]
fn control_characters_in_names_are_refused_and_never_echoed() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, key) in [
        (
            "name = \"UAV2\"",
            "name = \"\\u001b[2J\\u001b[31mUAV2\"",
            "agent[2].name",
        ),
        (
            "name = \"cruise\"",
            "name = \"cru\\u0007ise\"",
            "baseline[1].name",
        ),
        ("name = \"paper-3uav\"", "name = \"paper\\r3uav\"", "name"),
    ] {
        let text = paper_with(from, to);
        let s = write(&dir, "c.toml", &text);
        let o = evaluate(&s, "tests/data/paper-fc.toml", false);
        assert_refused(&o, "c.toml", line_of(&text, to), key);
        assert!(stderr(&o).contains("control character"), "{}", stderr(&o));
        assert!(
            !o.stderr
                .iter()
                .any(|&b| b == 0x1b || b == 0x07 || b == b'\r'),
            "{:?}",
            stderr(&o)
        );
    }
    // A design whose baseline name carries an escape is refused without echoing it raw.
    let design = std::fs::read_to_string("tests/data/paper-fc.toml")
        .unwrap()
        .replacen("name = \"cruise\"", "name = \"\\u001b[2J\"", 1);
    let d = write(&dir, "d.toml", &design);
    let o = evaluate(PAPER, &d, false);
    assert_eq!(o.status.code(), Some(2));
    assert!(!o.stderr.contains(&0x1b), "{:?}", stderr(&o));
    assert!(stderr(&o).contains("\\u{1b}[2J"), "{}", stderr(&o));
}

/// The longest run of digits in `s`.
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn huge_and_tiny_numbers_print_in_exponent_notation() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_with(
        "cost = [0, 250, 350, 450]",
        "cost = [0, 2.5e11, 3.5e11, 4.5e11]",
    )
    .replacen("requirement = 0.23", "requirement = 1e-12", 1);
    let s = write(&dir, "n.toml", &text);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(longest_digit_run(&out) <= 12, "{out}");
    let cost = out.lines().find(|l| l.contains("sensor cost")).unwrap();
    assert!(cost.contains('e'), "{cost}");
    // Baseline 1 asks for 1e-12 m^2: its three ratios are about 3e11.
    let huge: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("FAIL") && l.contains("e11"))
        .collect();
    assert_eq!(huge.len(), 3, "{out}");
}

fn wedge() -> Scenario {
    Scenario::load(std::path::Path::new("scenarios/wedge-5uav.toml")).unwrap()
}

#[test]
fn a_file_for_another_scenario_says_so_first() {
    let dir = tempfile::tempdir().unwrap();
    let w = wedge();
    let design = Design::richest(&w);
    let d = write(&dir, "wedge-design.toml", &design.to_toml(&w, ""));
    let archive = ArchiveFile {
        scenario: w.name.clone(),
        solutions: vec![ArchivedSolution {
            design: design.clone(),
            sensor_cost: 1.0,
            communication_cost: 1.0,
            computation_complexity: 1.0,
        }],
        run: None,
    };
    let a = write(&dir, "wedge-archive.toml", &archive.to_toml(&w));
    for file in [&d, &a] {
        let o = evaluate(PAPER, file, true);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        let first = e.lines().next().unwrap();
        assert!(first.contains("key `scenario`"), "{e}");
        let said = first.find("made for scenario \"wedge-5uav\"").unwrap();
        let shape = first.find("sc[1]").unwrap();
        assert!(said < shape, "{e}");
        assert!(first.contains("\"paper-3uav\""), "{e}");
    }
    // Against its own scenario it is fine.
    let o = evaluate("scenarios/wedge-5uav.toml", &d, true);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_archive_with_no_solutions_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(
        &dir,
        "empty.toml",
        "scenario = \"paper-3uav\"\n\n[run]\nseed = 1\nevaluations = 10\n",
    );
    for index in [Some("1"), None] {
        let mut args = vec!["evaluate", "--scenario", PAPER, "--design", &a];
        if let Some(k) = index {
            args.extend(["--index", k]);
        }
        let o = coopnav(&args);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(e.contains("no solutions"), "{e}");
        assert!(!e.contains("design file"), "{e}");
    }
}

#[test]
fn a_single_table_for_a_list_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(PAPER).unwrap();
    let first = text.find("[[agent]]").unwrap();
    let fixed = format!("{}[agent]{}", &text[..first], &text[first + 9..]);
    let s = write(&dir, "a.toml", &fixed);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("key `agent`") && e.contains("[[agent]]"), "{e}");
    let all = text.replace("[[baseline]]", "[baseline]");
    let s = write(&dir, "b.toml", &all);
    let o = evaluate(&s, "tests/data/paper-fc.toml", false);
    let e = stderr(&o);
    assert!(
        e.contains("key `baseline`") && e.contains("[[baseline]]"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Standard output that cannot be written

/// Runs coopnav with its stdout on a pipe whose reading end is already closed.
fn with_closed_pipe(args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let child = Command::new(BIN)
        .args(args)
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.wait_with_output().unwrap()
}

/// Runs coopnav with its stdout on /dev/full (every write fails: no space left).
fn with_full_disk(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    Command::new(BIN)
        .args(args)
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

fn every_printing_command(dir: &tempfile::TempDir) -> Vec<Vec<String>> {
    let archive = dir.path().join("a.toml").display().to_string();
    if !std::path::Path::new(&archive).exists() {
        let o = coopnav(&["run", "--scenario", SMALL, "--out", &archive]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let pics = dir.path().join("pics").display().to_string();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&[
            "evaluate",
            "--scenario",
            PAPER,
            "--design",
            "tests/data/paper-ld.toml",
        ]),
        v(&[
            "evaluate",
            "--scenario",
            PAPER,
            "--design",
            "tests/data/paper-ld.toml",
            "--json",
        ]),
        v(&["run", "--scenario", SMALL]),
        v(&["run", "--scenario", SMALL, "--json"]),
        v(&[
            "bench",
            "--scenario",
            PAPER,
            "--designs",
            "tests/data/paper-fc.toml",
            "--seconds",
            "0.05",
        ]),
        v(&[
            "plot",
            "--archive",
            &archive,
            "--scenario",
            SMALL,
            "--out",
            &pics,
        ]),
        v(&[
            "simulate",
            "--scenario",
            SMALL,
            "--design",
            &archive,
            "--index",
            "1",
            "--runs",
            "2",
        ]),
    ]
}

#[test]
fn a_closed_pipe_ends_every_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    for args in every_printing_command(&dir) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = with_closed_pipe(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {e}");
        assert!(
            !e.contains("panicked") && !e.contains("Broken pipe"),
            "{args:?}: {e}"
        );
    }
}

#[test]
fn a_full_disk_on_stdout_is_a_message_and_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    for args in every_printing_command(&dir) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = with_full_disk(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(
            e.contains("cannot write to standard output"),
            "{args:?}: {e}"
        );
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}

#[test]
fn head_c0_in_a_shell_pipeline_leaves_stderr_empty() {
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{BIN}' evaluate --scenario {PAPER} --design tests/data/paper-ld.toml | head -c0"
        ))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(stderr(&o), "");
}

// ---------------------------------------------------------------------------------------------
// Hints and choices a user would expect

#[test]
fn run_without_out_says_nothing_was_saved() {
    let o = coopnav(&["run", "--scenario", SMALL]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("pass --out FILE"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml").display().to_string();
    let o = coopnav(&["run", "--scenario", SMALL, "--out", &out]);
    assert!(o.status.success());
    assert!(!stderr(&o).contains("--out"), "{}", stderr(&o));
}

#[test]
fn plot_without_scenario_uses_the_shipped_scenario_the_archive_names() {
    let dir = tempfile::tempdir().unwrap();
    let w = wedge();
    let archive = ArchiveFile {
        scenario: w.name.clone(),
        solutions: vec![ArchivedSolution {
            design: Design::richest(&w),
            sensor_cost: 1.0,
            communication_cost: 2.0,
            computation_complexity: 3.0,
        }],
        run: None,
    };
    let text = archive.to_toml(&w);
    let a = write(&dir, "wedge.toml", &text);
    let pics = dir.path().join("pics");
    let o = coopnav(&["plot", "--archive", &a, "--out", pics.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(pics.join("weighted-cost-comm.svg")).unwrap();
    assert!(svg.contains("wedge-5uav"), "the title names the scenario");
    for b in 0..w.baselines.len() {
        let slug = format!("baseline{}-", b + 1);
        let found = std::fs::read_dir(&pics)
            .unwrap()
            .any(|f| f.unwrap().file_name().to_string_lossy().starts_with(&slug));
        assert!(found, "{slug}");
    }
    // An archive of a scenario that is not shipped needs --scenario.
    let other = text.replacen("scenario = \"wedge-5uav\"", "scenario = \"my-own\"", 1);
    let a = write(&dir, "other.toml", &other);
    let o = coopnav(&[
        "plot",
        "--archive",
        &a,
        "--out",
        dir.path().join("p2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("my-own") && stderr(&o).contains("--scenario"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("p2").exists());
}

#[test]
fn simulate_runs_are_bounded_with_a_message() {
    for runs in ["18446744073709551615", "1000000000000", "100000", "0"] {
        let o = coopnav(&[
            "simulate",
            "--scenario",
            PAPER,
            "--design",
            "tests/data/paper-fc.toml",
            "--runs",
            runs,
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{runs}: {e}");
        assert!(e.contains("--runs") && e.contains("10000"), "{runs}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn help_explains_the_columns_and_points_into_the_repository() {
    let o = coopnav(&["simulate", "--help"]);
    let out = stdout(&o);
    for col in ["excess", "inside", "above", "NEES"] {
        assert!(out.contains(col), "{col}: {out}");
    }
    let o = coopnav(&["evaluate", "--help"]);
    let out = stdout(&o);
    assert!(out.contains("docs/spec.md"), "{out}");
    assert!(!out.contains("../shared"), "{out}");
}

#[test]
fn plot_warns_when_the_given_scenario_is_not_the_one_the_archive_names() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("a.toml");
    let o = coopnav(&[
        "run",
        "--scenario",
        SMALL,
        "--out",
        archive.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&archive).unwrap().replacen(
        "scenario = \"opt-2uav\"",
        "scenario = \"renamed\"",
        1,
    );
    let a = write(&dir, "renamed.toml", &text);
    let pics = dir.path().join("pics");
    let o = coopnav(&[
        "plot",
        "--archive",
        &a,
        "--scenario",
        SMALL,
        "--out",
        pics.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning") && e.contains("\"renamed\"") && e.contains("\"opt-2uav\""),
        "{e}"
    );
}
