//! Writes the design sets that `coopnav bench` is measured on
//! (docs/performance.md#benchmark-designs):
//! `benches/designs/<scenario>/random-K.toml`, K = 1..=6, random genomes of the optimizer's
//! encoding (seed 1), decoded as the optimizer does, and `richest.toml` (every sensor at its
//! top level, every measurement, one centralized filter: feasible in every shipped scenario).
//!
//! `cargo run --release --example bench_designs -- scenarios/grid-12uav.toml ...`

use coopnav::model::{Design, Scenario};
use coopnav::optimize::Encoding;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for path in std::env::args().skip(1) {
        let scenario = Scenario::load(Path::new(&path))?;
        let dir = Path::new("benches/designs").join(&scenario.name);
        std::fs::create_dir_all(&dir)?;
        let encoding = Encoding::new(&scenario);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for k in 1..=6 {
            let design = encoding.decode(&encoding.random(&mut rng));
            let file = dir.join(format!("random-{k}.toml"));
            coopnav::files::write_atomic(&file, &design.to_toml(&scenario, ""), true)?;
            println!("{}", file.display());
        }
        let file = dir.join("richest.toml");
        let richest = Design::richest(&scenario).to_toml(&scenario, "");
        coopnav::files::write_atomic(&file, &richest, true)?;
        println!("{}", file.display());
    }
    Ok(())
}
