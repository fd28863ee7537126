use super::*;
use crate::model::FileError;
use crate::model::fingerprint::fingerprint;

#[test]
fn bounded_counts_name_their_own_bounds() {
    let with = |line: &str| {
        let text = PAPER_SCENARIO.replace("[optimizer]", &format!("[optimizer]\n{line}"));
        Scenario::from_toml_str(&text, "x.toml").map(|s| s.optimizer.descents)
    };
    assert_eq!(with("descents = 10000").ok(), Some(10_000));
    assert_eq!(with("descents = 0").ok(), Some(0));
    for (line, says) in [
        (
            "descents = -1",
            "must be a whole number from 0 to 10000, got -1",
        ),
        ("descents = 10001", "must be at most 10000, got 10001"),
        ("chains = 0", "must be a whole number from 1 to 4096, got 0"),
        ("population = 100001", "must be at most 100000, got 100001"),
    ] {
        match with(line) {
            Err(e) => assert!(e.to_string().contains(says), "{line}: {e}"),
            Ok(_) => panic!("{line} was accepted"),
        }
    }
}

#[test]
fn embedded_paper_scenario_is_table_4() {
    let s = Scenario::from_toml_str(PAPER_SCENARIO, "paper").unwrap();
    assert_eq!(s.n(), 3);
    assert_eq!(s.agents[1].state, [2.0, 0.0, 1.0, 0.0, 1.0, 1.0]);
    assert_eq!(s.agents[2].estimate, [5.0, 2.0, 3.0, 4.0, 3.0, 3.0]);
    assert_eq!(s.sensors.gnss.cost, vec![0.0, 250.0, 350.0, 450.0]);
    assert_eq!(s.baselines[0].requirement, [0.23; 6]);
    assert_eq!(s.baselines[1].weight, 0.3);
    assert_eq!(s.optimizer.p_nbhd, 0.35);
    assert_eq!(s.optimizer.neighbourhood, Neighbourhood::Adaptive);
}

fn err(text: &str) -> FileError {
    Scenario::from_toml_str(text, "s.toml").unwrap_err()
}

fn with(replace: &str, by: &str) -> String {
    assert!(PAPER_SCENARIO.contains(replace), "{replace}");
    PAPER_SCENARIO.replacen(replace, by, 1)
}

#[test]
fn bad_values_name_key_and_line() {
    let e = err(&with(
        "reference_variance = 1.0",
        "reference_variance = -1.0",
    ));
    assert_eq!(e.key, "sensors.gnss.reference_variance");
    assert!(e.position.is_some());
    let e = err(&with("weight = 0.7", "weight = 0"));
    assert_eq!(e.key, "baseline[1].weight");
    let e = err(&with("settle_steps = 100", "settle_steps = 300"));
    assert_eq!(e.key, "dynamics.settle_steps");
    let e = err(&with("requirement = 0.17", "requirement = [1, 2]"));
    assert_eq!(e.key, "baseline[2].requirement");
    let line = e.position.unwrap().0;
    let expected = PAPER_SCENARIO
        .lines()
        .position(|l| l.contains("requirement = 0.17"))
        .unwrap()
        + 1;
    assert_eq!(line, expected);
}

#[test]
fn unknown_and_missing_keys_are_refused() {
    let e = err(&with("accel_noise", "acel_noise"));
    assert!(e.message.contains("acel_noise"), "{e}");
    assert!(e.position.is_some());
    let e = err(&with("horizon_steps = 200", "horizon_steps = 200.5"));
    assert!(e.position.is_some(), "{e}");
}

