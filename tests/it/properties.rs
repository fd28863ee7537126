//! Invariants of the model, checked on random designs (proptest).

use crate::util;

use coopnav::eval::Evaluator;
use coopnav::model::design::missing_hardware;
use coopnav::model::scenario::{
    MEASUREMENT_VARIANCE_RANGE, PRECISION_SPREAD_ACCURATE, RATE_SPREAD_WEIGHT, precision_spread,
};
use coopnav::model::{Design, Scenario, Topology};
use proptest::prelude::*;

fn scenarios() -> Vec<Scenario> {
    ["scenarios/paper-3uav.toml", "scenarios/wedge-5uav.toml"]
        .iter()
        .map(|p| Scenario::load(std::path::Path::new(p)).unwrap())
        .collect()
}

/// Switches on the `pick`-th MT bit that is off and has its hardware; false when none is.
fn add_measurement(d: &mut Design, b: usize, pick: usize) -> bool {
    let n = d.sc.n();
    let mut free = Vec::new();
    for layer in 0..3 {
        for i in 0..n {
            for j in 0..n {
                let t = &d.topologies[b];
                if (layer == 0 || i != j)
                    && !t.mt(layer, i, j)
                    && missing_hardware(&d.sc, layer, i, j).is_none()
                {
                    free.push((layer, i, j));
                }
            }
        }
    }
    if free.is_empty() {
        return false;
    }
    let (layer, i, j) = free[pick % free.len()];
    d.topologies[b].set_mt(layer, i, j, true);
    true
}

