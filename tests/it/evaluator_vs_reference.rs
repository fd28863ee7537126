//! The fast evaluator against the plain reference analysis, on random designs of every shipped
//! scenario (many with unobservable states, whose covariances reach 1e5 m^2) and of N = 12 and
//! 20. Both use the Joseph form for the interaction update; they then agree to ~1e-12, far
//! inside the bound here. The early-exit feasibility check and the cheap objectives must give
//! exactly what the full evaluation gives, and the portable analysis exactly what the AVX2
//! one gives.

use crate::util;

use coopnav::eval::{Evaluation, Evaluator, EvaluatorStats, evaluate_reference};
use coopnav::model::scenario::{PRECISION_SPREAD_LIMIT, precision_spread};
use coopnav::model::{Design, Scenario};

/// Compares `designs` random designs of `s`; returns the work counters of the full
/// evaluator and of the early-exit one.
fn compare(s: &Scenario, designs: usize, seed: u64) -> (EvaluatorStats, EvaluatorStats) {
    let mut rng = util::rng(seed);
    let list: Vec<Design> = (0..designs)
        .map(|k| match k % 4 {
            3 => Design::richest(s),
            r => util::random_design(s, &mut rng, [0.2, 0.5, 0.9][r]),
        })
        .collect();
    compare_designs(s, &list)
}

/// The comparison of [`compare`] on the given designs.
fn compare_designs(s: &Scenario, designs: &[Design]) -> (EvaluatorStats, EvaluatorStats) {
    let mut ev = Evaluator::new(s);
    // A second evaluator that only ever runs the early-exit check, so its caches hold what
    // the check alone computed.
    let mut check = Evaluator::new(s);
    // The portable code, against the AVX2 build of the same analysis where the CPU has it:
    // the same numbers bit for bit (compared by their `Debug` text, so NaN matches NaN).
    let mut portable = Evaluator::new(s);
    portable.set_avx2(false);
    assert!(!portable.uses_avx2());
    #[cfg(target_arch = "x86_64")]
    assert_eq!(ev.uses_avx2(), std::arch::is_x86_feature_detected!("avx2"));
    let mut feasible = 0;
    for (k, d) in designs.iter().enumerate() {
        let fast = ev.evaluate(d);
        let slow = evaluate_reference(s, d);
        same(&fast, &slow, k, d);
        assert_eq!(
            format!("{:?}", portable.evaluate(d)),
            format!("{fast:?}"),
            "design {k}: the portable and the AVX2 analyses differ"
        );
        feasible += usize::from(slow.feasible());
        assert_eq!(fast.feasible(), slow.feasible(), "design {k}");
        assert_eq!(ev.objectives(d), slow.objectives(), "design {k}");
        let quick = check.evaluate_if_feasible(d);
        assert_eq!(quick.is_some(), slow.feasible(), "design {k}");
        if let Some(q) = &quick {
            assert_eq!(q, &fast, "design {k}");
        }
        assert_eq!(check.feasible(d), slow.feasible(), "design {k}");
        let per_baseline = check.feasible_baselines(d);
        for (b, r) in per_baseline.iter().enumerate() {
            let full = &fast.baselines[b];
            assert_eq!(r.is_some(), full.feasible(), "design {k} baseline {b}");
            if let Some(r) = r {
                assert_eq!(r, full, "design {k} baseline {b}");
            }
        }
        // After the check, the full evaluation from its caches is still exact.
        assert_eq!(check.evaluate(d), fast, "design {k}");
        assert_eq!(ev.evaluate_if_feasible(d).is_some(), slow.feasible());
    }
    assert!(
        feasible > 0,
        "{}: no feasible design among {}",
        s.name,
        designs.len()
    );
    (ev.stats(), check.stats())
}