#[test]
fn the_analysis_table_is_opt_in_and_checked() {
    assert_eq!(Scenario::paper().analysis, AnalysisOptions::default());
    assert_eq!(Scenario::paper().analysis.min_separation, 0.0);
    let on = format!("{PAPER_SCENARIO}\n[analysis]\nmin_separation = 2.5\n");
    let s = Scenario::from_toml_str(&on, "s.toml").unwrap();
    assert_eq!(s.analysis.min_separation, 2.5);
    for bad in ["-1.0", "nan", "inf", "1e7", "\"2\""] {
        let text = format!("{PAPER_SCENARIO}\n[analysis]\nmin_separation = {bad}\n");
        let e = err(&text);
        assert!(
            e.key == "analysis.min_separation" || e.message.contains("min_separation"),
            "{bad}: {e}"
        );
        assert!(e.position.is_some(), "{bad}: {e}");
    }
    // An unknown key of the table is refused (a typo of `margin`, which exists).
    let e = err(&format!("{PAPER_SCENARIO}\n[analysis]\nmargins = 0.9\n"));
    assert!(e.message.contains("margins"), "{e}");
    let tight = format!("{PAPER_SCENARIO}\n[analysis]\nmargin = 0.9\n");
    assert_eq!(
        Scenario::from_toml_str(&tight, "s.toml")
            .unwrap()
            .analysis
            .margin,
        0.9
    );
    for bad in ["0", "1.5", "-1.0", "nan", "1e-300"] {
        let e = err(&format!("{PAPER_SCENARIO}\n[analysis]\nmargin = {bad}\n"));
        assert_eq!(e.key, "analysis.margin", "{bad}: {e}");
        assert!(e.position.is_some(), "{bad}: {e}");
    }
}

#[test]
fn level_lists_must_agree() {
    let e = err(&with("cost = [0, 100, 150, 200]", "cost = [0, 100, 150]"));
    assert_eq!(e.key, "sensors.uwb.cost");
}

#[test]
fn weights_normalise_without_overflow() {
    let both = with("weight = 0.7", "weight = 1e308").replacen(
        "weight = 0.3",
        "weight = 1.7976931348623157e308",
        1,
    );
    let s = Scenario::from_toml_str(&both, "s").unwrap();
    let w = s.normalized_weights();
    assert!(
        (w[0] - 1.0 / (1.0 + f64::MAX / 1e308)).abs() < 1e-15,
        "{w:?}"
    );
    assert!((w[0] + w[1] - 1.0).abs() < 1e-15, "{w:?}");
    let s = Scenario::from_toml_str(&with("weight = 0.7", "weight = 1e-300"), "s").unwrap();
    assert_eq!(s.normalized_weights(), vec![1e-300 / 0.3, 1.0]);
    assert_eq!(Scenario::paper().normalized_weights(), vec![0.7, 0.3]);
}

#[test]
fn shipped_scenarios_are_valid_and_named_as_their_files() {
    for (name, _) in SHIPPED_SCENARIOS {
        let embedded = Scenario::shipped(name).unwrap();
        assert_eq!(embedded.name, name);
        // The same problem as the file, path files included.
        let file = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let loaded = Scenario::load(std::path::Path::new(&file)).unwrap();
        assert_eq!(fingerprint(&embedded), fingerprint(&loaded), "{name}");
    }
    assert!(Scenario::shipped("my-own").is_none());
}

#[test]
fn range_bounds_are_included_and_outside_refused() {
    for (from, ok, bad, key) in [
        ("dt = 0.1", "dt = 1e3", "dt = 1.0001e3", "dynamics.dt"),
        ("dt = 0.1", "dt = 1e-6", "dt = 9e-7", "dynamics.dt"),
        (
            "initial_variance = 5.0",
            "initial_variance = 1e12",
            "initial_variance = 2e12",
            "agent[1].initial_variance",
        ),
        (
            "heading = 0.0",
            "heading = -1e3",
            "heading = -1001",
            "agent[1].heading",
        ),
    ] {
        // Coarse sensors, so that the precision spread (tested below) admits the extremes.
        let roomy = |t: String| {
            t.replace("reference_variance = 1.0 ", "reference_variance = 1e12 ")
                .replace("reference_variance = 0.05 ", "reference_variance = 1e12 ")
                .replace("reference_variance = 0.001 ", "reference_variance = 1e12 ")
        };
        let text = roomy(with(from, ok));
        assert!(Scenario::from_toml_str(&text, "s").is_ok(), "{ok}");
        assert_eq!(err(&roomy(with(from, bad))).key, key);
    }
}

