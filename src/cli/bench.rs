//! `coopnav bench`: evaluations per second on given designs, one thread.

use super::evaluate::load_design;
use super::{BenchArgs, CliError, CliResult, load_scenario, output};
use crate::eval::Evaluator;
use crate::model::archive_file::archive_from_toml_str;
use crate::model::text::number;
use crate::model::{Design, read_text};
use std::fmt::Write as _;
use std::time::Instant;

/// Runs the command.
pub fn run(args: BenchArgs) -> CliResult {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 3600.0) {
        return Err(CliError::input(format!(
            "--seconds must be in (0, 3600], got {}",
            number(args.seconds)
        )));
    }
    let scenario = load_scenario(Some(&args.scenario))?;
    let mut designs: Vec<Design> = Vec::new();
    for path in &args.designs {
        let text = read_text(path)?;
        let table: Result<toml::Table, _> = toml::from_str(&text);
        if table.is_ok_and(|t| t.contains_key("solution")) {
            let a = archive_from_toml_str(&text, &path.display().to_string(), &scenario)?;
            designs.extend(a.solutions.into_iter().map(|s| s.design));
        } else {
            designs.push(load_design(path, &scenario, None)?);
        }
    }
    if designs.is_empty() {
        return Err(CliError::input(
            "no designs to evaluate (the archives are empty)",
        ));
    }
    let mut evaluator = Evaluator::new(&scenario);
    let start = Instant::now();
    let mut count: u64 = 0;
    let mut checksum = 0.0;
    while start.elapsed().as_secs_f64() < args.seconds {
        for d in &designs {
            if !args.warm {
                evaluator.clear_caches();
            }
            checksum += evaluator.evaluate(d).baselines[0].worst_ratio;
            count += 1;
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let stats = evaluator.stats();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "designs: {}  evaluations: {count}  seconds: {elapsed:.3}  (checksum {checksum:.6e})",
        designs.len()
    );
    if args.warm {
        let _ = writeln!(
            out,
            "cache: baseline hits {} misses {}, filter hits {} misses {}",
            stats.baseline_hits, stats.baseline_misses, stats.local_hits, stats.local_misses
        );
    }
    let _ = writeln!(out, "evaluations/s: {:.0}", count as f64 / elapsed);
    output::print(&out)
}
