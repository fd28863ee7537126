//! Archive files (docs/spec.md §7): one `[[solution]]` per design with its objective values, and
//! design-or-archive loading for `coopnav evaluate`.

use super::design::{Design, RawDesign, check_scenario_key, name_other_scenario, toml_string};
use super::location::{ErrorSite, FileError};
use super::scenario::Scenario;
use serde::Deserialize;
use std::cmp::Ordering;
use std::fmt::Write as _;
use toml::Spanned;

/// A design with the objective values written next to it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArchivedSolution {
    pub design: Design,
    pub sensor_cost: f64,
    pub communication_cost: f64,
    pub computation_complexity: f64,
}

/// The one order of fronts in files and summaries: by sensor cost, then communication cost,
/// then computation complexity, each compared with `f64::total_cmp`.
pub fn objective_order(a: &[f64; 3], b: &[f64; 3]) -> Ordering {
    a[0].total_cmp(&b[0])
        .then(a[1].total_cmp(&b[1]))
        .then(a[2].total_cmp(&b[2]))
}

impl ArchivedSolution {
    /// The objective values (sensor cost, communication, computation).
    pub fn objectives(&self) -> [f64; 3] {
        [
            self.sensor_cost,
            self.communication_cost,
            self.computation_complexity,
        ]
    }

    /// A design with its objectives (sensor cost, communication, computation).
    pub fn new(design: Design, objectives: [f64; 3]) -> Self {
        let [sensor_cost, communication_cost, computation_complexity] = objectives;
        Self {
            design,
            sensor_cost,
            communication_cost,
            computation_complexity,
        }
    }
}

/// Facts about the run that produced an archive (the `[run]` table).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunInfo {
    /// The scenario's fingerprint ([`super::fingerprint`]).
    pub fingerprint: String,
    /// False when the run was interrupted before its schedule ended.
    pub complete: bool,
    /// The seed; `None` for a merge of several runs.
    pub seed: Option<u64>,
    pub evaluations: u64,
    pub elapsed_s: f64,
    pub hypervolume: f64,
    pub reference_point: [f64; 3],
    /// The neighbourhood operator's name (empty for a merge).
    pub neighbourhood: String,
    /// The search algorithm's name when it is not the default annealing (`nsga2`); empty
    /// otherwise and for a merge.
    pub algorithm: String,
    /// For a merge: the archive files merged.
    pub merged_from: Vec<String>,
    /// For a merge with `--trust`: the objective values were taken as stored, never
    /// re-evaluated (written as `trusted = true`; nothing when false).
    pub trusted: bool,
    /// Runs: the convergence verdict's key and its sentence (written as `convergence`, the
    /// sentence as the line's comment; docs/model.md#convergence-verdict).
    pub convergence: Option<(String, String)>,
    /// Runs with an effort other than the default: its name (docs/model.md#effort).
    pub effort: Option<String>,
    /// Runs cut short by `--max-evaluations` or `--time-limit`: which one.
    pub stopped_by: Option<String>,
    /// The requirement margin the front was optimized against, when it is not 1 (written as
    /// `margin = M`; nothing at the default 1, so such archives keep their bytes).
    pub margin: Option<f64>,
    /// For a run started from an archive (`run --from`): that archive (the `from*` keys;
    /// nothing otherwise).
    pub from: Option<SeedFront>,
}

/// The archive a run started from (`run --from`), as its `[run]` table names it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SeedFront {
    /// The archive file's path, as given on the command line (`from`).
    pub path: String,
    /// The fingerprint of its `[run]` table, none in an older archive (`from_fingerprint`).
    pub fingerprint: Option<String>,
    /// `fnv1a64:` and the 64-bit FNV-1a of its text (`from_checksum`).
    pub checksum: String,
    /// Its solutions, the designs that seeded the run (`from_designs`).
    pub designs: usize,
}

/// The contents of an archive file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArchiveFile {
    pub scenario: String,
    pub solutions: Vec<ArchivedSolution>,
    pub run: Option<RunInfo>,
}

impl ArchiveFile {
    /// The archive file of a front of `scenario`: its solutions in [`objective_order`] (a
    /// stable sort, so equal objectives keep their order) and the run's facts.
    pub fn from_front(
        scenario: &Scenario,
        mut solutions: Vec<ArchivedSolution>,
        run: Option<RunInfo>,
    ) -> Self {
        solutions.sort_by(|a, b| objective_order(&a.objectives(), &b.objectives()));
        Self {
            scenario: scenario.name.clone(),
            solutions,
            run,
        }
    }

    /// The archive as TOML text.
    pub fn to_toml(&self, scenario: &Scenario) -> String {
        self.to_toml_with(scenario, "")
    }

