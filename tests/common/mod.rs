//! Helpers shared by the integration tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)] // tests panic on a broken invariant; index loops mirror the maths
#![allow(dead_code)]

use coopnav::model::{Design, Scenario, SensorConfig, Topology};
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
