//! Lean fusion topologies of the richest sensor configuration, where the *lean descents*
//! start (docs/model.md#lean-descents).
//!
//! The cost descents test an SC under one filter on UAV 1, the fusion topology that meets a
//! requirement with the least hardware, so their ends are the cheapest SCs, whose designs
//! all carry large filters. The front's other end, little computation, needs small filters,
//! and small filters need richer SCs: designs no cheap SC reaches. A lean descent tests SCs
//! under one *lean* host assignment per baseline instead, the one with the least computation
//! that the richest SC meets. Under fixed hosts, more measurements never make a covariance
//! larger, so the closure the descents rely on still holds, and their ends are the cheapest
//! SCs that can carry small filters.
//!
//! The candidates are the host assignments where every host estimates itself (every UAV its
//! own host, then the other groupings), ordered per baseline by the computation of the
//! richest SC's completion (a structure count, no analysis), up to N = 5, where all of them
//! can be listed. Each analysis tries, in every baseline not yet decided, its next
//! candidate; a baseline is decided at its first feasible one.

use super::polish::{every_host_assignment, is_grouping};
use crate::eval::structure::baseline_structure;
use crate::eval::{BaselineEvaluation, Evaluation};
use crate::model::{Design, Scenario};

/// Analyses the search may do at most.
pub const LEAN_ANALYSES: usize = 16;
/// The search runs up to this N, where every grouping is a candidate (191 at N = 5). Beyond,
/// the groupings are too many to try in a few analyses, and a sample of them did harm
/// (docs/model.md#lean-descents).
pub const LEAN_UP_TO: usize = 5;

/// The candidate host assignments of `n` UAVs (at most [`LEAN_UP_TO`]): every grouping, every
/// UAV its own host first, then in index order, but not one filter for all (the descents'
/// own test).
fn candidates(n: usize) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = vec![(0..n).collect()];
    for h in every_host_assignment(n) {
        let single = h.iter().all(|&x| x == h[0]);
        if is_grouping(&h) && !single && !out.contains(&h) {
            out.push(h);
        }
    }
    out
}

/// The richest design with baseline `b` hosted by `hosts[b]`.
fn with_hosts(scenario: &Scenario, hosts: &[Vec<usize>]) -> Design {
    let mut d = Design::richest(scenario);
    for (t, h) in d.topologies.iter_mut().zip(hosts) {
        t.host.clone_from(h);
    }
    d
}

/// What the search found: every design analysed with its evaluation (in order), and the
/// lean design when some baseline has a feasible candidate (the richest SC, every
/// measurement on, each baseline under its lean hosts or, where none is feasible, one
/// filter on UAV 1) with its exact evaluation, composed from the baselines' own results.
#[derive(Debug, Clone)]
pub struct LeanSearch {
    pub analysed: Vec<(Design, Evaluation)>,
    pub lean: Option<(Design, Evaluation)>,
}

