//! The covariance analysis and the cost counts against answers derived independently of the
//! evaluator: small per-axis Kalman recursions written out here, and counts worked by hand.

use crate::util;

use coopnav::eval::{Architecture, Evaluator, baseline_structure, evaluate_reference};
use coopnav::model::{Design, Scenario, SensorConfig, Topology};
use nalgebra::{Matrix3, Matrix6, Vector3};

fn load(path: &str) -> Scenario {
    Scenario::load(std::path::Path::new(path)).unwrap()
}

fn design_file(scenario: &Scenario, path: &str) -> Design {
    let text = std::fs::read_to_string(path).unwrap();
    Design::from_toml_str(&text, path, scenario).unwrap()
}

/// One axis of the constant-acceleration model.
fn axis_model(dt: f64, q: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let f = Matrix3::new(1.0, dt, dt * dt / 2.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
    let g = Vector3::new(dt * dt / 2.0, dt, 1.0);
    (f, g * g.transpose() * q)
}

/// Posterior of one axis with a position fix of variance `r` (None: no fix), epochs 1..=k.
fn axis_history(p0: f64, r: Option<f64>, k: usize, dt: f64, q: f64) -> Vec<Matrix3<f64>> {
    let (f, qm) = axis_model(dt, q);
    let mut p = Matrix3::identity() * p0;
    let mut out = Vec::new();
    for _ in 0..k {
        p = f * p * f.transpose() + qm;
        if let Some(r) = r {
            let col = p.column(0).into_owned();
            p -= col * col.transpose() / (p[(0, 0)] + r);
        }
        out.push(p);
    }
    out
}

fn max_diag_over(hist: &[Matrix3<f64>], from: usize) -> [f64; 3] {
    let mut m = [f64::NEG_INFINITY; 3];
    for p in &hist[from - 1..] {
        for d in 0..3 {
            m[d] = m[d].max(p[(d, d)]);
        }
    }
    m
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    util::rel(a, b) < tol
}

#[test]
fn one_uav_gnss_only_reaches_the_riccati_steady_state() {
    let s = load("tests/data/one-uav.toml");
    let mut t = Topology::empty(1);
    t.set_mt(0, 0, 0, true);
    let d = Design {
        sc: SensorConfig {
            gnss: vec![2],
            uwb: vec![0],
            vision: vec![0],
        },
        topologies: vec![t],
    };
    // Steady state of the per-axis recursion, iterated far past the horizon.
    let steady = *axis_history(5.0, Some(0.5), 20_000, 0.1, 0.01)
        .last()
        .unwrap();
    let e = Evaluator::new(&s).evaluate(&d);
    let b = &e.baselines[0];
    for d in 0..3 {
        assert!(
            close(b.worst_variance[0][d], steady[(d, d)], 1e-9),
            "x state {d}"
        );
        assert!(
            close(b.worst_variance[0][d + 3], steady[(d, d)], 1e-9),
            "y state {d}"
        );
    }
    // x and y are independent and alike: lambda_max of the 6x6 block is that of the 3x3.
    let lambda = steady.symmetric_eigenvalues().max();
    assert!(
        close(b.worst_ratio, lambda / 0.5, 1e-9),
        "{} vs {}",
        b.worst_ratio,
        lambda / 0.5
    );
    assert_eq!(b.architecture, Architecture::FullyCentralized);
    assert_eq!(b.communication_cost, 0);
    assert_eq!(b.computation_complexity, 36);
    assert_eq!(e.sensor_cost, 350.0);
    // The fixed-point shortcut agrees with the full loop.
    let r = evaluate_reference(&s, &d);
    assert!(close(r.baselines[0].worst_ratio, b.worst_ratio, 1e-9));
}

/// Two UAVs on the x axis; GNSS on A, UWB on both, the range used for B.
fn two_uav_design(host_b: usize) -> Design {
    let mut t = Topology::empty(2);
    t.set_mt(0, 0, 0, true); // GNSS(1) for 1
    t.set_mt(0, 0, 1, true); // UWB{1,2} for 2
    t.host = vec![0, host_b];
    Design {
        sc: SensorConfig {
            gnss: vec![1, 0],
            uwb: vec![1, 1],
            vision: vec![0, 0],
        },
        topologies: vec![t.clone(), t],
    }
}

#[test]
fn two_uav_range_centralized() {
    let s = load("tests/data/two-uav-line.toml");
    let (k, settle, dt, q) = (60, 30, 0.1, 0.01);
    let e = Evaluator::new(&s).evaluate(&two_uav_design(0));
    let b = &e.baselines[0];
    // y axes: A has its GNSS fix, B has no information at all (open loop).
    let a_y = max_diag_over(&axis_history(2.0, Some(1.0), k, dt, q), settle);
    let b_y = max_diag_over(&axis_history(3.0, None, k, dt, q), settle);
    for d in 0..3 {
        assert!(close(b.worst_variance[0][3 + d], a_y[d], 1e-9));
        assert!(close(b.worst_variance[1][3 + d], b_y[d], 1e-9));
    }
    // x axes: one 6-state Kalman filter [A; B] with z1 = pA (var 1), z2 = pA - pB (var 0.05).
    let (f, qm) = axis_model(dt, q);
    let mut fx = Matrix6::zeros();
    let mut qx = Matrix6::zeros();
    fx.fixed_view_mut::<3, 3>(0, 0).copy_from(&f);
    fx.fixed_view_mut::<3, 3>(3, 3).copy_from(&f);
    qx.fixed_view_mut::<3, 3>(0, 0).copy_from(&qm);
    qx.fixed_view_mut::<3, 3>(3, 3).copy_from(&qm);
    let mut p = Matrix6::from_diagonal(&nalgebra::Vector6::new(2.0, 2.0, 2.0, 3.0, 3.0, 3.0));
    let mut worst = [f64::NEG_INFINITY; 6];
    for epoch in 1..=k {
        p = fx * p * fx.transpose() + qx;
        let h =
            nalgebra::Matrix2x6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0);
        let sm = h * p * h.transpose() + nalgebra::Matrix2::new(1.0, 0.0, 0.0, 0.05);
        p -= p * h.transpose() * sm.try_inverse().unwrap() * h * p;
        if epoch >= settle {
            for d in 0..6 {
                worst[d] = worst[d].max(p[(d, d)]);
            }
        }
    }
    for d in 0..3 {
        assert!(
            close(b.worst_variance[0][d], worst[d], 1e-9),
            "A x state {d}"
        );
        assert!(
            close(b.worst_variance[1][d], worst[3 + d], 1e-9),
            "B x state {d}"
        );
    }
    // B's y position grows without bound: the requirement (1.0) is far exceeded.
    assert!(b.worst_ratio > 1.0 && !b.feasible());
}

