//! The requirement margin (`[analysis] margin`, `run --margin`): the covariance analysis checks
//! every baseline against `margin` times its written requirement, so that a design chosen by
//! the optimizer keeps room to spare in flight (docs/spec.md §4, "Margin"). The Monte Carlo
//! judges flights against the written requirement.

use super::ranges::VARIANCE_RANGE;
use super::types::Scenario;

/// Why a margin cannot be used with a scenario: a sentence naming the rule broken.
pub fn margin_problem(scenario: &Scenario, margin: f64) -> Option<String> {
    if !(margin.is_finite() && margin > 0.0 && margin <= 1.0) {
        return Some(format!(
            "must be a fraction of the requirement above 0 and at most 1, got {margin}"
        ));
    }
    for (b, base) in scenario.baselines.iter().enumerate() {
        if let Some(&r) = base
            .requirement
            .iter()
            .find(|&&r| r * margin < VARIANCE_RANGE.min)
        {
            return Some(format!(
                "{margin} times baseline[{}].requirement ({r}) is below {}, the smallest \
                 requirement the analysis accepts",
                b + 1,
                VARIANCE_RANGE.min
            ));
        }
    }
    None
}

impl Scenario {
    /// Baseline `b`'s requirement as the covariance analysis checks it: the written one times
    /// `analysis.margin` (the written one itself at the default margin 1, bit for bit).
    pub fn analysed_requirement(&self, b: usize) -> [f64; 6] {
        let written = self.baselines[b].requirement;
        let m = self.analysis.margin;
        if m == 1.0 {
            written
        } else {
            written.map(|r| r * m)
        }
    }

    /// The scenario whose written requirements are the analysed ones (margin 1): what the
    /// evaluator checks designs against.
    pub fn analysed(&self) -> Scenario {
        let mut out = self.clone();
        for (b, base) in out.baselines.iter_mut().enumerate() {
            base.requirement = self.analysed_requirement(b);
        }
        out.analysis.margin = 1.0;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_margin_leaves_every_requirement_bit_for_bit() {
        let s = Scenario::paper();
        assert_eq!(s.analysis.margin, 1.0);
        assert_eq!(s.analysed(), s);
    }

    #[test]
    fn a_margin_scales_every_requirement_entry() {
        let mut s = Scenario::paper();
        s.analysis.margin = 0.5;
        for b in 0..s.baselines.len() {
            let want: Vec<f64> = s.baselines[b].requirement.iter().map(|r| r / 2.0).collect();
            assert_eq!(s.analysed_requirement(b).to_vec(), want);
            assert_eq!(s.analysed().baselines[b].requirement.to_vec(), want);
        }
    }

    #[test]
    fn margins_outside_zero_to_one_are_refused() {
        let s = Scenario::paper();
        for m in [0.0, -0.1, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
            assert!(margin_problem(&s, m).is_some(), "{m}");
        }
        for m in [1.0, 0.9, 1e-6] {
            assert_eq!(margin_problem(&s, m), None, "{m}");
        }
        let tiny = margin_problem(&s, 1e-300).unwrap_or_default();
        assert!(tiny.contains("baseline[1].requirement"), "{tiny}");
    }
}
