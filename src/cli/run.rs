//! `coopnav run`: the optimizer headless; writes the archive (MODEL.md §7 plus a `[run]` table).

use super::{CliError, CliResult, RunArgs, load_scenario, output};
use crate::eval::Architecture;
use crate::files::write_atomic;
use crate::model::{ArchiveFile, ArchivedSolution, Neighbourhood, RunInfo, Scenario};
use crate::optimize::{AnnealOptions, Annealer, Phase, Progress, Solution, hypervolume};
use serde_json::json;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::time::{Duration, Instant};

/// Seconds between progress lines on a terminal.
const PROGRESS_EVERY: Duration = Duration::from_millis(200);

/// Runs the command.
pub fn run(args: RunArgs) -> CliResult {
    let scenario = load_scenario(Some(&args.scenario))?;
    let seed = args.seed.unwrap_or(scenario.optimizer.seed);
    let neighbourhood = match args.neighbourhood.as_deref() {
        None => scenario.optimizer.neighbourhood,
        Some(s) => Neighbourhood::parse(s).ok_or_else(|| {
            CliError::input(format!(
                "--neighbourhood must be `paper` or `adaptive`, got `{s}`"
            ))
        })?,
    };
    if let Some(out) = &args.out
        && out.exists()
        && !args.force
    {
        return Err(CliError::input(format!(
            "{} exists; pass --force to overwrite it",
            out.display()
        )));
    }
    if let Some(out) = &args.out {
        let dir = match out.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => std::path::Path::new("."),
        };
        if !dir.is_dir() {
            return Err(CliError::input(format!(
                "{}: the directory {} does not exist",
                out.display(),
                dir.display()
            )));
        }
    }
    let mut scenario = scenario;
    if let Some(c) = args.chains {
        scenario.optimizer.chains = c as usize;
    }
    let options = AnnealOptions {
        threads: args.threads.map_or(0, |t| t as usize),
        ..AnnealOptions::new(seed, neighbourhood)
    };
    let start = Instant::now();
    let progress = std::io::stderr().is_terminal();
    if progress {
        status_line(&format!(
            "scenario `{}`: checking that the richest design meets the requirements",
            scenario.name
        ));
    }
    let mut annealer = Annealer::new(&scenario, options)
        .map_err(|e| CliError::failure(format!("scenario `{}`: {e}", scenario.name)))?;
    let reference = args
        .reference_point
        .unwrap_or_else(|| annealer.reference_point());
    let mut last: Option<Instant> = None;
    loop {
        if progress && last.is_none_or(|t| t.elapsed() >= PROGRESS_EVERY) {
            last = Some(Instant::now());
            print_progress(&annealer, reference, start.elapsed());
        }
        match annealer.step() {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                if progress {
                    eprintln!();
                }
                return Err(CliError::failure(format!(
                    "scenario `{}`: {e}",
                    scenario.name
                )));
            }
        }
    }
    let elapsed = start.elapsed();
    if progress {
        print_progress(&annealer, reference, elapsed);
        eprintln!();
    }
    let stats = annealer.stats();
    let mut members: Vec<&Solution> = annealer
        .archive()
        .members()
        .iter()
        .map(|m| &m.item)
        .collect();
    members.sort_by(|a, b| {
        let (x, y) = (a.evaluation.objectives(), b.evaluation.objectives());
        x[0].total_cmp(&y[0])
            .then(x[1].total_cmp(&y[1]))
            .then(x[2].total_cmp(&y[2]))
    });
    let hv = hypervolume(&annealer.archive().points(), reference);
    let file = ArchiveFile {
        scenario: scenario.name.clone(),
        solutions: members
            .iter()
            .map(|m| ArchivedSolution {
                design: m.design.clone(),
                sensor_cost: m.evaluation.sensor_cost,
                communication_cost: m.evaluation.communication_cost,
                computation_complexity: m.evaluation.computation_complexity,
            })
            .collect(),
        run: Some(RunInfo {
            seed,
            evaluations: stats.evaluations,
            elapsed_s: elapsed.as_secs_f64(),
            hypervolume: hv,
            reference_point: reference,
            neighbourhood: neighbourhood.key().to_string(),
        }),
    };
    if let Some(out) = &args.out {
        write_atomic(out, &file.to_toml(&scenario), args.force)?;
    }
    let summary = Summary {
        scenario: &scenario,
        annealer: &annealer,
        members: &members,
        seed,
        neighbourhood,
        elapsed,
        reference,
        hypervolume: hv,
    };
    if args.out.is_none() {
        eprintln!("coopnav: note: nothing was saved; pass --out FILE to write the archive");
    }
    if args.json {
        output::print(&format!("{}\n", summary.json(args.out.as_deref())))
    } else {
        let mut text = summary.text();
        if let Some(out) = &args.out {
            let _ = writeln!(
                text,
                "wrote {} solutions to {}",
                members.len(),
                out.display()
            );
        }
        output::print(&text)
    }
}

/// The status line of a run (pure: the text only).
fn progress_text(
    p: &Progress,
    hv: f64,
    chains: usize,
    threads: usize,
    elapsed: Duration,
) -> String {
    let rate = p.evaluations as f64 / elapsed.as_secs_f64().max(1e-9);
    let secs = elapsed.as_secs_f64();
    match p.phase {
        Phase::Sampling => format!(
            "start-up: {}/{} feasible samples, {} evaluations, {secs:.1} s",
            p.samples_found, p.samples_wanted, p.evaluations
        ),
        Phase::Annealing | Phase::Finished => format!(
            "level {}/{}  T {:.3}  archive {}  HV {:.6e}  {:.0} eval/s ({} chains, {} threads)  {secs:.1} s",
            p.level, p.total_levels, p.temperature, p.archive, hv, rate, chains, threads
        ),
    }
}