fn same(fast: &Evaluation, slow: &Evaluation, k: usize, d: &Design) {
    assert_eq!(fast.sensor_cost, slow.sensor_cost);
    assert_eq!(fast.communication_cost, slow.communication_cost);
    assert_eq!(fast.computation_complexity, slow.computation_complexity);
    for (b, (f, r)) in fast.baselines.iter().zip(&slow.baselines).enumerate() {
        assert_eq!(f.architecture, r.architecture);
        assert!(
            util::rel(f.worst_ratio, r.worst_ratio) < 1e-9,
            "design {k} baseline {b}: fast {} reference {}\n{d:?}",
            f.worst_ratio,
            r.worst_ratio
        );
        for (i, (vf, vr)) in f.worst_variance.iter().zip(&r.worst_variance).enumerate() {
            for d6 in 0..6 {
                assert!(
                    util::rel(vf[d6], vr[d6]) < 1e-9,
                    "design {k} b {b} uav {i} var {d6}: {} vs {}",
                    vf[d6],
                    vr[d6]
                );
            }
        }
    }
}

fn load(path: &str) -> Scenario {
    Scenario::load(std::path::Path::new(path)).unwrap()
}

/// `s` with its horizon and settle window cut to `horizon` and `settle` epochs (the reference
/// analysis is slow at N = 12 and 20).
fn shortened(mut s: Scenario, horizon: usize, settle: usize) -> Scenario {
    s.dynamics.horizon_steps = horizon;
    s.dynamics.settle_steps = settle;
    s
}

#[test]
fn paper_scenario_random_designs() {
    // The compared early-exit checks include filters whose recursion stopped at the first
    // failing epoch.
    let (_, check) = compare(&Scenario::paper(), 60, 7);
    assert!(check.failed_locals > 0, "{check:?}");
}

/// A walk of `steps` one-gene changes from `start`, a design of `s` (a sensor level one up or
/// down, an MT bit switched; down more often): every early-exit answer must be the reference's.
/// Failed local recursions cover those of later designs with fewer or worse measurements, which
/// then fail without being run (docs/model.md#covered-failures); returns the early-exit evaluator's
/// counters.
fn walk(s: &Scenario, start: Design, steps: usize, seed: u64) -> EvaluatorStats {
    use rand::Rng;
    let mut rng = util::rng(seed);
    let (n, top) = (s.n(), s.sensors.max_level());
    let mut d = start;
    let mut check = Evaluator::new(s);
    let mut ev = Evaluator::new(s);
    let mut feasible = 0;
    for k in 0..steps {
        let i = rng.random_range(0..n);
        let up = rng.random_bool(0.3);
        match rng.random_range(0..3) {
            0 => {
                let g = &mut d.sc.gnss[i];
                *g = if up {
                    (*g + 1).min(top)
                } else {
                    g.saturating_sub(1)
                };
            }
            1 => {
                let v = &mut d.sc.vision[i];
                *v = if up {
                    (*v + 1).min(top)
                } else {
                    v.saturating_sub(1)
                };
            }
            _ => {
                let (layer, j) = (rng.random_range(0..3), rng.random_range(0..n));
                if layer == 0 || i != j {
                    let b = rng.random_range(0..d.topologies.len());
                    d.topologies[b].set_mt(layer, i, j, up);
                }
            }
        }
        d.apply_hardware_mask();
        let slow = evaluate_reference(s, &d);
        feasible += usize::from(slow.feasible());
        let quick = check.evaluate_if_feasible(&d);
        assert_eq!(quick.is_some(), slow.feasible(), "step {k}: {d:?}");
        if let Some(q) = &quick {
            assert_eq!(q, &ev.evaluate(&d), "step {k}");
        }
        for (b, r) in check.feasible_baselines(&d).iter().enumerate() {
            assert_eq!(
                r.is_some(),
                slow.baselines[b].feasible(),
                "step {k} baseline {b}"
            );
        }
    }
    assert!(
        feasible > 0 && feasible < steps,
        "{}: {feasible} of {steps} feasible",
        s.name
    );
    check.stats()
}

#[test]
fn failures_answer_for_the_recursions_they_cover() {
    let mut covered = 0;
    for (s, richest, steps, seed) in [
        (Scenario::paper(), true, 150, 21),
        (load("scenarios/square-4uav.toml"), true, 80, 22),
        (load("scenarios/wedge-5uav.toml"), true, 250, 23),
    ] {
        let start = if richest {
            Design::richest(&s)
        } else {
            util::random_design(&s, &mut util::rng(seed), 0.9)
        };
        let stats = walk(&s, start, steps, seed);

        covered += stats.covered_failures;
        assert!(stats.failed_locals > 0, "{}: {stats:?}", s.name);
    }
    assert!(covered > 0);
}

