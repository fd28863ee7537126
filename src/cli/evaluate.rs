//! `coopnav evaluate`: one design against a scenario, as the JSON of docs/spec.md §7 or a
//! report.

use super::{CliResult, EvaluateArgs, output};
use crate::eval::risk::{UavRisk, design_risk};
use crate::eval::{BaselineStructure, Evaluation, Evaluator, baseline_structure};
use crate::model::archive_file::design_or_solution_from_toml_str;
use crate::model::text::{fixed, name, number};
use crate::model::{Design, Scenario, read_text};
use serde_json::json;
use std::fmt::Write as _;

/// Runs the command.
pub fn run(args: EvaluateArgs) -> CliResult {
    let (scenario, design) = args.target.load()?;
    let evaluation = Evaluator::new(&scenario).evaluate(&design);
    if args.json {
        let json = evaluation_json(&scenario, &design, &evaluation);
        output::print(&format!("{json}\n"))
    } else {
        let risk = design_risk(&scenario, &design);
        output::print(&report(&scenario, &design, &evaluation, &risk))
    }
}

/// The JSON object `evaluate --json` prints for `evaluation` of `design`: docs/spec.md §7
/// with the flight-risk keys.
pub fn evaluation_json(
    scenario: &Scenario,
    design: &Design,
    evaluation: &Evaluation,
) -> serde_json::Value {
    let mut json = to_json(scenario, evaluation);
    add_risk(&mut json, &design_risk(scenario, design));
    json
}

/// Loads a design file, or solution `index` of an archive file (with a warning when the
/// archive's values were merged with `--trust`).
pub fn load_design(
    path: &std::path::Path,
    scenario: &Scenario,
    index: Option<usize>,
) -> Result<Design, super::CliError> {
    let text = read_text(path)?;
    let shown = path.display().to_string();
    let design = design_or_solution_from_toml_str(&text, &shown, scenario, index)?;
    super::files::warn_if_trusted(&shown, &text, "the design is evaluated afresh here");
    Ok(design)
}

/// The JSON object of docs/spec.md §7.
pub fn to_json(scenario: &Scenario, e: &Evaluation) -> serde_json::Value {
    let weights = scenario.normalized_weights();
    let baselines: Vec<serde_json::Value> = e
        .baselines
        .iter()
        .enumerate()
        .map(|(b, be)| {
            json!({
                "name": scenario.baselines[b].name,
                "weight": weights[b],
                "feasible": be.feasible(),
                "architecture": be.architecture.name(),
                "communication_cost": be.communication_cost,
                "computation_complexity": be.computation_complexity,
                "worst_ratio": be.worst_ratio,
                "worst_variance": be.worst_variance,
            })
        })
        .collect();
    json!({
        "feasible": e.feasible(),
        "sensor_cost": e.sensor_cost,
        "communication_cost": e.communication_cost,
        "computation_complexity": e.computation_complexity,
        "baselines": baselines,
    })
}

/// Adds the flight-risk keys to the JSON of [`to_json`] (docs/spec.md §7): `at_risk` last at
/// the top, `risk` last in each baseline; every other key and value stays as it is.
pub fn add_risk(json: &mut serde_json::Value, risk: &[Vec<UavRisk>]) {
    if let Some(baselines) = json["baselines"].as_array_mut() {
        for (b, uavs) in baselines.iter_mut().zip(risk) {
            b["risk"] = uavs.iter().map(risk_json).collect();
        }
    }
    json["at_risk"] = risk.iter().any(|b| !b.is_empty()).into();
}

