//! The running maxima of ratios and variances over the settle window, one tracker per UAV and
//! baseline.

use crate::eval::{checked_variance, loewner_ratio, worst};
use crate::model::{Baseline, Criterion};
use nalgebra::Matrix6;

/// The running maxima of one UAV's ratio and variances over the settle window.
///
/// Loewner ratios are eigenvalues; most epochs are skipped exactly: with M_j the whitened block
/// of the last epoch computed exactly, lambda_max(M) <= lambda_max(M_j) + g(M - M_j) (Weyl), where
/// g is the Gershgorin bound of the difference. An epoch whose bound is not above the maximum so
/// far cannot change it.
#[derive(Debug, Clone)]
pub(super) struct WindowMax {
    criterion: Criterion,
    inv_sqrt: [f64; 6],
    inv_req: [f64; 6],
    /// The largest ratio so far.
    pub(super) ratio: f64,
    /// The largest of each of the six variances so far.
    pub(super) variance: [f64; 6],
    /// The whitened block of the last epoch whose eigenvalue was computed, and that eigenvalue.
    anchor: Option<([f64; 36], f64)>,
}

impl WindowMax {
    /// No epoch yet, for the requirement of baseline `b`.
    pub(super) fn new(b: &Baseline) -> Self {
        Self {
            criterion: b.criterion,
            inv_sqrt: b.requirement.map(|r| 1.0 / r.sqrt()),
            inv_req: b.requirement.map(|r| 1.0 / r),
            ratio: f64::NEG_INFINITY,
            variance: [f64::NEG_INFINITY; 6],
            anchor: None,
        }
    }

    /// Whether the maximum so far fails the requirement (or is not a number).
    pub(super) fn fails(&self) -> bool {
        self.ratio.is_nan() || self.ratio > 1.0
    }

    /// Whether the maximum so far and `1 + slack` times it give the same pass or fail.
    pub(super) fn decided_within(&self, slack: f64) -> bool {
        self.ratio.is_finite() && (self.ratio > 1.0 || self.ratio * (1.0 + slack) <= 1.0)
    }

    /// Adds the block of member `slot` of a dim x dim covariance.
    #[inline(always)]
    pub(super) fn add(&mut self, p: &[f64], dim: usize, slot: usize) {
        let base = 6 * slot;
        for d in 0..6 {
            self.variance[d] = worst(self.variance[d], p[(base + d) * dim + base + d]);
        }
        if self.criterion == Criterion::Diagonal {
            for d in 0..6 {
                let v = checked_variance(p[(base + d) * dim + base + d]);
                self.ratio = worst(self.ratio, v * self.inv_req[d]);
            }
            return;
        }
        let mut m = [0.0; 36];
        for r in 0..6 {
            for c in 0..6 {
                m[6 * r + c] = p[(base + r) * dim + base + c] * self.inv_sqrt[r] * self.inv_sqrt[c];
            }
        }
        if m.iter().any(|x| !x.is_finite()) || (0..6).any(|d| m[7 * d] < 0.0) {
            // NaN, infinite or a negative variance: no bound holds; the ratio becomes NaN or
            // +inf for good.
            self.ratio = worst(self.ratio, loewner_ratio(&Matrix6::from_row_slice(&m)));
            self.anchor = None;
            return;
        }
        if let Some((anchor, lambda)) = &self.anchor {
            let mut g = f64::NEG_INFINITY;
            for r in 0..6 {
                let mut row = m[6 * r + r] - anchor[6 * r + r];
                for c in 0..6 {
                    if c != r {
                        row += (m[6 * r + c] - anchor[6 * r + c]).abs();
                    }
                }
                g = g.max(row);
            }
            if lambda + g <= self.ratio {
                return;
            }
        }
        let lambda = loewner_ratio(&Matrix6::from_row_slice(&m));
        self.ratio = worst(self.ratio, lambda);
        self.anchor = Some((m, lambda));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;

    #[test]
    fn a_bound_decides_only_ratios_clear_of_the_requirement_by_its_slack() {
        let mut t = WindowMax::new(&Scenario::paper().baselines[0]);
        for (ratio, decided) in [
            (0.5, true),
            (1.0, false),
            (1.0 - 1e-11, false),
            (1.0 + 1e-12, true),
            (2.0, true),
            (f64::NAN, false),
            (f64::INFINITY, false),
        ] {
            t.ratio = ratio;
            assert_eq!(t.decided_within(1e-10), decided, "ratio {ratio}");
        }
    }
}