#[test]
fn non_rigid_wedge_with_per_state_and_diagonal_requirements() {
    compare(&load("scenarios/wedge-5uav.toml"), 12, 11);
}

#[test]
fn four_uav_square_with_three_baselines() {
    compare(&load("scenarios/square-4uav.toml"), 16, 4);
}

#[test]
fn six_uavs_with_five_sensor_levels() {
    compare(&load("scenarios/relay-6uav.toml"), 8, 5);
}

#[test]
fn small_scenarios_with_fixed_points() {
    compare(&load("tests/data/one-uav.toml"), 6, 2);
    compare(&load("tests/data/two-uav-line.toml"), 20, 3);
}

#[test]
fn rigid_twelve_uav_grid() {
    // The full horizon on few designs, then a short one on more. The grid is rigid: every
    // local recursion is time-invariant, and the compared results include recursions and
    // interaction updates cut short by the bound on their later epochs.
    let (full, check) = compare(&load("scenarios/grid-12uav.toml"), 4, 12);
    let (short, short_check) =
        compare(&shortened(load("scenarios/grid-12uav.toml"), 40, 30), 8, 13);
    assert!(
        full.bounded_tails + short.bounded_tails > 0,
        "{full:?} {short:?}"
    );
    assert!(check.bounded_tails + short_check.bounded_tails > 0);
    // The front of a default run (seed 1): designs near the requirements whose interaction
    // updates read bounded local recursions and are cut short by the bound.
    let s = load("scenarios/grid-12uav.toml");
    let path = "tests/data/grid-12uav-front.toml";
    let text = std::fs::read_to_string(path).unwrap();
    let front = coopnav::model::archive_file::archive_from_toml_str(&text, path, &s).unwrap();
    let designs: Vec<Design> = front.solutions.into_iter().map(|m| m.design).collect();
    let (found, found_check) = compare_designs(&s, &designs);
    assert!(found.bounded_interactions > 0, "{found:?}");
    assert!(found_check.bounded_interactions > 0, "{found_check:?}");
}

#[test]
fn twenty_uavs_in_two_drifting_groups() {
    compare(&shortened(load("scenarios/split-20uav.toml"), 12, 6), 4, 20);
}

#[test]
fn an_interaction_update_whose_s_rounding_leaves_indefinite() {
    // A paper design with UAV 2 unobservable (covariance ~1e11 m^2) and 1.8e-5 rad^2 bearings:
    // at epochs 196, 198 and 200 the Cholesky of the interaction S fails through rounding. Both
    // paths then use S's pseudo-inverse with the Joseph form and must agree (skipping the update
    // gives a ratio of 1.02e12, inverting S 6.1e11). (A scenario file with
    // these numbers is refused: its precision spread, 9.5e12, is above the accepted 1e11 of
    // docs/spec.md §1. The robust forms are kept; this checks them in memory.)
    let mut s = Scenario::paper();
    let mut rng = util::rng(6261022422866092078);
    let d = util::random_design(&s, &mut rng, 0.5647044866445825);
    s.sensors.vision.reference_variance = 1.8063791648869095e-5;
    for a in &mut s.agents {
        a.initial_variance = 5.73533825899634e6;
    }
    s.dynamics.settle_steps = 196;
    let spread = precision_spread(5.73533825899634e6, &s.dynamics, &s.sensors);
    assert!(spread > PRECISION_SPREAD_LIMIT, "{spread:e}");
    let (fast, slow) = (Evaluator::new(&s).evaluate(&d), evaluate_reference(&s, &d));
    // Baseline 1 (cruise) is the one traced. (Baseline 2 of this design is ill-conditioned in
    // another way, and its ratios agree to 3e-5 only: docs/model.md#precision.)
    for (f, r) in fast.baselines.iter().zip(&slow.baselines).take(1) {
        for (x, y) in f.uav_ratio.iter().zip(&r.uav_ratio) {
            assert!(
                util::rel(*x, *y) < 1e-9,
                "{:?} vs {:?}",
                f.uav_ratio,
                r.uav_ratio
            );
        }
        // The variances beside the unobservable UAV agree to about 1e-8 only (ill-conditioned
        // in float64; docs/model.md#precision); a skipped update makes them differ by 70 %.
        for (vf, vr) in f.worst_variance.iter().zip(&r.worst_variance) {
            for (x, y) in vf.iter().zip(vr) {
                assert!(util::rel(*x, *y) < 1e-7, "{vf:?} vs {vr:?}");
            }
        }
    }
}

