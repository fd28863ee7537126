//! The mission keys (docs/spec.md §1, §3, §4) against answers derived without them: a GNSS fix
//! does not depend on where the UAV is, so a path gives the straight line's numbers; a path
//! drawn along a straight line is that line; a range that leaves its sensor's range leaves the
//! estimate to the motion model (a covariance the test propagates by hand); a bearing outside
//! the camera's field of view is no measurement at all; a baseline's window is the maximum
//! over its own epochs; and no limit ever lowers a covariance.

use crate::util;

use coopnav::eval::reference::covariance_history;
use coopnav::eval::{Evaluator, baseline_structure, evaluate_reference, ratio};
use coopnav::model::{Design, Scenario, SensorConfig, Topology};
use proptest::prelude::*;

/// A two-UAV scenario: the agents' flight lines `a` and `b`, extra lines for `[sensors.uwb]`
/// and `[sensors.vision]`, and the baseline's extra lines.
pub fn two_uavs(a: &str, b: &str, uwb: &str, vision: &str, baseline: &str) -> String {
    format!(
        "name = \"mission\"\n\
         [dynamics]\ndt = 0.1\naccel_noise = 0.01\nhorizon_steps = 60\nsettle_steps = 1\n\
         [[agent]]\nname = \"A\"\ninitial_variance = 2.0\n{a}\n\
         [[agent]]\nname = \"B\"\ninitial_variance = 3.0\n{b}\n\
         [sensors.gnss]\ncost = [0, 250, 350, 450]\nreference_variance = 1.0\n\
         [sensors.uwb]\ncost = [0, 100, 150, 200]\nreference_variance = 0.05\n{uwb}\n\
         [sensors.vision]\ncost = [0, 150, 200, 250]\nreference_variance = 0.001\n{vision}\n\
         [[baseline]]\nname = \"b\"\nweight = 1.0\nrequirement = 100.0\n{baseline}\n"
    )
}

fn parse(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "mission.toml").unwrap()
}

/// A design of two UAVs with the given levels, MT bits `(layer, i, j)` and hosts.
fn design(gnss: [u8; 2], uwb: [u8; 2], vision: [u8; 2], bits: &[(usize, usize, usize)]) -> Design {
    let mut t = Topology::empty(2);
    for &(layer, i, j) in bits {
        t.set_mt(layer, i, j, true);
    }
    t.host = vec![0, 1];
    let sc = SensorConfig {
        gnss: gnss.to_vec(),
        uwb: uwb.to_vec(),
        vision: vision.to_vec(),
    };
    Design {
        sc,
        topologies: vec![t],
    }
}

#[test]
fn one_uav_with_gnss_on_a_path_has_the_numbers_of_the_straight_line() {
    let one = |flight: &str| {
        parse(&format!(
            "name = \"one\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\nhorizon_steps = 80\n\
             settle_steps = 10\n[[agent]]\nname = \"A\"\ninitial_variance = 5.0\n{flight}\n\
             [sensors.gnss]\ncost = [0, 1, 2]\nreference_variance = 1.0\n\
             [sensors.uwb]\ncost = [0, 1, 2]\nreference_variance = 1.0\n\
             [sensors.vision]\ncost = [0, 1, 2]\nreference_variance = 1.0\n\
             [[baseline]]\nname = \"b\"\nweight = 1\nrequirement = 1.0\n"
        ))
    };
    let line = one("state = [0.0, 1.0, 0.0, 0.0, 0.5, 0.0]");
    let zigzag = one("waypoints = [[0, 0, 0], [2, 30, -4], [5, -7, 12], [9, 1, 1]]");
    assert!(zigzag.agents[0].path.is_some());
    let mut t = Topology::empty(1);
    t.set_mt(0, 0, 0, true);
    let sc = SensorConfig {
        gnss: vec![2],
        uwb: vec![0],
        vision: vec![0],
    };
    let d = Design {
        sc,
        topologies: vec![t],
    };
    let straight = Evaluator::new(&line).evaluate(&d);
    assert_eq!(Evaluator::new(&zigzag).evaluate(&d), straight);
    assert_eq!(
        evaluate_reference(&zigzag, &d),
        evaluate_reference(&line, &d)
    );
    // The answer is a real one: the fix brings the prior of 5 m^2 well down.
    assert!(
        straight.baselines[0].worst_variance[0][0] < 1.0,
        "{straight:?}"
    );
}

