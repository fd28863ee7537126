//! Confidence intervals of the simulated figures: a BCa bootstrap over whole runs, and
//! the verdict they give on a requirement.
//!
//! The epochs of one run are strongly correlated (the same filter, a few independent error
//! samples per window), the runs are independent. So the unit that is resampled is the run:
//! a replicate draws as many runs as were flown, with replacement, and recomputes the statistic
//! from the per-run summaries of those runs ([`RunSummary`]: the run's window-mean e e^T and
//! NEES of every UAV). The interval is the 2.5 % and 97.5 % percentile of [`REPLICATES`]
//! replicates, adjusted by BCa (bias-corrected and accelerated, Efron 1987): the percentiles
//! α1, α2 become Φ(z0 + (z0 + z_α) / (1 − a (z0 + z_α))), where z0 = Φ⁻¹(share of replicates
//! below θ̂) corrects the median bias of θ̂ (the worst of several noisy ratios is biased
//! upward, docs/validation.md finding 4) and the acceleration a (from the jackknife over runs)
//! its skewness. The worst of several ratios gets the simultaneous interval of
//! [`Interval::of_largest`]. The bias-corrected estimate is 2 θ̂ − mean(θ*), the bootstrap
//! estimate of the bias (mean(θ*) − θ̂) taken off θ̂. Every replicate has its own ChaCha8
//! generator seeded from (seed, baseline, replicate), so an interval is the same whatever the
//! number of threads.

use super::stats::{normal_cdf, normal_quantile};
use nalgebra::Matrix6;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

/// Bootstrap replicates per interval: with B = 999 the α-percentile is the ((B + 1) α)-th
/// smallest replicate (no interpolation), e.g. the 25th and the 975th for 2.5 % and 97.5 %.
pub const REPLICATES: usize = 999;

/// What one run of one baseline leaves for the intervals: per UAV the window mean of
/// e e^T and of the NEES.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Per UAV: (1 / E) sum over window epochs of e e^T.
    pub moments: Vec<Matrix6<f64>>,
    /// Per UAV: the window mean of the NEES.
    pub nees: Vec<f64>,
}

/// A 95 % BCa bootstrap interval of a simulated figure and its bias-corrected estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// The BCa-adjusted 2.5 % percentile of the bootstrap replicates.
    pub lower: f64,
    /// The BCa-adjusted 97.5 % percentile.
    pub upper: f64,
    /// 2 θ̂ − mean(θ*): the point estimate less its bootstrap bias.
    pub bias_corrected: f64,
    /// The standard deviation of the bootstrap replicates (the standard error of θ̂).
    pub std_error: f64,
}

impl Interval {
    /// No interval (no runs): every bound NaN.
    pub const NONE: Interval = Interval {
        lower: f64::NAN,
        upper: f64::NAN,
        bias_corrected: f64::NAN,
        std_error: f64::NAN,
    };

    /// The BCa interval of the estimate `estimate` from its bootstrap `replicates` and the
    /// acceleration `acceleration` (see [`acceleration`]).
    pub fn from_replicates(estimate: f64, replicates: &[f64], acceleration: f64) -> Interval {
        if replicates.is_empty() {
            return Interval::NONE;
        }
        let mut sorted = replicates.to_vec();
        sorted.sort_by(f64::total_cmp);
        let b = sorted.len();
        // Bias correction z0: the normal quantile of the share of replicates below the
        // estimate (ties count half), kept off 0 and 1 so that z0 stays finite.
        let below = sorted.iter().filter(|&&x| x < estimate).count() as f64;
        let ties = sorted.iter().filter(|&&x| x == estimate).count() as f64;
        let share = ((below + 0.5 * ties) / b as f64).clamp(0.5 / b as f64, 1.0 - 0.5 / b as f64);
        let z0 = normal_quantile(share);
        let a = if acceleration.is_finite() {
            acceleration
        } else {
            0.0
        };
        let at = |alpha: f64| {
            let z = z0 + normal_quantile(alpha);
            let adjusted = normal_cdf(z0 + z / (1.0 - a * z));
            // The ((B + 1) alpha')-th smallest, 1-based, kept inside 1..=B; 1e-4 of a rank
            // absorbs the rounding of Phi(Phi^-1(alpha)) (~1e-7 relative), so that alpha' =
            // alpha gives the rank (B + 1) alpha exactly.
            let k = ((b + 1) as f64 * adjusted + 1e-4).floor();
            let k = if k.is_nan() {
                1
            } else {
                (k as usize).clamp(1, b)
            };
            sorted[k - 1]
        };
        let (mean, std_error) = mean_and_std(replicates);
        Interval {
            lower: at(0.025),
            upper: at(0.975),
            bias_corrected: 2.0 * estimate - mean,
            std_error,
        }
    }