/// One UAV at risk as JSON (1-based UAVs; no link keys when no chain reaches it; the
/// `interaction` object only for a weak interaction link).
fn risk_json(r: &UavRisk) -> serde_json::Value {
    let mut v = json!({"uav": r.uav + 1, "hops": r.chain.len()});
    if let Some(anchor) = r.anchor() {
        let (shortest, longest) = r.link_lengths();
        v["anchor"] = (anchor + 1).into();
        v["shortest_link"] = shortest.into();
        v["longest_link"] = longest.into();
        v["ranges_only"] = r.ranges_only().into();
    }
    v["initial_std"] = r.initial_std.into();
    v["reason"] = r.reason().into();
    if let Some(l) = &r.interaction {
        v["interaction"] = json!({
            "uav": l.other + 1,
            "range": l.range,
            "bearing": l.bearing,
            "time": l.time,
            "length": l.length,
            "relative_std": l.relative_std,
        });
    }
    v
}

/// The readable report.
pub fn report(
    scenario: &Scenario,
    design: &Design,
    e: &Evaluation,
    risk: &[Vec<UavRisk>],
) -> String {
    let mut out = String::new();
    let weights = scenario.normalized_weights();
    let verdict = if e.feasible() {
        "FEASIBLE"
    } else {
        "INFEASIBLE"
    };
    let _ = writeln!(
        out,
        "Design on scenario `{}`: {verdict}",
        name(&scenario.name)
    );
    if let Some(m) = scenario.analysis.margin_note() {
        let _ = writeln!(
            out,
            "  margin                  {m} (every ratio is against {m} x the requirement)"
        );
    }
    let _ = writeln!(out, "  sensor cost             {}", number(e.sensor_cost));
    let _ = writeln!(
        out,
        "  communication cost      {} items/epoch (weighted)",
        fixed(e.communication_cost, 4)
    );
    let _ = writeln!(
        out,
        "  computation complexity  {} (weighted)",
        fixed(e.computation_complexity, 4)
    );
    for (b, (be, t)) in e.baselines.iter().zip(&design.topologies).enumerate() {
        let base = &scenario.baselines[b];
        let st = baseline_structure(scenario, &design.sc, t);
        let _ = writeln!(
            out,
            "\nBaseline {} `{}` (weight {}, {} criterion): {}",
            b + 1,
            name(&base.name),
            fixed(weights[b], 4),
            base.criterion.key(),
            if be.feasible() { "met" } else { "NOT met" }
        );
        let _ = writeln!(out, "  architecture            {}", be.architecture.name());
        let _ = writeln!(out, "  communication cost      {}", be.communication_cost);
        let _ = writeln!(
            out,
            "  computation complexity  {}",
            be.computation_complexity
        );
        filters_report(&mut out, &st);
        let _ = writeln!(out, "  worst ratio (<= 1 meets the requirement):");
        for (i, r) in be.uav_ratio.iter().enumerate() {
            let _ = writeln!(
                out,
                "    UAV {} {:<12} {:>12}  {}",
                i + 1,
                name(&scenario.agents[i].name),
                fixed(*r, 6),
                if r.is_finite() && *r <= 1.0 {
                    "pass"
                } else {
                    "FAIL"
                }
            );
        }
        if let Some(uavs) = risk.get(b).filter(|u| !u.is_empty()) {
            let _ = writeln!(out, "  flight risk (the analysis may trust these too far):");
            for r in uavs {
                let _ = writeln!(out, "    {}", r.reason());
            }
        }
    }
    out
}

/// The filters of one baseline, each with its local and interaction measurements.
fn filters_report(out: &mut String, st: &BaselineStructure) {
    for f in &st.filters {
        let uavs: Vec<String> = f.members().iter().map(|i| (i + 1).to_string()).collect();
        let names = |idx: &[usize]| {
            if idx.is_empty() {
                "none".to_string()
            } else {
                idx.iter()
                    .map(|&k| st.measurements[k].label())
                    .collect::<Vec<_>>()
                    .join(" ")
            }
        };
        let _ = writeln!(
            out,
            "  filter on UAV {} estimates UAV {}",
            f.host + 1,
            uavs.join(", ")
        );
        let _ = writeln!(out, "    local:       {}", names(&f.local));
        let _ = writeln!(out, "    interaction: {}", names(&f.interaction));
    }
}
