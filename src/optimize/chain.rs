//! One annealing chain as a plain value: its current design, its energy direction, its own
//! random stream and its counters. Nothing else about a chain lives anywhere else, so a chain
//! can be cloned, compared and serialised (the checkpoint of a run is its chains, the shared
//! archive, the store and the schedule position).
//!
//! The step of a chain ([`Chain::propose`]) reads the shared archive and the temperature and
//! returns what it evaluated and what it offers to the archive; the annealer applies the
//! offers of all chains in chain order, so the result never depends on which thread ran which
//! chain.

use super::Solution;
use super::archive::Archive;
use super::encoding::Encoding;
use super::evaluation::SplitEvaluator;
use super::neighbourhood::neighbour;
use crate::eval::{Evaluation, Evaluator, baseline_structure};
use crate::model::{Design, Neighbourhood, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Counters of a run or of one chain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Every covariance analysis, start-up included.
    pub evaluations: u64,
    /// Candidates of the annealing loop.
    pub candidates: u64,
    /// Candidates found feasible (among those whose covariance was analysed).
    pub feasible: u64,
    /// Accepted candidates (entered the archive, or passed the Metropolis test).
    pub accepted: u64,
    /// Candidates that entered the archive.
    pub insertions: u64,
    /// Candidates whose decoded design equals the current one.
    pub unchanged: u64,
    /// Candidates rejected without a covariance analysis (lazy constraint: the Metropolis
    /// draw rejected them and they could not enter the archive).
    pub skipped: u64,
}

impl Stats {
    /// Feasible candidates / analysed candidates (0 before the first).
    pub fn feasible_rate(&self) -> f64 {
        ratio(self.feasible, self.candidates - self.skipped)
    }

    /// Accepted candidates / candidates (0 before the first).
    pub fn acceptance_rate(&self) -> f64 {
        ratio(self.accepted, self.candidates)
    }

    /// Adds another set of counters.
    pub fn add(&mut self, o: &Stats) {
        self.evaluations += o.evaluations;
        self.candidates += o.candidates;
        self.feasible += o.feasible;
        self.accepted += o.accepted;
        self.insertions += o.insertions;
        self.unchanged += o.unchanged;
        self.skipped += o.skipped;
    }
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

/// Where the Metropolis draw sits in a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepOrder {
    /// The paper's Algorithm 1: evaluate, then draw only for a feasible candidate that does
    /// not enter the archive.
    Paper,
    /// Draw first, for every candidate; then the covariance is analysed only when the outcome
    /// depends on feasibility (the candidate would enter the archive, or the draw accepts it).
    /// With `lazy = false` every candidate is analysed and the outcome is the same.
    DrawFirst { lazy: bool },
}

/// One annealing chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Position among the run's chains (0-based).
    pub index: usize,
    /// Energy factors: the chain's direction times the run's normalisation weights;
    /// E = Σ factor_k · objective_k.
    pub factors: [f64; 3],
    /// The current genome (as proposed, masked genes included).
    pub genome: Vec<u8>,
    /// Its canonical form ([`Encoding::canonical`]).
    pub canonical: Vec<u8>,
    /// Its energy.
    pub energy: f64,
    /// The chain's own random stream.
    pub rng: ChaCha8Rng,
    /// The chain's counters.
    pub stats: Stats,
}

/// What the annealer needs from one chain step.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The analysed candidate (canonical genome and evaluation), for the store: every
    /// analysed candidate in [`StepOrder::Paper`], the feasible ones in
    /// [`StepOrder::DrawFirst`] (which stops the analysis of an infeasible one early).
    pub evaluated: Option<(Vec<u8>, Evaluation)>,
    /// Whether the step's decision needed the analysis (the candidate would enter the
    /// archive or the draw accepts it): the candidates a lazy run analyses, whether or not
    /// this one is lazy.
    pub decisive: bool,
    /// An accepted candidate that was not dominated by the archive: offered to it.
    pub offer: Option<Solution>,
    /// The chain's counters for this step.
    pub stats: Stats,
    /// The step's one question to the archive: these objectives, and whether they would
    /// enter ([`Archive::would_enter`]); `None` when it asked none. Nothing else of the
    /// archive reaches a step.
    pub probe: Option<([f64; 3], bool)>,
}

impl Outcome {
    /// Whether the step comes out the same against `archive` (its probe gets the same
    /// answer), so that a step taken ahead against an older archive can stand.
    pub fn holds_for(&self, archive: &Archive<Solution>) -> bool {
        self.probe
            .is_none_or(|(obj, enter)| archive.would_enter(obj) == enter)
    }
}

