//! The cold analysis of two designs of a swarm, for the table of how it grows with N
//! (docs/performance.md#from-24-to-64-uavs): a structured design with filters of 2 UAVs
//! (GNSS, UWB and vision at level 3, ranges and bearings to the 4 nearest UAVs; the start-up's
//! shape, docs/model.md#structured-start) and the richest design, each on a fresh evaluator.
//!
//! `cargo run --release --example scale_probe -- <scenario.toml>`

use coopnav::eval::Evaluator;
use coopnav::model::{Design, Scenario};
use coopnav::optimize::structured::Shape;
use std::time::Instant;

/// The CPU time this thread has run, in seconds (Linux's scheduler statistics), or `None`
/// where they are not kept: on a loaded machine it says more than the wall time.
fn thread_cpu() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn time(label: &str, s: &Scenario, d: &Design) {
    let mut e = Evaluator::new(s);
    let (t, cpu) = (Instant::now(), thread_cpu());
    let ev = e.evaluate(d);
    let worst: Vec<f64> = ev.baselines.iter().map(|b| b.worst_ratio).collect();
    let (secs, feasible) = (t.elapsed().as_secs_f64(), ev.feasible());
    let cpu = match (cpu, thread_cpu()) {
        (Some(a), Some(b)) => format!("{:.4} s CPU", b - a),
        _ => "CPU time unknown".to_string(),
    };
    println!("{label}: {secs:.4} s, {cpu}, feasible {feasible}, worst ratios {worst:?}");
}

fn main() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: scale_probe <scenario.toml>")?;
    let s = Scenario::load(std::path::Path::new(&path)).map_err(|e| e.to_string())?;
    println!("N = {}", s.n());
    let top = s.sensors.max_level();
    let pairs = Shape {
        levels: [top; 3],
        reach: 0,
        cluster: 2,
    };
    time("filters of 2", &s, &pairs.design(&s));
    time("richest", &s, &Design::richest(&s));
    Ok(())
}
