//! Evaluation for the annealer: one [`Evaluator`] per baseline, the baselines of a design
//! analysed in parallel (rayon). Each baseline's analysis depends only on the SC and that
//! baseline's topology, so the result is exactly [`Evaluator::evaluate`]'s (a test checks it);
//! only the wall time changes.

use crate::eval::{BaselineEvaluation, CancelFlag, Evaluation, Evaluator};
use crate::model::{Design, Scenario};
use rayon::prelude::*;

/// Per-baseline evaluators of one scenario.
#[derive(Debug)]
pub struct SplitEvaluator {
    scenario: Scenario,
    weights: Vec<f64>,
    parts: Vec<Evaluator>,
}

impl SplitEvaluator {
    /// Evaluators for every baseline of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let parts = scenario
            .baselines
            .iter()
            .map(|b| {
                let mut one = scenario.clone();
                one.baselines = vec![b.clone()];
                Evaluator::new(&one)
            })
            .collect();
        Self {
            scenario: scenario.clone(),
            weights: scenario.normalized_weights(),
            parts,
        }
    }

    /// Sets the flag that cancels the analyses ([`Evaluator::set_cancel`]).
    pub fn set_cancel(&mut self, flag: Option<CancelFlag>) {
        for e in &mut self.parts {
            e.set_cancel(flag.clone());
        }
    }

    /// The scenario evaluated.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Evaluates a design (docs/spec.md §4 and §5), baselines in parallel.
    pub fn evaluate(&mut self, design: &Design) -> Evaluation {
        let sc = &design.sc;
        let baselines: Vec<BaselineEvaluation> = self
            .parts
            .par_iter_mut()
            .zip(design.topologies.par_iter())
            .filter_map(|(ev, t)| {
                let one = Design {
                    sc: sc.clone(),
                    topologies: vec![t.clone()],
                };
                ev.evaluate(&one).baselines.into_iter().next()
            })
            .collect();
        Evaluation::from_baselines(sc.cost(&self.scenario), baselines, &self.weights)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Encoding;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn split_evaluation_equals_the_evaluator() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut split = SplitEvaluator::new(&s);
        let mut whole = Evaluator::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..40 {
            let d = e.decode(&e.random(&mut rng));
            assert_eq!(split.evaluate(&d), whole.evaluate(&d));
        }
        let r = Design::richest(&s);
        assert_eq!(split.evaluate(&r), whole.evaluate(&r));
    }
}
