//! Random scenario numbers, extremes included (1e308, 5e-324, inf, nan, 0, negatives): every
//! number an evaluation reports is finite, or the scenario is refused with a message naming
//! the file and the key. Nothing in between.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use coopnav::eval::Evaluator;
use coopnav::model::Scenario;
use coopnav::model::archive_file::design_or_solution_from_toml_str;
use proptest::prelude::*;

const DESIGNS: [&str; 4] = [
    include_str!("data/paper-fc.toml"),
    include_str!("data/paper-fd.toml"),
    include_str!("data/paper-ld.toml"),
    include_str!("data/paper-richest.toml"),
];

/// An ordinary number as TOML: 1e-3 to 1e3, inside every accepted range.
fn ordinary() -> impl Strategy<Value = String> {
    (-3.0f64..3.0).prop_map(|e| format!("{:e}", 10f64.powf(e)))
}

/// Any number as TOML: any magnitude of f64 with either sign, its extremes, zero, inf, nan.
fn wild() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => (-300.0f64..300.0).prop_map(|e| format!("{:e}", 10f64.powf(e))),
        1 => (-300.0f64..300.0).prop_map(|e| format!("{:e}", -(10f64.powf(e)))),
        2 => prop::sample::select(vec![
            "1e308", "1.7976931348623157e308", "5e-324", "2.2250738585072014e-308", "1e-300",
            "1e30", "0.0", "-0.0", "inf", "-inf", "nan", "1e12", "1e-12", "1e3", "1e-6", "1e7",
            "-1e7",
        ])
        .prop_map(str::to_string),
    ]
}

/// 17 scenario numbers: ordinary ones with one or two replaced by wild ones, so that every
/// case tests a wild value in one place while the rest of the scenario is sensible.
fn numbers() -> impl Strategy<Value = Vec<String>> {
    (
        prop::collection::vec(ordinary(), 17),
        prop::collection::vec((0usize..17, wild()), 1..=2),
    )
        .prop_map(|(mut v, wilds)| {
            for (k, x) in wilds {
                v[k] = x;
            }
            v
        })
}

/// The paper scenario with `n` numbers replaced (in order: dt, accel_noise, three
/// initial_variance, three reference_variance, two weights, two requirements, a state entry,
/// a heading, two costs) and a short horizon.
fn scenario_text(v: &[String], horizon: usize, settle: usize) -> String {
    let mut t = coopnav::model::scenario::PAPER_SCENARIO.to_string();
    let mut k = 0;
    let mut next = || {
        k += 1;
        v[k - 1].clone()
    };
    let mut sub = |from: &str, to: String| {
        assert!(t.contains(from), "{from}");
        t = t.replacen(from, &to, 1);
    };
    sub("dt = 0.1 ", format!("dt = {} ", next()));
    sub("accel_noise = 0.01", format!("accel_noise = {}", next()));
    for _ in 0..3 {
        sub(
            "initial_variance = 5.0",
            format!("initial_variance = {} ", next()),
        );
    }
    for from in [
        "reference_variance = 1.0",
        "reference_variance = 0.05",
        "reference_variance = 0.001",
    ] {
        sub(from, format!("reference_variance = {}", next()));
    }
    sub("weight = 0.7", format!("weight = {}", next()));
    sub("weight = 0.3", format!("weight = {}", next()));
    sub("requirement = 0.23", format!("requirement = {}", next()));
    sub(
        "requirement = 0.17",
        format!("requirement = [0.17, {}, 0.17, 0.17, 0.17, 0.17]", next()),
    );
    sub(
        "state = [1.0, 0.0, 1.0, 1.5, 1.0, 1.0]",
        format!("state = [1.0, {}, 1.0, 1.5, 1.0, 1.0]", next()),
    );
    sub("heading = 0.0", format!("heading = {}", next()));
    sub(
        "cost = [0, 250, 350, 450]",
        format!("cost = [0, {}, 350, {}]", next(), next()),
    );
    sub("horizon_steps = 200", format!("horizon_steps = {horizon}"));
    sub("settle_steps = 100", format!("settle_steps = {settle}"));
    t
}

