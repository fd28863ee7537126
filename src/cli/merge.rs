//! `coopnav merge`: the non-dominated union of archives of one scenario (runs with different
//! seeds, on different hosts). Every input must carry the scenario's fingerprint in its `[run]`
//! table; every solution is re-evaluated under the scenario on the way in (unless `--trust`), so
//! a stale or hand-edited archive cannot bring in a point that is not true: an infeasible design
//! is dropped, wrong objective values are replaced by the evaluator's.

use super::exact::{Certificate, merge_certificates};
use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, MergeArgs, load_scenario, output};
use crate::eval::Evaluator;
use crate::files::{Destination, Placeholder, placeholder};
use crate::model::archive_file::archive_from_toml_str;
use crate::model::fingerprint::fingerprint;
use crate::model::text::{fixed, name};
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

/// The merged front: every solution kept with the number of the input it came from.
type Front = Archive<(usize, ArchivedSolution)>;

/// Runs the command.
pub fn run(args: MergeArgs) -> CliResult {
    let interrupt = Interrupt::install()?;
    let start = Instant::now();
    let scenario = load_scenario(args.scenario.as_deref())?;
    let print = fingerprint(&scenario);
    let mut out =
        Destination::claim(&args.out, args.force).map_err(|e| CliError::input(e.to_string()))?;
    let (front, mut reports, evaluations, certified) =
        merge_inputs(&args, &scenario, &print, &interrupt)?;
    let certificate = merge_certificates(&certified).map_err(CliError::input)?;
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
        trusted: args.trust,
        convergence: None,
        effort: None,
        stopped_by: None,
        margin: scenario.analysis.margin_note(),
        from: None,
    };
    let file = ArchiveFile::from_front(&scenario, solutions, Some(run));
    let tables = certificate
        .as_ref()
        .map(Certificate::to_toml)
        .unwrap_or_default();
    out.write(&file.to_toml_with(&scenario, &tables))
        .map_err(|e| CliError::input(e.to_string()))?;
    let merged = Merged {
        scenario: &scenario,
        fingerprint: &print,
        front_size: file.solutions.len(),
        hypervolume: hv,
        reference_point: rp,
        reports: &reports,
    };
    if args.json {
        output::print(&format!("{}\n", merged.json(&args)))
    } else {
        let mut text = merged.text(&args);
        if let Some(c) = &certificate {
            text.push_str(&certificate_line(c));
        }
        output::print(&text)
    }
}

/// What an exact search's certificate says of the merge.
fn certificate_line(c: &Certificate) -> String {
    if c.complete() {
        format!(
            "certificate: all {} parts present, the front is exact\n",
            c.parts
        )
    } else {
        format!(
            "certificate: INCOMPLETE, parts missing {:?} of {}: the front is exact only for the \
             parts present\n",
            c.missing(),
            c.parts
        )
    }
}

/// The inputs' certificates: (file, certificate) of those that carry one.
type Certified = Vec<(String, Certificate)>;

/// Reads every input in order and offers its solutions to the front (re-evaluated unless
/// `--trust`); the front, one report per input, the number of evaluations and the inputs'
/// certificates. A signal stops it before anything is written.
fn merge_inputs(
    args: &MergeArgs,
    scenario: &Scenario,
    print: &str,
    interrupt: &Interrupt,
) -> Result<(Front, Vec<InputReport>, u64, Certified), CliError> {
    let mut evaluator = Evaluator::new(scenario);
    let mut front: Front = Archive::new();
    let mut reports = Vec::with_capacity(args.archives.len());
    let mut evaluations = 0u64;
    let mut certified = Vec::new();
    for (k, path) in args.archives.iter().enumerate() {
        let (archive, complete, certificate) =
            read_input(path, scenario, print, args.scenario.as_deref(), args.trust)?;
        if let Some(c) = certificate {
            certified.push((path.display().to_string(), c));
        }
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
            if !args.trust {
                evaluations += 1;
            }
            let checker = (!args.trust).then_some(&mut evaluator);
            if let Some(objectives) = admit(&mut s, checker, &mut report) {
                front.insert(objectives, true, (k, s));
            }
        }
        reports.push(report);
    }
    Ok((front, reports, evaluations, certified))
}