#[test]
fn a_path_drawn_along_a_straight_line_is_that_line() {
    let a = "state = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]";
    let line = parse(&two_uavs(
        a,
        "state = [5.0, -0.5, 0.0, 1.0, 1.0, 0.0]",
        "",
        "",
        "",
    ));
    // B's line at t = 0, 2.5 and 6 s (the horizon): x = 5 - 0.5 t, y = 1 + t.
    let drawn = "waypoints = [[0, 5, 1], [2.5, 3.75, 3.5], [6, 2, 7]]";
    let path = parse(&two_uavs(a, drawn, "", "", ""));
    let d = design(
        [2, 0],
        [1, 1],
        [1, 0],
        &[(0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 0, 1)],
    );
    for (fast, slow) in [
        (
            Evaluator::new(&line).evaluate(&d),
            Evaluator::new(&path).evaluate(&d),
        ),
        (evaluate_reference(&line, &d), evaluate_reference(&path, &d)),
    ] {
        let (x, y) = (&fast.baselines[0], &slow.baselines[0]);
        assert!(
            util::rel(x.worst_ratio, y.worst_ratio) < 1e-9,
            "{x:?} {y:?}"
        );
        for (u, v) in x.worst_variance.iter().zip(&y.worst_variance) {
            for s in 0..6 {
                assert!(util::rel(u[s], v[s]) < 1e-9, "{u:?} {v:?}");
            }
        }
    }
}

/// The covariance of one UAV no measurement reaches after `k` epochs from `p0 I6`, by hand:
/// per axis P <- F P F^T + Q.
fn propagated(p0: f64, k: usize, dt: f64, q: f64) -> [[f64; 3]; 3] {
    let f = [[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]];
    let g = [dt * dt / 2.0, dt, 1.0];
    let mut p = [[0.0; 3]; 3];
    (0..3).for_each(|d| p[d][d] = p0);
    for _ in 0..k {
        let mut next = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let fpf: f64 = (0..3)
                    .flat_map(|i| (0..3).map(move |j| (i, j)))
                    .map(|(i, j)| f[r][i] * p[i][j] * f[c][j])
                    .sum();
                next[r][c] = fpf + q * g[r] * g[c];
            }
        }
        p = next;
    }
    p
}

#[test]
fn a_range_that_leaves_its_sensor_range_halfway_lets_the_covariance_grow_from_that_epoch() {
    // A hovers at the origin with GNSS; B flies away along x at 1 m/s from 1 m: 3.0 m apart at
    // epoch 20, 3.1 m at epoch 21. B's own filter fuses only the range (an interaction
    // measurement), so once the range is out its estimate is its propagated prior.
    let a = "state = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]";
    let b = "state = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]";
    let free = parse(&two_uavs(a, b, "", "", ""));
    let limited = parse(&two_uavs(a, b, "max_range = 3.05", "", ""));
    let d = design([1, 0], [1, 1], [0, 0], &[(0, 0, 0), (0, 0, 1)]);
    let history =
        |s: &Scenario| covariance_history(s, &baseline_structure(s, &d.sc, &d.topologies[0]));
    let (with, without) = (history(&limited), history(&free));
    for k in 1..=60 {
        let (p, q) = (&with[k - 1][1], &without[k - 1][1]);
        if k <= 20 {
            assert_eq!(p, q, "epoch {k}: in range, nothing changes");
            continue;
        }
        let hand = propagated(3.0, k, 0.1, 0.01);
        for axis in [0, 3] {
            for r in 0..3 {
                for c in 0..3 {
                    let v = p[(axis + r, axis + c)];
                    assert!(
                        util::rel(v, hand[r][c]) < 1e-12,
                        "epoch {k}: {v} vs {hand:?}"
                    );
                }
            }
        }
        assert!(p[(0, 0)] > q[(0, 0)], "epoch {k}: the range helped before");
        assert!(p[(0, 0)] > with[k - 2][1][(0, 0)], "epoch {k}: it grows");
    }
    // The evaluator agrees with the reference on the limited scenario.
    let (fast, slow) = (
        Evaluator::new(&limited).evaluate(&d),
        evaluate_reference(&limited, &d),
    );
    let (f, s) = (&fast.baselines[0], &slow.baselines[0]);
    assert!(
        util::rel(f.worst_ratio, s.worst_ratio) < 1e-9,
        "{f:?} {s:?}"
    );
}

