//! How long one choice of a topology-polish walk takes (docs/model.md#topology-polish):
//! the choice weighs the removal of up to `CHOICE_WINDOW` bits by their structure counts, and
//! it is not cancellable, so its length bounds how soon a signal or a pause is answered during
//! the polish. No covariance is analysed: the walk is given feasible baselines.
//!
//! `cargo run --release --example choose_cost -- <scenario.toml>`
//!
//! Prints the time of one choice from the richest sensor configuration, centralized on UAV 1
//! and with every UAV its own host.

use coopnav::eval::{Architecture, BaselineEvaluation};
use coopnav::model::{Design, Scenario};
use coopnav::optimize::chain::stream;
use coopnav::optimize::polish::Walk;
use std::time::Instant;

fn main() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: choose_cost <scenario.toml>")?;
    let s = Scenario::load(std::path::Path::new(&path)).map_err(|e| e.to_string())?;
    let weights = s.normalized_weights();
    let richest = Design::richest(&s);
    let n = s.n();
    let feasible = |d: &Design| {
        d.topologies
            .iter()
            .map(|_| {
                Some(BaselineEvaluation {
                    architecture: Architecture::FullyCentralized,
                    communication_cost: 0,
                    computation_complexity: 0,
                    worst_ratio: 0.5,
                    uav_ratio: vec![0.5; n],
                    worst_variance: vec![[0.0; 6]; n],
                })
            })
            .collect()
    };
    for (label, host) in [
        ("centralized", vec![0; n]),
        ("decentralized", (0..n).collect::<Vec<_>>()),
    ] {
        let mut walk = Walk::new(0, &richest.sc, &host, s.baselines.len(), &mut stream(1, 0));
        walk.step(&s, &weights, feasible);
        let t = Instant::now();
        walk.step(&s, &weights, feasible);
        println!(
            "N = {n}, {label}: one choice {:.3} s",
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
