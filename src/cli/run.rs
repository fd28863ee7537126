//! `coopnav run`: the optimizer headless; writes the archive (MODEL.md §7 plus a `[run]` table).

use super::{CliError, CliResult, RunArgs, load_scenario, output};
use crate::eval::Architecture;
use crate::files::write_atomic;
use crate::model::{ArchiveFile, ArchivedSolution, Neighbourhood, RunInfo, Scenario};
use crate::optimize::{Annealer, Solution};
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
    let start = Instant::now();
    let mut annealer = Annealer::new(&scenario, seed, neighbourhood)
        .map_err(|e| CliError::failure(format!("scenario `{}`: {e}", scenario.name)))?;
    let progress = std::io::stderr().is_terminal();
    let mut last = Instant::now();
    let mut count: u64 = 0;
    while annealer.step() {
        count += 1;
        if progress && count.is_multiple_of(64) && last.elapsed() >= PROGRESS_EVERY {
            last = Instant::now();
            print_progress(&annealer, start.elapsed());
        }
    }
    let elapsed = start.elapsed();
    if progress {
        print_progress(&annealer, elapsed);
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
    let hv = annealer.hypervolume();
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
            reference_point: annealer.reference_point(),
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

fn print_progress(a: &Annealer, elapsed: Duration) {
    let s = a.stats();
    let rate = s.evaluations as f64 / elapsed.as_secs_f64().max(1e-9);
    let mut err = std::io::stderr();
    let _ = write!(
        err,
        "\rT {:>9.3}  level {:>4}/{}  archive {:>4}  HV {:.6e}  {:>8.0} eval/s ",
        a.temperature(),
        a.level(),
        a.total_levels(),
        a.archive().len(),
        a.hypervolume(),
        rate
    );
    let _ = err.flush();
}

/// What the summary shows.
struct Summary<'a> {
    scenario: &'a Scenario,
    annealer: &'a Annealer,
    members: &'a [&'a Solution],
    seed: u64,
    neighbourhood: Neighbourhood,
    elapsed: Duration,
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
            "hypervolume": self.annealer.hypervolume(),
            "reference_point": self.annealer.reference_point(),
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
            "Scenario `{}`, seed {}, {} neighbourhood",
            self.scenario.name,
            self.seed,
            self.neighbourhood.key()
        );
        let _ = writeln!(
            out,
            "  {} evaluations ({} candidates) in {secs:.2} s ({:.0}/s); feasible {:.1}%, accepted {:.1}%",
            s.evaluations,
            s.candidates,
            s.evaluations as f64 / secs.max(1e-9),
            100.0 * s.feasible_rate(),
            100.0 * s.acceptance_rate()
        );
        let rp = self.annealer.reference_point();
        let _ = writeln!(
            out,
            "  {} Pareto solutions; hypervolume {:.6e} (reference point {:.1}, {:.2}, {:.1})",
            self.members.len(),
            self.annealer.hypervolume(),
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