/// The outcome of one random scenario: refused, or evaluated with every number finite.
fn check(
    v: &[String],
    horizon: usize,
    settle: usize,
    design: usize,
) -> Result<bool, TestCaseError> {
    let settle = settle.min(horizon);
    let text = scenario_text(v, horizon, settle);
    let scenario = match Scenario::from_toml_str(&text, "x.toml") {
        Ok(s) => s,
        Err(e) => {
            prop_assert!(e.to_string().starts_with("x.toml:"), "{e}");
            prop_assert!(!e.key.is_empty(), "{e}");
            return Ok(false);
        }
    };
    let d = design_or_solution_from_toml_str(DESIGNS[design], "d.toml", &scenario, None).unwrap();
    let e = Evaluator::new(&scenario).evaluate(&d);
    let mut numbers = vec![
        e.sensor_cost,
        e.communication_cost,
        e.computation_complexity,
    ];
    numbers.extend(scenario.normalized_weights());
    for b in &e.baselines {
        numbers.push(b.worst_ratio);
        numbers.extend(&b.uav_ratio);
        numbers.extend(b.worst_variance.iter().flatten());
    }
    prop_assert!(numbers.iter().all(|x| x.is_finite()), "{numbers:?}\n{text}");
    let weights: f64 = scenario.normalized_weights().iter().sum();
    prop_assert!((weights - 1.0).abs() < 1e-12, "{weights}");
    Ok(true)
}

#[test]
fn every_reported_number_is_finite_or_the_input_is_refused() {
    let accepted = std::cell::Cell::new(0);
    let refused = std::cell::Cell::new(0);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(400));
    let strategy = (numbers(), 1usize..30, 1usize..30, 0usize..4);
    let result = runner.run(&strategy, |(v, horizon, settle, design)| {
        let cell = if check(&v, horizon, settle, design)? {
            &accepted
        } else {
            &refused
        };
        cell.set(cell.get() + 1);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // Both outcomes are exercised (the counts include shrinking runs, if any).
    assert!(accepted.get() >= 20, "accepted {}", accepted.get());
    assert!(refused.get() >= 20, "refused {}", refused.get());
}

#[test]
fn the_corners_of_the_accepted_ranges_give_finite_numbers() {
    // Every combination of the extreme accepted values of the quantities that drive the
    // covariance, on each design: nothing overflows, and where the spread between the largest
    // covariance and the smallest measurement variance exceeds what float64 resolves (a 1e12
    // prior or a 1e17 process-noise growth beside a 1e-9 measurement) the analysis may lose
    // the covariance to NaN: that baseline is then reported infeasible, never passing
    // (docs/model.md, "Precision"). Every other number stays finite.
    let corners = |lo: &str, hi: &str| [lo.to_string(), hi.to_string()];
    let mut checked = 0;
    let mut lost = 0;
    for dt in corners("1e-6", "1e3") {
        for q in corners("1e-12", "1e6") {
            for p0 in corners("1e-12", "1e12") {
                for rv in corners("1e-9", "1e12") {
                    for req in corners("1e-12", "1e12") {
                        let mut v = vec![dt.clone(), q.clone()];
                        v.extend([p0.clone(), p0.clone(), p0.clone()]);
                        v.extend([rv.clone(), rv.clone(), rv.clone()]);
                        v.extend(["1e-300".to_string(), "1e300".to_string()]);
                        v.extend([req.clone(), req.clone()]);
                        v.extend(["1e7", "1e3", "1e12", "0"].map(str::to_string));
                        let text = scenario_text(&v, 40, 1);
                        let scenario = Scenario::from_toml_str(&text, "c.toml").unwrap();
                        let mut evaluator = Evaluator::new(&scenario);
                        for d in DESIGNS {
                            let d =
                                design_or_solution_from_toml_str(d, "d", &scenario, None).unwrap();
                            let e = evaluator.evaluate(&d);
                            for b in &e.baselines {
                                let finite = b.worst_ratio.is_finite()
                                    && b.worst_variance.iter().flatten().all(|x| x.is_finite());
                                if !finite {
                                    assert!(!b.feasible() && !e.feasible(), "{text}");
                                    lost += 1;
                                }
                            }
                            assert!(e.sensor_cost.is_finite());
                            assert!(e.communication_cost.is_finite());
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 32 * 4);
    // Only the far corners lose the covariance (most cases keep every number).
    assert!(lost * 4 < checked * 2, "{lost} of {checked} baselines lost");
}