#[test]
fn two_uav_range_as_interaction() {
    let s = load("tests/data/two-uav-line.toml");
    let (k, settle, dt, q) = (60, 30, 0.1, 0.01);
    let e = Evaluator::new(&s).evaluate(&two_uav_design(1));
    let b = &e.baselines[0];
    assert_eq!(b.architecture, Architecture::FullyDecentralized);
    // Filter 1 runs GNSS only; filter 2 has no local measurement, and fuses the range with A's
    // local posterior as extra noise: S = P_B[0,0] + P_A[0,0] + r.
    let a = axis_history(2.0, Some(1.0), k, dt, q);
    let b_loc = axis_history(3.0, None, k, dt, q);
    let mut worst = [f64::NEG_INFINITY; 3];
    for epoch in settle..=k {
        let (pa, pb) = (a[epoch - 1], b_loc[epoch - 1]);
        let col = pb.column(0).into_owned();
        let post = pb - col * col.transpose() / (pb[(0, 0)] + pa[(0, 0)] + 0.05);
        for d in 0..3 {
            worst[d] = worst[d].max(post[(d, d)]);
        }
    }
    for d in 0..3 {
        assert!(
            close(b.worst_variance[1][d], worst[d], 1e-9),
            "B x state {d}: {} vs {}",
            b.worst_variance[1][d],
            worst[d]
        );
    }
    // Counts: filter 2 fuses UWB{1,2} (available on 2: free), foreign UAV 1 (1 state sent).
    assert_eq!(b.communication_cost, 1);
    // (6*1)^2 * 1 for each filter.
    assert_eq!(b.computation_complexity, 72);
}