/// The design and scenario with UAV i renamed perm[i].
fn relabel(s: &Scenario, d: &Design, perm: &[usize]) -> (Scenario, Design) {
    let n = s.n();
    let mut s2 = s.clone();
    let mut d2 = d.clone();
    for i in 0..n {
        s2.agents[perm[i]] = s.agents[i].clone();
        d2.sc.gnss[perm[i]] = d.sc.gnss[i];
        d2.sc.uwb[perm[i]] = d.sc.uwb[i];
        d2.sc.vision[perm[i]] = d.sc.vision[i];
    }
    for (t, t2) in d.topologies.iter().zip(d2.topologies.iter_mut()) {
        let mut fresh = Topology::empty(n);
        for i in 0..n {
            fresh.host[perm[i]] = perm[t.host[i]];
            for j in 0..n {
                if t.mt(0, i, j) {
                    fresh.set_mt(0, perm[i], perm[j], true);
                }
                for layer in 1..3 {
                    if i == j || !t.mt(layer, i, j) {
                        continue;
                    }
                    // The bearing's observer: the lower index of the pair in layer 2 (index 1
                    // here), the higher in layer 3; after relabelling the layer follows the
                    // observer's new rank within the pair.
                    let observer = if layer == 1 { i.min(j) } else { i.max(j) };
                    let (pi, pj) = (perm[i], perm[j]);
                    let new_layer = if perm[observer] == pi.min(pj) { 1 } else { 2 };
                    fresh.set_mt(new_layer, pi, pj, true);
                }
            }
        }
        *t2 = fresh;
    }
    (s2, d2)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn adding_a_measurement_never_increases_a_ratio(
        seed in any::<u64>(),
        which in 0usize..2,
        pick in any::<usize>(),
        density in 0.1f64..0.7,
    ) {
        let s = &scenarios()[which];
        let mut rng = util::rng(seed);
        let d = util::random_design(s, &mut rng, density);
        let mut more = d.clone();
        let b = pick % s.baselines.len();
        prop_assume!(add_measurement(&mut more, b, pick / 2));
        let mut ev = Evaluator::new(s);
        let before = ev.evaluate(&d);
        let after = ev.evaluate(&more);
        let pairs = before.baselines[b].uav_ratio.iter().zip(&after.baselines[b].uav_ratio);
        for (i, (x, y)) in pairs.enumerate() {
            prop_assert!(*y <= x * (1.0 + 1e-9) + 1e-12, "UAV {}: {} -> {}", i + 1, x, y);
        }
    }

    #[test]
    fn a_smaller_measurement_variance_never_raises_a_ratio(
        seed in any::<u64>(),
        which in 0usize..2,
        sensor in 0usize..3,
        exponent in -5.0f64..1.0,
        drop in 0.5f64..7.0,
        density in 0.1f64..0.8,
    ) {
        // Smaller noise gives a smaller posterior in the Loewner order at every step of the
        // analysis (local and interaction updates, propagation), so no ratio may rise. Down
        // to 1e-9, the smallest variance a scenario file may give: beside covariances of
        // unobservable states up to 1e5 m^2, smaller ones exceed what doubles resolve
        // (docs/model.md#precision); the richest design, fully observable, is checked down
        // to 1e-18 in tests/it/evaluate_model.rs.
        let s = &scenarios()[which];
        let mut rng = util::rng(seed);
        let d = util::random_design(s, &mut rng, density);
        let with = |v: f64| {
            let mut s2 = s.clone();
            let kind = match sensor {
                0 => &mut s2.sensors.gnss,
                1 => &mut s2.sensors.uwb,
                _ => &mut s2.sensors.vision,
            };
            kind.reference_variance = v;
            Evaluator::new(&s2).evaluate(&d)
        };
        // Down to the smallest reference variance a scenario file may give
        // (MEASUREMENT_VARIANCE_RANGE).
        let floor = MEASUREMENT_VARIANCE_RANGE.min;
        let v = 10f64.powf(exponent).max(floor);
        let smaller = (v * 10f64.powf(-drop)).max(floor);
        prop_assume!(smaller < v);
        let (before, after) = (with(v), with(smaller));
        for (b, (x, y)) in before.baselines.iter().zip(&after.baselines).enumerate() {
            for i in 0..s.n() {
                let (rx, ry) = (x.uav_ratio[i], y.uav_ratio[i]);
                prop_assert!(ry <= rx * (1.0 + 1e-7) + 1e-12,
                    "baseline {} UAV {}: variance {:e} ratio {} -> {}", b, i + 1, v, rx, ry);
            }
        }
    }

    #[test]
    fn a_smaller_measurement_variance_never_raises_a_ratio_up_to_the_accurate_spread(
        seed in any::<u64>(),
        which in 0usize..2,
        sensor in 0usize..3,
        exponent in -4.0f64..1.0,
        drop in 0.3f64..4.0,
        density in 0.1f64..0.8,
        log_spread in 3.0f64..7.0,
        dt in prop::sample::select(vec![0.1, 1.0]),
    ) {
        // As above, with every UAV's prior raised so that the scenario with the smaller
        // variance has a precision spread up to 1e7, the bound up to which the evaluator
        // keeps 1e-6 (docs/spec.md §1; above it a scenario is accepted with a warning), at
        // the shipped dt = 0.1 and at dt = 1 (where the velocity and acceleration terms
        // dominate). Within 1e-6 (docs/model.md#precision).
        let base = &scenarios()[which];
        let mut rng = util::rng(seed);
        let d = util::random_design(base, &mut rng, density);
        let floor = MEASUREMENT_VARIANCE_RANGE.min;
        let v = 10f64.powf(exponent).max(floor);
        let smaller = (v * 10f64.powf(-drop)).max(floor);
        prop_assume!(smaller < v);
        let with = |var: f64| {
            let mut s2 = base.clone();
            s2.dynamics.dt = dt;
            match sensor {
                0 => s2.sensors.gnss.reference_variance = var,
                1 => s2.sensors.uwb.reference_variance = var,
                _ => s2.sensors.vision.reference_variance = var,
            }
            s2
        };
        let mut fine = with(smaller);
        let top = fine.sensors.max_level();
        let r_min = [&fine.sensors.gnss, &fine.sensors.uwb, &fine.sensors.vision]
            .iter()
            .map(|t| t.variance(top))
            .fold(f64::INFINITY, f64::min);
        let p0 = 10f64.powf(log_spread) * r_min / (RATE_SPREAD_WEIGHT * dt.powi(4)).max(1.0);
        prop_assume!((1e-12..=1e12).contains(&p0));
        for a in &mut fine.agents {
            a.initial_variance = p0;
        }
        let spread = precision_spread(p0, &fine.dynamics, &fine.sensors);
        prop_assume!(spread <= PRECISION_SPREAD_ACCURATE);
        let mut coarse = with(v);
        coarse.agents.clone_from(&fine.agents);
        let (before, after) =
            (Evaluator::new(&coarse).evaluate(&d), Evaluator::new(&fine).evaluate(&d));
        for (b, (x, y)) in before.baselines.iter().zip(&after.baselines).enumerate() {
            for i in 0..base.n() {
                let (rx, ry) = (x.uav_ratio[i], y.uav_ratio[i]);
                prop_assert!(ry <= rx * (1.0 + 1e-6) + 1e-12,
                    "baseline {} UAV {}: spread {:e} variance {:e} -> {:e}: ratio {} -> {}",
                    b, i + 1, spread, v, smaller, rx, ry);
            }
        }
    }

    #[test]
    fn relabelling_the_uavs_permutes_the_results(
        seed in any::<u64>(),
        which in 0usize..2,
        density in 0.1f64..0.8,
    ) {
        let s = &scenarios()[which];
        let n = s.n();
        let mut rng = util::rng(seed);
        let d = util::random_design(s, &mut rng, density);
        let mut perm: Vec<usize> = (0..n).collect();
        perm.rotate_left((seed % n as u64) as usize);
        if seed % 2 == 0 { perm.reverse(); }
        let (s2, d2) = relabel(s, &d, &perm);
        let a = Evaluator::new(s).evaluate(&d);
        let b = Evaluator::new(&s2).evaluate(&d2);
        prop_assert_eq!(a.sensor_cost, b.sensor_cost);
        prop_assert_eq!(a.communication_cost, b.communication_cost);
        prop_assert_eq!(a.computation_complexity, b.computation_complexity);
        for (x, y) in a.baselines.iter().zip(&b.baselines) {
            prop_assert_eq!(x.architecture, y.architecture);
            for i in 0..n {
                prop_assert!(util::rel(x.uav_ratio[i], y.uav_ratio[perm[i]]) < 1e-8,
                    "UAV {} -> {}: {} vs {}", i, perm[i], x.uav_ratio[i], y.uav_ratio[perm[i]]);
            }
        }
    }

    #[test]
    fn a_design_written_and_read_back_is_the_same(
        seed in any::<u64>(),
        which in 0usize..2,
        density in 0.0f64..1.0,
    ) {
        let s = &scenarios()[which];
        let mut rng = util::rng(seed);
        let d = util::random_design(s, &mut rng, density);
        let text = d.to_toml(s, "sensor_cost = 1.0\n");
        let back = Design::from_toml_str(&text, "roundtrip.toml", s);
        prop_assert_eq!(back, Ok(d), "{}", text);
    }
}

/// proptest replays the failing cases saved for this module before any new case: they are
/// found from this file's path (`tests/proptest-regressions/properties.txt`, beside the
/// directory that holds `main.rs`).
#[test]
fn the_saved_failing_cases_are_found() {
    use proptest::test_runner::{FailurePersistence, FileFailurePersistence};
    let saved = FileFailurePersistence::default().load_persisted_failures2(Some(file!()));
    assert!(!saved.is_empty(), "no saved case found for {}", file!());
}