/// Replaces the status line on stderr.
fn status_line(text: &str) {
    let mut err = std::io::stderr();
    let _ = write!(err, "\r\x1b[2K{text}");
    let _ = err.flush();
}

fn print_progress(a: &Annealer, reference: [f64; 3], elapsed: Duration) {
    let hv = hypervolume(&a.archive().points(), reference);
    status_line(&progress_text(
        &a.progress(),
        hv,
        a.chain_count(),
        a.threads(),
        elapsed,
    ));
}

/// What the summary shows.
struct Summary<'a> {
    scenario: &'a Scenario,
    annealer: &'a Annealer,
    members: &'a [&'a Solution],
    seed: u64,
    neighbourhood: Neighbourhood,
    elapsed: Duration,
    reference: [f64; 3],
    hypervolume: f64,
}

impl Summary<'_> {
    /// Per baseline, the number of members of each architecture class.
    fn architecture_counts(&self) -> Vec<[usize; 4]> {
        (0..self.scenario.baselines.len())
            .map(|b| {
                let mut c = [0; 4];
                for m in self.members {
                    let a = m.evaluation.baselines[b].architecture;
                    if let Some(k) = Architecture::ALL.iter().position(|x| *x == a) {
                        c[k] += 1;
                    }
                }
                c
            })
            .collect()
    }

    /// Per objective, (min, max) over the members.
    fn ranges(&self) -> [[f64; 2]; 3] {
        let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for m in self.members {
            let o = m.evaluation.objectives();
            for k in 0..3 {
                r[k][0] = r[k][0].min(o[k]);
                r[k][1] = r[k][1].max(o[k]);
            }
        }
        r
    }

    fn json(&self, out: Option<&std::path::Path>) -> serde_json::Value {
        let s = self.annealer.stats();
        let secs = self.elapsed.as_secs_f64();
        let counts = self.architecture_counts();
        let baselines: Vec<serde_json::Value> = self
            .scenario
            .baselines
            .iter()
            .enumerate()
            .map(|(b, base)| {
                let mut arch = serde_json::Map::new();
                for (k, a) in Architecture::ALL.iter().enumerate() {
                    arch.insert(a.name().to_string(), json!(counts[b][k]));
                }
                json!({"name": base.name, "architectures": arch})
            })
            .collect();
        let r = self.ranges();
        json!({
            "scenario": self.scenario.name,
            "seed": self.seed,
            "neighbourhood": self.neighbourhood.key(),
            "archive_size": self.members.len(),
            "evaluations": s.evaluations,
            "candidates": s.candidates,
            "elapsed_s": secs,
            "evaluations_per_s": s.evaluations as f64 / secs.max(1e-9),
            "hypervolume": self.hypervolume,
            "reference_point": self.reference,
            "chains": self.annealer.chain_count(),
            "threads": self.annealer.threads(),
            "skipped_candidates": s.skipped,
            "feasible_rate": s.feasible_rate(),
            "acceptance_rate": s.acceptance_rate(),
            "insertions": s.insertions,
            "unchanged_candidates": s.unchanged,
            "energy_weights": self.annealer.energy_weights(),
            "stored_designs": self.annealer.store().len(),
            "ranges": {
                "sensor_cost": r[0],
                "communication_cost": r[1],
                "computation_complexity": r[2],
            },
            "baselines": baselines,
            "out": out.map(|p| p.display().to_string()),
        })
    }

    fn text(&self) -> String {
        let s = self.annealer.stats();
        let secs = self.elapsed.as_secs_f64();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Scenario `{}`, seed {}, {} neighbourhood, {} chains on {} threads",
            self.scenario.name,
            self.seed,
            self.neighbourhood.key(),
            self.annealer.chain_count(),
            self.annealer.threads()
        );
        let _ = writeln!(
            out,
            "  {} evaluations ({} candidates, {} rejected without covariance) in {secs:.2} s ({:.0}/s); feasible {:.1}%, accepted {:.1}%",
            s.evaluations,
            s.candidates,
            s.skipped,
            s.evaluations as f64 / secs.max(1e-9),
            100.0 * s.feasible_rate(),
            100.0 * s.acceptance_rate()
        );
        let rp = self.reference;
        let _ = writeln!(
            out,
            "  {} Pareto solutions; hypervolume {:.6e} (reference point {:.1}, {:.2}, {:.1})",
            self.members.len(),
            self.hypervolume,
            rp[0],
            rp[1],
            rp[2]
        );
        let names: Vec<&str> = self
            .scenario
            .baselines
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "\n  {:>3}  {:>10}  {:>8}  {:>10}  architecture ({})",
            "#",
            "cost",
            "comm",
            "comp",
            names.join(" / ")
        );
        for (k, m) in self.members.iter().enumerate() {
            let e = &m.evaluation;
            let arch: Vec<&str> = e.baselines.iter().map(|b| b.architecture.name()).collect();
            let _ = writeln!(
                out,
                "  {:>3}  {:>10.1}  {:>8.2}  {:>10.1}  {}",
                k + 1,
                e.sensor_cost,
                e.communication_cost,
                e.computation_complexity,
                arch.join(" / ")
            );
        }
        let counts = self.architecture_counts();
        let _ = writeln!(out, "\n  architecture classes per baseline:");
        for (b, name) in names.iter().enumerate() {
            let parts: Vec<String> = Architecture::ALL
                .iter()
                .enumerate()
                .map(|(k, a)| format!("{} {}", a.name(), counts[b][k]))
                .collect();
            let _ = writeln!(out, "    {name}: {}", parts.join(", "));
        }
        out
    }
}
