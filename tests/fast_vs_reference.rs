//! The fast evaluator against the plain reference analysis, on random designs (many with
//! unobservable states, whose covariances reach 1e5 m^2). Both use the Joseph form for the
//! interaction update; they then agree to ~1e-12, far inside the bound here.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)] // tests panic on a broken invariant; index loops mirror the maths

mod common;

use coopnav::eval::{Evaluator, evaluate_reference};
use coopnav::model::Scenario;

fn compare(s: &Scenario, designs: usize, seed: u64) {
    let mut rng = common::rng(seed);
    let mut ev = Evaluator::new(s);
    for k in 0..designs {
        let density = [0.2, 0.5, 0.9][k % 3];
        let d = common::random_design(s, &mut rng, density);
        let fast = ev.evaluate(&d);
        let slow = evaluate_reference(s, &d);
        assert_eq!(fast.sensor_cost, slow.sensor_cost);
        assert_eq!(fast.communication_cost, slow.communication_cost);
        assert_eq!(fast.computation_complexity, slow.computation_complexity);
        for (b, (f, r)) in fast.baselines.iter().zip(&slow.baselines).enumerate() {
            assert_eq!(f.architecture, r.architecture);
            assert!(
                common::rel(f.worst_ratio, r.worst_ratio) < 1e-9,
                "design {k} baseline {b}: fast {} reference {}\n{d:?}",
                f.worst_ratio,
                r.worst_ratio
            );
            for (i, (vf, vr)) in f.worst_variance.iter().zip(&r.worst_variance).enumerate() {
                for d6 in 0..6 {
                    assert!(
                        common::rel(vf[d6], vr[d6]) < 1e-9,
                        "design {k} b {b} uav {i} var {d6}: {} vs {}",
                        vf[d6],
                        vr[d6]
                    );
                }
            }
        }
    }
}

#[test]
fn paper_scenario_random_designs() {
    compare(&Scenario::paper(), 60, 7);
}

fn load(path: &str) -> Scenario {
    Scenario::load(std::path::Path::new(path)).unwrap()
}

#[test]
fn non_rigid_wedge_with_per_state_and_diagonal_requirements() {
    compare(&load("scenarios/wedge-5uav.toml"), 12, 11);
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