#[test]
fn counts_of_the_four_architecture_classes() {
    let s = Scenario::paper();
    // Each case: file, per baseline (architecture, communication, computation), worked below.
    //
    // paper-fc: one filter on UAV 1 estimating 1, 2, 3; fuses GNSS(1..3) and UWB{1,2}, {1,3},
    //   {2,3}, all local. Measurements not available on UAV 1: GNSS(2), GNSS(3), UWB{2,3} = 3;
    //   no foreign states; estimates sent back to UAVs 2 and 3 = 2. Communication 5.
    //   Computation (6*3)^2 * 6 = 1944.
    // paper-lc: filter 1 = {1, 2} fuses GNSS(1), GNSS(2) (sent from 2: 1), UWB{1,2} (on 1: 0);
    //   filter 3 = {3} fuses GNSS(3). No interaction. Estimate of 2 sent back: 1. Comm 2.
    //   Computation 12^2 * 3 + 6^2 * 1 = 468.
    // paper-ld, cruise: filter 2 = {1, 2}: GNSS(1) (from 1: 1), GNSS(2), UWB{1,2} (on 2: 0);
    //   filter 3 = {3}: GNSS(3), VIS(1->3) interaction (taken on 1: 1; foreign UAV 1: 1).
    //   Estimate of 1 sent back to 1: 1. Comm 4. Computation 12^2 * 3 + 6^2 * 2 = 504.
    // paper-ld, approach: as cruise plus VIS(1->2) used for 1 and 2, local to filter 2 and taken
    //   on 1: +1. Comm 5. Computation 12^2 * 4 + 6^2 * 2 = 648.
    // paper-fd: three single-UAV filters, each with its GNSS and two ranges to the others as
    //   interaction (taken on itself: 0), two foreign states each: 3 * 2 = 6. Nothing sent back.
    //   Computation 3 * 6^2 * 3 = 324.
    let cases = [
        (
            "tests/data/paper-fc.toml",
            [(Architecture::FullyCentralized, 5, 1944); 2],
        ),
        (
            "tests/data/paper-lc.toml",
            [(Architecture::LocallyCentralized, 2, 468); 2],
        ),
        (
            "tests/data/paper-ld.toml",
            [
                (Architecture::LocallyDecentralized, 4, 504),
                (Architecture::LocallyDecentralized, 5, 648),
            ],
        ),
        (
            "tests/data/paper-fd.toml",
            [(Architecture::FullyDecentralized, 6, 324); 2],
        ),
    ];
    let mut ev = Evaluator::new(&s);
    for (path, expected) in cases {
        let d = design_file(&s, path);
        let e = ev.evaluate(&d);
        for (b, (arch, comm, comp)) in expected.iter().enumerate() {
            assert_eq!(e.baselines[b].architecture, *arch, "{path} baseline {b}");
            assert_eq!(
                e.baselines[b].communication_cost, *comm,
                "{path} baseline {b}"
            );
            assert_eq!(
                e.baselines[b].computation_complexity, *comp,
                "{path} baseline {b}"
            );
        }
        let wc = 0.7 * expected[0].1 as f64 + 0.3 * expected[1].1 as f64;
        let wp = 0.7 * expected[0].2 as f64 + 0.3 * expected[1].2 as f64;
        assert!((e.communication_cost - wc).abs() < 1e-12, "{path}");
        assert!((e.computation_complexity - wp).abs() < 1e-9, "{path}");
    }
}

#[test]
fn local_and_interaction_split() {
    let s = Scenario::paper();
    let d = design_file(&s, "tests/data/paper-ld.toml");
    let st = baseline_structure(&s, &d.sc, &d.topologies[1]);
    let labels = |idx: &[usize]| {
        idx.iter()
            .map(|&k| st.measurements[k].label())
            .collect::<Vec<_>>()
    };
    assert_eq!(st.filters.len(), 2);
    let f2 = &st.filters[0];
    assert_eq!((f2.host, f2.members()), (1, vec![0, 1]));
    assert_eq!(
        labels(&f2.local),
        ["GNSS(1)", "GNSS(2)", "UWB{1,2}", "VIS(1->2)"]
    );
    assert!(f2.interaction.is_empty());
    let f3 = &st.filters[1];
    assert_eq!((f3.host, f3.members()), (2, vec![2]));
    assert_eq!(labels(&f3.local), ["GNSS(3)"]);
    assert_eq!(labels(&f3.interaction), ["VIS(1->3)"]);
    assert_eq!(f3.foreign, 0b001);
}

