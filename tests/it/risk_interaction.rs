//! The flight-risk flag's interaction rule (docs/spec.md §4, "Flight risk"; docs/model.md,
//! "Flight risk") on a hand-built pair whose local covariances are worked out by hand.
//!
//! UAV A stands at the origin with its own GNSS fix; UAV B stands still `spacing` m along x with
//! no fix. A's camera takes the bearing of B. Both start with variance 1 on every state. Fused
//! by B's own filter, the bearing is an interaction measurement, and B's filter has no local
//! measurement, so B's local covariance is its prior propagated: per axis p = p0 + v0 t +
//! a0 t^2 / 2, variance 1 + t^2 + t^4 / 4 (plus process noise of 1e-9, negligible), which is
//! 9 at the window's last epoch (t = 2 s) and grows with t. A's local position variance lies in
//! (0, 0.01]: it fuses a fix of variance 0.01 every epoch. So the relative standard deviation
//! at t = 2 s lies in (3, 3.002], and the bearing is weakest at the window's last epoch.

use crate::util::cli::{coopnav, stderr, write};

use coopnav::eval::risk::design_risk;
use coopnav::model::{Design, Scenario};

fn scenario_text(spacing: f64) -> String {
    format!(
        "name = \"pair-2uav\"\n[dynamics]\ndt = 0.1\naccel_noise = 1e-9\nhorizon_steps = 20\n\
         settle_steps = 10\n\
         [[agent]]\nname = \"A\"\nstate = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\ninitial_variance = 1.0\n\
         [[agent]]\nname = \"B\"\nstate = [{spacing:?}, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         initial_variance = 1.0\n\
         [sensors.gnss]\ncost = [0, 250]\nreference_variance = 0.01\n\
         [sensors.uwb]\ncost = [0, 100]\nreference_variance = 0.05\n\
         [sensors.vision]\ncost = [0, 150]\nreference_variance = 0.001\n\
         [[baseline]]\nname = \"hold\"\nweight = 1.0\nrequirement = 1e6\n"
    )
}

/// GNSS on A (and on B with `b_fix`), A's camera; the bearing A -> B used for B; B estimated
/// by its own filter, or by A's with `centralized`.
fn design_text(b_fix: bool, centralized: bool) -> String {
    let b_gnss = u8::from(b_fix);
    let ft = if centralized {
        "[[1,0],[1,0]]"
    } else {
        "[[1,0],[0,1]]"
    };
    format!(
        "sc = [[1, {b_gnss}], [0, 0], [1, 0]]\n[[baseline]]\nname = \"hold\"\n\
         mt = [[[1,0],[0,{b_gnss}]], [[0,1],[0,0]], [[0,0],[0,0]]]\nft = {ft}\n"
    )
}

fn load(spacing: f64, b_fix: bool, centralized: bool) -> (Scenario, Design) {
    let s = Scenario::from_toml_str(&scenario_text(spacing), "pair-2uav.toml").unwrap();
    let d = Design::from_toml_str(&design_text(b_fix, centralized), "d.toml", &s).unwrap();
    (s, d)
}

#[test]
fn an_interaction_bearing_shorter_than_three_local_deviations_is_flagged() {
    // 8 m at t = 2 s under a relative standard deviation in (3, 3.002]: below 8 / 3 = 2.67
    // deviations. At the first epoch the chain rule sees 8 / sqrt 2 = 5.66: not weak.
    let (s, d) = load(8.0, false, false);
    let risk = design_risk(&s, &d);
    assert_eq!(risk[0].len(), 1, "{risk:?}");
    let b = &risk[0][0];
    assert_eq!(b.uav, 1);
    assert!(!b.weak_chain(), "the chain rule alone does not flag it");
    let l = b.interaction.expect("a weak interaction link");
    assert_eq!(
        (l.other, l.epoch),
        (0, 20),
        "weakest at the window's last epoch"
    );
    assert!((l.time - 2.0).abs() < 1e-12);
    assert_eq!(l.length, 8.0);
    assert!(
        l.relative_std > 3.0 && l.relative_std <= 3.002,
        "{}",
        l.relative_std
    );
    assert!(l.bearing && !l.range);
    let reason = b.reason();
    for part in [
        "UAV 2 has no absolute fix",
        "interaction bearing with UAV 1",
        "at t = 2.0 s it is 8.0 m long",
        "3.0 m relative standard deviation",
        "2.67 relative standard deviations, below 3",
    ] {
        assert!(reason.contains(part), "{part:?} in {reason}");
    }
}

#[test]
fn an_interaction_bearing_of_three_local_deviations_or_more_is_not_flagged() {
    // 9.5 m under at most 3.002 m: 3.16 deviations or more.
    let (s, d) = load(9.5, false, false);
    assert_eq!(design_risk(&s, &d), vec![vec![]]);
}

#[test]
fn the_same_bearing_fused_locally_or_a_uav_with_its_fix_is_not_flagged() {
    // In A's filter the bearing is local: B's local covariance is then what the bearing and A's
    // fix give it, and the chain rule (5.66 deviations) finds nothing weak.
    let (s, d) = load(8.0, false, true);
    assert_eq!(design_risk(&s, &d), vec![vec![]]);
    // With its own fix B is anchored: its filter does not depend on the bearing's geometry.
    let (s, d) = load(8.0, true, false);
    assert_eq!(design_risk(&s, &d), vec![vec![]]);
}

#[test]
fn evaluate_json_adds_the_interaction_object_after_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(&dir, "s.toml", &scenario_text(8.0));
    let df = write(&dir, "d.toml", &design_text(false, false));
    let o = coopnav(&["evaluate", "--scenario", &sc, "--design", &df, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["at_risk"], true);
    let r = &j["baselines"][0]["risk"][0];
    let keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "uav",
            "hops",
            "anchor",
            "shortest_link",
            "longest_link",
            "ranges_only",
            "initial_std",
            "reason",
            "interaction"
        ]
    );
    let l = &r["interaction"];
    assert_eq!(
        (l["uav"].as_u64(), l["length"].as_f64()),
        (Some(1), Some(8.0))
    );
    assert_eq!(
        (l["bearing"].as_bool(), l["range"].as_bool()),
        (Some(true), Some(false))
    );
    assert!((l["time"].as_f64().unwrap() - 2.0).abs() < 1e-12);
}
