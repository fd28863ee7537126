//! The opt-in `[analysis] min_separation` (docs/spec.md §4): ranges and bearings between UAVs
//! nominally closer than it are not fused at that epoch. Off by default (the pinned analysis);
//! above every nominal distance it leaves GNSS only; below every one it changes nothing; the
//! fast evaluator and the reference analysis agree with it on a scenario whose UAVs cross.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

mod common;

use coopnav::eval::{Evaluator, evaluate_reference};
use coopnav::model::{Design, Scenario};

/// A shipped scenario's text with `[analysis] min_separation = m` appended.
fn with_separation(name: &str, m: f64) -> Scenario {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let text = format!("{text}\n[analysis]\nmin_separation = {m:?}\n");
    let s = Scenario::from_toml_str(&text, &path).unwrap();
    assert_eq!(s.analysis.min_separation, m);
    s
}

fn worst_variances(s: &Scenario, d: &Design) -> Vec<Vec<[f64; 6]>> {
    let fast = Evaluator::new(s).evaluate(d);
    let slow = evaluate_reference(s, d);
    for (f, r) in fast.baselines.iter().zip(&slow.baselines) {
        assert!(common::rel(f.worst_ratio, r.worst_ratio) < 1e-9);
    }
    fast.baselines
        .iter()
        .map(|b| b.worst_variance.clone())
        .collect()
}

fn assert_close(a: &[Vec<[f64; 6]>], b: &[Vec<[f64; 6]>], what: &str) {
    for (ba, bb) in a.iter().zip(b) {
        for (ua, ub) in ba.iter().zip(bb) {
            for d in 0..6 {
                assert!(
                    common::rel(ua[d], ub[d]) < 1e-9,
                    "{what}: {} vs {}",
                    ua[d],
                    ub[d]
                );
            }
        }
    }
}

#[test]
fn above_every_distance_only_gnss_is_left() {
    let pinned = Scenario::paper();
    let far = with_separation("paper-3uav", 1e6);
    let rich = Design::richest(&pinned);
    let mut gnss_only = rich.clone();
    gnss_only.sc.uwb.iter_mut().for_each(|l| *l = 0);
    gnss_only.sc.vision.iter_mut().for_each(|l| *l = 0);
    gnss_only.apply_hardware_mask();
    let skipped = worst_variances(&far, &rich);
    assert_close(&skipped, &worst_variances(&pinned, &gnss_only), "1e6 m");
    // The pinned analysis does use the relative measurements: far better than GNSS alone.
    let used = worst_variances(&pinned, &rich);
    assert!(
        used[0][0][0] < 0.9 * skipped[0][0][0],
        "{used:?} {skipped:?}"
    );
}

#[test]
fn below_every_distance_nothing_changes() {
    // The paper formation is rigid, its UAVs 1.80 to 2.24 m apart.
    let pinned = Scenario::paper();
    let near = with_separation("paper-3uav", 1.7);
    let mut rng = common::rng(7);
    for k in 0..8 {
        let d = common::random_design(&pinned, &mut rng, 0.6);
        assert_eq!(
            Evaluator::new(&near).evaluate(&d),
            Evaluator::new(&pinned).evaluate(&d),
            "design {k}"
        );
    }
}

#[test]
fn crossing_uavs_fast_and_reference_agree_and_lose_accuracy() {
    // relay-6uav: A_i and B_i meet at t = 10 s.
    let pinned = Scenario::shipped("relay-6uav").unwrap();
    let gated = with_separation("relay-6uav", 2.0);
    let mut rng = common::rng(11);
    let mut changed = 0;
    for k in 0..12 {
        let d = match k {
            0 => Design::richest(&pinned),
            _ => common::random_design(&pinned, &mut rng, 0.6),
        };
        let with = worst_variances(&gated, &d);
        let without = worst_variances(&pinned, &d);
        // Fewer measurements fused: no variance gets smaller.
        for (bw, bo) in with.iter().zip(&without) {
            for (uw, uo) in bw.iter().zip(bo) {
                for dim in 0..6 {
                    assert!(uw[dim] >= uo[dim] * (1.0 - 1e-9), "design {k}");
                }
            }
        }
        changed += usize::from(with != without);
    }
    assert!(changed > 0, "the gate changed no design");
}
