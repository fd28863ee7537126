//! Monte Carlo validation on the paper's three UAVs (shortened horizon): a fully centralized
//! EKF, a fully decentralized design with interaction, and determinism.

use coopnav::eval::Architecture;
use coopnav::model::{Design, Scenario};
use coopnav::simulate::{SimulationReport, simulate};

use crate::util::{paper_design as design, short_paper as scenario};

fn run(s: &Scenario, d: &Design, runs: usize, seed: u64) -> SimulationReport {
    simulate(s, d, runs, seed, &|_, _| {})
}

#[test]
fn fully_centralized_filter_is_consistent() {
    let s = scenario();
    let r = run(&s, &design(&s, "fully-centralized"), 40, 3);
    for b in &r.baselines {
        assert_eq!(b.architecture, Architecture::FullyCentralized);
        assert_eq!(b.filters.len(), 1);
        assert!(b.consistent, "{b:?}");
        for u in &b.uavs {
            assert!(
                u.nees_mean >= r.nees_lower && u.nees_mean <= r.nees_upper,
                "NEES {} outside [{}, {}]",
                u.nees_mean,
                r.nees_lower,
                r.nees_upper
            );
            assert!(u.nees_inside >= 0.8, "inside {}", u.nees_inside);
            // The errors match the filter's own covariance.
            assert!((u.rms_position / u.filter_position_std - 1.0).abs() < 0.15);
        }
    }
}

#[test]
fn fully_decentralized_nees_not_above_upper_bound() {
    let s = scenario();
    let r = run(&s, &design(&s, "fully-decentralized"), 40, 5);
    let b = &r.baselines[0];
    assert_eq!(b.architecture, Architecture::FullyDecentralized);
    assert_eq!(b.filters.len(), 3);
    assert!(b.filters.iter().all(|f| f.interaction && f.consistent));
    for u in &b.uavs {
        assert!(u.nees_mean <= r.nees_upper, "NEES {}", u.nees_mean);
        assert!(u.nees_above <= 0.1, "above {}", u.nees_above);
    }
}

#[test]
fn same_seed_same_report_whatever_the_threads() {
    let mut s = scenario();
    s.dynamics.horizon_steps = 30;
    s.dynamics.settle_steps = 20;
    let d = design(&s, "locally-decentralized");
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
    };
    let one = pool(1).install(|| run(&s, &d, 9, 42));
    let three = pool(3).install(|| run(&s, &d, 9, 42));
    let again = run(&s, &d, 9, 42);
    assert_eq!(one, three);
    assert_eq!(one, again);
    let other = run(&s, &d, 9, 43);
    assert_ne!(one, other);
}

#[test]
fn progress_reaches_the_total() {
    let mut s = scenario();
    s.dynamics.horizon_steps = 10;
    s.dynamics.settle_steps = 5;
    let d = design(&s, "fully-centralized");
    let seen = std::sync::atomic::AtomicUsize::new(0);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let report = simulate(&s, &d, 4, 1, &|done, total| {
        assert_eq!(total, 8);
        seen.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(seen.into_inner(), 8);
    assert_eq!(calls.into_inner(), 8);
    assert_eq!(report.baselines.len(), 2);
}

/// With every noise scaled down by 1e-6 the estimates stay within millimetres of the nominal
/// trajectory, so the filters' own covariances (linearised at their estimates) must reproduce
/// the covariance analysis (linearised on the nominal trajectory): a check of the local and
/// interaction updates against docs/spec.md §4 for every architecture class.
#[test]
fn filters_reproduce_the_covariance_analysis_when_noise_is_small() {
    let s = crate::util::with_noise_scaled(scenario(), 1e-6);
    for name in [
        "fully-centralized",
        "locally-centralized",
        "locally-decentralized",
        "fully-decentralized",
    ] {
        let r = run(&s, &design(&s, name), 4, 9);
        for b in &r.baselines {
            for (i, u) in b.uavs.iter().enumerate() {
                for (filter, predicted) in [
                    (u.filter_position_std, u.predicted_position_std),
                    (u.filter_velocity_std, u.predicted_velocity_std),
                ] {
                    assert!(
                        (filter / predicted - 1.0).abs() < 1e-3,
                        "{name} {} UAV {}: filter {filter} predicted {predicted}",
                        b.name,
                        i + 1
                    );
                }
            }
        }
    }
}