/// A random mission on the paper's sensors, 60 epochs: each UAV on its paper line or on a
/// random path of four waypoints, with a fixed or a course heading; random UWB and camera
/// ranges and field of view (or none); each baseline with a random window (or none).
fn random_mission(rng: &mut impl rand::Rng) -> Scenario {
    let paper = std::fs::read_to_string("scenarios/paper-3uav.toml").unwrap();
    let states = [
        "state = [1.0, 0.0, 1.0, 1.5, 1.0, 1.0]",
        "state = [2.0, 0.0, 1.0, 0.0, 1.0, 1.0]",
        "state = [3.0, 0.0, 1.0, 2.0, 1.0, 1.0]",
    ];
    let mut text = paper
        .replace("horizon_steps = 200", "horizon_steps = 60")
        .replace("settle_steps = 100", "settle_steps = 20")
        .replace("requirement = 0.23", "requirement = 6.0")
        .replace("requirement = 0.17", "requirement = 4.5")
        .replace("heading = 0.0\n", "");
    for (i, line) in states.iter().enumerate() {
        let mut flight = if rng.random_bool(0.5) {
            line.to_string()
        } else {
            let mut c = || rng.random_range(-6.0..6.0f64);
            let points: Vec<String> = [0.0, 2.0, 4.5, 6.0]
                .iter()
                .map(|t| format!("[{t:?}, {:?}, {:?}]", c() + i as f64, c()))
                .collect();
            format!("waypoints = [{}]", points.join(", "))
        };
        if rng.random_bool(0.5) && !flight.starts_with("state") {
            flight.push_str("\nheading = \"course\"");
        }
        text = text.replacen(&format!("{line}\n"), &format!("{flight}\n"), 1);
    }
    let uwb = limit(rng, 1.0, 6.0, "max_range");
    let vision = limit(rng, 1.0, 6.0, "max_range")
        + &limit(rng, 0.5, std::f64::consts::TAU, "field_of_view");
    let (w1, w2) = (window(rng), window(rng));
    text = text
        .replace(
            "reference_variance = 0.05 ",
            &format!("{uwb}reference_variance = 0.05 "),
        )
        .replace(
            "reference_variance = 0.001 ",
            &format!("{vision}reference_variance = 0.001 "),
        )
        .replace("weight = 0.7\n", &format!("weight = 0.7\n{w1}"))
        .replace("weight = 0.3\n", &format!("weight = 0.3\n{w2}"));
    Scenario::from_toml_str(&text, "mission.toml").unwrap()
}

/// `key = x` with x uniform in [lo, hi), or nothing (three times in ten).
fn limit(rng: &mut impl rand::Rng, lo: f64, hi: f64, key: &str) -> String {
    if rng.random_bool(0.7) {
        format!("{key} = {:?}\n", rng.random_range(lo..hi))
    } else {
        String::new()
    }
}

/// `window = [from, to]` inside the 6 s flight, or nothing (four times in ten).
fn window(rng: &mut impl rand::Rng) -> String {
    if rng.random_bool(0.6) {
        let from = rng.random_range(1.0..4.0f64);
        format!(
            "window = [{from:?}, {:?}]\n",
            rng.random_range(from + 0.2..6.0)
        )
    } else {
        String::new()
    }
}

#[test]
fn random_missions_with_paths_windows_ranges_and_fields_of_view() {
    let mut rng = util::rng(40);
    let (mut paths, mut windows, mut limits) = (0, 0, 0);
    for k in 0..10 {
        let s = random_mission(&mut rng);
        paths += s.agents.iter().filter(|a| a.path.is_some()).count();
        windows += s.baselines.iter().filter(|b| b.window.is_some()).count();
        limits += usize::from(s.sensors.uwb.max_range.is_some());
        limits += usize::from(s.sensors.vision.field_of_view.is_some());
        compare(&s, 8, 100 + k);
    }
    assert!(
        paths > 0 && windows > 0 && limits > 0,
        "{paths} {windows} {limits}"
    );
}
