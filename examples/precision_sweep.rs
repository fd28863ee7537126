//! The precision sweep behind `PRECISION_SPREAD_LIMIT` (docs/model.md#the-accuracy-sweep): for
//! precision spreads from 1e3 to 1e11 by decades, on the paper, wedge and a two-UAV scenario,
//! with the spread produced by each of its drivers (the initial variances, the measurement
//! variances, the process noise, a long time step), compares the fast evaluator with the
//! reference analysis on random designs and the richest one (largest relative difference over
//! every ratio and every worst variance), and checks that raising any one sensor's
//! `reference_variance` tenfold never lowers a ratio (the smaller-variance property).
//!
//! `cargo run --profile test --example precision_sweep -- [designs per case, default 6]`
//!
//! With `SWEEP_DT=<dt>` (and optionally `SWEEP_R=<factor>` scaling every reference variance)
//! it evaluates the three scenarios as they are, with that time step, instead; with
//! `SWEEP_TRACE=1` every worst variance that disagrees beyond 1e-6 is printed on stderr.

#[path = "../tests/it/util/designs.rs"]
mod common;

use coopnav::eval::{Evaluation, Evaluator, evaluate_reference};
use coopnav::model::scenario::{RATE_SPREAD_WEIGHT, precision_spread};
use coopnav::model::{Design, Scenario};
use std::path::Path;

/// The largest relative difference over every ratio and every worst variance.
fn disagreement(a: &Evaluation, b: &Evaluation) -> f64 {
    let mut worst = 0.0f64;
    for (x, y) in a.baselines.iter().zip(&b.baselines) {
        worst = worst.max(common::rel(x.worst_ratio, y.worst_ratio));
        for (p, q) in x.uav_ratio.iter().zip(&y.uav_ratio) {
            worst = worst.max(common::rel(*p, *q));
        }
        for (i, (p, q)) in x.worst_variance.iter().zip(&y.worst_variance).enumerate() {
            for k in 0..6 {
                let r = common::rel(p[k], q[k]);
                if std::env::var_os("SWEEP_TRACE").is_some() && r > 1e-6 {
                    eprintln!(
                        "uav {i} var {k}: {:e} vs {:e} (ratios {:e} {:e})",
                        p[k], q[k], x.uav_ratio[i], y.uav_ratio[i]
                    );
                }
                worst = worst.max(r);
            }
        }
    }
    if worst.is_nan() { f64::INFINITY } else { worst }
}

/// How far a ratio fell when a variance rose (0 when none did, beyond a 1e-7 tolerance).
fn property_violation(smaller: &Evaluation, larger: &Evaluation) -> f64 {
    let mut worst = 0.0f64;
    for (x, y) in smaller.baselines.iter().zip(&larger.baselines) {
        for (p, q) in x.uav_ratio.iter().zip(&y.uav_ratio) {
            let within = *p <= q * (1.0 + 1e-7) + 1e-12;
            if !within {
                worst = worst.max(if p.is_finite() {
                    p / q - 1.0
                } else {
                    f64::INFINITY
                });
            }
        }
    }
    worst
}

fn r_min(s: &Scenario) -> f64 {
    [&s.sensors.gnss, &s.sensors.uwb, &s.sensors.vision]
        .iter()
        .map(|t| t.variance(t.max_level()))
        .fold(f64::INFINITY, f64::min)
}

fn scale_sensors(s: &mut Scenario, f: f64) {
    s.sensors.gnss.reference_variance *= f;
    s.sensors.uwb.reference_variance *= f;
    s.sensors.vision.reference_variance *= f;
}

/// `base` with its spread set to `target` by `driver` (`what@dt`: the time step set to dt and
/// the spread reached through the initial variances `p0`, one UAV's `p0-one`, the measurement
/// variances `r` or the process noise `q`), or None when that leaves the accepted ranges.
fn with_spread(base: &Scenario, driver: &str, target: f64) -> Option<Scenario> {
    let (what, dt) = driver.split_once('@')?;
    let mut s = base.clone();
    s.dynamics.dt = dt.parse().ok()?;
    let rate = RATE_SPREAD_WEIGHT * s.dynamics.dt.powi(4);
    match what {
        "p0" | "p0-one" => {
            s.dynamics.accel_noise = s.dynamics.accel_noise.min(target * r_min(&s) / rate);
            let p0 = target * r_min(&s) / rate.max(1.0);
            for a in &mut s.agents[..if what == "p0" { base.n() } else { 1 }] {
                a.initial_variance = p0;
            }
        }
        "r" => {
            let f = largest_p0(&s) * rate.max(1.0) / target / r_min(&s);
            scale_sensors(&mut s, f);
        }
        "q" => {
            s.dynamics.accel_noise = target * r_min(&s) / rate;
            let p0 = (r_min(&s) / rate.max(1.0)).max(1e-12);
            for a in &mut s.agents {
                a.initial_variance = p0;
            }
        }
        _ => return None,
    }
    let ok = s
        .agents
        .iter()
        .all(|a| (1e-12..=1e12).contains(&a.initial_variance))
        && [&s.sensors.gnss, &s.sensors.uwb, &s.sensors.vision]
            .iter()
            .all(|t| (1e-9..=1e12).contains(&t.reference_variance))
        && (1e-12..=1e6).contains(&s.dynamics.accel_noise);
    ok.then_some(s)
}