/// The covariance analysis as a chain step uses it.
pub trait Analyser {
    /// The full evaluation.
    fn evaluate(&mut self, design: &Design) -> Evaluation;
    /// The full evaluation when the design is feasible, `None` when it is not (exactly
    /// `Some(e)` for `e = evaluate(design)` if `e.feasible()`; may stop early otherwise).
    fn if_feasible(&mut self, design: &Design) -> Option<Evaluation>;
}

impl Analyser for Evaluator {
    fn evaluate(&mut self, design: &Design) -> Evaluation {
        Evaluator::evaluate(self, design)
    }

    fn if_feasible(&mut self, design: &Design) -> Option<Evaluation> {
        self.evaluate_if_feasible(design)
    }
}

impl Analyser for SplitEvaluator {
    fn evaluate(&mut self, design: &Design) -> Evaluation {
        SplitEvaluator::evaluate(self, design)
    }

    fn if_feasible(&mut self, design: &Design) -> Option<Evaluation> {
        Some(SplitEvaluator::evaluate(self, design)).filter(Evaluation::feasible)
    }
}

/// Read-only context of a chain step.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    pub scenario: &'a Scenario,
    pub encoding: &'a Encoding,
    pub weights: &'a [f64],
    pub archive: &'a Archive<Solution>,
    pub temperature: f64,
    pub neighbourhood: Neighbourhood,
    pub order: StepOrder,
}

/// Random stream number `stream` of a run with seed `seed` (stream 0 is `seed_from_u64(seed)`).
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    if stream != 0 {
        r.set_stream(stream);
    }
    r
}

/// The weighted objectives of a design without its covariance analysis: sensor cost, and the
/// weight-averaged communication and computation of the baselines' structures, summed exactly
/// as [`Evaluation::from_baselines`] sums them (so the values are bit-identical).
pub fn cheap_objectives(scenario: &Scenario, weights: &[f64], design: &Design) -> [f64; 3] {
    let structures: Vec<_> = design
        .topologies
        .iter()
        .map(|t| baseline_structure(scenario, &design.sc, t))
        .collect();
    let comm = structures
        .iter()
        .zip(weights)
        .map(|(b, w)| w * b.communication_cost as f64)
        .sum();
    let comp = structures
        .iter()
        .zip(weights)
        .map(|(b, w)| w * b.computation_complexity as f64)
        .sum();
    [design.sc.cost(scenario), comm, comp]
}

/// What a step decided about its candidate.
struct Decision {
    /// The candidate's analysis: `None` when skipped, `Some(None)` when analysed and found
    /// infeasible without its full evaluation.
    analysed: Option<Option<Evaluation>>,
    /// It enters the archive.
    enter: bool,
    /// It becomes the chain's current design.
    accept: bool,
    /// Its energy.
    energy: f64,
    /// The decision needed the analysis ([`Outcome::decisive`]).
    decisive: bool,
}

impl Chain {
    /// Chain `index` with energy `factors` and its own stream `rng`, before it has a current
    /// design ([`Chain::set_current`]).
    pub fn new(index: usize, factors: [f64; 3], rng: ChaCha8Rng) -> Self {
        Self {
            index,
            factors,
            genome: Vec::new(),
            canonical: Vec::new(),
            energy: 0.0,
            rng,
            stats: Stats::default(),
        }
    }

    /// The chain's energy of an objective vector.
    pub fn energy_of(&self, obj: [f64; 3]) -> f64 {
        (0..3).map(|k| self.factors[k] * obj[k]).sum()
    }

    /// Makes `solution` the current design.
    pub fn set_current(&mut self, encoding: &Encoding, genome: Vec<u8>, obj: [f64; 3]) {
        self.canonical = encoding.canonical(&genome);
        self.genome = genome;
        self.energy = self.energy_of(obj);
    }

    /// Whether `other` is in the same state (the counters aside), so that the same steps
    /// follow from both.
    pub fn same_state(&self, other: &Chain) -> bool {
        self.index == other.index
            && self.factors.map(f64::to_bits) == other.factors.map(f64::to_bits)
            && self.genome == other.genome
            && self.canonical == other.canonical
            && self.energy.to_bits() == other.energy.to_bits()
            && self.rng == other.rng
    }

    /// Restarts from a uniformly random member of `archive`, drawn with the chain's own
    /// stream (the rule after every level); nothing when the archive is empty.
    pub fn restart(&mut self, encoding: &Encoding, archive: &Archive<Solution>) {
        let members = archive.members();
        if !members.is_empty() {
            let m = &members[self.rng.random_range(0..members.len())];
            self.set_current(encoding, m.item.genome.clone(), m.objectives);
        }
    }