    /// The archive as TOML text with `tables` (whole TOML tables, e.g. exact search's
    /// `[certificate]`) after the `[run]` table.
    pub fn to_toml_with(&self, scenario: &Scenario, tables: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# coopnav archive: {} Pareto-optimal designs",
            self.solutions.len()
        );
        let _ = writeln!(out, "scenario = {}", toml_string(&self.scenario));
        if let Some(run) = &self.run {
            write_run(&mut out, run);
        }
        out.push_str(tables);
        for (k, s) in self.solutions.iter().enumerate() {
            let _ = writeln!(out, "\n[[solution]]  # {}", k + 1);
            write_objectives(
                &mut out,
                [
                    s.sensor_cost,
                    s.communication_cost,
                    s.computation_complexity,
                ],
            );
            s.design
                .write_body(&mut out, scenario, "solution.baseline", "");
        }
        out
    }
}

/// Writes the `[run]` table: the keys every run has, then [`write_run_notes`].
fn write_run(out: &mut String, run: &RunInfo) {
    let _ = writeln!(out, "\n[run]");
    let _ = writeln!(out, "fingerprint = {}", toml_string(&run.fingerprint));
    if run.complete {
        let _ = writeln!(out, "complete = true");
    } else {
        let _ = writeln!(
            out,
            "complete = false  # interrupted: the schedule did not finish"
        );
    }
    if let Some(seed) = run.seed {
        let _ = writeln!(out, "seed = {seed}");
    }
    let _ = writeln!(out, "evaluations = {}", run.evaluations);
    let _ = writeln!(out, "elapsed_s = {}", fmt_f64(run.elapsed_s));
    let _ = writeln!(out, "hypervolume = {}", fmt_f64(run.hypervolume));
    let rp: Vec<String> = run.reference_point.iter().map(|x| fmt_f64(*x)).collect();
    let _ = writeln!(
        out,
        "reference_point = [{}]  # sensor cost, communication, computation",
        rp.join(", ")
    );
    write_run_notes(out, run);
}

/// Writes the `[run]` keys only some runs have (each absent at its default, so archives
/// without them keep their bytes).
fn write_run_notes(out: &mut String, run: &RunInfo) {
    if !run.neighbourhood.is_empty() {
        let _ = writeln!(out, "neighbourhood = {}", toml_string(&run.neighbourhood));
    }
    if !run.algorithm.is_empty() {
        let _ = writeln!(out, "algorithm = {}", toml_string(&run.algorithm));
    }
    if !run.merged_from.is_empty() {
        let names: Vec<String> = run.merged_from.iter().map(|n| toml_string(n)).collect();
        let _ = writeln!(out, "merged_from = [{}]", names.join(", "));
    }
    if let Some(m) = run.margin {
        let _ = writeln!(
            out,
            "margin = {}  # optimized against this fraction of every requirement",
            fmt_f64(m)
        );
    }
    if run.trusted {
        let _ = writeln!(
            out,
            "trusted = true  # merged with --trust: the objective values were not checked"
        );
    }
    if let Some(effort) = &run.effort {
        let _ = writeln!(out, "effort = {}", toml_string(effort));
    }
    if let Some(stop) = &run.stopped_by {
        let _ = writeln!(out, "stopped_by = {}", toml_string(stop));
    }
    if let Some((key, sentence)) = &run.convergence {
        let _ = writeln!(out, "convergence = {}  # {sentence}", toml_string(key));
    }
    if let Some(from) = &run.from {
        write_seed_front(out, from);
    }
}

/// Writes the `from*` keys of the `[run]` table of a run started from an archive.
fn write_seed_front(out: &mut String, from: &SeedFront) {
    let _ = writeln!(out, "from = {}", toml_string(&from.path));
    if let Some(f) = &from.fingerprint {
        let _ = writeln!(out, "from_fingerprint = {}", toml_string(f));
    }
    let _ = writeln!(out, "from_checksum = {}", toml_string(&from.checksum));
    let _ = writeln!(
        out,
        "from_designs = {}  # the seed designs, re-evaluated under the scenario",
        from.designs
    );
}

/// Writes the three objective keys (sensor cost, communication, computation) as TOML lines.
pub fn write_objectives(out: &mut String, objectives: [f64; 3]) {
    for (key, x) in [
        "sensor_cost",
        "communication_cost",
        "computation_complexity",
    ]
    .iter()
    .zip(objectives)
    {
        let _ = writeln!(out, "{key} = {}", fmt_f64(x));
    }
}

/// A float as TOML (always with a decimal point or exponent, round-trip exact).
pub fn fmt_f64(x: f64) -> String {
    toml::Value::Float(x).to_string()
}

#[derive(Deserialize)]
struct RawArchive {
    #[serde(default)]
    scenario: Option<Spanned<toml::Value>>,
    #[serde(default)]
    solution: Vec<Spanned<RawSolution>>,
}

