//! The flight-risk flag (docs/spec.md §4, "Flight risk") on hand-built designs whose chains are
//! worked out by hand, and the requirement margin of `run --margin` and `[analysis] margin`
//! (docs/spec.md §4, "Margin"): its bad input, what the archive records, and that margin 1 is
//! today's run byte for byte.

use crate::util::cli::{coopnav, stderr, write};

use coopnav::eval::Evaluator;
use coopnav::eval::risk::{LINK_RATIO, design_risk};
use coopnav::model::design::LAYER_RANGE;
use coopnav::model::{Design, Scenario, SensorConfig, Topology};

/// Three UAVs standing still on the x axis, `spacing` m apart, initial variance 1 (so every
/// link's relative standard deviation is sqrt 2), one baseline.
fn line_scenario(spacing: f64) -> Scenario {
    Scenario::from_toml_str(&scenario_text(spacing), "line-3uav.toml").unwrap()
}

/// GNSS on the UAVs of `gnss` (fused by their own filters), UWB on all three; the range A-B
/// used for B and the range B-C used for C; every UAV its own filter.
fn chain_design(gnss: [u8; 3]) -> Design {
    let mut t = Topology::empty(3);
    for i in 0..3 {
        t.set_mt(LAYER_RANGE, i, i, gnss[i] > 0);
    }
    t.set_mt(LAYER_RANGE, 0, 1, true);
    t.set_mt(LAYER_RANGE, 1, 2, true);
    Design {
        sc: SensorConfig {
            gnss: gnss.to_vec(),
            uwb: vec![1, 1, 1],
            vision: vec![0, 0, 0],
        },
        topologies: vec![t],
    }
}

#[test]
fn a_chain_of_ranges_from_the_gnss_uav_is_flagged_with_its_hops_and_lengths() {
    // 2 m links under a relative standard deviation of sqrt 2: 1.41 deviations, below 3.
    let s = line_scenario(2.0);
    let risk = design_risk(&s, &chain_design([1, 0, 0]));
    assert_eq!(risk.len(), 1);
    let uavs: Vec<usize> = risk[0].iter().map(|r| r.uav).collect();
    assert_eq!(uavs, [1, 2], "A has its fix; B and C rest on the ranges");
    let (b, c) = (&risk[0][0], &risk[0][1]);
    assert_eq!((b.chain.len(), b.anchor()), (1, Some(0)));
    assert_eq!((c.chain.len(), c.anchor()), (2, Some(0)));
    assert_eq!(
        c.chain.iter().map(|l| (l.from, l.to)).collect::<Vec<_>>(),
        [(0, 1), (1, 2)]
    );
    assert_eq!(c.link_lengths(), (2.0, 2.0));
    assert_eq!(c.chain[0].relative_std, 2f64.sqrt());
    assert_eq!(c.initial_std, 1.0);
    assert!(c.ranges_only());
    let reason = c.reason();
    for part in [
        "UAV 3 has no absolute fix",
        "ranges of 2.0 m",
        "2 hops from UAV 1's GNSS",
        "1.0 m initial standard deviation",
        "mirror image",
    ] {
        assert!(reason.contains(part), "{part:?} in {reason}");
    }
}

#[test]
fn gnss_everywhere_is_not_flagged() {
    let s = line_scenario(2.0);
    assert_eq!(design_risk(&s, &chain_design([1, 1, 1])), vec![vec![]]);
}

#[test]
fn links_of_three_relative_deviations_or_more_are_not_flagged() {
    // The threshold is 3 sqrt 2 = 4.243 m: just below it both flagged, just above neither.
    let edge = LINK_RATIO * 2f64.sqrt();
    let below = design_risk(&line_scenario(edge * 0.99), &chain_design([1, 0, 0]));
    assert_eq!(below[0].len(), 2);
    assert!(below[0].iter().all(|r| r.weak_chain()));
    let above = design_risk(&line_scenario(edge * 1.01), &chain_design([1, 0, 0]));
    // Above it no chain is weak. Both ranges are interaction measurements of B's and C's own
    // filters, which have no local measurement: their local covariance is the prior
    // propagated, 1 + t^2 + t^4 / 4 = 9 per axis at the window's end (t = 2 s), so 4.3 m
    // links are below 3 local deviations and the interaction rule flags both.
    assert_eq!(above[0].len(), 2);
    assert!(
        above[0]
            .iter()
            .all(|r| !r.weak_chain() && r.interaction.is_some())
    );
}

