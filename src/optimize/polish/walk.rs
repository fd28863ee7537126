//! A thinning walk of the polish: one SC under one host assignment, from every measurement the
//! hardware allows, removing one bit per analysis while each baseline stays feasible.

use super::CHOICE_WINDOW;
use crate::eval::{BaselineEvaluation, Evaluation, baseline_structure};
use crate::model::design::{LAYER_RANGE, missing_hardware};
use crate::model::{Design, Scenario, SensorConfig, Topology};
use rand::Rng;
use rand::seq::SliceRandom;

/// One MT bit: (layer, i, j), 0-based.
type Bit = (usize, usize, usize);

/// A baseline block found feasible, with its result.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub topology: Topology,
    pub result: BaselineEvaluation,
}

/// One thinning walk: an SC, hosts, and the bits still to try.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// Index of its SC in the polish's list.
    pub(super) sc_index: usize,
    sc: SensorConfig,
    /// Per baseline, the current block.
    pub(super) current: Vec<Topology>,
    /// Per baseline: its block with every measurement on was feasible (it is being thinned).
    pub(super) live: Vec<bool>,
    /// Bits not tried yet, in the walk's random order (the tie-break of the greedy choice).
    untried: Vec<Bit>,
    /// The full block has been analysed.
    started: bool,
}

/// What one step of a walk did: whether it took an analysis (a step that changes no fusion
/// needs none), the design analysed with its evaluation when every baseline met its
/// requirement, and the blocks it found feasible (baseline index, block).
#[derive(Debug, Clone)]
pub struct WalkStep {
    pub analysed: bool,
    pub feasible: Option<(Design, Evaluation)>,
    pub found: Vec<(usize, Block)>,
}

/// Per baseline of a design, its result when it meets its requirement
/// ([`crate::eval::Evaluator::feasible_baselines`]).
pub type BaselineResults = Vec<Option<BaselineEvaluation>>;

impl Walk {
    /// A walk of `sc` under `host` in each of `baselines` baselines, drawing its order from
    /// `rng`.
    pub fn new(
        sc_index: usize,
        sc: &SensorConfig,
        host: &[usize],
        baselines: usize,
        rng: &mut impl Rng,
    ) -> Self {
        let n = sc.n();
        let mut t = Topology::empty(n);
        let mut untried = Vec::new();
        for layer in 0..3 {
            for i in 0..n {
                for j in 0..n {
                    if (layer == LAYER_RANGE || i != j)
                        && missing_hardware(sc, layer, i, j).is_none()
                    {
                        t.set_mt(layer, i, j, true);
                        untried.push((layer, i, j));
                    }
                }
            }
        }
        t.host = host.to_vec();
        untried.shuffle(rng);
        Self {
            sc_index,
            sc: sc.clone(),
            current: vec![t; baselines],
            live: vec![true; baselines],
            untried,
            started: false,
        }
    }

    /// No analysis is left: every bit was tried, or no baseline is being thinned.
    pub fn finished(&self) -> bool {
        self.started && (self.untried.is_empty() || !self.live.iter().any(|&l| l))
    }

    fn design(&self, topologies: Vec<Topology>) -> Design {
        Design {
            sc: self.sc.clone(),
            topologies,
        }
    }

    /// The next bit to try (index into `untried`) and the blocks without it: among the first
    /// [`CHOICE_WINDOW`] untried bits, the one whose removal saves the most weighted
    /// communication over the live baselines, then the most computation; the first in the
    /// walk's order among equals. Also whether the removal
    /// changes any fusion (computation unchanged in every live baseline means the same
    /// measurements are fused by the same filters, so the analysis would be the same).
    fn choose(&self, scenario: &Scenario, weights: &[f64]) -> (usize, Vec<Topology>, bool) {
        let costs = |t: &Topology| {
            let st = baseline_structure(scenario, &self.sc, t);
            (st.communication_cost, st.computation_complexity)
        };
        let now: Vec<(u64, u64)> = self.current.iter().map(costs).collect();
        let mut best: Option<(f64, f64, usize, Vec<Topology>, bool)> = None;
        for (k, &(layer, i, j)) in self.untried.iter().enumerate().take(CHOICE_WINDOW) {
            let mut cand = self.current.clone();
            let (mut comm, mut comp, mut changes) = (0.0, 0.0, false);
            for (b, t) in cand.iter_mut().enumerate() {
                if !self.live[b] {
                    continue;
                }
                t.set_mt(layer, i, j, false);
                let (c, p) = costs(t);
                comm += weights[b] * now[b].0.saturating_sub(c) as f64;
                comp += weights[b] * now[b].1.saturating_sub(p) as f64;
                changes |= p != now[b].1;
            }
            if best
                .as_ref()
                .is_none_or(|(bc, bp, ..)| comm > *bc || (comm == *bc && comp > *bp))
            {
                best = Some((comm, comp, k, cand, changes));
            }
        }
        match best {
            Some((_, _, k, cand, changes)) => (k, cand, changes),
            // Not reached: `step` is only called on an unfinished walk, which has a bit left.
            None => (0, self.current.clone(), false),
        }
    }

    /// Takes the walk's next analysis with `analyse`: the full block first, then one bit.
    /// Call only while `!finished()`.
    pub fn step(
        &mut self,
        scenario: &Scenario,
        weights: &[f64],
        analyse: impl FnOnce(&Design) -> BaselineResults,
    ) -> WalkStep {
        let design = if self.started {
            let (k, cand, changes) = self.choose(scenario, weights);
            self.untried.remove(k);
            if !changes {
                // The same fusions: feasibility and costs unchanged, nothing new to record.
                for (b, t) in cand.into_iter().enumerate() {
                    if self.live[b] {
                        self.current[b] = t;
                    }
                }
                return WalkStep {
                    analysed: false,
                    feasible: None,
                    found: Vec::new(),
                };
            }
            self.design(cand)
        } else {
            self.design(self.current.clone())
        };
        let results = analyse(&design);
        let mut found = Vec::new();
        for (b, r) in results.iter().enumerate() {
            if !self.started {
                self.live[b] = r.is_some();
            }
            if let (true, Some(r)) = (self.live[b], r) {
                self.current[b] = design.topologies[b].clone();
                found.push((
                    b,
                    Block {
                        topology: self.current[b].clone(),
                        result: r.clone(),
                    },
                ));
            }
        }
        self.started = true;
        let feasible = results.iter().all(Option::is_some).then(|| {
            let e = Evaluation::from_baselines(
                design.sc.cost(scenario),
                results.into_iter().flatten().collect(),
                weights,
            );
            (design, e)
        });
        WalkStep {
            analysed: true,
            feasible,
            found,
        }
    }
}