#[test]
fn the_precision_spread_is_bounded_and_its_bounds_included() {
    // Paper: r_min = 0.001 / 3 (vision, level 3), dt = 0.1, q = 0.01. The prior term
    // P0 max(1, 1e5 dt^4) / r_min = 10 P0 / r_min reaches a bound b exactly at
    // P0 = b / 10 * 0.001 / 3 (a hair below: 1e5 * 0.1^4 rounds above 10).
    let p0_at = |bound: f64| bound / 10.0 * (0.001 / 3.0) * (1.0 - 1e-14);
    let scenario = |p0: f64| {
        with(
            "initial_variance = 5.0",
            &format!("initial_variance = {p0:e}"),
        )
    };
    let warned = |p0: f64| {
        let (_, w) = Scenario::from_toml_str_with_warnings(&scenario(p0), "s").unwrap();
        w.iter().map(|e| e.key.clone()).collect::<Vec<_>>()
    };
    // Up to the accurate bound: accepted without a word.
    let p0 = p0_at(PRECISION_SPREAD_ACCURATE);
    let s = Scenario::from_toml_str(&scenario(p0), "s").unwrap();
    let spread = precision_spread(p0, &s.dynamics, &s.sensors);
    assert!(
        (spread / PRECISION_SPREAD_ACCURATE - 1.0).abs() < 1e-12,
        "{spread:e}"
    );
    assert!(warned(p0).is_empty());
    // Above it and up to the limit: accepted with a warning naming the key.
    assert_eq!(warned(p0 * 1.01), ["agent[1].initial_variance"]);
    let p0 = p0_at(PRECISION_SPREAD_LIMIT);
    let s = Scenario::from_toml_str(&scenario(p0), "s").unwrap();
    let spread = precision_spread(p0, &s.dynamics, &s.sensors);
    assert!(
        (spread / PRECISION_SPREAD_LIMIT - 1.0).abs() < 1e-12,
        "{spread:e}"
    );
    assert_eq!(warned(p0), ["agent[1].initial_variance"]);
    // Above the limit: refused.
    assert_eq!(err(&scenario(p0 * 1.01)).key, "agent[1].initial_variance");
    // The noise term 1e5 q dt^4 / r_min: dt = 100, q = 1e3 gives 3e19 (the prior term
    // 1e5 P0 dt^4 / r_min only 1.5e17).
    let noisy = with("dt = 0.1", "dt = 100").replacen("accel_noise = 0.01", "accel_noise = 1e3", 1);
    let e = err(&noisy);
    assert_eq!(e.key, "dynamics.accel_noise");
    assert!(e.position.is_some());
}

#[test]
fn warnings_name_key_and_line() {
    let text = with("cost = [0, 150, 200, 250]", "cost = [5, 150, 140, 250]");
    let (_, w) = Scenario::from_toml_str_with_warnings(&text, "s").unwrap();
    let keys: Vec<&str> = w.iter().map(|e| e.key.as_str()).collect();
    assert_eq!(keys, ["sensors.vision.cost[1]", "sensors.vision.cost[3]"]);
    assert!(w.iter().all(|e| e.position.is_some()));
    let (_, w) = Scenario::from_toml_str_with_warnings(PAPER_SCENARIO, "s").unwrap();
    assert!(w.is_empty(), "{w:?}");
}

#[test]
fn requirement_forms() {
    let s = Scenario::from_toml_str(
        &with("requirement = 0.17", "requirement = [1, 2, 3, 4, 5, 6.5]"),
        "s",
    )
    .unwrap();
    assert_eq!(s.baselines[1].requirement, [1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
}
