//! Whether a run's front was still improving when it ended
//! (docs/model.md#convergence-verdict). Two pieces of evidence:
//! - the *gain*: the archive's hypervolume is recorded at the end of every temperature level
//!   (or generation), and the gain is what the last [`WINDOW`] of the levels run added, the
//!   topology polish after the last level included, relative to the final hypervolume;
//! - the *work*: the analyses the run did per gene of its genome.
//!
//! A run is "converged" when its gain is below [`CONVERGED_GAIN`] and it did at least
//! [`MIN_ANALYSES_PER_GENE`] analyses per gene: in every calibration run with less work, a
//! 16x run of the same seed found more than 2 % more hypervolume, however flat its own last
//! levels were (docs/performance.md#convergence-verdict).

use serde::{Deserialize, Serialize};

/// The share of the levels run over which the gain is judged.
pub const WINDOW: f64 = 0.25;

/// The largest gain over the window, relative to the final hypervolume, of a converged run
/// (calibrated against 16x runs of the same seed: docs/performance.md#convergence-verdict).
pub const CONVERGED_GAIN: f64 = 0.05;

/// The fewest analyses per gene of the genome of a converged run (the paper scenario's
/// default run does about 248).
pub const MIN_ANALYSES_PER_GENE: f64 = 200.0;

/// The hypervolume at the end of levels, as a run records them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HypervolumeCurve {
    /// `(level, hypervolume)` in increasing level order.
    pub points: Vec<(usize, f64)>,
}

/// What the curve says of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// The front gained `gain` (relative) over the last levels, less than
    /// [`CONVERGED_GAIN`], after `per_gene` analyses per gene, at least
    /// [`MIN_ANALYSES_PER_GENE`].
    Converged { gain: f64, per_gene: f64 },
    /// The gain was too large or the work too small: the front was probably still growing.
    Improving { gain: f64, per_gene: f64 },
    /// Too few levels were recorded to judge (a run stopped during its start-up, or a
    /// schedule of fewer than 4 levels).
    Unknown,
}

impl HypervolumeCurve {
    /// Records the hypervolume `hv` after level `level` (a level already recorded is kept).
    pub fn record(&mut self, level: usize, hv: impl FnOnce() -> f64) {
        if self.points.last().is_none_or(|&(l, _)| level > l) {
            self.points.push((level, hv()));
        }
    }

    /// The verdict on a run whose final hypervolume is `last` after `per_gene` analyses per
    /// gene of its genome.
    pub fn verdict(&self, last: f64, per_gene: f64) -> Verdict {
        let Some(&(level, _)) = self.points.last() else {
            return Verdict::Unknown;
        };
        let back = (WINDOW * level as f64).ceil() as usize;
        if level < 4 || last.is_nan() || last <= 0.0 {
            return Verdict::Unknown;
        }
        let start = level - back;
        let Some(&(_, at)) = self.points.iter().rev().find(|&&(l, _)| l <= start) else {
            return Verdict::Unknown;
        };
        let gain = ((last - at) / last).max(0.0);
        if gain < CONVERGED_GAIN && per_gene >= MIN_ANALYSES_PER_GENE {
            Verdict::Converged { gain, per_gene }
        } else {
            Verdict::Improving { gain, per_gene }
        }
    }
}