fn main() {
    let designs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(6);
    let scenarios: Vec<Scenario> = [
        "scenarios/paper-3uav.toml",
        "scenarios/wedge-5uav.toml",
        "tests/data/two-uav-line.toml",
    ]
    .iter()
    .map(|p| Scenario::load(Path::new(p)).unwrap_or_else(|e| panic!("{e}")))
    .collect();
    if let Some(dt) = std::env::var("SWEEP_DT")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        at_time_step(&scenarios, designs, dt);
    } else {
        sweep(&scenarios, designs);
    }
}

/// The largest initial variance of any UAV.
fn largest_p0(s: &Scenario) -> f64 {
    s.agents
        .iter()
        .map(|a| a.initial_variance)
        .fold(0.0, f64::max)
}

/// Design `k` of a case: the richest, then random designs of three densities in turn.
fn case_design(s: &Scenario, rng: &mut impl rand::Rng, k: usize) -> Design {
    match k % 4 {
        0 => Design::richest(s),
        r => common::random_design(s, rng, [0.2, 0.5, 0.9][r - 1]),
    }
}

/// `SWEEP_DT`: the scenarios as they are with time step `dt` (and every reference variance
/// scaled by `SWEEP_R`), the evaluator against the reference analysis.
fn at_time_step(scenarios: &[Scenario], designs: usize, dt: f64) {
    for base in scenarios {
        let mut s = base.clone();
        s.dynamics.dt = dt;
        if let Some(f) = std::env::var("SWEEP_R")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
        {
            scale_sensors(&mut s, f);
        }
        let mut ev = Evaluator::new(&s);
        let mut rng = common::rng(1);
        let mut dis = 0.0f64;
        for k in 0..designs {
            let d = case_design(&s, &mut rng, k);
            dis = dis.max(disagreement(&ev.evaluate(&d), &evaluate_reference(&s, &d)));
        }
        println!(
            "{} dt {dt}: spread {:.1e} max rel {dis:.1e}",
            s.name,
            precision_spread(largest_p0(&s), &s.dynamics, &s.sensors)
        );
    }
}

/// The sweep: every decade of spread, scenario and driver, one row each, then a summary per
/// decade.
fn sweep(scenarios: &[Scenario], designs: usize) {
    let drivers = [
        "p0@0.01",
        "p0@0.1",
        "p0-one@0.1",
        "r@0.1",
        "q@0.1",
        "p0@1",
        "r@1",
        "q@1",
        "p0@10",
        "q@10",
    ];
    println!(
        "spread\tscenario\tdriver\tcases\tmax_rel_fast_vs_ref\tproperty_violations\tworst_violation"
    );
    let mut summary = Vec::new();
    for e in 3..=11 {
        let target = 10f64.powi(e);
        let (mut dec_dis, mut dec_viol, mut dec_cases, mut dec_worst_viol) = (0.0f64, 0, 0, 0.0f64);
        for base in scenarios {
            for driver in drivers {
                let Some(s) = with_spread(base, driver, target) else {
                    continue;
                };
                let spread = precision_spread(largest_p0(&s), &s.dynamics, &s.sensors);
                if (spread / target - 1.0).abs() > 1e-6 {
                    continue; // another term dominates
                }
                let mut rng = common::rng(e as u64 * 7919 + driver.len() as u64);
                let (dis, viol, worst_viol) = case(&s, designs, &mut rng);
                println!(
                    "{target:.0e}\t{}\t{driver}\t{designs}\t{dis:.1e}\t{viol}\t{worst_viol:.1e}",
                    s.name
                );
                dec_dis = dec_dis.max(dis);
                dec_viol += viol;
                dec_cases += designs;
                dec_worst_viol = dec_worst_viol.max(worst_viol);
            }
        }
        summary.push((target, dec_cases, dec_dis, dec_viol, dec_worst_viol));
    }
    println!(
        "\n| spread | designs | max relative fast vs reference | property violations \
         | largest violation |"
    );
    println!("|---|---|---|---|---|");
    for (t, c, d, v, w) in summary {
        println!("| {t:.0e} | {c} | {d:.1e} | {v} | {w:.1e} |");
    }
}

/// One case of the sweep: the largest disagreement of the evaluator with the reference over
/// `designs` designs, and the property's violations (how many, the largest).
fn case(s: &Scenario, designs: usize, rng: &mut impl rand::Rng) -> (f64, usize, f64) {
    let mut ev = Evaluator::new(s);
    let (mut dis, mut viol, mut worst_viol) = (0.0f64, 0, 0.0f64);
    for k in 0..designs {
        let d = case_design(s, rng, k);
        let fast = ev.evaluate(&d);
        dis = dis.max(disagreement(&fast, &evaluate_reference(s, &d)));
        for sensor in 0..3 {
            let mut noisier = s.clone();
            let t = match sensor {
                0 => &mut noisier.sensors.gnss,
                1 => &mut noisier.sensors.uwb,
                _ => &mut noisier.sensors.vision,
            };
            t.reference_variance = (t.reference_variance * 10.0).min(1e12);
            let v = property_violation(&fast, &Evaluator::new(&noisier).evaluate(&d));
            if v > 0.0 {
                viol += 1;
                worst_viol = worst_viol.max(v);
            }
        }
    }
    (dis, viol, worst_viol)
}