#[derive(Deserialize)]
struct RawSolution {
    sc: super::design::SpannedMatrix,
    #[serde(default)]
    baseline: Vec<Spanned<super::design::RawTopology>>,
    sensor_cost: Spanned<f64>,
    communication_cost: Spanned<f64>,
    computation_complexity: Spanned<f64>,
}

/// Reads and validates an archive file's text.
pub fn archive_from_toml_str(
    text: &str,
    path: &str,
    scenario: &Scenario,
) -> Result<ArchiveFile, FileError> {
    let site = ErrorSite::new(path, text);
    let raw: RawArchive = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
    check_scenario_key(&site, raw.scenario.as_ref())?;
    let named = raw.scenario.clone();
    archive_solutions(&site, raw, scenario)
        .map_err(|e| name_other_scenario(&site, named.as_ref(), scenario, e))
}

/// The solutions of a parsed archive, validated against `scenario`.
fn archive_solutions(
    site: &ErrorSite,
    raw: RawArchive,
    scenario: &Scenario,
) -> Result<ArchiveFile, FileError> {
    let mut solutions = Vec::with_capacity(raw.solution.len());
    for (k, s) in raw.solution.into_iter().enumerate() {
        let prefix = format!("solution[{}].", k + 1);
        let s = s.into_inner();
        let raw_design = RawDesign {
            scenario: None,
            sc: s.sc,
            baseline: s.baseline,
        };
        let design = raw_design.validate(site, scenario, &prefix)?;
        let num = |v: &Spanned<f64>, name: &str| {
            let x = *v.get_ref();
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                Err(site.at(
                    format!("{prefix}{name}"),
                    v.span(),
                    format!(
                        "must be a finite number >= 0, got {}",
                        super::text::number(x)
                    ),
                ))
            }
        };
        solutions.push(ArchivedSolution {
            design,
            sensor_cost: num(&s.sensor_cost, "sensor_cost")?,
            communication_cost: num(&s.communication_cost, "communication_cost")?,
            computation_complexity: num(&s.computation_complexity, "computation_complexity")?,
        });
    }
    let name = match raw.scenario.as_ref().map(|s| s.get_ref()) {
        Some(toml::Value::String(s)) => s.clone(),
        _ => scenario.name.clone(),
    };
    Ok(ArchiveFile {
        scenario: name,
        solutions,
        run: None,
    })
}

/// Reads a design file, or picks solution `index` (1-based) of an archive file.
pub fn design_or_solution_from_toml_str(
    text: &str,
    path: &str,
    scenario: &Scenario,
    index: Option<usize>,
) -> Result<Design, FileError> {
    let site = ErrorSite::new(path, text);
    let table: toml::Table = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
    if table.contains_key("solution") || table.contains_key("run") {
        let archive = archive_from_toml_str(text, path, scenario)?;
        let count = archive.solutions.len();
        if count == 0 {
            return Err(site.nowhere(
                "solution",
                "this archive holds no solutions ([[solution]] tables): there is no design to pick",
            ));
        }
        let k = match index {
            Some(k) => k,
            None if count == 1 => 1,
            None => {
                return Err(site.nowhere(
                    "solution",
                    format!(
                        "this is an archive of {count} solutions: pick one with --index K \
                         (1 to {count})"
                    ),
                ));
            }
        };
        if k == 0 || k > count {
            return Err(site.nowhere(
                "solution",
                format!(
                    "--index {k} is out of range: the archive has {count} solutions (1 to {count})"
                ),
            ));
        }
        return Ok(archive.solutions[k - 1].design.clone());
    }
    if let Some(k) = index {
        return Err(site.nowhere(
            "",
            format!("--index {k} was given but this is a design file, not an archive"),
        ));
    }
    Design::from_toml_str(text, path, scenario)
}

/// The scenario name an archive (or design) file records in its `scenario` key, if any.
pub fn scenario_name_from_toml_str(text: &str, path: &str) -> Result<Option<String>, FileError> {
    let site = ErrorSite::new(path, text);
    let table: toml::Table = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
    Ok(match table.get("scenario") {
        Some(toml::Value::String(s)) => Some(s.trim().to_string()),
        _ => None,
    })
}

/// Whether archive `text` says in its `[run]` table that its objective values were merged
/// with `--trust` (`trusted = true`: taken as stored, never checked by the evaluator). False
/// for any other text, a design file included.
pub fn trusted_values(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| {
        t.get("run")
            .and_then(|r| r.get("trusted"))
            .and_then(toml::Value::as_bool)
            == Some(true)
    })
}

/// The `[run] margin` an archive records (a front optimized against that fraction of every
/// requirement), if any; the explorer continues such a front under the same margin.
pub fn recorded_margin(text: &str) -> Option<f64> {
    let table = toml::from_str::<toml::Table>(text).ok()?;
    table.get("run")?.get("margin")?.as_float()
}