/// Searches the lean host assignments of the richest SC, whose evaluation under one filter
/// on UAV 1 in every baseline is `richest` (feasible: the run checked it), analysing with
/// `evaluate`, at most [`LEAN_ANALYSES`] analyses; nothing beyond N = [`LEAN_UP_TO`].
pub fn search(
    scenario: &Scenario,
    richest: &Evaluation,
    mut evaluate: impl FnMut(&Design) -> Evaluation,
) -> LeanSearch {
    let n = scenario.n();
    let nb = scenario.baselines.len();
    let top = Design::richest(scenario);
    let all = if n <= LEAN_UP_TO {
        candidates(n)
    } else {
        Vec::new()
    };
    // Per baseline: the candidates with less computation than one filter, least first.
    let queues: Vec<Vec<Vec<usize>>> = (0..nb)
        .map(|b| {
            let count = |h: &[usize]| {
                let mut t = top.topologies[b].clone();
                t.host = h.to_vec();
                baseline_structure(scenario, &top.sc, &t).computation_complexity
            };
            let central = count(&top.topologies[b].host);
            let mut q: Vec<(u64, Vec<usize>)> = all
                .iter()
                .map(|h| (count(h), h.clone()))
                .filter(|(c, _)| *c < central)
                .collect();
            q.sort_by_key(|(c, _)| *c);
            q.into_iter().map(|(_, h)| h).collect()
        })
        .collect();
    let mut next = vec![0usize; nb];
    let mut found: Vec<Option<(Vec<usize>, BaselineEvaluation)>> = vec![None; nb];
    let mut analysed = Vec::new();
    while analysed.len() < LEAN_ANALYSES {
        let open: Vec<usize> = (0..nb)
            .filter(|&b| found[b].is_none() && next[b] < queues[b].len())
            .collect();
        if open.is_empty() {
            break;
        }
        let hosts: Vec<Vec<usize>> = (0..nb)
            .map(|b| match &found[b] {
                Some((h, _)) => h.clone(),
                None => queues[b]
                    .get(next[b])
                    .cloned()
                    .unwrap_or_else(|| top.topologies[b].host.clone()),
            })
            .collect();
        let design = with_hosts(scenario, &hosts);
        let evaluation = evaluate(&design);
        for &b in &open {
            next[b] += 1;
            if let Some(r) = evaluation.baselines.get(b).filter(|r| r.feasible()) {
                found[b] = Some((hosts[b].clone(), r.clone()));
            }
        }
        analysed.push((design, evaluation));
    }
    let lean = found.iter().any(Option::is_some).then(|| {
        let hosts: Vec<Vec<usize>> = (0..nb)
            .map(|b| match &found[b] {
                Some((h, _)) => h.clone(),
                None => top.topologies[b].host.clone(),
            })
            .collect();
        let results: Vec<BaselineEvaluation> = (0..nb)
            .map(|b| match &found[b] {
                Some((_, r)) => r.clone(),
                None => richest.baselines[b].clone(),
            })
            .collect();
        let weights = scenario.normalized_weights();
        let e = Evaluation::from_baselines(top.sc.cost(scenario), results, &weights);
        (with_hosts(scenario, &hosts), e)
    });
    LeanSearch { analysed, lean }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;

    fn scenario(text: &str, name: &str) -> Scenario {
        Scenario::from_toml_str(text, name).expect("the shipped scenario parses")
    }

    /// The candidates are groupings, each once, every UAV its own host first, never one
    /// filter for all, and all of them: the groupings of N UAVs less the N single hosts.
    /// Counted by hand from the set partitions, a block of k UAVs having k choices of host:
    /// N = 2: 2 + 1 = 3; N = 3: 3 + 3 x 2 + 1 = 10; N = 4: 4 + 4 x 3 + 3 x 4 + 6 x 2 + 1 = 41.
    #[test]
    fn candidates_are_every_grouping_but_one_filter() {
        for (n, count) in [(2, 1), (3, 7), (4, 37)] {
            let c = candidates(n);
            assert_eq!(c.len(), count, "N = {n}");
            assert_eq!(c[0], (0..n).collect::<Vec<_>>());
            for (k, h) in c.iter().enumerate() {
                assert!(is_grouping(h), "{h:?}");
                assert!(h.iter().any(|&x| x != h[0]), "one filter: {h:?}");
                assert!(!c[..k].contains(h), "{h:?} twice");
            }
        }
    }

    /// Beyond N = 5 the search analyses nothing and finds nothing.
    #[test]
    fn no_search_beyond_five_uavs() {
        let s = scenario(
            include_str!("../../scenarios/relay-6uav.toml"),
            "relay-6uav",
        );
        let richest = Evaluator::new(&s).evaluate(&Design::richest(&s));
        let found = search(&s, &richest, |_| panic!("no analysis beyond N = 5"));
        assert!(found.analysed.is_empty() && found.lean.is_none());
    }

    /// Against a brute force over every candidate: each baseline's lean hosts are a feasible
    /// candidate of the least computation among the feasible ones (or none is feasible and
    /// the baseline keeps one filter on UAV 1), and the composed evaluation is exactly what
    /// the evaluator gives for the lean design.
    #[test]
    fn the_lean_hosts_are_the_feasible_candidates_of_least_computation() {
        let cases = [
            scenario(
                include_str!("../../scenarios/paper-3uav.toml"),
                "paper-3uav",
            ),
            scenario(
                include_str!("../../scenarios/square-4uav.toml"),
                "square-4uav",
            ),
        ];
        for s in &cases {
            let mut ev = Evaluator::new(s);
            let top = Design::richest(s);
            let richest = ev.evaluate(&top);
            let found = search(s, &richest, |d| ev.evaluate(d));
            assert!(found.analysed.len() <= LEAN_ANALYSES);
            let mut brute = Evaluator::new(s);
            let all = candidates(s.n());
            let (design, evaluation) = found.lean.clone().expect("a lean design");
            assert_eq!(brute.evaluate(&design), evaluation, "{}", s.name);
            for (b, t) in design.topologies.iter().enumerate() {
                let computation = |h: &[usize]| {
                    let mut x = top.topologies[b].clone();
                    x.host = h.to_vec();
                    baseline_structure(s, &top.sc, &x).computation_complexity
                };
                let least = all
                    .iter()
                    .filter(|h| computation(h) < computation(&top.topologies[b].host))
                    .filter(|h| {
                        brute
                            .evaluate(&with_hosts(s, &vec![h.to_vec(); s.baselines.len()]))
                            .baselines[b]
                            .feasible()
                    })
                    .map(|h| computation(h))
                    .min();
                match least {
                    Some(c) => assert_eq!(computation(&t.host), c, "{} baseline {b}", s.name),
                    None => assert_eq!(t.host, top.topologies[b].host, "{} baseline {b}", s.name),
                }
            }
        }
    }
}
