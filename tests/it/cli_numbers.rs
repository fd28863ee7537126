//! What the commands print and accept as numbers and options: reference points and gains
//! bounded so that nothing printed or archived is infinite, every printed number in the
//! exponent form of docs/spec.md#output-conventions, `merge --trust` saying that its values
//! were not checked, thread counts capped, and options that would do nothing refused.

use crate::util::SMALL;
use crate::util::cli::{coopnav, stderr, stdout};
use coopnav::eval::Evaluator;
use coopnav::model::text::fixed;
use coopnav::model::{Design, Scenario};
use std::path::Path;

const PAPER: &str = "scenarios/paper-3uav.toml";
const PAPER_FC: &str = "tests/data/paper-fc.toml";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Refused as input: exit 2, nothing on stdout, no panic, and stderr names every `needle`.
fn assert_refused(o: &std::process::Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(o.stdout.is_empty(), "{}", stdout(o));
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` not in: {e}");
    }
}

/// The longest run of digits in `text` (long for a number printed without its exponent).
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn reference_points_that_overflow_the_hypervolume_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml");
    for bad in [
        "1e308,1e308,1e308",
        "1e200,1,1",
        "1,1.0000001e100,1",
        "0,1,1",
        "1,-5,1",
    ] {
        let o = coopnav(&[
            "run",
            "--scenario",
            SMALL,
            "--reference-point",
            bad,
            "--out",
            s(&out),
        ]);
        assert_refused(&o, &["--reference-point", "above 0 and at most 1e100"]);
        assert!(!out.exists(), "{bad}");
    }
    // The largest point accepted: (1e100)^3 = 1e300 bounds the hypervolume, which stays a
    // finite number in the JSON, the text and the archive.
    let o = coopnav(&[
        "run",
        "--scenario",
        SMALL,
        "--reference-point",
        "1e100,1e100,1e100",
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let hv = v["hypervolume"].as_f64().unwrap();
    // The front's points are nothing beside 1e100: the region is the whole box.
    assert!((hv / 1e300 - 1.0).abs() < 1e-12, "{hv}");
    let archive = std::fs::read_to_string(&out).unwrap();
    assert!(!archive.contains("inf"), "{archive}");
    let o = coopnav(&[
        "run",
        "--scenario",
        SMALL,
        "--reference-point",
        "1e100,1e100,1e100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("(reference point 1.0e100, 1.00e100, 1.0e100)"),
        "{text}"
    );
    assert!(longest_digit_run(&text) < 20, "{text}");
    // plot takes the same flag under the same bounds.
    let o = coopnav(&[
        "plot",
        "--archive",
        s(&out),
        "--scenario",
        SMALL,
        "--out",
        s(&dir.path().join("pics")),
        "--reference-point",
        "1e200,1e200,1e200",
    ]);
    assert_refused(&o, &["--reference-point", "at most 1e100"]);
}

#[test]
fn an_unmeetable_requirement_prints_the_worst_ratio_in_exponent_form() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(SMALL)
        .unwrap()
        .replace("requirement = 0.5", "requirement = 1e-12");
    let path = dir.path().join("strict.toml");
    std::fs::write(&path, &text).unwrap();
    let o = coopnav(&["run", "--scenario", s(&path)]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    // The richest design's ratio, as the evaluator (and `evaluate`) finds it.
    let scenario = Scenario::load(&path).unwrap();
    let rich = Evaluator::new(&scenario).evaluate(&Design::richest(&scenario));
    let ratio = rich.baselines[0].worst_ratio;
    assert!(ratio >= 1e9, "{ratio}");
    assert!(
        e.contains(&format!("baseline 1: {}", fixed(ratio, 6))),
        "{e}"
    );
    assert!(longest_digit_run(&e) < 10, "{e}");
}

#[test]
fn gains_and_separations_beyond_their_bounds_are_refused() {
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--scenario",
            PAPER,
            "--design",
            PAPER_FC,
            "--runs",
            "1",
        ];
        args.extend_from_slice(extra);
        coopnav(&args)
    };
    let o = sim(&["--gains", "1.7e308,1,1"]);
    assert_refused(&o, &["--gains", "at most 1e100", "1.7e308"]);
    assert!(!stderr(&o).contains("inf"), "{}", stderr(&o));
    // The largest gains accepted are unstable, with a finite radius in exponent form.
    let o = sim(&["--gains", "1e100,1,1"]);
    assert_refused(&o, &["--gains", "spectral radius", "e97"]);
    assert!(!stderr(&o).contains("inf"), "{}", stderr(&o));
    assert!(longest_digit_run(&stderr(&o)) < 10, "{}", stderr(&o));
    // --min-separation takes the range of the scenario key `analysis.min_separation`.
    for bad in ["1.5e6", "-1", "inf"] {
        let o = sim(&[&format!("--min-separation={bad}")]);
        assert_refused(&o, &["--min-separation", "from 0 to 1e6 m"]);
    }
    let o = sim(&["--min-separation", "1e6", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["min_separation"], 1e6);
}

/// A run archive of the small scenario whose first solution claims a sensor cost of 1 (no
/// design costs that little: the evaluator corrects it).
fn forged_archive(dir: &Path) -> std::path::PathBuf {
    let run = dir.join("run.toml");
    let o = coopnav(&["run", "--scenario", SMALL, "--out", s(&run)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&run).unwrap();
    let first = text
        .lines()
        .find(|l| l.starts_with("sensor_cost"))
        .unwrap()
        .to_string();
    let forged = dir.join("forged.toml");
    std::fs::write(&forged, text.replacen(&first, "sensor_cost = 1.0", 1)).unwrap();
    forged
}

#[test]
fn a_trusted_merge_says_its_values_were_not_checked() {
    let dir = tempfile::tempdir().unwrap();
    let forged = forged_archive(dir.path());
    let merge = |out: &Path, trust: bool| {
        let mut args = vec!["merge", s(&forged), "--scenario", SMALL, "--out", s(out)];
        if trust {
            args.push("--trust");
        }
        let o = coopnav(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (stdout(&o), std::fs::read_to_string(out).unwrap())
    };
    let trusted = dir.path().join("trusted.toml");
    let (text, file) = merge(&trusted, true);
    assert!(
        text.contains("taken as stored (--trust), not re-evaluated"),
        "{text}"
    );
    assert!(file.contains("sensor_cost = 1.0"), "{file}");
    let table: toml::Table = toml::from_str(&file).unwrap();
    assert_eq!(table["run"]["trusted"].as_bool(), Some(true), "{file}");
    // Re-evaluated: nothing of the kind.
    let checked = dir.path().join("checked.toml");
    let (text, file) = merge(&checked, false);
    assert!(!text.contains("--trust"), "{text}");
    assert!(!file.contains("trusted"), "{file}");

    // evaluate warns of the trusted archive, and prints the evaluator's values either way.
    let evaluate = |archive: &Path| {
        let o = coopnav(&[
            "evaluate",
            "--scenario",
            SMALL,
            "--design",
            s(archive),
            "--index",
            "1",
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        (stdout(&o), stderr(&o))
    };
    let (json_trusted, warned) = evaluate(&trusted);
    assert!(
        warned.contains(&format!("warning: {}", s(&trusted))) && warned.contains("--trust"),
        "{warned}"
    );
    let (json_forged, quiet) = evaluate(&forged);
    assert!(!quiet.contains("--trust"), "{quiet}");
    assert_eq!(json_trusted, json_forged);
    let v: serde_json::Value = serde_json::from_str(&json_trusted).unwrap();
    assert!(v["sensor_cost"].as_f64().unwrap() > 1.0, "{v}");
    // simulate --archive and plot show the stored values: they warn too.
    let o = coopnav(&[
        "simulate",
        "--scenario",
        SMALL,
        "--archive",
        s(&trusted),
        "--runs",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("merged with --trust"), "{}", stderr(&o));
    let pics = dir.path().join("pics");
    for (archive, warned) in [(&trusted, true), (&checked, false)] {
        let o = coopnav(&[
            "plot",
            "--archive",
            s(archive),
            "--scenario",
            SMALL,
            "--out",
            s(&pics),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            stderr(&o).contains("merged with --trust"),
            warned,
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn more_threads_than_four_per_core_are_capped_with_a_warning() {
    let cores = std::thread::available_parallelism().unwrap().get();
    let asked = (4 * cores + 1).to_string();
    let o = coopnav(&["run", "--scenario", SMALL, "--threads", &asked, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "warning: --threads {asked} is more than 4 per core"
        )),
        "{e}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["threads"], 4 * cores);
    // Up to the cap the count is taken as given, without a word.
    let at_cap = (4 * cores).to_string();
    let o = coopnav(&["run", "--scenario", SMALL, "--threads", &at_cap, "--json"]);
    assert!(!stderr(&o).contains("--threads"), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["threads"], 4 * cores);
}

#[test]
fn options_that_would_do_nothing_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml");
    for (extra, flag) in [
        (vec!["--checkpoint-every", "5"], "--checkpoint-every"),
        (vec!["--population", "8"], "--population"),
        (
            vec!["--algorithm", "nsga2", "--population", "8", "--chains", "2"],
            "--chains",
        ),
        (
            vec!["--algorithm", "nsga2", "--neighbourhood", "paper"],
            "--neighbourhood",
        ),
    ] {
        let mut args = vec!["run", "--scenario", SMALL, "--out", s(&out)];
        args.extend_from_slice(&extra);
        let o = coopnav(&args);
        assert_refused(&o, &[&format!("{flag} would do nothing")]);
        assert!(!out.exists(), "{extra:?}");
    }
    // With what they act on, they are taken.
    let ck = dir.path().join("c.json");
    let o = coopnav(&[
        "run",
        "--scenario",
        SMALL,
        "--checkpoint",
        s(&ck),
        "--checkpoint-every",
        "5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = coopnav(&["run", "--resume", s(&ck), "--checkpoint-every", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Harmless ones are a warning.
    let o = coopnav(&["run", "--scenario", SMALL, "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: --force does nothing"),
        "{}",
        stderr(&o)
    );
    let o = coopnav(&[
        "bench",
        "--scenario",
        PAPER,
        "--designs",
        PAPER_FC,
        "--seconds",
        "0.01",
        "--walk",
        "--warm",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: --warm does nothing with --walk"),
        "{}",
        stderr(&o)
    );
}