#[test]
fn a_uav_no_chain_reaches_is_flagged_without_an_anchor() {
    // GNSS on C only: the A-B range informs B, but neither A nor B reaches C's fix.
    let s = line_scenario(10.0);
    let mut d = chain_design([0, 0, 1]);
    d.topologies[0].set_mt(LAYER_RANGE, 1, 2, false);
    let risk = &design_risk(&s, &d)[0];
    assert_eq!(risk.iter().map(|r| r.uav).collect::<Vec<_>>(), [0, 1]);
    assert!(
        risk.iter()
            .all(|r| r.chain.is_empty() && r.anchor().is_none())
    );
    assert!(
        risk[1]
            .reason()
            .contains("no chain of ranges and bearings reaches one")
    );
}

#[test]
fn evaluate_shows_the_flag_in_its_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let s = line_scenario(2.0);
    let d = chain_design([1, 0, 0]);
    let sc = write(&dir, "s.toml", &scenario_text(2.0));
    let df = write(&dir, "d.toml", &d.to_toml(&s, ""));
    let o = coopnav(&["evaluate", "--scenario", &sc, "--design", &df, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["at_risk"], true);
    let risk = &j["baselines"][0]["risk"];
    assert_eq!(risk[1]["uav"], 3);
    assert_eq!(risk[1]["hops"], 2);
    assert_eq!(risk[1]["anchor"], 1);
    assert_eq!(risk[1]["shortest_link"], 2.0);
    assert_eq!(risk[1]["ranges_only"], true);
    let keys: Vec<&String> = j.as_object().unwrap().keys().collect();
    assert_eq!(
        keys.last().map(|k| k.as_str()),
        Some("at_risk"),
        "added last"
    );
    let text = coopnav(&["evaluate", "--scenario", &sc, "--design", &df]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("flight risk"), "{text}");
    assert!(text.contains("UAV 2 has no absolute fix"), "{text}");
}

/// The text of [`line_scenario`], as a file holds it.
fn scenario_text(spacing: f64) -> String {
    format!(
        "name = \"line-3uav\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\nhorizon_steps = 20\n\
         settle_steps = 10\n\
         [[agent]]\nname = \"A\"\nstate = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\ninitial_variance = 1.0\n\
         [[agent]]\nname = \"B\"\nstate = [{spacing:?}, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         initial_variance = 1.0\n\
         [[agent]]\nname = \"C\"\nstate = [{:?}, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         initial_variance = 1.0\n\
         [sensors.gnss]\ncost = [0, 250]\nreference_variance = 1.0\n\
         [sensors.uwb]\ncost = [0, 100]\nreference_variance = 0.05\n\
         [sensors.vision]\ncost = [0, 150]\nreference_variance = 0.001\n\
         [[baseline]]\nname = \"cruise\"\nweight = 1.0\nrequirement = 1e6\n",
        2.0 * spacing
    )
}

const TINY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny-2uav.toml");

/// Runs `run` on tiny-2uav with `extra` arguments, writing the archive to `out`.
fn run_tiny(out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "--scenario", TINY, "--out", out];
    args.extend_from_slice(extra);
    coopnav(&args)
}

/// The archive's text without its `elapsed_s` line (the one value a rerun changes).
fn without_elapsed(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("elapsed_s"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_margin_outside_zero_to_one_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml").display().to_string();
    for m in ["0", "-0.5", "1.5", "NaN", "inf"] {
        let o = run_tiny(&out, &[&format!("--margin={m}")]);
        assert_eq!(o.status.code(), Some(2), "--margin {m}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--margin must be a fraction"), "{e}");
        assert!(
            !dir.path().join("a.toml").exists(),
            "--margin {m} wrote the archive"
        );
    }
    let text = std::fs::read_to_string(TINY).unwrap() + "\n[analysis]\nmargin = 1.5\n";
    let sc = write(&dir, "s.toml", &text);
    let o = coopnav(&["run", "--scenario", &sc, "--out", &out]);
    assert_eq!(o.status.code(), Some(2));
    let line = text.lines().count();
    let e = stderr(&o);
    assert!(
        e.contains(&format!("s.toml:{line}:10: key `analysis.margin`")),
        "{e}"
    );
}

#[test]
fn a_negative_margin_after_a_space_gets_the_range_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml").display().to_string();
    for m in ["-0.5", "-1e3"] {
        let o = run_tiny(&out, &["--margin", m]);
        assert_eq!(o.status.code(), Some(2), "--margin {m}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--margin must be a fraction"), "{e}");
        assert!(!e.contains("unexpected argument"), "{e}");
        assert!(!dir.path().join("a.toml").exists());
    }
}