#[test]
fn loewner_and_diagonal_criteria() {
    let text = std::fs::read_to_string("tests/data/two-uav-line.toml").unwrap();
    let s = Scenario::from_toml_str(&text, "two").unwrap();
    let e = Evaluator::new(&s).evaluate(&two_uav_design(0));
    // Baseline 2 is diagonal with requirement [1,2,3,1,2,3]: the ratio is the largest
    // variance / bound over the UAVs.
    let req = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0];
    let b2 = &e.baselines[1];
    let by_hand = b2
        .worst_variance
        .iter()
        .flat_map(|v| (0..6).map(move |d| v[d] / req[d]))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(close(b2.worst_ratio, by_hand, 1e-12));
    // The same phase under the Loewner criterion is at least as strict, and strictly here,
    // since the range correlates the two x axes and each axis' p, v, a.
    let loewner =
        Scenario::from_toml_str(&text.replace("criterion = \"diagonal\"", ""), "two").unwrap();
    let l2 = &Evaluator::new(&loewner)
        .evaluate(&two_uav_design(0))
        .baselines[1];
    assert!(
        l2.worst_ratio > b2.worst_ratio * (1.0 + 1e-6),
        "{} vs {}",
        l2.worst_ratio,
        b2.worst_ratio
    );
    // Loewner check by definition at a UAV that meets a tightened requirement: ratio * Req - P
    // is positive semidefinite with a zero eigenvalue at the worst epoch (checked via the
    // reference history).
    let st = baseline_structure(
        &loewner,
        &two_uav_design(0).sc,
        &two_uav_design(0).topologies[1],
    );
    let hist = coopnav::eval::reference::covariance_history(&loewner, &st);
    let ratio_a = l2.uav_ratio[0];
    let mut min_eig = f64::INFINITY;
    for blocks in &hist[29..] {
        let m =
            Matrix6::from_diagonal(&nalgebra::Vector6::from_row_slice(&req)) * ratio_a - blocks[0];
        min_eig = min_eig.min(m.symmetric_eigenvalues().min());
    }
    assert!(min_eig.abs() < 1e-9 * ratio_a, "min eigenvalue {min_eig}");
}

#[test]
fn weights_are_normalised() {
    let s = Scenario::paper();
    let d = design_file(&s, "tests/data/paper-ld.toml");
    let text = coopnav::model::scenario::PAPER_SCENARIO
        .replace("weight = 0.7", "weight = 7")
        .replace("weight = 0.3", "weight = 3");
    let s10 = Scenario::from_toml_str(&text, "w").unwrap();
    let a = Evaluator::new(&s).evaluate(&d);
    let b = Evaluator::new(&s10).evaluate(&d);
    assert!((a.communication_cost - b.communication_cost).abs() < 1e-12);
    assert!((b.communication_cost - 4.3).abs() < 1e-12, "0.7*4 + 0.3*5");
    assert!(
        (b.computation_complexity - 547.2).abs() < 1e-9,
        "0.7*504 + 0.3*648"
    );
    let equal = Scenario::from_toml_str(
        &coopnav::model::scenario::PAPER_SCENARIO
            .replace("weight = 0.7", "weight = 5")
            .replace("weight = 0.3", "weight = 5"),
        "w",
    )
    .unwrap();
    let c = Evaluator::new(&equal).evaluate(&d);
    assert!((c.communication_cost - 4.5).abs() < 1e-12);
    // GNSS 350 * 3, UWB 150 * 2, vision level 3 = 250.
    assert_eq!(c.sensor_cost, 1600.0);
}

/// Both evaluators on `s`: every baseline infeasible, and no ratio reported as a pass.
fn assert_never_passes(s: &Scenario, what: &str) {
    let d = Design::richest(s);
    for e in [Evaluator::new(s).evaluate(&d), evaluate_reference(s, &d)] {
        assert!(!e.feasible(), "{what}: feasible {e:?}");
        for b in &e.baselines {
            assert!(!b.feasible(), "{what}: baseline feasible {b:?}");
            assert!(
                b.worst_ratio.is_nan() || b.worst_ratio > 1.0,
                "{what}: worst ratio {}",
                b.worst_ratio
            );
            // The ratio is never below what the variances alone show (lambda_max >= diagonal).
            for v in &b.worst_variance {
                for d6 in 0..6 {
                    assert!(
                        b.worst_ratio.is_nan() || v[d6] / 0.23 <= b.worst_ratio || v[d6].is_nan(),
                        "{what}: variance {} but ratio {}",
                        v[d6],
                        b.worst_ratio
                    );
                }
            }
        }
    }
}

