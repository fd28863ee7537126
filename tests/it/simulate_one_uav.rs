//! Monte Carlo validation of one UAV with GNSS only: a linear Kalman filter, so the simulated
//! errors must match both the filter's covariance and the covariance analysis.

use coopnav::model::{Design, Scenario};
use coopnav::simulate::simulate;

fn load() -> (Scenario, Design) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let scenario = Scenario::load(format!("{dir}/one-uav-short.toml").as_ref()).expect("scenario");
    let path = format!("{dir}/one-uav-gnss.toml");
    let text = std::fs::read_to_string(&path).expect("design file");
    let design = Design::from_toml_str(&text, &path, &scenario).expect("design");
    (scenario, design)
}

#[test]
fn gnss_only_nees_is_six_within_bounds() {
    let (scenario, design) = load();
    let runs = 200;
    let report = simulate(&scenario, &design, runs, 11, &|_, _| {});
    assert_eq!(report.runs, runs);
    assert_eq!((report.first_epoch, report.last_epoch), (40, 80));
    // chi-square(1200) 2.5% and 97.5% quantiles over 200.
    assert!(
        (report.nees_lower - 5.5285).abs() < 2e-3,
        "{}",
        report.nees_lower
    );
    assert!(
        (report.nees_upper - 6.4888).abs() < 2e-3,
        "{}",
        report.nees_upper
    );
    let b = &report.baselines[0];
    assert_eq!(b.architecture.name(), "fully-centralized");
    let u = &b.uavs[0];
    assert!(
        u.nees_mean > report.nees_lower && u.nees_mean < report.nees_upper,
        "NEES {}",
        u.nees_mean
    );
    assert!((u.nees_mean - 6.0).abs() < 0.3, "NEES {}", u.nees_mean);
    assert!(u.nees_inside >= 0.8, "inside {}", u.nees_inside);
    assert_eq!(u.nees_by_epoch.len(), 41);
    assert!(b.consistent && report.consistent());
    // Linear: the filter's covariance is the covariance analysis, and the errors match both.
    assert!((u.filter_position_std / u.predicted_position_std - 1.0).abs() < 1e-6);
    assert!((u.rms_position / u.predicted_position_std - 1.0).abs() < 0.08);
    assert!((u.rms_velocity / u.predicted_velocity_std - 1.0).abs() < 0.08);
    assert!(u.excess.abs() < 0.15, "excess {}", u.excess);
    assert!(b.predicted_requirement_met);
    assert_eq!(b.requirement_met, u.sample_ratio <= 1.0);
}
