//! `coopnav run` and `coopnav plot` end to end, with the built binary.

use crate::util::cli::coopnav;
use crate::util::{SMALL, SmallScenario};
use std::path::Path;

fn scenario() -> String {
    SMALL.to_string()
}

#[test]
fn run_writes_an_archive_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml");
    let out_s = out.to_str().unwrap();
    let sc = scenario();
    let o = coopnav(&[
        "run",
        "--scenario",
        &sc,
        "--seed",
        "4",
        "--out",
        out_s,
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Not a terminal: no progress line on stderr.
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let size = v["archive_size"].as_u64().unwrap();
    assert!(size >= 1);
    assert_eq!(v["seed"], 4);
    // 11 levels of 20 candidates, less the first ones, whose place the cost descents and the
    // polish take: at most 220 / 2 = 110 analyses together, so at most six levels
    // (tests/it/optimize_chains.rs, progress_goes_through_the_phases).
    let candidates = v["candidates"].as_u64().unwrap();
    assert!(
        candidates.is_multiple_of(20) && (5 * 20..=10 * 20).contains(&candidates),
        "{candidates}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.matches("[[solution]]").count() as u64, size);
    assert!(
        text.contains("[run]") && text.contains("seed = 4") && text.contains("reference_point")
    );
    // Every archived design evaluates to its written objectives and is feasible.
    for k in 1..=size {
        let e = coopnav(&[
            "evaluate",
            "--scenario",
            &sc,
            "--design",
            out_s,
            "--index",
            &k.to_string(),
            "--json",
        ]);
        assert!(e.status.success());
        let ev: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
        assert_eq!(ev["feasible"], true);
    }
    // No overwrite without --force; the file is untouched.
    let again = coopnav(&["run", "--scenario", &sc, "--seed", "5", "--out", out_s]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    let forced = coopnav(&[
        "run",
        "--scenario",
        &sc,
        "--seed",
        "5",
        "--out",
        out_s,
        "--force",
    ]);
    assert!(forced.status.success());
    assert!(std::fs::read_to_string(&out).unwrap().contains("seed = 5"));
}

#[test]
fn same_seed_same_file_apart_from_timing() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario();
    let strip = |p: &Path| -> String {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("elapsed_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let a = dir.path().join("a.toml");
    let b = dir.path().join("b.toml");
    for p in [&a, &b] {
        let o = coopnav(&[
            "run",
            "--scenario",
            &sc,
            "--neighbourhood",
            "paper",
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success());
    }
    assert_eq!(strip(&a), strip(&b));
}

#[test]
fn bad_arguments_are_input_errors() {
    let o = coopnav(&["run", "--scenario", &scenario(), "--neighbourhood", "wild"]);
    assert_eq!(o.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/a.toml");
    let o = coopnav(&[
        "run",
        "--scenario",
        &scenario(),
        "--out",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
}

#[test]
fn impossible_requirements_fail_plainly() {
    let dir = tempfile::tempdir().unwrap();
    let sc = SmallScenario::new()
        .replace("requirement = 0.3", "requirement = 1e-7")
        .write(dir.path(), "hard.toml");
    let o = coopnav(&["run", "--scenario", sc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no design can meet the requirements") && err.contains("baseline 2"),
        "{err}"
    );
}

#[test]
fn plot_draws_the_projections() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("a.toml");
    let sc = scenario();
    let o = coopnav(&["run", "--scenario", &sc, "--out", archive.to_str().unwrap()]);
    assert!(o.status.success());
    let pics = dir.path().join("pics/nested");
    let p = coopnav(&[
        "plot",
        "--archive",
        archive.to_str().unwrap(),
        "--scenario",
        &sc,
        "--out",
        pics.to_str().unwrap(),
    ]);
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    for set in ["weighted", "baseline1-loose", "baseline2-tight"] {
        for proj in ["cost-comm", "cost-comp", "comm-comp"] {
            let f = pics.join(format!("{set}-{proj}.svg"));
            let svg =
                std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            assert!(
                svg.contains("<svg") && svg.contains("<circle"),
                "{}",
                f.display()
            );
        }
    }
}

/// Hypervolume by brute force: the union of boxes on the grid of every coordinate.
fn grid_hypervolume(points: &[[f64; 3]], r: [f64; 3]) -> f64 {
    let pts: Vec<[f64; 3]> = points
        .iter()
        .copied()
        .filter(|p| (0..3).all(|k| p[k] < r[k]))
        .collect();
    let axis = |k: usize| {
        let mut v: Vec<f64> = pts.iter().map(|p| p[k]).chain([r[k]]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (xs, ys, zs) = (axis(0), axis(1), axis(2));
    let mut total = 0.0;
    for i in 0..xs.len() - 1 {
        for j in 0..ys.len() - 1 {
            for k in 0..zs.len() - 1 {
                if pts
                    .iter()
                    .any(|p| p[0] <= xs[i] && p[1] <= ys[j] && p[2] <= zs[k])
                {
                    total += (xs[i + 1] - xs[i]) * (ys[j + 1] - ys[j]) * (zs[k + 1] - zs[k]);
                }
            }
        }
    }
    total
}

fn archive_points(path: &Path) -> Vec<[f64; 3]> {
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["solution"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let f = |k: &str| s[k].as_float().unwrap();
            [
                f("sensor_cost"),
                f("communication_cost"),
                f("computation_complexity"),
            ]
        })
        .collect()
}

#[test]
fn threads_do_not_change_the_file_and_the_reference_point_is_used() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario();
    let mut texts = Vec::new();
    let mut hvs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.toml"));
        let o = coopnav(&[
            "run",
            "--scenario",
            &sc,
            "--threads",
            threads,
            "--chains",
            "4",
            "--reference-point",
            "3000,10,900",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["chains"], 4);
        assert_eq!(v["threads"].as_u64().unwrap().to_string(), threads);
        assert_eq!(
            v["reference_point"],
            serde_json::json!([3000.0, 10.0, 900.0])
        );
        let expect = grid_hypervolume(&archive_points(&out), [3000.0, 10.0, 900.0]);
        let hv = v["hypervolume"].as_f64().unwrap();
        assert!(
            expect > 0.0 && (hv - expect).abs() <= 1e-9 * expect,
            "{hv} {expect}"
        );
        hvs.push(hv);
        texts.push(
            std::fs::read_to_string(&out)
                .unwrap()
                .lines()
                .filter(|l| !l.starts_with("elapsed_s"))
                .collect::<Vec<_>>()
                .join("\n"),
        );
    }
    assert_eq!(texts[0], texts[1]);
    // plot prints the hypervolume at the same point.
    let archive = dir.path().join("t1.toml");
    let p = coopnav(&[
        "plot",
        "--archive",
        archive.to_str().unwrap(),
        "--scenario",
        &sc,
        "--out",
        dir.path().join("pics").to_str().unwrap(),
        "--reference-point",
        "3000,10,900",
    ]);
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    let line = String::from_utf8_lossy(&p.stdout).to_string();
    assert!(
        line.contains(&format!("hypervolume {:.6e}", hvs[0])),
        "{line}"
    );
    for bad in ["1,2", "a,b,c", "1,2,nan"] {
        let o = coopnav(&["run", "--scenario", &sc, "--reference-point", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--reference-point"));
    }
    let o = coopnav(&["run", "--scenario", &sc, "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
}
