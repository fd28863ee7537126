//! `coopnav exact --check F`: re-verifies an exact search's archive: every solution
//! re-evaluated (feasible, the stored objectives exactly), no solution dominating another, the
//! counts' identities, the space's sizes against the scenario, and the completeness claimed.

use super::Certificate;
use crate::cli::{CliError, CliResult, load_scenario, output};
use crate::eval::Evaluator;
use crate::model::archive_file::archive_from_toml_str;
use crate::model::fingerprint::fingerprint;
use crate::model::{Scenario, read_text};
use crate::optimize::archive::{dominates, same_objectives};
use crate::optimize::exact::{ScCounts, SpaceSize};
use std::path::Path;

/// Runs the check of `path` (against `scenario`, or the shipped scenario it names).
pub fn run(path: &Path, scenario: Option<&Path>) -> CliResult {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    let table: toml::Table = toml::from_str(&text)
        .map_err(|e| CliError::input(format!("{shown}: not a TOML file: {}", e.message())))?;
    let name = table.get("scenario").and_then(|v| v.as_str()).unwrap_or("");
    let scenario = match scenario {
        Some(p) => load_scenario(Some(p))?,
        None => Scenario::shipped(name).ok_or_else(|| {
            CliError::input(format!(
                "{shown}: scenario `{name}` is not shipped; pass --scenario with its file"
            ))
        })?,
    };
    let cert = table
        .get("certificate")
        .and_then(|c| c.as_table())
        .ok_or_else(|| CliError::input(format!("{shown}: no [certificate] table")))?;
    let cert =
        Certificate::from_table(cert).map_err(|e| CliError::input(format!("{shown}: {e}")))?;
    let archive = archive_from_toml_str(&text, &shown, &scenario)?;
    let mut problems = Vec::new();
    if cert.fingerprint != fingerprint(&scenario) {
        problems.push(format!(
            "made for another scenario (fingerprint {}) than `{}`",
            cert.fingerprint, scenario.name
        ));
    }
    problems.extend(count_problems(&cert, &scenario, archive.solutions.len()));
    let mut ev = Evaluator::new(&scenario);
    let points: Vec<[f64; 3]> = archive.solutions.iter().map(|s| s.objectives()).collect();
    for (k, s) in archive.solutions.iter().enumerate() {
        let e = ev.evaluate(&s.design);
        if !e.feasible() {
            problems.push(format!("solution {}: infeasible", k + 1));
        } else if e.objectives() != s.objectives() {
            problems.push(format!(
                "solution {}: objectives {:?}, stored {:?}",
                k + 1,
                e.objectives(),
                s.objectives()
            ));
        }
        if let Some(j) = points.iter().position(|p| dominates(p, &points[k])) {
            problems.push(format!(
                "solution {} is dominated by solution {}",
                k + 1,
                j + 1
            ));
        }
        if points[..k].iter().any(|p| same_objectives(p, &points[k])) {
            problems.push(format!(
                "solution {}: objectives repeat an earlier one",
                k + 1
            ));
        }
    }
    if !problems.is_empty() {
        return Err(CliError::failure(format!(
            "{shown}: certificate not verified:\n  {}",
            problems.join("\n  ")
        )));
    }
    let status = if cert.complete() {
        "complete: the front is exact".to_string()
    } else if cert.counts.sc_unsearched > 0 {
        format!("incomplete: {} SCs not reached", cert.counts.sc_unsearched)
    } else {
        format!("incomplete: parts missing {:?}", cert.missing())
    };
    output::print(&format!(
        "{shown}: certificate verified: {} solutions re-evaluated, counts consistent, {status}\n",
        archive.solutions.len()
    ))
}

/// What is wrong with the counts: an identity that fails, sizes that are not the scenario's,
/// a completeness the parts do not support.
fn count_problems(c: &Certificate, scenario: &Scenario, solutions: usize) -> Vec<String> {
    let mut p = Vec::new();
    let n = &c.counts;
    let mut with_part = n.clone();
    with_part.part = c.parts_present.first().copied().unwrap_or(0);
    if !with_part.consistent() {
        p.push("the counts do not add up (docs/model.md#exact-search-certificate)".to_string());
    }
    let size = SpaceSize::of(scenario);
    let sc = ScCounts::of(scenario);
    let same = size.genomes == n.genomes
        && size.sc_genomes == n.sc_genomes
        && sc.physical == n.sc_physical
        && sc.repeated == n.sc_repeated
        && sc.lone_uwb == n.sc_lone_uwb;
    if !same {
        p.push(format!(
            "the space's sizes are not those of `{}`",
            scenario.name
        ));
    }
    let searched = u128::from(n.sc_searched + n.sc_for_bounds);
    if n.phases.topologies + u128::from(n.phases_skipped) * phase_genomes(&size)
        != searched * scenario.baselines.len() as u128 * phase_genomes(&size)
    {
        p.push("the phases' topologies are not every phase of the SCs searched".to_string());
    }
    if solutions as u64 > n.front {
        p.push(format!(
            "{solutions} solutions but the parts' fronts have {}",
            n.front
        ));
    }
    if c.parts_present.windows(2).any(|w| w[0] == w[1]) {
        p.push(format!("a part appears twice: {:?}", c.parts_present));
    }
    p
}

/// Topology genomes of one phase as an integer (exact: the search takes at most 2^48).
fn phase_genomes(size: &SpaceSize) -> u128 {
    size.phase_genomes as u128
}
