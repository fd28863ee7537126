//! How long the annealer's steps take during a run's start-up (and its first annealing
//! steps): what bounds how soon `run` reacts to SIGINT/SIGTERM and the explorer to pause or
//! stop (docs/performance.md#responsiveness).
//!
//! `cargo run --release --example startup_steps -- <scenario.toml> [seed]`
//!
//! Prints when the first feasible sample is committed, when all are, the start-up's wall time,
//! step count and longest step, then the same for the first 20 annealing steps.

use coopnav::model::{Neighbourhood, Scenario};
use coopnav::optimize::{AnnealOptions, Annealer, Phase};
use std::time::{Duration, Instant};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: startup_steps <scenario.toml> [seed]")?;
    let seed = match args.get(2) {
        Some(s) => s.parse().map_err(|e| format!("seed `{s}`: {e}"))?,
        None => 1,
    };
    let scenario = Scenario::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
    let begun = Instant::now();
    let options = AnnealOptions::new(seed, Neighbourhood::Adaptive);
    let mut a = Annealer::new(&scenario, options).map_err(|e| e.to_string())?;
    println!("created in {:.2} s", begun.elapsed().as_secs_f64());
    let (mut steps, mut longest, mut found) = (0, Duration::ZERO, 0);
    while a.phase() == Phase::Sampling {
        let t = Instant::now();
        a.step().map_err(|e| e.to_string())?;
        steps += 1;
        longest = longest.max(t.elapsed());
        let p = a.progress();
        if p.phase == Phase::Sampling && p.samples_found > found {
            if found == 0 {
                println!(
                    "first feasible sample at {:.2} s",
                    begun.elapsed().as_secs_f64()
                );
            }
            found = p.samples_found;
        }
    }
    println!(
        "start-up: {:.2} s, {steps} steps, longest {:.3} s",
        begun.elapsed().as_secs_f64(),
        longest.as_secs_f64()
    );
    let (t0, mut longest) = (Instant::now(), Duration::ZERO);
    for _ in 0..20 {
        let t = Instant::now();
        if !a.step().map_err(|e| e.to_string())? {
            break;
        }
        longest = longest.max(t.elapsed());
    }
    println!(
        "20 annealing steps: {:.2} s, longest {:.3} s",
        t0.elapsed().as_secs_f64(),
        longest.as_secs_f64()
    );
    Ok(())
}
