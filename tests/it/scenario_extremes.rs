//! Random scenario numbers, extremes included (1e308, 5e-324, inf, nan, 0, negatives): every
//! number an evaluation reports is finite, or the scenario is refused with a message naming
//! the file and the key. Nothing in between.

use coopnav::eval::{Evaluation, Evaluator, evaluate_reference};
use coopnav::model::Scenario;
use coopnav::model::archive_file::design_or_solution_from_toml_str;
use coopnav::model::scenario::{precision_spread, trusted_to};
use proptest::prelude::*;

const DESIGNS: [&str; 4] = [
    include_str!("../data/paper-fc.toml"),
    include_str!("../data/paper-fd.toml"),
    include_str!("../data/paper-ld.toml"),
    include_str!("../data/paper-richest.toml"),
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
    // Patterns are replaced whole (with the end of line or the blank after them), so that a
    // number written earlier, e.g. 5.06e1 for 5.0, is never matched again.
    for _ in 0..3 {
        sub(
            "initial_variance = 5.0\n",
            format!("initial_variance = {}\n", next()),
        );
    }
    for from in [
        "reference_variance = 1.0 ",
        "reference_variance = 0.05 ",
        "reference_variance = 0.001 ",
    ] {
        sub(from, format!("reference_variance = {} ", next()));
    }
    sub("weight = 0.7\n", format!("weight = {}\n", next()));
    sub("weight = 0.3\n", format!("weight = {}\n", next()));
    sub("requirement = 0.23 ", format!("requirement = {} ", next()));
    sub(
        "requirement = 0.17\n",
        format!("requirement = [0.17, {}, 0.17, 0.17, 0.17, 0.17]\n", next()),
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
    let slow = evaluate_reference(&scenario, &d);
    let numbers = reported_numbers(&slow);
    prop_assert!(
        numbers.iter().all(|x| x.is_finite()),
        "reference {numbers:?}\n{text}"
    );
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
    // Both paths agree on every number to what the precision spread promises (1e-6 up to
    // 1e7, then what the warning says; docs/model.md#precision).
    let trusted = trusted_to(spread_of(&scenario));
    for (x, y) in reported_numbers(&e).iter().zip(&reported_numbers(&slow)) {
        let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
        prop_assert!(
            rel <= trusted,
            "fast {x:e} reference {y:e} (trusted to {trusted:e})\n{text}"
        );
    }
    let weights: f64 = scenario.normalized_weights().iter().sum();
    prop_assert!((weights - 1.0).abs() < 1e-12, "{weights}");
    Ok(true)
}

/// A runner with a fixed random stream: the counts of accepted and refused cases the tests
/// assert are then the same on every run (a random stream made them flaky).
fn runner(cases: u32) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    TestRunner::new_with_rng(
        ProptestConfig::with_cases(cases),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

#[test]
fn every_reported_number_is_finite_or_the_input_is_refused() {
    let accepted = std::cell::Cell::new(0);
    let refused = std::cell::Cell::new(0);
    let mut runner = runner(400);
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

/// Every number of an evaluation, fast or reference: the objectives, and per baseline the worst
/// ratio, the per-UAV ratios and the worst variances.
fn reported_numbers(e: &Evaluation) -> Vec<f64> {
    let mut numbers = e.objectives().to_vec();
    for b in &e.baselines {
        numbers.push(b.worst_ratio);
        numbers.extend(&b.uav_ratio);
        numbers.extend(b.worst_variance.iter().flatten());
    }
    numbers
}

#[test]
fn the_corners_of_the_accepted_ranges_give_finite_numbers_or_are_refused() {
    // Every combination of the extreme accepted values of the quantities that drive the
    // covariance, on each design. A corner whose precision spread (docs/spec.md §1) exceeds
    // 1e11 is refused with a message naming the keys; every other corner gives finite numbers
    // on both paths, and the two paths agree on feasibility and on every number to what the
    // spread promises (docs/model.md#precision).
    let corners = |lo: &str, hi: &str| [lo.to_string(), hi.to_string()];
    let (mut checked, mut refused) = (0, 0);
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
                        // The spread, from the numbers as written: the top level is 3, and the
                        // three reference variances are equal.
                        let [dt_v, q_v, p0_v, rv_v] =
                            [&dt, &q, &p0, &rv].map(|x| x.parse::<f64>().unwrap());
                        let (spread, key) = spread_and_key(dt_v, q_v, p0_v, rv_v / 3.0);
                        let scenario = match Scenario::from_toml_str(&text, "c.toml") {
                            Ok(s) => s,
                            Err(e) => {
                                assert!(spread > LIMIT, "{spread:e} refused: {e}");
                                let m = e.to_string();
                                assert!(m.starts_with("c.toml:"), "{m}");
                                assert_eq!(e.key, key, "{m}");
                                for part in ["dynamics.dt", "reference_variance", "float64"] {
                                    assert!(m.contains(part), "{m}");
                                }
                                refused += 1;
                                continue;
                            }
                        };
                        assert!(spread <= LIMIT, "{spread:e} accepted:\n{text}");
                        let mut evaluator = Evaluator::new(&scenario);
                        for d in DESIGNS {
                            let d =
                                design_or_solution_from_toml_str(d, "d", &scenario, None).unwrap();
                            let fast = evaluator.evaluate(&d);
                            let slow = evaluate_reference(&scenario, &d);
                            for e in [&fast, &slow] {
                                let numbers = reported_numbers(e);
                                assert!(
                                    numbers.iter().all(|x| x.is_finite()),
                                    "{numbers:?}\n{text}"
                                );
                            }
                            for (f, r) in fast.baselines.iter().zip(&slow.baselines) {
                                assert_eq!(f.feasible(), r.feasible(), "{f:?} {r:?}\n{text}");
                            }
                            let trusted = trusted_to(spread);
                            for (x, y) in
                                reported_numbers(&fast).iter().zip(&reported_numbers(&slow))
                            {
                                let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
                                assert!(rel <= trusted, "fast {x:e} reference {y:e}\n{text}");
                            }
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    // Refused (each for both requirements), with w = 1e5 and r = 1e-9 / 3 or 1e12 / 3: at
    // dt = 1e-6 (w dt^4 = 1e-19, so the spread is p0 / r) the prior 1e12 beside the fine
    // sensors (3e21, both q): 2; at dt = 1e3 (w dt^4 = 1e17) every corner but the prior and q
    // both 1e-12 beside the coarse sensors (1e5 / 3.3e11 = 3e-7): the prior 1e12 (1e29 / r,
    // both q, both r) 4, q = 1e6 with the prior 1e-12 (1e23 / r: 3e32 and 3e11, both r) 2, and
    // both 1e-12 beside the fine sensors (1e5 / r = 3e14) 1. 9 of 16, twice.
    assert_eq!(refused, 18);
    assert_eq!(checked, 14 * 4);
}

/// The largest accepted precision spread (docs/spec.md §1); above 1e7 with a warning.
const LIMIT: f64 = 1e11;

/// A loaded scenario's precision spread (its largest initial variance).
fn spread_of(s: &Scenario) -> f64 {
    let p0 = s
        .agents
        .iter()
        .map(|a| a.initial_variance)
        .fold(0.0, f64::max);
    precision_spread(p0, &s.dynamics, &s.sensors)
}

/// The precision spread max(p0 max(1, 1e5 dt^4), 1e5 q dt^4) / r_min (docs/spec.md §1), and
/// the key a refusal names: the larger term's.
fn spread_and_key(dt: f64, q: f64, p0: f64, r_min: f64) -> (f64, &'static str) {
    let rate = 1e5 * dt.powi(4);
    let prior = p0 * rate.max(1.0) / r_min;
    let noise = q * rate / r_min;
    if prior >= noise {
        (prior, "agent[1].initial_variance")
    } else {
        (noise, "dynamics.accel_noise")
    }
}

/// A number log-uniform in [lo, hi], as TOML.
fn within(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    (lo.log10()..=hi.log10()).prop_map(|e| format!("{:e}", 10f64.powf(e)))
}

#[test]
fn numbers_anywhere_in_the_accepted_ranges_give_finite_numbers_or_are_refused() {
    // dt, q, the three initial variances and reference variances and the two requirements
    // drawn anywhere in their accepted ranges together (the other numbers ordinary): refused
    // exactly when the precision spread exceeds its limit, otherwise finite on both paths.
    let accepted = std::cell::Cell::new(0);
    let mut runner = runner(300);
    let numbers = (
        within(1e-6, 1e3),
        within(1e-12, 1e6),
        prop::collection::vec(within(1e-12, 1e12), 3),
        prop::collection::vec(within(1e-9, 1e12), 3),
        prop::collection::vec(within(1e-12, 1e12), 2),
    )
        .prop_map(|(dt, q, p0, rv, req)| {
            let mut v = vec![dt, q];
            v.extend(p0);
            v.extend(rv);
            v.extend(["0.7", "0.3"].map(str::to_string));
            v.extend(req);
            v.extend(["0", "0", "250", "450"].map(str::to_string));
            v
        });
    let strategy = (numbers, 1usize..60, 0usize..4);
    let result = runner.run(&strategy, |(v, horizon, design)| {
        let text = scenario_text(&v, horizon, 1);
        let dt: f64 = v[0].parse().unwrap();
        let p0 = v[2..5]
            .iter()
            .map(|x| x.parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let r_min = v[5..8]
            .iter()
            .map(|x| x.parse::<f64>().unwrap())
            .fold(f64::INFINITY, f64::min)
            / 3.0;
        let q: f64 = v[1].parse().unwrap();
        let (spread, key) = spread_and_key(dt, q, p0, r_min);
        match Scenario::from_toml_str(&text, "x.toml") {
            Err(e) => {
                prop_assert!(spread > LIMIT * (1.0 - 1e-9), "{spread:e}: {e}");
                if key == "dynamics.accel_noise" {
                    prop_assert_eq!(&e.key, key);
                } else {
                    prop_assert!(e.key.ends_with(".initial_variance"), "{e}");
                }
            }
            Ok(_) => {
                prop_assert!(spread <= LIMIT * (1.0 + 1e-9), "{spread:e} accepted");
                prop_assert!(check(&v, horizon, 1, design)?);
                accepted.set(accepted.get() + 1);
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(accepted.get() >= 30, "accepted {}", accepted.get());
}

#[test]
fn the_shipped_and_test_scenarios_lie_inside_the_precision_spread() {
    // Their spreads as docs/spec.md §1 states them, by hand: r_min = 0.001 / 3 (0.002 / 4 for
    // relay, whose top level is 4), max(P0 max(1, 1e5 dt^4), 1e5 q dt^4) / r_min.
    let r = 0.001 / 3.0;
    for (path, expected) in [
        ("scenarios/paper-3uav.toml", 5.0 * 10.0 / r),
        ("scenarios/grid-12uav.toml", 5.0 * 10.0 / r),
        ("scenarios/wedge-5uav.toml", 6.0 * 10.0 / r),
        ("scenarios/relay-6uav.toml", 3.0 * 160.0 / (0.002 / 4.0)),
        ("scenarios/split-20uav.toml", 5.0 * 160.0 / r),
        ("tests/data/one-uav.toml", 5.0 * 10.0 / r),
        ("tests/data/one-uav-short.toml", 5.0 * 10.0 / r),
        ("tests/data/opt-2uav.toml", 5.0 * 10.0 / r),
        ("tests/data/two-uav-line.toml", 3.0 * 10.0 / r),
    ] {
        let s = Scenario::load(std::path::Path::new(path)).unwrap();
        let p0 = s
            .agents
            .iter()
            .map(|a| a.initial_variance)
            .fold(0.0, f64::max);
        let (spread, _) = spread_and_key(s.dynamics.dt, s.dynamics.accel_noise, p0, {
            let top = s.sensors.max_level();
            [&s.sensors.gnss, &s.sensors.uwb, &s.sensors.vision]
                .iter()
                .map(|t| t.variance(top))
                .fold(f64::INFINITY, f64::min)
        });
        assert!((spread / expected - 1.0).abs() < 1e-9, "{path}: {spread:e}");
        assert!(spread <= LIMIT, "{path}: {spread:e}");
    }
}