#[test]
fn covariances_that_overflow_never_pass() {
    for dt in [1e30, 1e100, 1e308] {
        let mut s = Scenario::paper();
        s.dynamics.dt = dt;
        assert_never_passes(&s, &format!("dt = {dt:e}"));
    }
    let mut s = Scenario::paper();
    for a in &mut s.agents {
        a.initial_variance = 1e308;
    }
    assert_never_passes(&s, "initial_variance = 1e308");
}

#[test]
fn non_finite_ratios_and_objectives_are_infeasible() {
    let s = Scenario::paper();
    let good = Evaluator::new(&s).evaluate(&Design::richest(&s));
    assert!(good.feasible());
    for bad in [f64::NAN, f64::NEG_INFINITY, f64::INFINITY] {
        let mut e = good.clone();
        e.baselines[0].worst_ratio = bad;
        assert!(
            !e.baselines[0].feasible() && !e.feasible(),
            "worst ratio {bad}"
        );
        let mut e = good.clone();
        e.sensor_cost = bad;
        assert!(!e.feasible(), "sensor cost {bad}");
        let mut e = good.clone();
        e.communication_cost = bad;
        assert!(!e.feasible(), "communication cost {bad}");
    }
}

#[test]
fn a_nearly_perfect_uwb_never_loses_the_gnss_information() {
    // The fast evaluator merged the rows of a filter through an eigendecomposition of their
    // information, accurate to 1e-16 of its largest eigenvalue only: with UWB at 1e-15 m^2 the
    // GNSS information (1 m^2) vanished and the absolute positions drifted (ratio 3e5).
    let d = Design::richest(&Scenario::paper());
    let mut previous: Option<Vec<f64>> = None;
    for v in [1e-9, 1e-12, 1e-15, 1e-18] {
        let mut s = Scenario::paper();
        s.sensors.uwb.reference_variance = v;
        let fast = Evaluator::new(&s).evaluate(&d);
        let slow = evaluate_reference(&s, &d);
        let ratios: Vec<f64> = fast.baselines.iter().map(|b| b.worst_ratio).collect();
        for (f, r) in fast.baselines.iter().zip(&slow.baselines) {
            assert!(
                util::rel(f.worst_ratio, r.worst_ratio) < 1e-9,
                "UWB {v:e}: fast {} reference {}",
                f.worst_ratio,
                r.worst_ratio
            );
        }
        if let Some(p) = &previous {
            for (x, y) in p.iter().zip(&ratios) {
                assert!(*y <= x * (1.0 + 1e-9), "UWB {v:e}: ratio {x} -> {y}");
            }
        }
        previous = Some(ratios);
    }
}

#[test]
fn shipped_scenarios_load_and_have_feasible_designs() {
    for path in [
        "scenarios/paper-3uav.toml",
        "scenarios/square-4uav.toml",
        "scenarios/wedge-5uav.toml",
        "scenarios/relay-6uav.toml",
        "scenarios/grid-12uav.toml",
        "scenarios/split-20uav.toml",
        "scenarios/field-48uav.toml",
    ] {
        let s = load(path);
        let mut ev = Evaluator::new(&s);
        let richest = ev.evaluate(&Design::richest(&s));
        assert!(richest.feasible(), "{path}: richest design {richest:?}");
    }
    let grid = load("scenarios/grid-12uav.toml");
    assert_eq!(grid.n(), 12);
    assert_eq!(grid.baselines.len(), 2);
    assert_eq!(grid.baselines[0].requirement, [0.23; 6]);
    assert_eq!(grid.baselines[1].requirement, [0.17; 6]);
    assert_eq!(load("scenarios/split-20uav.toml").n(), 20);
    let field = load("scenarios/field-48uav.toml");
    assert_eq!(field.n(), 48);
    assert_eq!(field.sensors.uwb.max_range, Some(10.0));
    assert_eq!(field.sensors.vision.max_range, Some(10.0));
}