    /// The interval of the largest of several ratios, from each one's `(estimate, interval)`
    /// and the bootstrap replicates of the largest, `replicates`. It covers the true largest
    /// ratio with probability at least 95 % (a simultaneous bound: the bootstrap of a largest
    /// value does not correct its selection bias, see
    /// docs/validation.md#confidence-intervals-and-verdicts):
    /// - upper: the largest of the upper bounds (the true largest ratio θ_j exceeds it only
    ///   if θ_j exceeds its own upper bound, probability 2.5 %);
    /// - lower: the largest of the lower bounds at level 2.5 % / m, m = `parts.len()`
    ///   (Bonferroni: some part's bound lies above its own θ_i with probability at most
    ///   2.5 %), each the normal bound bias_corrected − Φ⁻¹(1 − 0.025 / m) std_error (the
    ///   replicates do not reach so far into the tail);
    /// - bias-corrected estimate and standard error from `replicates`.
    pub fn of_largest(parts: &[(f64, Interval)], replicates: &[f64]) -> Interval {
        if parts.is_empty() || replicates.is_empty() {
            return Interval::NONE;
        }
        let z = normal_quantile(1.0 - 0.025 / parts.len() as f64);
        let max = |xs: &mut dyn Iterator<Item = f64>| xs.fold(f64::NEG_INFINITY, f64::max);
        let estimate = max(&mut parts.iter().map(|p| p.0));
        let upper = max(&mut parts.iter().map(|p| p.1.upper));
        let lower = max(&mut parts.iter().map(|p| p.1.bias_corrected - z * p.1.std_error));
        let (mean, std_error) = mean_and_std(replicates);
        Interval {
            lower: lower.min(upper),
            upper,
            bias_corrected: 2.0 * estimate - mean,
            std_error,
        }
    }

    /// The verdict of this interval on a requirement `ratio <= 1`.
    pub fn verdict(&self) -> Verdict {
        if self.upper <= 1.0 {
            Verdict::Met
        } else if self.lower > 1.0 {
            Verdict::Missed
        } else {
            Verdict::Undecided
        }
    }
}

/// The mean and the standard deviation (divisor B − 1) of `xs`.
fn mean_and_std(xs: &[f64]) -> (f64, f64) {
    let b = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / b;
    let squares: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
    (mean, (squares / (b - 1.0).max(1.0)).sqrt())
}

/// What the simulation says of a requirement `ratio <= 1`, from the 95 % interval of the
/// simulated ratio.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The interval lies at or below 1.
    Met,
    /// The interval lies above 1.
    Missed,
    /// The interval straddles 1 (or there is none).
    Undecided,
}

impl Verdict {
    /// `met`, `missed` or `undecided`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Met => "met",
            Verdict::Missed => "missed",
            Verdict::Undecided => "undecided",
        }
    }

    /// The verdict on several requirements that must all hold: missed when one is missed,
    /// met when all are met, otherwise undecided.
    pub fn all(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let mut out = Verdict::Met;
        for v in verdicts {
            match v {
                Verdict::Missed => return Verdict::Missed,
                Verdict::Undecided => out = Verdict::Undecided,
                Verdict::Met => {}
            }
        }
        out
    }
}

