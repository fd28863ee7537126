//! Helpers shared by the integration tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)] // tests panic on a broken invariant; index loops mirror the maths
#![allow(dead_code)]

use coopnav::model::{Design, Scenario, SensorConfig, Topology};
use coopnav::optimize::Annealer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random valid design: random levels, random MT bits (masked by the hardware), random FT.
/// `density` is the probability of each MT bit.
pub fn random_design(s: &Scenario, rng: &mut impl Rng, density: f64) -> Design {
    let n = s.n();
    let top = s.sensors.max_level();
    let uwb_level = rng.random_range(1..=top);
    let sc = SensorConfig {
        gnss: (0..n).map(|_| rng.random_range(0..=top)).collect(),
        uwb: (0..n)
            .map(|_| if rng.random_bool(0.6) { uwb_level } else { 0 })
            .collect(),
        vision: (0..n).map(|_| rng.random_range(0..=top)).collect(),
    };
    let topologies = (0..s.baselines.len())
        .map(|_| {
            let mut t = Topology::empty(n);
            for layer in 0..3 {
                for i in 0..n {
                    for j in 0..n {
                        if (layer == 0 || i != j) && rng.random_bool(density) {
                            t.set_mt(layer, i, j, true);
                        }
                    }
                }
            }
            t.host = (0..n).map(|_| rng.random_range(0..n)).collect();
            t
        })
        .collect();
    let mut d = Design { sc, topologies };
    d.apply_hardware_mask();
    d
}

/// A seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Relative difference, guarded near zero.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The optimizer tests' small scenario (`tests/data/opt-2uav.toml`).
pub fn small_scenario() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/opt-2uav.toml");
    match Scenario::load(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// The paper scenario with a short horizon (60 epochs, window from 30), for Monte Carlo tests.
pub fn short_paper() -> Scenario {
    let mut s = Scenario::paper();
    s.dynamics.horizon_steps = 60;
    s.dynamics.settle_steps = 30;
    s
}

/// A design of `docs/designs/` read against `s`.
pub fn paper_design(s: &Scenario, name: &str) -> Design {
    let path = format!("{}/docs/designs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("design file");
    Design::from_toml_str(&text, &path, s).expect("design")
}

/// A run's archive: each member's design and objectives, in member order.
pub fn archive_points(a: &Annealer) -> Vec<(Design, [f64; 3])> {
    a.archive()
        .members()
        .iter()
        .map(|m| (m.item.design.clone(), m.objectives))
        .collect()
}

/// The text of the small optimizer scenario with four UAVs and a million epochs: the check of
/// its richest design, the first thing a run does, takes seconds (6 to 12 s in a release
/// build on a 2-core machine).
pub fn slow_start_scenario_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/opt-2uav.toml");
    std::fs::read_to_string(path)
        .unwrap()
        .replace("horizon_steps = 60", "horizon_steps = 1000000")
        .replace("settle_steps = 30", "settle_steps = 999990")
        .replace(
            "[sensors.gnss]",
            "[[agent]]\nname = \"C\"\nstate = [0.0, 5.0, 1.0, 0.0, -1.0, 0.0]\n\
             initial_variance = 5.0\n\n[[agent]]\nname = \"D\"\n\
             state = [6.0, 5.0, -1.0, 0.0, 0.0, 0.5]\ninitial_variance = 5.0\n\n[sensors.gnss]",
        )
}
