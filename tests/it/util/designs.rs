//! Random designs and the comparison of the numbers they give. The precision-sweep example
//! includes this file too (`#[path]`), so it holds nothing else.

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
