//! `coopnav merge`: the non-dominated union of archives of one scenario (runs with different
//! seeds, on different hosts). Every input must carry the scenario's fingerprint in its `[run]`
//! table; every solution is re-evaluated under the scenario on the way in (unless `--trust`), so
//! a stale or hand-edited archive cannot bring in a point that is not true: an infeasible design
//! is dropped, wrong objective values are replaced by the evaluator's.

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, MergeArgs, load_scenario, output};
use crate::eval::Evaluator;
use crate::files::Destination;
use crate::model::archive_file::archive_from_toml_str;
use crate::model::fingerprint::fingerprint;
use crate::model::{ArchiveFile, ArchivedSolution, RunInfo, Scenario, read_text};
use crate::optimize::archive::same_objectives;
use crate::optimize::{Archive, hypervolume, reference_point};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// What one input brought.
#[derive(Debug, Default)]
struct InputReport {
    file: String,
    solutions: usize,
    /// Members of the merged front that came from this input (ties go to the earlier input).
    contributed: usize,
    /// Solutions the evaluator found infeasible (dropped).
    infeasible: usize,
    /// Solutions whose stored objective values were not the evaluator's (corrected).
    corrected: usize,
    complete: bool,
}

/// Runs the command.
pub fn run(args: MergeArgs) -> CliResult {
    let interrupt = Interrupt::install()?;
    let start = Instant::now();
    let scenario = load_scenario(args.scenario.as_deref())?;
    let print = fingerprint(&scenario);
    let mut out =
        Destination::claim(&args.out, args.force).map_err(|e| CliError::input(e.to_string()))?;
    let mut evaluator = Evaluator::new(&scenario);
    let mut front: Archive<(usize, ArchivedSolution)> = Archive::new();
    let mut reports = Vec::with_capacity(args.archives.len());
    let mut evaluations = 0u64;
    for (k, path) in args.archives.iter().enumerate() {
        let (archive, complete) = read_input(path, &scenario, &print, &args)?;
        let mut report = InputReport {
            file: path.display().to_string(),
            solutions: archive.solutions.len(),
            complete,
            ..InputReport::default()
        };
        for mut s in archive.solutions {
            if let Some(sig) = interrupt.received() {
                return Err(CliError {
                    message: format!(
                        "interrupted by {}; {} not written",
                        signal_name(sig),
                        args.out.display()
                    ),
                    code: exit_code(sig),
                });
            }
            let stored = [
                s.sensor_cost,
                s.communication_cost,
                s.computation_complexity,
            ];
            let (objectives, feasible) = if args.trust {
                (stored, true)
            } else {
                let e = evaluator.evaluate(&s.design);
                evaluations += 1;
                let o = e.objectives();
                if e.feasible() && !same_objectives(&o, &stored) {
                    report.corrected += 1;
                }
                [
                    s.sensor_cost,
                    s.communication_cost,
                    s.computation_complexity,
                ] = o;
                (o, e.feasible())
            };
            if !feasible {
                report.infeasible += 1;
                continue;
            }
            front.insert(objectives, true, (k, s));
        }
        reports.push(report);
    }
    for m in front.members() {
        reports[m.item.0].contributed += 1;
    }
    let solutions = front.members().iter().map(|m| m.item.1.clone()).collect();
    let rp = reference_point(&scenario);
    let hv = hypervolume(&front.points(), rp);
    let run = RunInfo {
        fingerprint: print.clone(),
        complete: reports.iter().all(|r| r.complete),
        seed: None,
        evaluations,
        elapsed_s: start.elapsed().as_secs_f64(),
        hypervolume: hv,
        reference_point: rp,
        neighbourhood: String::new(),
        algorithm: String::new(),
        merged_from: reports.iter().map(|r| r.file.clone()).collect(),
    };
    let file = ArchiveFile::from_front(&scenario, solutions, Some(run));
    out.write(&file.to_toml(&scenario))
        .map_err(|e| CliError::input(e.to_string()))?;
    if args.json {
        let inputs: Vec<serde_json::Value> = reports
            .iter()
            .map(|r| {
                json!({
                    "file": r.file,
                    "solutions": r.solutions,
                    "contributed": r.contributed,
                    "infeasible": r.infeasible,
                    "corrected": r.corrected,
                    "complete": r.complete,
                })
            })
            .collect();
        output::print(&format!(
            "{}\n",
            json!({
                "scenario": scenario.name,
                "fingerprint": print,
                "front_size": file.solutions.len(),
                "hypervolume": hv,
                "reference_point": rp,
                "re_evaluated": !args.trust,
                "inputs": inputs,
                "out": args.out.display().to_string(),
            })
        ))
    } else {
        let mut text = String::new();
        let _ = writeln!(
            text,
            "merged {} archives of `{}`: {} Pareto solutions, hypervolume {:.6e} (reference point {:.1}, {:.2}, {:.1})",
            reports.len(),
            scenario.name,
            file.solutions.len(),
            hv,
            rp[0],
            rp[1],
            rp[2]
        );
        for r in &reports {
            let mut notes = Vec::new();
            if r.infeasible > 0 {
                notes.push(format!("{} infeasible dropped", r.infeasible));
            }
            if r.corrected > 0 {
                notes.push(format!(
                    "{} with wrong objective values corrected",
                    r.corrected
                ));
            }
            if !r.complete {
                notes.push("from an interrupted run".to_string());
            }
            let notes = if notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", notes.join(", "))
            };
            let _ = writeln!(
                text,
                "  {}: {} solutions, {} contributed{notes}",
                r.file, r.solutions, r.contributed
            );
        }
        let _ = writeln!(
            text,
            "wrote {} solutions to {}",
            file.solutions.len(),
            args.out.display()
        );
        output::print(&text)
    }
}