/// One bootstrap replicate of a baseline: per UAV the ratio and the mean NEES of the resampled
/// runs.
pub struct Replicate {
    /// Per UAV: the statistic's ratio of the resampled runs' mean e e^T.
    pub ratios: Vec<f64>,
    /// Per UAV: the resampled runs' mean NEES.
    pub nees: Vec<f64>,
}

/// [`REPLICATES`] bootstrap replicates of `runs` (resampled jointly for every UAV, so the
/// correlation between UAVs is kept), replicate `k` drawn from the generator seeded by
/// `seed_of(k)`; `ratio` turns a mean e e^T of UAV `i` into its ratio.
pub fn replicates(
    runs: &[RunSummary],
    seed_of: &(dyn Fn(usize) -> u64 + Sync),
    ratio: &(dyn Fn(usize, &Matrix6<f64>) -> f64 + Sync),
) -> Vec<Replicate> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let n = first.nees.len();
    (0..REPLICATES)
        .into_par_iter()
        .map(|k| {
            let counts = resample_counts(runs.len(), seed_of(k));
            let total = runs.len() as f64;
            let mut moments = vec![Matrix6::zeros(); n];
            let mut nees = vec![0.0; n];
            for (run, &c) in runs.iter().zip(&counts) {
                if c == 0 {
                    continue;
                }
                let c = f64::from(c);
                for i in 0..n {
                    moments[i] += run.moments[i] * c;
                    nees[i] += run.nees[i] * c;
                }
            }
            Replicate {
                ratios: (0..n).map(|i| ratio(i, &(moments[i] / total))).collect(),
                nees: nees.iter().map(|s| s / total).collect(),
            }
        })
        .collect()
}

/// The jackknife of `runs`: per UAV, the ratio of the mean e e^T of the runs without run r,
/// for every r (empty with fewer than 2 runs).
pub fn jackknife(
    runs: &[RunSummary],
    ratio: &(dyn Fn(usize, &Matrix6<f64>) -> f64 + Sync),
) -> Vec<Vec<f64>> {
    let Some(first) = runs.first().filter(|_| runs.len() >= 2) else {
        return Vec::new();
    };
    let n = first.moments.len();
    let rest = (runs.len() - 1) as f64;
    (0..n)
        .map(|i| {
            let total = runs
                .iter()
                .fold(Matrix6::zeros(), |acc, r| acc + r.moments[i]);
            runs.iter()
                .map(|r| ratio(i, &((total - r.moments[i]) / rest)))
                .collect()
        })
        .collect()
}

/// The BCa acceleration of a statistic of independent samples from its jackknife values:
/// `samples[s][r]` is the statistic without run r of sample s (Efron 1987, the multi-sample
/// form): with U = (n_s − 1)(mean_s − value) and u = U / n_s,
/// a = sum u³ / (6 (sum u²)^(3/2)). 0 when the jackknife does not vary.
pub fn acceleration(samples: &[&[f64]]) -> f64 {
    let (mut cubes, mut squares) = (0.0, 0.0);
    for values in samples.iter().filter(|v| v.len() >= 2) {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        for v in values.iter() {
            let u = (n - 1.0) * (mean - v) / n;
            cubes += u * u * u;
            squares += u * u;
        }
    }
    if squares > 0.0 && squares.is_finite() {
        cubes / (6.0 * squares.powf(1.5))
    } else {
        0.0
    }
}

