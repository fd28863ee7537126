//! The opt-in `[analysis] min_separation` (docs/spec.md §4): ranges and bearings between UAVs
//! nominally closer than it are not fused at that epoch. Off by default (the pinned analysis);
//! above every nominal distance it leaves GNSS only; below every one it changes nothing; the
//! fast evaluator and the reference analysis agree with it on a scenario whose UAVs cross.

use crate::util;

use coopnav::eval::{Evaluator, evaluate_reference};
use coopnav::model::{Design, Scenario};

/// A shipped scenario's text (`relay-6uav`: the version whose trios cross,
/// tests/data/relay-6uav-crossing.toml) with `[analysis] min_separation = m` appended.
fn with_separation(name: &str, m: f64) -> Scenario {
    let file = match name {
        "relay-6uav" => "tests/data/relay-6uav-crossing.toml".to_string(),
        other => format!("scenarios/{other}.toml"),
    };
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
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
        assert!(util::rel(f.worst_ratio, r.worst_ratio) < 1e-9);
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
                    util::rel(ua[d], ub[d]) < 1e-9,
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
    let mut rng = util::rng(7);
    for k in 0..8 {
        let d = util::random_design(&pinned, &mut rng, 0.6);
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
    let pinned = with_separation("relay-6uav", 0.0);
    let gated = with_separation("relay-6uav", 2.0);
    let mut rng = util::rng(11);
    let mut changed = 0;
    for k in 0..12 {
        let d = match k {
            0 => Design::richest(&pinned),
            _ => util::random_design(&pinned, &mut rng, 0.6),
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

#[test]
fn the_simulated_filters_skip_what_the_analysis_skips() {
    // Above every distance both fuse GNSS only: linear filters, whose own covariance is the
    // analysis' exactly, whatever the flight. With the pinned analysis the EKFs linearise at
    // their estimates and differ from the prediction.
    let gap = |s: &Scenario| {
        let settings = coopnav::simulate::Settings::new(s, 8, 1);
        let never = std::sync::atomic::AtomicBool::new(false);
        let v = coopnav::simulate::validate(s, &Design::richest(s), &settings, &|_, _| {}, &never)
            .unwrap();
        v.report
            .baselines
            .iter()
            .flat_map(|b| &b.uavs)
            .map(|u| util::rel(u.filter_position_std, u.predicted_position_std))
            .fold(0.0, f64::max)
    };
    assert!(gap(&with_separation("paper-3uav", 1e6)) < 1e-9);
    assert!(gap(&Scenario::paper()) > 1e-6);
}

#[test]
fn a_bad_min_separation_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = format!("{}/scenarios/paper-3uav.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let design = format!("{}/tests/data/paper-fc.toml", env!("CARGO_MANIFEST_DIR"));
    for bad in ["-0.5", "nan", "2e6", "\"far\""] {
        let s = dir.path().join("s.toml");
        std::fs::write(&s, format!("{text}\n[analysis]\nmin_separation = {bad}\n")).unwrap();
        let o = std::process::Command::new(util::cli::BIN)
            .arg("evaluate")
            .arg("--scenario")
            .arg(&s)
            .args(["--design", &design])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {e}");
        assert!(
            e.contains("s.toml:") && e.contains("min_separation") && !e.contains("panicked"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn gated_filters_reproduce_the_gated_analysis_through_the_crossing() {
    let differs = |a: f64, b: f64| util::rel(a, b) > 1e-2;
    // relay-6uav gated at 6 m (A_i and B_i closer from t = 7 to 13 s, into the window that
    // starts at 12 s), every noise scaled by 1e-6 so that the flight stays on the
    // nominal trajectory: the filters' own covariances must equal the gated analysis, which
    // differs from the pinned one (the crossing test above), so both skip the same
    // measurements at the same epochs.
    let s = util::with_noise_scaled(with_separation("relay-6uav", 6.0), 1e-6);
    // Group B without GNSS: it leans on the ranges and bearings to group A, which the gate
    // leaves out while the groups cross.
    let mut d = Design::richest(&s);
    d.sc.gnss[3..].iter_mut().for_each(|l| *l = 0);
    d.apply_hardware_mask();
    let mut pinned = s.clone();
    pinned.analysis.min_separation = 0.0;
    assert_ne!(
        worst_variances(&s, &d),
        worst_variances(&pinned, &d),
        "the gate must matter for this design"
    );
    let settings = coopnav::simulate::Settings::new(&s, 4, 9);
    let never = std::sync::atomic::AtomicBool::new(false);
    let v = coopnav::simulate::validate(&s, &d, &settings, &|_, _| {}, &never).unwrap();
    let ungated = coopnav::simulate::validate(&pinned, &d, &settings, &|_, _| {}, &never).unwrap();
    let mut gate_shows = false;
    for (b, o) in v.report.baselines.iter().zip(&ungated.report.baselines) {
        for (i, (u, w)) in b.uavs.iter().zip(&o.uavs).enumerate() {
            gate_shows |= differs(u.predicted_position_std, w.predicted_position_std);
            assert!(
                (u.filter_position_std / u.predicted_position_std - 1.0).abs() < 1e-3,
                "{} UAV {}: filter {} predicted {}",
                b.name,
                i + 1,
                u.filter_position_std,
                u.predicted_position_std
            );
        }
    }
    assert!(gate_shows, "the gate changes no window-averaged prediction");
}