/// Reads one input archive after checking its fingerprint; returns it and whether its run
/// completed.
fn read_input(
    path: &Path,
    scenario: &Scenario,
    print: &str,
    args: &MergeArgs,
) -> Result<(ArchiveFile, bool), CliError> {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    let table: toml::Table = match toml::from_str(&text) {
        Ok(t) => t,
        // The archive reader gives the located message.
        Err(_) => {
            archive_from_toml_str(&text, &shown, scenario)?;
            return Err(CliError::input(format!("{shown}: not an archive file")));
        }
    };
    let run = table.get("run").and_then(|r| r.as_table());
    let named = table
        .get("scenario")
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let against = match &args.scenario {
        Some(p) => format!("{} (fingerprint {print})", p.display()),
        None => format!(
            "the embedded paper scenario (fingerprint {print}); pass --scenario with the archive's scenario file"
        ),
    };
    match run
        .and_then(|r| r.get("fingerprint"))
        .and_then(|f| f.as_str())
    {
        Some(f) if f == print => {}
        Some(f) => {
            return Err(CliError::input(format!(
                "{shown}: made for another scenario (`{named}`, fingerprint {f}) than {against}"
            )));
        }
        None if args.trust => {
            return Err(CliError::input(format!(
                "{shown}: no scenario fingerprint in its [run] table, so it cannot be trusted; merge without --trust to re-evaluate every solution"
            )));
        }
        None => eprintln!(
            "coopnav: warning: {shown} has no scenario fingerprint (an older archive); its solutions are re-evaluated under {}",
            scenario.name
        ),
    }
    if !table.contains_key("solution") {
        return Ok((ArchiveFile::default(), run_complete(run)));
    }
    let archive = archive_from_toml_str(&text, &shown, scenario)?;
    Ok((archive, run_complete(run)))
}

fn run_complete(run: Option<&toml::Table>) -> bool {
    run.and_then(|r| r.get("complete"))
        .and_then(|c| c.as_bool())
        .unwrap_or(true)
}
