//! Whether a run's front was still improving when it ended
//! (docs/model.md#convergence-verdict): the archive's hypervolume is recorded at the end of
//! every temperature level (or generation), and the verdict takes what the last [`WINDOW`] of
//! the levels run added, the topology polish after the last level included, relative to the
//! final hypervolume. A front that gained less than [`CONVERGED_GAIN`] over that window is
//! "converged". The polish counts: a run whose polish still adds much ended its annealing far
//! from the front (docs/performance.md#convergence-verdict).

use serde::{Deserialize, Serialize};

/// The share of the levels run over which the gain is judged.
pub const WINDOW: f64 = 0.25;

/// The largest gain over the window, relative to the final hypervolume, of a converged run
/// (calibrated against 16x runs of the same seed: docs/performance.md#convergence-verdict).
pub const CONVERGED_GAIN: f64 = 0.05;

/// The hypervolume at the end of levels, as a run records them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HypervolumeCurve {
    /// `(level, hypervolume)` in increasing level order.
    pub points: Vec<(usize, f64)>,
}

/// What the curve says of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// The front gained `gain` (relative) over the last levels: less than [`CONVERGED_GAIN`].
    Converged { gain: f64 },
    /// The front gained `gain` over the last levels: it was still improving.
    Improving { gain: f64 },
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

    /// The verdict on a run whose final hypervolume is `last`.
    pub fn verdict(&self, last: f64) -> Verdict {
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
        if gain < CONVERGED_GAIN {
            Verdict::Converged { gain }
        } else {
            Verdict::Improving { gain }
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
            Self::Converged { gain } | Self::Improving { gain } => Some(*gain),
            Self::Unknown => None,
        }
    }

    /// One sentence for the user: the verdict, its evidence and, unless converged, what to do.
    pub fn sentence(&self) -> String {
        let pct = |g: f64| format!("{:.2} %", 100.0 * g);
        match self {
            Self::Converged { gain } => format!(
                "converged: the last quarter of the run added {} to the hypervolume",
                pct(*gain)
            ),
            Self::Improving { gain } => format!(
                "not converged: the last quarter of the run added {} to the \
                 hypervolume, so the front was still growing; run again with `--effort thorough`, or merge \
                 runs of more seeds (`coopnav merge`)",
                pct(*gain)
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
        let flat = curve(&[(10, 50.0), (75, 96.0), (100, 98.0)]);
        assert_eq!(flat.verdict(100.0).key(), "converged");
        let rising = curve(&[(10, 50.0), (75, 93.0), (100, 98.0)]);
        let v = rising.verdict(100.0);
        assert_eq!(v.key(), "improving");
        assert!((v.gain().unwrap_or(0.0) - 0.07).abs() < 1e-12);
    }

    #[test]
    fn the_window_starts_at_the_last_level_recorded_before_it() {
        // Level 70 is the last one at or before level 75: its 90 is the window's start.
        let c = curve(&[(70, 90.0), (80, 100.0), (100, 100.0)]);
        assert!((c.verdict(100.0).gain().unwrap_or(0.0) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_run_without_levels_before_the_window_is_not_judged() {
        assert_eq!(
            curve(&[(80, 1.0), (100, 1.0)]).verdict(1.0),
            Verdict::Unknown
        );
        assert_eq!(curve(&[(1, 1.0), (3, 1.0)]).verdict(1.0), Verdict::Unknown);
        assert_eq!(
            curve(&[(1, 0.0), (100, 0.0)]).verdict(0.0),
            Verdict::Unknown
        );
        assert_eq!(curve(&[]).verdict(1.0), Verdict::Unknown);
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
