//! `coopnav run --effort`, `--max-evaluations`, `--time-limit` and the convergence verdict
//! (docs/model.md#effort, docs/model.md#convergence-verdict).

use crate::util::archives::without_timing;
use crate::util::cli::{coopnav, stderr, stdout};
use crate::util::scenarios::{SMALL, SmallScenario};

/// The JSON summary of a finished run with `args`.
fn json_run(args: &[&str]) -> serde_json::Value {
    let o = coopnav(&[&["run", "--json"], args].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

#[test]
fn the_default_effort_gives_a_short_schedule_255_candidates_per_gene_up_to_4_times_it() {
    // The small scenario: 2 UAVs and 2 baselines make 3*2 + 1 + 2*(3*4 - 2) = 27 genes; its
    // schedule cools from 10 to 1 by 0.8, 11 levels (10 * 0.8^10 = 1.07 >= 1). The genes ask
    // for ceil(255 * 27 / 11) = 626 per level, more than 4 times the schedule's 20: so 80; a
    // 0.05 multiple of it is 4.
    let j = json_run(&["--scenario", SMALL, "--effort", "default"]);
    assert_eq!(j["inner_iterations"], 80);
    let j = json_run(&["--scenario", SMALL, "--effort", "0.05"]);
    assert_eq!(j["inner_iterations"], 4);
    assert_eq!(j["schedule_inner_iterations"], 20);
    assert_eq!(j["effort"], "0.05");
    // The file's own `effort = "schedule"` keeps its 20.
    assert_eq!(json_run(&["--scenario", SMALL])["inner_iterations"], 20);
}

#[test]
fn the_verdict_is_in_the_text_the_json_and_the_run_table_and_follows_its_gain_and_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml");
    let out_s = out.display().to_string();
    let j = json_run(&["--scenario", SMALL, "--out", &out_s]);
    let c = &j["convergence"];
    let key = c["verdict"].as_str().unwrap();
    let gain = c["gain"].as_f64().unwrap();
    let threshold = c["threshold"].as_f64().unwrap();
    // The small scenario's 27 genes (the test above).
    let per_gene = j["evaluations"].as_f64().unwrap() / 27.0;
    assert!(
        (c["analyses_per_gene"].as_f64().unwrap() - per_gene).abs() < 1e-9,
        "{c}"
    );
    let enough = per_gene >= c["min_analyses_per_gene"].as_f64().unwrap();
    assert_eq!(key == "converged", gain < threshold && enough, "{c}");
    assert_eq!(
        c["converged"].as_bool().unwrap(),
        gain < threshold && enough
    );
    let archive = std::fs::read_to_string(&out).unwrap();
    assert!(
        archive.contains(&format!("convergence = \"{key}\"  # ")),
        "{archive}"
    );
    let text = stdout(&coopnav(&["run", "--scenario", SMALL]));
    let said = match (key == "converged", gain < threshold) {
        (true, _) => "  converged: the last quarter of the run added ",
        (false, false) => "  not converged: the last quarter of the run added ",
        (false, true) => " analyses per gene are fewer than the 200 ",
    };
    assert!(text.contains(said), "{text}");
    if key != "converged" {
        assert!(text.contains("--effort thorough"), "{text}");
    }
}

#[test]
fn an_evaluation_limit_ends_at_a_level_end_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let whole = json_run(&["--scenario", SMALL]);
    let mut texts = Vec::new();
    for threads in ["1", "3"] {
        let out = dir.path().join(format!("t{threads}.toml"));
        let j = json_run(&[
            "--scenario",
            SMALL,
            "--max-evaluations",
            "150",
            "--threads",
            threads,
            "--out",
            &out.display().to_string(),
        ]);
        assert_eq!(j["stopped_by"], "max evaluations");
        assert_eq!(j["complete"], false);
        assert_eq!(j["deterministic"], true);
        let e = j["evaluations"].as_u64().unwrap();
        assert!(
            e >= 150 && e < whole["evaluations"].as_u64().unwrap(),
            "{e}"
        );
        texts.push(without_timing(&out));
    }
    assert_eq!(texts[0], texts[1]);
    assert!(texts[0].contains("stopped_by = \"max evaluations\""));
}

#[test]
fn a_time_limit_says_that_the_run_is_not_deterministic() {
    let o = coopnav(&["run", "--scenario", SMALL, "--time-limit", "0.000001"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("ended by --time-limit") && text.contains("(not deterministic)"),
        "{text}"
    );
    let j = json_run(&["--scenario", SMALL, "--time-limit", "0.000001"]);
    assert_eq!(j["deterministic"], false);
    assert_eq!(j["stopped_by"], "time limit");
}

#[test]
fn a_resumed_run_keeps_its_verdict_and_refuses_another_effort() {
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("run.ck");
    let ck_s = ck.display().to_string();
    let first = json_run(&["--scenario", SMALL, "--checkpoint", &ck_s]);
    assert_ne!(first["convergence"]["verdict"], "unknown");
    // Resuming the finished run: its hypervolume curve comes from the checkpoint.
    let again = json_run(&["--resume", &ck_s]);
    assert_eq!(again["convergence"], first["convergence"]);
    let o = coopnav(&["run", "--resume", &ck_s, "--effort", "thorough"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--effort differs from the resumed run's (schedule in"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_bad_effort_in_the_scenario_is_refused_at_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let path = SmallScenario::new()
        .replace("effort = \"schedule\"", "effort = \"lots\"")
        .write(dir.path(), "bad.toml");
    let o = coopnav(&["run", "--scenario", &path.display().to_string()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml:") && e.contains("optimizer.effort") && e.contains("`lots`"),
        "{e}"
    );
}