#[test]
fn a_bearing_outside_the_field_of_view_contributes_nothing() {
    // B is 5 m behind A (heading 0 looks along +x); both fly +y at 1 m/s.
    let b = "state = [-5.0, 0.0, 0.0, 0.0, 1.0, 0.0]";
    let fov = "field_of_view = 1.5707963267948966";
    let scenario = |heading: &str| {
        let a = format!("state = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n{heading}");
        parse(&two_uavs(&a, b, "", fov, ""))
    };
    // B's filter fuses its own GNSS and A's bearing of it.
    let bits = [(0, 0, 0), (0, 1, 1), (1, 0, 1)];
    let with = design([1, 1], [0, 0], [1, 0], &bits);
    let without = design([1, 1], [0, 0], [1, 0], &bits[..2]);
    let away = scenario("heading = 0.0");
    for eval in [
        |s: &Scenario, d: &Design| Evaluator::new(s).evaluate(d),
        |s: &Scenario, d: &Design| evaluate_reference(s, d),
    ] {
        let (x, y) = (eval(&away, &with), eval(&away, &without));
        assert_eq!(x.baselines[0].worst_ratio, y.baselines[0].worst_ratio);
        assert_eq!(x.baselines[0].worst_variance, y.baselines[0].worst_variance);
        // Facing B, or flying towards it with the course heading, the bearing is fused: B's
        // lateral (y) variance falls.
        for heading in ["heading = 3.141592653589793", "heading = 2.5"] {
            let facing = scenario(heading);
            let seen = eval(&facing, &with).baselines[0].worst_variance[1][3];
            assert!(
                seen < 0.9 * y.baselines[0].worst_variance[1][3],
                "{heading}: {seen}"
            );
        }
    }
    let a = "state = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0]\nheading = \"course\"";
    let towards = parse(&two_uavs(
        a,
        "state = [-5.0, -1.0, 0.0, 0.0, 0.0, 0.0]",
        "",
        fov,
        "",
    ));
    let fixed = parse(&two_uavs(
        "state = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0]\nheading = 3.0",
        "state = [-5.0, -1.0, 0.0, 0.0, 0.0, 0.0]",
        "",
        fov,
        "",
    ));
    let (c, f) = (
        Evaluator::new(&towards).evaluate(&with),
        Evaluator::new(&fixed).evaluate(&with),
    );
    assert!(util::rel(c.baselines[0].worst_ratio, f.baselines[0].worst_ratio) < 1e-9);
}

#[test]
fn a_baseline_window_is_the_maximum_over_its_own_epochs() {
    let text = std::fs::read_to_string("scenarios/paper-3uav.toml").unwrap();
    let text = text.replacen(
        "requirement = 0.17",
        "requirement = 0.17\nwindow = [5, 12]",
        1,
    );
    let s = parse(&text);
    assert_eq!(s.baselines[1].window, Some([5.0, 12.0]));
    assert_eq!(s.window(1), (50, 120));
    let mut rng = util::rng(40);
    for k in 0..6 {
        let d = util::random_design(&s, &mut rng, 0.5);
        let st = baseline_structure(&s, &d.sc, &d.topologies[1]);
        let history = covariance_history(&s, &st);
        let b = &s.baselines[1];
        let by_hand = history[49..120]
            .iter()
            .flat_map(|blocks| blocks.iter().map(|p| ratio(p, &b.requirement, b.criterion)))
            .fold(f64::NEG_INFINITY, f64::max);
        let slow = evaluate_reference(&s, &d).baselines[1].worst_ratio;
        let fast = Evaluator::new(&s).evaluate(&d).baselines[1].worst_ratio;
        assert_eq!(slow, by_hand, "design {k}");
        assert!(
            util::rel(fast, by_hand) < 1e-9,
            "design {k}: {fast} vs {by_hand}"
        );
    }
}