/// The objective values `s` enters the front with, `None` when it is infeasible. With an
/// `evaluator`, `s` is re-evaluated and its stored values replaced by the evaluator's;
/// without one (`--trust`) they are taken as they are. Counts the drops and corrections.
fn admit(
    s: &mut ArchivedSolution,
    evaluator: Option<&mut Evaluator>,
    report: &mut InputReport,
) -> Option<[f64; 3]> {
    let stored = s.objectives();
    let (objectives, feasible) = match evaluator {
        None => (stored, true),
        Some(evaluator) => {
            let e = evaluator.evaluate(&s.design);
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
        }
    };
    if !feasible {
        report.infeasible += 1;
        return None;
    }
    Some(objectives)
}

/// What the merge prints.
struct Merged<'a> {
    scenario: &'a Scenario,
    fingerprint: &'a str,
    front_size: usize,
    hypervolume: f64,
    reference_point: [f64; 3],
    reports: &'a [InputReport],
}

impl Merged<'_> {
    /// The JSON summary.
    fn json(&self, args: &MergeArgs) -> serde_json::Value {
        let inputs: Vec<serde_json::Value> = self
            .reports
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
        json!({
            "scenario": self.scenario.name,
            "fingerprint": self.fingerprint,
            "front_size": self.front_size,
            "hypervolume": self.hypervolume,
            "reference_point": self.reference_point,
            "re_evaluated": !args.trust,
            "inputs": inputs,
            "out": args.out.display().to_string(),
        })
    }

    /// The readable summary: the front, then a line per input.
    fn text(&self, args: &MergeArgs) -> String {
        let rp = self.reference_point;
        let mut text = String::new();
        let _ = writeln!(
            text,
            "merged {} archives of `{}`: {} Pareto solutions, hypervolume {:.6e} \
             (reference point {}, {}, {})",
            self.reports.len(),
            name(&self.scenario.name),
            self.front_size,
            self.hypervolume,
            fixed(rp[0], 1),
            fixed(rp[1], 2),
            fixed(rp[2], 1)
        );
        if args.trust {
            let _ = writeln!(
                text,
                "  the objective values were taken as stored (--trust), not re-evaluated: \
                 infeasible designs and wrong values were not caught"
            );
        }
        for r in self.reports {
            let _ = writeln!(
                text,
                "  {}: {} solutions, {} contributed{}",
                r.file,
                r.solutions,
                r.contributed,
                r.notes()
            );
        }
        let _ = writeln!(
            text,
            "wrote {} solutions to {}",
            self.front_size,
            args.out.display()
        );
        if let Some(line) = interrupted_summary(self.reports) {
            let _ = writeln!(text, "{line}");
        }
        text
    }
}

/// The closing line of a merge with interrupted inputs (`2 of 3 inputs are interrupted runs;
/// this front is not final`), so that a study's log ends with it; none when every run finished.
fn interrupted_summary(reports: &[InputReport]) -> Option<String> {
    let interrupted = reports.iter().filter(|r| !r.complete).count();
    let verb = if interrupted == 1 {
        "is an interrupted run"
    } else {
        "are interrupted runs"
    };
    (interrupted > 0).then(|| {
        format!(
            "{interrupted} of {} inputs {verb}; this front is not final",
            reports.len()
        )
    })
}

impl InputReport {
    /// ` (…)` with what was dropped, corrected or incomplete; empty when nothing was.
    fn notes(&self) -> String {
        let mut notes = Vec::new();
        if self.infeasible > 0 {
            notes.push(format!("{} infeasible dropped", self.infeasible));
        }
        if self.corrected > 0 {
            notes.push(format!(
                "{} with wrong objective values corrected",
                self.corrected
            ));
        }
        if !self.complete {
            notes.push("from an interrupted run".to_string());
        }
        if notes.is_empty() {
            String::new()
        } else {
            format!(" ({})", notes.join(", "))
        }
    }
}