    /// One candidate: move, decide, analyse the covariance when needed.
    pub fn propose(&mut self, ctx: &StepContext<'_>, analyser: &mut dyn Analyser) -> Outcome {
        let candidate = neighbour(
            ctx.neighbourhood,
            ctx.encoding,
            &self.genome,
            ctx.scenario.optimizer.p_nbhd,
            &mut self.rng,
        );
        let design = ctx.encoding.decode(&candidate);
        let canonical = ctx.encoding.encode(&design);
        let mut st = Stats {
            candidates: 1,
            ..Stats::default()
        };
        if canonical == self.canonical {
            st.unchanged = 1;
        }
        let mut probe = None;
        let mut would_enter = |obj| {
            let enter = ctx.archive.would_enter(obj);
            probe = Some((obj, enter));
            enter
        };
        let decision = self.decide(ctx, analyser, &design, &mut st, &mut would_enter);
        st.evaluations = u64::from(decision.analysed.is_some());
        let evaluation = decision.analysed.flatten();
        let mut offer = None;
        if decision.accept {
            st.accepted = 1;
            if decision.enter
                && let Some(e) = &evaluation
            {
                offer = Some(Solution {
                    genome: candidate.clone(),
                    design,
                    evaluation: e.clone(),
                });
            }
            self.genome = candidate;
            self.canonical = canonical.clone();
            self.energy = decision.energy;
        }
        self.stats.add(&st);
        Outcome {
            evaluated: evaluation.map(|e| (canonical, e)),
            decisive: decision.decisive,
            offer,
            stats: st,
            probe,
        }
    }

    /// The decision on `design` in the step's order ([`StepOrder`]): the analysed candidate,
    /// whether it enters the archive (asked through `would_enter`), whether it is accepted;
    /// its feasibility and skip counted in `st`.
    fn decide(
        &mut self,
        ctx: &StepContext<'_>,
        analyser: &mut dyn Analyser,
        design: &Design,
        st: &mut Stats,
        would_enter: &mut dyn FnMut([f64; 3]) -> bool,
    ) -> Decision {
        match ctx.order {
            StepOrder::Paper => {
                let evaluation = analyser.evaluate(design);
                let obj = evaluation.objectives();
                let e_new = self.energy_of(obj);
                let feasible = evaluation.feasible();
                let enter = feasible && would_enter(obj);
                let accept = enter
                    || (feasible && {
                        let delta: f64 = self.rng.random();
                        delta < (-(e_new - self.energy) / ctx.temperature).exp()
                    });
                st.feasible = u64::from(feasible);
                Decision {
                    analysed: Some(Some(evaluation)),
                    enter,
                    accept,
                    energy: e_new,
                    decisive: true,
                }
            }
            StepOrder::DrawFirst { lazy } => {
                let delta: f64 = self.rng.random();
                let obj = cheap_objectives(ctx.scenario, ctx.weights, design);
                let e_new = self.energy_of(obj);
                let enter = would_enter(obj);
                let wanted = enter || delta < (-(e_new - self.energy) / ctx.temperature).exp();
                if wanted || !lazy {
                    let evaluation = analyser.if_feasible(design);
                    let feasible = evaluation.is_some();
                    st.feasible = u64::from(feasible);
                    Decision {
                        analysed: Some(evaluation),
                        enter: enter && feasible,
                        accept: wanted && feasible,
                        energy: e_new,
                        decisive: wanted,
                    }
                } else {
                    st.skipped = 1;
                    Decision {
                        analysed: None,
                        enter: false,
                        accept: false,
                        energy: e_new,
                        decisive: false,
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;

    #[test]
    fn cheap_objectives_are_the_evaluated_ones_bit_for_bit() {
        let mut rng = stream(11, 0);
        for s in [Scenario::paper(), {
            let mut s = Scenario::paper();
            s.baselines[0].weight = 0.123;
            s.baselines[1].weight = 0.456;
            s
        }] {
            let e = Encoding::new(&s);
            let w = s.normalized_weights();
            let mut ev = Evaluator::new(&s);
            for _ in 0..60 {
                let d = e.decode(&e.random(&mut rng));
                let full = ev.evaluate(&d).objectives();
                let cheap = cheap_objectives(&s, &w, &d);
                assert_eq!(cheap.map(f64::to_bits), full.map(f64::to_bits));
            }
        }
    }

    #[test]
    fn stream_zero_is_the_plain_seed() {
        let mut a = stream(9, 0);
        let mut b = ChaCha8Rng::seed_from_u64(9);
        assert_eq!(a.random::<u64>(), b.random::<u64>());
        let mut c = stream(9, 1);
        assert_ne!(
            c.random::<u64>(),
            ChaCha8Rng::seed_from_u64(9).random::<u64>()
        );
    }
}