/// How many times each of `runs` runs is drawn in one resample of `runs` draws.
fn resample_counts(runs: usize, seed: u64) -> Vec<u32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = vec![0u32; runs];
    for _ in 0..runs {
        counts[rng.random_range(0..runs)] += 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_bias_or_acceleration_the_interval_is_the_25th_and_975th_of_999() {
        // Replicates 1..=999 (reversed): the estimate 500 has 499 below, one tie, so z0 = 0
        // and a = 0 leave the percentiles alone: the 25th and 975th smallest, 25 and 975. The
        // mean is 500, so the bias-corrected estimate is 2 * 500 - 500.
        let mut xs: Vec<f64> = (1..=999).map(f64::from).collect();
        xs.reverse();
        let i = Interval::from_replicates(500.0, &xs, 0.0);
        assert_eq!((i.lower, i.upper, i.bias_corrected), (25.0, 975.0, 500.0));
    }

    #[test]
    fn a_biased_estimate_moves_the_percentiles() {
        // 599.5 has 599 of 999 replicates below: z0 = Phi^-1(599/999) = 0.252311; with
        // a = 0 the lower percentile is Phi(2 z0 - 1.959964) = 0.072787, the
        // floor((B + 1) 0.072787) = 72nd replicate; the upper Phi(2 z0 + 1.959964) =
        // 0.993141, the 993rd (Python's statistics.NormalDist).
        let xs: Vec<f64> = (1..=999).map(f64::from).collect();
        let i = Interval::from_replicates(599.5, &xs, 0.0);
        assert_eq!((i.lower, i.upper), (72.0, 993.0));
    }

    #[test]
    fn the_largest_takes_the_largest_upper_and_a_bonferroni_lower() {
        let part = |bias_corrected: f64, std_error: f64, upper: f64| Interval {
            lower: f64::NAN,
            upper,
            bias_corrected,
            std_error,
        };
        // m = 2: z = Phi^-1(1 - 0.0125) = 2.241403 (Python's statistics.NormalDist); lower
        // bounds 1.0 - 0.2241403 = 0.775860 and 0.9 - 0.1120701 = 0.787930, the larger.
        let parts = [(1.02, part(1.0, 0.1, 1.2)), (0.95, part(0.9, 0.05, 1.3))];
        // Replicates 1.0, 1.1, 1.2: mean 1.1, standard deviation 0.1; estimate 1.02.
        let i = Interval::of_largest(&parts, &[1.0, 1.1, 1.2]);
        assert!((i.lower - 0.787_929_9).abs() < 1e-6, "{i:?}");
        assert_eq!(i.upper, 1.3);
        assert!((i.bias_corrected - 0.94).abs() < 1e-12);
        assert!((i.std_error - 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_acceleration_of_one_sample_is_its_jackknife_skewness() {
        // Jackknife values 0, 0, 3: mean 1, n = 3, u = (2/3)(1, 1, -2): sum u^3 = (8/27)(-6),
        // sum u^2 = (4/9)(6); a = (-48/27) / (6 (24/9)^1.5).
        let a = acceleration(&[&[0.0, 0.0, 3.0]]);
        let want = (-48.0 / 27.0) / (6.0 * (24.0f64 / 9.0).powf(1.5));
        assert!((a - want).abs() < 1e-15, "{a} {want}");
        assert_eq!(acceleration(&[&[2.0, 2.0]]), 0.0);
        assert_eq!(acceleration(&[&[1.0]]), 0.0);
    }

    #[test]
    fn verdicts_follow_the_interval() {
        let at = |lower, upper| Interval {
            lower,
            upper,
            bias_corrected: 1.0,
            std_error: 0.1,
        };
        assert_eq!(at(0.9, 1.0).verdict(), Verdict::Met);
        assert_eq!(at(1.0 + 1e-12, 2.0).verdict(), Verdict::Missed);
        assert_eq!(at(0.99, 1.01).verdict(), Verdict::Undecided);
        assert_eq!(Interval::NONE.verdict(), Verdict::Undecided);
        use Verdict::*;
        assert_eq!(Verdict::all([Met, Met]), Met);
        assert_eq!(Verdict::all([Met, Undecided]), Undecided);
        assert_eq!(Verdict::all([Undecided, Missed, Met]), Missed);
    }

    #[test]
    fn resampling_draws_as_many_runs_as_there_are() {
        for runs in [1, 2, 37, 500] {
            let counts = resample_counts(runs, 9);
            assert_eq!(counts.iter().map(|&c| c as usize).sum::<usize>(), runs);
        }
        assert_ne!(resample_counts(50, 1), resample_counts(50, 2));
    }
}