/// Reads one input archive after checking its fingerprint ([`input_from_text`]).
fn read_input(
    path: &Path,
    scenario: &Scenario,
    print: &str,
    scenario_file: Option<&Path>,
    trust: bool,
) -> Result<(ArchiveFile, bool, Option<Certificate>), CliError> {
    let text = read_text(path)?;
    if text.is_empty() {
        return Err(empty_input(path));
    }
    input_from_text(
        &text,
        &path.display().to_string(),
        scenario,
        print,
        scenario_file,
        trust,
    )
}

/// The input archive of text `text` (of file `shown`), after checking its fingerprint `print`
/// (of `scenario`, read from `scenario_file`, the embedded paper scenario when `None`;
/// `trust`: its values are to be taken as stored); returns it, whether its run completed and
/// its exact search's certificate if it has one. `coopnav run --from` reads its archive with
/// it too.
pub(super) fn input_from_text(
    text: &str,
    shown: &str,
    scenario: &Scenario,
    print: &str,
    scenario_file: Option<&Path>,
    trust: bool,
) -> Result<(ArchiveFile, bool, Option<Certificate>), CliError> {
    let table: toml::Table = match toml::from_str(text) {
        Ok(t) => t,
        // The archive reader gives the located message.
        Err(_) => {
            archive_from_toml_str(text, shown, scenario)?;
            return Err(CliError::input(format!("{shown}: not an archive file")));
        }
    };
    if !table.contains_key("run") && !table.contains_key("solution") {
        return Err(CliError::input(format!(
            "{shown}: not an archive file (no [run] table and no [[solution]])"
        )));
    }
    let run = table.get("run").and_then(|r| r.as_table());
    let named = table
        .get("scenario")
        .and_then(|v| v.as_str())
        .unwrap_or("?");
    let against = match scenario_file {
        Some(p) => format!("{} (fingerprint {print})", p.display()),
        None => format!(
            "the embedded paper scenario (fingerprint {print}); \
             pass --scenario with the archive's scenario file"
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
        None if trust => {
            return Err(CliError::input(format!(
                "{shown}: no scenario fingerprint in its [run] table, so it cannot be trusted; \
                 merge without --trust to re-evaluate every solution"
            )));
        }
        None => eprintln!(
            "coopnav: warning: {shown} has no scenario fingerprint (an older archive); \
             its solutions are re-evaluated under {}",
            scenario.name
        ),
    }
    let certificate = match table.get("certificate").and_then(|c| c.as_table()) {
        Some(c) => {
            Some(Certificate::from_table(c).map_err(|e| CliError::input(format!("{shown}: {e}")))?)
        }
        None => None,
    };
    if !table.contains_key("solution") {
        return Ok((ArchiveFile::default(), run_complete(run), certificate));
    }
    let archive = archive_from_toml_str(text, shown, scenario)?;
    Ok((archive, run_complete(run), certificate))
}

/// The refusal of an empty input: a claim's placeholder (docs/cluster.md), not an archive.
fn empty_input(path: &Path) -> CliError {
    let shown = path.display();
    CliError::input(match placeholder(path) {
        Some(Placeholder::Held) => format!(
            "{shown} is empty: a coopnav run still in progress holds it; \
             wait for the run to end, or leave the file out of the merge"
        ),
        _ => format!(
            "{shown} is empty (0 bytes): the placeholder of a run that died before writing its \
             archive, not an archive; leave it out of the merge (or run that seed again)"
        ),
    })
}

fn run_complete(run: Option<&toml::Table>) -> bool {
    run.and_then(|r| r.get("complete"))
        .and_then(|c| c.as_bool())
        .unwrap_or(true)
}