#[test]
fn a_margin_the_richest_design_cannot_meet_names_the_phase_and_writes_nothing() {
    let s = Scenario::load(std::path::Path::new(TINY)).unwrap();
    let richest = Evaluator::new(&s).evaluate(&Design::richest(&s));
    let r: Vec<f64> = richest.baselines.iter().map(|b| b.worst_ratio).collect();
    // Between the two phases' ratios: only the phase with the larger one is missed.
    let (hi, lo) = if r[0] > r[1] { (0, 1) } else { (1, 0) };
    assert!(r[hi] > r[lo]);
    let m = (r[hi] + r[lo]) / 2.0;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml").display().to_string();
    let o = run_tiny(&out, &["--margin", &m.to_string()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    let name = |b: usize| format!("baseline {} `{}`", b + 1, s.baselines[b].name);
    assert!(e.contains(&name(hi)), "{e}");
    assert!(!e.contains(&name(lo)), "{e}");
    assert!(e.contains("nothing was written"), "{e}");
    assert!(!dir.path().join("a.toml").exists());
}

/// The largest worst ratio, against `s`'s written requirements, of the designs of archive text
/// `text`.
fn largest_ratio(s: &Scenario, text: &str) -> f64 {
    let archive = coopnav::model::archive_file::archive_from_toml_str(text, "a.toml", s).unwrap();
    assert!(!archive.solutions.is_empty());
    let mut evaluator = Evaluator::new(s);
    archive
        .solutions
        .iter()
        .flat_map(|sol| evaluator.evaluate(&sol.design).baselines)
        .map(|b| b.worst_ratio)
        .fold(0.0, f64::max)
}

#[test]
fn a_margin_is_recorded_and_every_design_keeps_it_against_the_written_requirement() {
    // tiny-3uav's own front has a design above 0.9 of a requirement (0.998), so a margin
    // that did not reach the analysis would show.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny-3uav.toml");
    let s = Scenario::load(std::path::Path::new(path)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.toml").display().to_string();
    let tight = dir.path().join("tight.toml").display().to_string();
    assert!(
        coopnav(&["run", "--scenario", path, "--out", &plain])
            .status
            .success()
    );
    let o = coopnav(&[
        "run",
        "--scenario",
        path,
        "--out",
        &tight,
        "--margin",
        "0.9",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&tight).unwrap();
    assert!(text.contains("\nmargin = 0.9 "), "{text}");
    let fingerprint = |t: &str| {
        let v: toml::Value = toml::from_str(t).unwrap();
        v["run"]["fingerprint"].as_str().unwrap().to_string()
    };
    let plain_text = std::fs::read_to_string(&plain).unwrap();
    assert!(!plain_text.contains("margin"));
    assert_ne!(fingerprint(&text), fingerprint(&plain_text));
    assert!(largest_ratio(&s, &plain_text) > 0.9);
    // Against the written requirement (margin 1), every design has 10 % to spare.
    assert!(largest_ratio(&s, &text) <= 0.9);
}

#[test]
fn margin_one_is_todays_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.toml").display().to_string();
    let one = dir.path().join("one.toml").display().to_string();
    let key = dir.path().join("key.toml").display().to_string();
    assert!(run_tiny(&plain, &[]).status.success());
    assert!(run_tiny(&one, &["--margin", "1"]).status.success());
    let text = std::fs::read_to_string(TINY).unwrap() + "\n[analysis]\nmargin = 1.0\n";
    let sc = write(&dir, "s.toml", &text);
    assert!(
        coopnav(&["run", "--scenario", &sc, "--out", &key])
            .status
            .success()
    );
    let read = |p: &str| without_elapsed(&std::fs::read_to_string(p).unwrap());
    assert_eq!(read(&plain), read(&one));
    assert_eq!(read(&plain), read(&key));
}

#[test]
fn a_resumed_run_keeps_its_margin_and_refuses_another() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.toml").display().to_string();
    let ck = dir.path().join("ck.json").display().to_string();
    let o = run_tiny(&out, &["--margin", "0.9", "--checkpoint", &ck]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = std::fs::read_to_string(&out).unwrap();
    let ck_text = std::fs::read_to_string(&ck).unwrap();
    assert!(ck_text.contains("\"margin\":0.9"), "{ck_text}");
    let o = coopnav(&["run", "--resume", &ck, "--margin", "0.8"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--margin differs"), "{}", stderr(&o));
    let o = coopnav(&["run", "--resume", &ck, "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = std::fs::read_to_string(&out).unwrap();
    assert_eq!(without_elapsed(&first), without_elapsed(&again));
}
