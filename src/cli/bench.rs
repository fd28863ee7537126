//! `coopnav bench`: evaluations per second on given designs (or on random walks from them),
//! one thread.

use super::evaluate::load_design;
use super::{BenchArgs, CliError, CliResult, load_scenario, output};
use crate::eval::Evaluator;
use crate::model::archive_file::archive_from_toml_str;
use crate::model::text::{fixed, number};
use crate::model::{Design, Scenario, read_text};
use crate::optimize::Encoding;
use crate::optimize::neighbourhood::adaptive_move;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::time::Instant;

/// Steps of the `--walk` from each design.
const WALK_STEPS: usize = 100;

/// Runs the command.
pub fn run(args: BenchArgs) -> CliResult {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 3600.0) {
        return Err(CliError::input(format!(
            "--seconds must be in (0, 3600], got {}",
            number(args.seconds)
        )));
    }
    if args.warm && args.walk {
        eprintln!("coopnav: warning: --warm does nothing with --walk, which keeps the caches");
    }
    let scenario = load_scenario(Some(&args.scenario))?;
    let designs = load_designs(&args, &scenario)?;
    if designs.is_empty() {
        return Err(CliError::input(
            "no designs to evaluate (the archives are empty)",
        ));
    }
    let mut evaluator = Evaluator::new(&scenario);
    evaluator.set_avx2(!args.portable);
    let encoding = Encoding::new(&scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let start = Instant::now();
    let mut count: u64 = 0;
    let mut feasible: u64 = 0;
    let mut checksum = 0.0;
    while start.elapsed().as_secs_f64() < args.seconds {
        for d in &designs {
            let mut genome = encoding.encode(d);
            for step in 0..if args.walk { WALK_STEPS } else { 1 } {
                if !(args.warm || args.walk) {
                    evaluator.clear_caches();
                }
                let design = if args.walk {
                    genome = adaptive_move(&encoding, &genome, &mut rng);
                    encoding.decode(&genome)
                } else {
                    d.clone()
                };
                let ok = if args.feasibility {
                    evaluator.feasible(&design)
                } else {
                    let e = evaluator.evaluate(&design);
                    checksum += e.baselines[0].worst_ratio;
                    e.feasible()
                };
                feasible += u64::from(ok);
                count += 1;
                if args.walk && step % 10 == 9 && start.elapsed().as_secs_f64() >= args.seconds {
                    break;
                }
            }
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    output::print(&report(
        &args,
        &evaluator,
        designs.len(),
        count,
        feasible,
        checksum,
        elapsed,
    ))
}

/// Every design of the `--designs` files: a design file's design, every solution of an
/// archive.
fn load_designs(args: &BenchArgs, scenario: &Scenario) -> Result<Vec<Design>, CliError> {
    let mut designs: Vec<Design> = Vec::new();
    for path in &args.designs {
        let text = read_text(path)?;
        let table: Result<toml::Table, _> = toml::from_str(&text);
        if table.is_ok_and(|t| t.contains_key("solution")) {
            let a = archive_from_toml_str(&text, &path.display().to_string(), scenario)?;
            designs.extend(a.solutions.into_iter().map(|s| s.design));
        } else {
            designs.push(load_design(path, scenario, None)?);
        }
    }
    Ok(designs)
}

/// What the bench prints: the counts, the cache hits (warm or walk) and the rate.
fn report(
    args: &BenchArgs,
    evaluator: &Evaluator,
    designs: usize,
    count: u64,
    feasible: u64,
    checksum: f64,
    elapsed: f64,
) -> String {
    let stats = evaluator.stats();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "designs: {}  evaluations: {count}  feasible: {feasible}  seconds: {}  \
         (checksum {checksum:.6e})",
        designs,
        fixed(elapsed, 3)
    );
    if args.warm || args.walk {
        let _ = writeln!(
            out,
            "cache: baseline hits {} misses {}, filter hits {} misses {}",
            stats.baseline_hits, stats.baseline_misses, stats.local_hits, stats.local_misses
        );
    }
    let code = if evaluator.uses_avx2() {
        "AVX2"
    } else {
        "portable"
    };
    let _ = writeln!(out, "analysis code: {code}");
    let _ = writeln!(out, "evaluations/s: {}", fixed(count as f64 / elapsed, 0));
    out
}