impl Verdict {
    /// `converged`, `improving` or `unknown`.
    pub fn key(&self) -> &'static str {
        match self {
            Self::Converged { .. } => "converged",
            Self::Improving { .. } => "improving",
            Self::Unknown => "unknown",
        }
    }

    /// The relative gain over the window, when judged.
    pub fn gain(&self) -> Option<f64> {
        match self {
            Self::Converged { gain, .. } | Self::Improving { gain, .. } => Some(*gain),
            Self::Unknown => None,
        }
    }

    /// The analyses per gene of the genome, when judged.
    pub fn per_gene(&self) -> Option<f64> {
        match self {
            Self::Converged { per_gene, .. } | Self::Improving { per_gene, .. } => Some(*per_gene),
            Self::Unknown => None,
        }
    }

    /// One sentence for the user: the verdict, its evidence and, unless converged, what to do.
    pub fn sentence(&self) -> String {
        let pct = |g: f64| format!("{:.2} %", 100.0 * g);
        let advice = "run again with `--effort thorough`, or merge runs of more seeds \
             (`coopnav merge`)";
        match *self {
            Self::Converged { gain, per_gene } => format!(
                "converged: the last quarter of the run added {} to the hypervolume, after \
                 {per_gene:.0} analyses per gene",
                pct(gain)
            ),
            Self::Improving { gain, .. } if gain >= CONVERGED_GAIN => format!(
                "not converged: the last quarter of the run added {} to the hypervolume, so \
                 the front was still growing; {advice}",
                pct(gain)
            ),
            Self::Improving { per_gene, .. } => format!(
                "not converged: {per_gene:.0} analyses per gene are fewer than the \
                 {MIN_ANALYSES_PER_GENE:.0} after which runs stopped finding more; {advice}"
            ),
            Self::Unknown => "convergence not judged: the run ended before a quarter of its \
                 levels could be compared; run the whole schedule"
                .to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(points: &[(usize, f64)]) -> HypervolumeCurve {
        HypervolumeCurve {
            points: points.to_vec(),
        }
    }

    #[test]
    fn a_flat_last_quarter_is_converged_and_a_rising_one_is_not() {
        // 100 levels: the window starts after level 75; the polish took 98 to 100.
        let enough = MIN_ANALYSES_PER_GENE;
        let below = 100.0 - 100.0 * CONVERGED_GAIN;
        let flat = curve(&[(10, 50.0), (75, below + 0.01), (100, 98.0)]);
        let v = flat.verdict(100.0, enough);
        assert_eq!(v.key(), "converged");
        assert_eq!(v.per_gene(), Some(enough));
        assert!(
            v.sentence().contains("200 analyses per gene"),
            "{}",
            v.sentence()
        );
        let rising = curve(&[(10, 50.0), (75, below), (100, 98.0)]);
        let v = rising.verdict(100.0, enough);
        assert_eq!(v.key(), "improving");
        assert!((v.gain().unwrap_or(0.0) - CONVERGED_GAIN).abs() < 1e-12);
        assert!(v.sentence().contains("still growing"), "{}", v.sentence());
    }

    #[test]
    fn a_flat_run_with_too_little_work_is_not_converged() {
        let flat = curve(&[(10, 50.0), (75, 100.0), (100, 100.0)]);
        let v = flat.verdict(100.0, MIN_ANALYSES_PER_GENE - 0.5);
        assert_eq!(v.key(), "improving");
        assert_eq!(v.gain(), Some(0.0));
        let text = v.sentence();
        assert!(text.contains("fewer than the 200"), "{text}");
        assert!(text.contains("--effort thorough"), "{text}");
    }

    #[test]
    fn the_window_starts_at_the_last_level_recorded_before_it() {
        // Level 70 is the last one at or before level 75: its 90 is the window's start.
        let c = curve(&[(70, 90.0), (80, 100.0), (100, 100.0)]);
        assert!((c.verdict(100.0, 1e9).gain().unwrap_or(0.0) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_run_without_levels_before_the_window_is_not_judged() {
        assert_eq!(
            curve(&[(80, 1.0), (100, 1.0)]).verdict(1.0, 1e9),
            Verdict::Unknown
        );
        assert_eq!(
            curve(&[(1, 1.0), (3, 1.0)]).verdict(1.0, 1e9),
            Verdict::Unknown
        );
        assert_eq!(
            curve(&[(1, 0.0), (100, 0.0)]).verdict(0.0, 1e9),
            Verdict::Unknown
        );
        assert_eq!(curve(&[]).verdict(1.0, 1e9), Verdict::Unknown);
    }

    #[test]
    fn a_level_is_recorded_once() {
        let mut c = HypervolumeCurve::default();
        c.record(3, || 1.0);
        c.record(3, || 2.0);
        c.record(2, || 3.0);
        assert_eq!(c.points, vec![(3, 1.0)]);
    }
}
