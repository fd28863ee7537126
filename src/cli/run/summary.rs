//! What `coopnav run` prints at the end: the summary as text or as JSON.

use super::progress::search_label;
use crate::eval::Architecture;
use crate::model::Effort;
use crate::model::fingerprint::fingerprint;
use crate::model::text::fixed;
use crate::model::{Algorithm, Neighbourhood, Scenario};
use crate::optimize::convergence::{CONVERGED_GAIN, MIN_ANALYSES_PER_GENE, Verdict, WINDOW};
use crate::optimize::{Annealer, Solution};
use serde_json::json;
use std::fmt::Write as _;
use std::time::Duration;

/// What the summary shows.
pub(super) struct Summary<'a> {
    pub(super) scenario: &'a Scenario,
    pub(super) annealer: &'a Annealer,
    /// The archive, in objective order.
    pub(super) members: &'a [&'a Solution],
    pub(super) seed: u64,
    pub(super) neighbourhood: Neighbourhood,
    pub(super) elapsed: Duration,
    pub(super) reference: [f64; 3],
    pub(super) hypervolume: f64,
    pub(super) complete: bool,
    pub(super) effort: Effort,
    /// The scenario file's own `inner_iterations`.
    pub(super) file_inner: usize,
    pub(super) verdict: Verdict,
    /// The limit that ended the annealing early, if one did.
    pub(super) stopped_by: Option<&'static str>,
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

    /// The candidates per level the run tried.
    fn inner(&self) -> usize {
        self.scenario.optimizer.inner_iterations
    }

    /// Whether the same command gives the same archive (a time limit depends on the machine).
    fn deterministic(&self) -> bool {
        self.stopped_by != Some("time limit")
    }

    /// The effort's line: its name, the candidates per level, its multiple of the schedule,
    /// and the limit that cut it.
    fn effort_line(&self) -> String {
        let mut line = format!(
            "  effort {}: {} candidates per level ({}x the scenario's schedule of {})",
            self.effort.key(),
            self.inner(),
            fixed(self.inner() as f64 / self.file_inner.max(1) as f64, 2),
            self.file_inner
        );
        match self.stopped_by {
            Some("time limit") => line.push_str(
                "; ended by --time-limit: the archive depends on the machine's speed and load \
                 (not deterministic)",
            ),
            Some(_) => line.push_str("; ended by --max-evaluations at a level's end"),
            None => {}
        }
        line
    }

    /// The JSON summary (`out`: the archive file written, if any).
    pub(super) fn json(&self, out: Option<&std::path::Path>) -> serde_json::Value {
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
            "complete": self.complete,
            "fingerprint": fingerprint(self.scenario),
            "archive_size": self.members.len(),
            "evaluations": s.evaluations,
            "candidates": s.candidates,
            "elapsed_s": secs,
            "evaluations_per_s": s.evaluations as f64 / secs.max(1e-9),
            "hypervolume": self.hypervolume,
            "reference_point": self.reference,
            "algorithm": self.annealer.algorithm().key(),
            "population": (self.annealer.algorithm() == Algorithm::Nsga2)
                .then(|| self.scenario.optimizer.population.max(2)),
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
            "effort": self.effort.key(),
            "inner_iterations": self.inner(),
            "schedule_inner_iterations": self.file_inner,
            "stopped_by": self.stopped_by,
            "deterministic": self.deterministic(),
            "convergence": {
                "verdict": self.verdict.key(),
                "converged": matches!(self.verdict, Verdict::Converged { .. }),
                "gain": self.verdict.gain(),
                "window": WINDOW,
                "threshold": CONVERGED_GAIN,
                "analyses_per_gene": self.verdict.per_gene(),
                "min_analyses_per_gene": MIN_ANALYSES_PER_GENE,
                "advice": self.verdict.sentence(),
            },
            "out": out.map(|p| p.display().to_string()),
        })
    }

    /// The readable summary: the run, then one row per solution and the classes.
    pub(super) fn text(&self) -> String {
        let s = self.annealer.stats();
        let secs = self.elapsed.as_secs_f64();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Scenario `{}`, seed {}, {} neighbourhood, {} on {} threads",
            self.scenario.name,
            self.seed,
            self.neighbourhood.key(),
            search_label(self.annealer),
            self.annealer.threads()
        );
        let _ = writeln!(
            out,
            "  {} evaluations ({} candidates, {} rejected without covariance) in {} s \
             ({}/s); feasible {}%, accepted {}%",
            s.evaluations,
            s.candidates,
            s.skipped,
            fixed(secs, 2),
            fixed(s.evaluations as f64 / secs.max(1e-9), 0),
            fixed(100.0 * s.feasible_rate(), 1),
            fixed(100.0 * s.acceptance_rate(), 1)
        );
        let rp = self.reference;
        let _ = writeln!(
            out,
            "  {} Pareto solutions; hypervolume {:.6e} (reference point {}, {}, {})",
            self.members.len(),
            self.hypervolume,
            fixed(rp[0], 1),
            fixed(rp[1], 2),
            fixed(rp[2], 1)
        );
        let _ = writeln!(out, "{}", self.effort_line());
        let _ = writeln!(out, "  {}", self.verdict.sentence());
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
                "  {:>3}  {:>10}  {:>8}  {:>10}  {}",
                k + 1,
                fixed(e.sensor_cost, 1),
                fixed(e.communication_cost, 2),
                fixed(e.computation_complexity, 1),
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
