//! The truth model of the Monte Carlo: open loop drifts as the Wiener-process acceleration
//! model says, formation keeping stays near the nominal trajectory and keeps the filters
//! consistent and equal to the covariance analysis.

use coopnav::model::{Design, Scenario};
use coopnav::simulate::{Controller, LqrWeights, Settings, Truth, Update, Validation, validate};
use std::sync::atomic::AtomicBool;

use crate::util::{paper_design as design, short_paper as scenario};

fn fly(s: &Scenario, d: &Design, runs: usize, truth: Truth) -> Validation {
    let settings = Settings {
        runs,
        max_runs: None,
        seed: 11,
        truth,
        min_separation: 0.0,
        update: Update::Iterated,
    };
    validate(s, d, &settings, &|_, _| {}, &AtomicBool::new(false)).expect("not cancelled")
}

/// In open loop the position deviation of one axis at epoch k has variance
/// q sum_{m=0}^{k-1} (e1^T F^m g)^2 with e1^T F^m g = dt^2/2 + m dt^2 + (m dt)^2 / 2 (the
/// control-free Wiener-process acceleration model); the 2-D mean square is twice that.
#[test]
fn open_loop_drift_matches_the_closed_form() {
    let s = scenario();
    let d = &s.dynamics;
    let window = d.settle_steps..=d.horizon_steps;
    let mean_square: f64 = window
        .clone()
        .map(|k| {
            let var: f64 = (0..k)
                .map(|m| {
                    let m = m as f64;
                    let c = d.dt * d.dt / 2.0 + m * d.dt * d.dt + (m * d.dt).powi(2) / 2.0;
                    d.accel_noise * c * c
                })
                .sum();
            2.0 * var
        })
        .sum::<f64>()
        / window.count() as f64;
    let v = fly(&s, &design(&s, "fully-centralized"), 60, Truth::OpenLoop);
    for (b, f) in v.flight.iter().enumerate() {
        for (i, u) in f.uavs.iter().enumerate() {
            let expected = mean_square.sqrt();
            assert!(
                (u.rms / expected - 1.0).abs() < 0.2,
                "baseline {b} UAV {}: rms {} expected {expected}",
                i + 1,
                u.rms
            );
            assert!(u.max >= u.rms);
        }
    }
}

#[test]
fn formation_keeping_stays_near_the_nominal_formation() {
    let s = scenario();
    let d = design(&s, "fully-decentralized");
    let closed = fly(&s, &d, 30, Truth::formation_keeping(s.dynamics.dt));
    let open = fly(&s, &d, 30, Truth::OpenLoop);
    for (c, o) in closed.flight.iter().zip(&open.flight) {
        for (cu, ou) in c.uavs.iter().zip(&o.uavs) {
            assert!(cu.rms < 0.6, "closed-loop deviation {}", cu.rms);
            assert!(ou.rms > 3.0, "open-loop deviation {}", ou.rms);
        }
        assert_eq!(c.pairs.len(), 3);
        for (cp, op) in c.pairs.iter().zip(&o.pairs) {
            assert!(cp.nominal_distance > 1.0 && cp.nominal_distance < 3.0);
            assert!(cp.distance.rms < 0.4, "{cp:?}");
            assert!(cp.bearing.rms < 0.2, "{cp:?}");
            assert!(op.distance.rms > 10.0 * cp.distance.rms, "{op:?}");
            assert!(cp.distance.max >= cp.distance.rms);
        }
    }
}

/// Closed loop puts the flight back where the analysis linearises: the filters' own
/// covariances match the prediction, and their errors match their covariances.
#[test]
fn formation_keeping_filters_match_the_analysis() {
    let s = scenario();
    for name in ["fully-centralized", "fully-decentralized"] {
        let v = fly(
            &s,
            &design(&s, name),
            40,
            Truth::formation_keeping(s.dynamics.dt),
        );
        for b in &v.report.baselines {
            assert!(b.consistent, "{name} {}", b.name);
            for u in &b.uavs {
                assert!(
                    (u.filter_position_std / u.predicted_position_std - 1.0).abs() < 0.03,
                    "{name} {}: filter {} predicted {}",
                    b.name,
                    u.filter_position_std,
                    u.predicted_position_std
                );
                assert!((u.rms_position / u.filter_position_std - 1.0).abs() < 0.15);
            }
        }
    }
}

/// A controller the filters did not know about would bias their predictions: with the input
/// in the prediction the filter of a GNSS-only UAV stays consistent even with very high gains.
#[test]
fn filters_know_the_commanded_input() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let s = Scenario::load(format!("{data}/one-uav-short.toml").as_ref()).expect("scenario");
    let dtext = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/one-uav-gnss.toml"
    ))
    .expect("design");
    let d = Design::from_toml_str(&dtext, "one-uav-gnss.toml", &s).expect("design");
    let strong = Controller::lqr(
        s.dynamics.dt,
        LqrWeights {
            position: 1e4,
            velocity: 100.0,
            acceleration: 1.0,
            input: 1.0,
        },
    );
    let default = Controller::lqr(s.dynamics.dt, LqrWeights::default());
    assert!(strong.gains[0] > 2.0 * default.gains[0], "{strong:?}");
    let v = fly(&s, &d, 100, Truth::FormationKeeping(strong));
    let u = &v.report.baselines[0].uavs[0];
    assert!(u.consistent, "{u:?}");
    assert!(u.nees_mean > v.report.nees_lower, "{u:?}");
    assert!((u.rms_position / u.predicted_position_std - 1.0).abs() < 0.1);
}

/// The gate only removes relative measurements: a GNSS-only design is unchanged by it, and a
/// gate wider than the whole formation turns a UWB/bearing design into its GNSS-only part
/// (larger errors).
#[test]
fn min_separation_gate_removes_relative_measurements_only() {
    let s = scenario();
    let d = design(&s, "fully-centralized");
    let truth = Truth::formation_keeping(s.dynamics.dt);
    let run = |gate: f64| {
        let settings = Settings {
            runs: 10,
            max_runs: None,
            seed: 3,
            truth,
            min_separation: gate,
            update: Update::Iterated,
        };
        validate(&s, &d, &settings, &|_, _| {}, &AtomicBool::new(false)).expect("runs")
    };
    let off = run(0.0);
    let tiny = run(1e-3);
    let wide = run(100.0);
    // The formation is 1.8 to 2.2 m across: a 1 mm gate never applies.
    assert_eq!(off.report, tiny.report);
    for (o, w) in off.report.baselines.iter().zip(&wide.report.baselines) {
        for (uo, uw) in o.uavs.iter().zip(&w.uavs) {
            assert!(
                uw.filter_position_std > 1.2 * uo.filter_position_std,
                "{uo:?} {uw:?}"
            );
        }
    }
}