/// The paper scenario cut to 60 epochs, with `uwb` added to its UWB table and `vision` to
/// its vision table.
fn paper_with(uwb: &str, vision: &str) -> Scenario {
    let text = std::fs::read_to_string("scenarios/paper-3uav.toml").unwrap();
    let text = text
        .replace("horizon_steps = 200", "horizon_steps = 60")
        .replace("settle_steps = 100", "settle_steps = 30")
        .replace(
            "[sensors.vision]",
            &format!("{uwb}\n[sensors.vision]\n{vision}"),
        );
    assert!(text.contains("horizon_steps = 60"));
    parse(&text)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn limits_never_lower_a_covariance(
        uwb_range in 0.5f64..4.0,
        vision_range in 0.5f64..4.0,
        fov in 0.3f64..std::f64::consts::TAU,
        seed in 0u64..1000,
    ) {
        let free = paper_with("", "");
        let limited = paper_with(
            &format!("max_range = {uwb_range:?}"),
            &format!("max_range = {vision_range:?}\nfield_of_view = {fov:?}"),
        );
        let d = util::random_design(&free, &mut util::rng(seed), 0.6);
        let (x, y) = (Evaluator::new(&limited).evaluate(&d), Evaluator::new(&free).evaluate(&d));
        for (bl, bf) in x.baselines.iter().zip(&y.baselines) {
            prop_assert!(bl.worst_ratio >= bf.worst_ratio * (1.0 - 1e-9));
            for (ul, uf) in bl.worst_variance.iter().zip(&bf.worst_variance) {
                for s in 0..6 {
                    prop_assert!(ul[s] >= uf[s] * (1.0 - 1e-9), "{ul:?} {uf:?}");
                }
            }
        }
    }
}

#[test]
fn a_path_that_turns_back_brings_the_range_back_in() {
    // B flies out along x from 1 m to 4 m in 3 s and back: beyond 3.05 m for epochs 21..=39.
    let a = "state = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]";
    let b = "waypoints = [[0, 1, 0], [3, 4, 0], [6, 1, 0]]";
    let s = parse(&two_uavs(a, b, "max_range = 3.05", "", ""));
    let d = design([1, 0], [1, 1], [0, 0], &[(0, 0, 0), (0, 0, 1)]);
    let history = covariance_history(&s, &baseline_structure(&s, &d.sc, &d.topologies[0]));
    for k in 21..=40 {
        let hand = propagated(3.0, k, 0.1, 0.01)[0][0];
        let p = history[k - 1][1][(0, 0)];
        if k < 40 {
            assert!(
                util::rel(p, hand) < 1e-12,
                "epoch {k}: out of range, {p} vs {hand}"
            );
        } else {
            assert!(p < 0.5 * hand, "epoch {k}: back in range, {p} vs {hand}");
        }
    }
}

#[test]
fn the_monte_carlo_truth_follows_a_path_with_turns() {
    // One UAV with GNSS on a square, 16 m a side, 4 m/s: the formation-keeping truth stays on
    // it (its feed-forward is the path's own motion) and the filter stays consistent.
    let s = parse(
        "name = \"square\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\nhorizon_steps = 160\n\
         settle_steps = 20\n[[agent]]\nname = \"A\"\ninitial_variance = 1.0\n\
         waypoints = [[0, 0, 0], [4, 16, 0], [8, 16, 16], [12, 0, 16], [16, 0, 0]]\n\
         [sensors.gnss]\ncost = [0, 1]\nreference_variance = 0.01\n\
         [sensors.uwb]\ncost = [0, 1]\nreference_variance = 1.0\n\
         [sensors.vision]\ncost = [0, 1]\nreference_variance = 1.0\n\
         [[baseline]]\nname = \"b\"\nweight = 1\nrequirement = 1.0\n",
    );
    let mut t = Topology::empty(1);
    t.set_mt(0, 0, 0, true);
    let sc = SensorConfig {
        gnss: vec![1],
        uwb: vec![0],
        vision: vec![0],
    };
    let d = Design {
        sc,
        topologies: vec![t],
    };
    let settings = coopnav::simulate::Settings::new(&s, 40, 3);
    let never = std::sync::atomic::AtomicBool::new(false);
    let v = coopnav::simulate::validate(&s, &d, &settings, &|_, _| {}, &never).unwrap();
    let flown = &v.flight[0].uavs[0];
    // Measured: 0.19 m RMS, 0.51 m at worst; on the feedback alone (no feed-forward) the
    // truth lags at the corners, 0.33 m RMS and 1.2 m.
    assert!(flown.rms < 0.25 && flown.max < 0.8, "{flown:?}");
    assert!(v.report.consistent(), "{:?}", v.report.baselines[0].uavs[0]);
}
