//! The bootstrap intervals of the Monte Carlo
//! (docs/validation.md#confidence-intervals-and-verdicts): on synthetic runs whose true value
//! is known, they cover it at about the nominal rate, a constant sample gives a zero-width interval, and the worst of several equal ratios (biased
//! upward) is not declared missed more often than a 95 % interval allows.

use coopnav::simulate::{Interval, RunSummary, Verdict, acceleration, jackknife, replicates};
use nalgebra::Matrix6;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Per run and UAV: a second moment diag(x, ..., x) with x a chi-square(3) / 3 draw (mean 1,
/// skewed, like a window mean of a few squared errors).
fn synthetic_runs(rng: &mut ChaCha8Rng, runs: usize, uavs: usize) -> Vec<RunSummary> {
    let mut normal = || {
        // Box–Muller.
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    (0..runs)
        .map(|_| {
            let xs: Vec<f64> = (0..uavs)
                .map(|_| (0..3).map(|_| normal().powi(2)).sum::<f64>() / 3.0)
                .collect();
            RunSummary {
                moments: xs.iter().map(|&x| Matrix6::identity() * x).collect(),
                nees: xs.clone(),
            }
        })
        .collect()
}

/// The ratio the tests use: the first diagonal entry (the mean of x over the runs).
fn first_entry(_: usize, m: &Matrix6<f64>) -> f64 {
    m[(0, 0)]
}

/// The interval of the worst UAV's ratio, as the simulation computes it: BCa per UAV, then
/// the simultaneous interval of the largest.
fn worst_interval(runs: &[RunSummary], seed: u64) -> Interval {
    let n = runs.len() as f64;
    let uavs = runs[0].moments.len();
    let reps = replicates(runs, &|k| seed * 1_000_003 + k as u64, &first_entry);
    let jack = jackknife(runs, &first_entry);
    let parts: Vec<(f64, Interval)> = (0..uavs)
        .map(|i| {
            let estimate = runs.iter().map(|r| r.moments[i][(0, 0)]).sum::<f64>() / n;
            let each: Vec<f64> = reps.iter().map(|r| r.ratios[i]).collect();
            let a = jack.get(i).map_or(0.0, |j| acceleration(&[j]));
            (estimate, Interval::from_replicates(estimate, &each, a))
        })
        .collect();
    let worst: Vec<f64> = reps
        .iter()
        .map(|r| r.ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        .collect();
    Interval::of_largest(&parts, &worst)
}

/// One UAV, 60 runs, true value 1: over 400 independent samples the interval covers 1 at about
/// 95 %. The count of covering samples is binomial(400, p); for p = 0.95 its standard
/// deviation is 4.4, so 3 of them (±13 samples, ±0.033) bound the sampling noise, and BCa's
/// own error at 60 skewed runs (second order, about 1 %) fits inside.
#[test]
fn the_interval_of_one_ratio_covers_the_truth_at_about_95_percent() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let trials = 400;
    let covered = (0..trials)
        .filter(|&t| {
            let runs = synthetic_runs(&mut rng, 60, 1);
            let i = worst_interval(&runs, t);
            i.lower <= 1.0 && 1.0 <= i.upper
        })
        .count();
    let rate = covered as f64 / trials as f64;
    assert!((0.95 - rate).abs() <= 0.033, "coverage {rate}");
}

/// Five UAVs with the same true ratio 1 (the wedge-5uav case): the worst of five means is
/// biased upward (above 1 in most samples), yet its interval lies wholly above 1 ("missed")
/// in at most the 2.5 % of a one-sided 95 % bound plus the binomial noise of 400 trials (3
/// standard deviations: 0.023), and covers 1 at least 95 % of the time less that noise
/// (0.033). The plain percentile interval of the bootstrapped worst, which keeps the
/// selection bias, is "missed" far more often.
#[test]
fn the_worst_of_equal_ratios_is_rarely_declared_missed() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let trials = 400;
    let (mut missed, mut missed_percentile, mut above, mut covered) = (0, 0, 0, 0);
    for t in 0..trials {
        let runs = synthetic_runs(&mut rng, 100, 5);
        let i = worst_interval(&runs, t);
        missed += usize::from(i.verdict() == Verdict::Missed);
        covered += usize::from(i.lower <= 1.0 && 1.0 <= i.upper);
        let n = runs.len() as f64;
        let estimate = (0..5)
            .map(|u| runs.iter().map(|r| r.moments[u][(0, 0)]).sum::<f64>() / n)
            .fold(f64::NEG_INFINITY, f64::max);
        above += usize::from(estimate > 1.0);
        let reps = replicates(&runs, &|k| t * 1_000_003 + k as u64, &first_entry);
        let mut worst: Vec<f64> = reps
            .iter()
            .map(|r| r.ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect();
        worst.sort_by(f64::total_cmp);
        missed_percentile += usize::from(worst[24] > 1.0);
    }
    let rate = |k: usize| k as f64 / trials as f64;
    assert!(
        rate(above) > 0.8,
        "the worst of five is biased upward: {}",
        rate(above)
    );
    assert!(rate(missed) <= 0.025 + 0.023, "missed {}", rate(missed));
    assert!(rate(covered) >= 0.95 - 0.033, "covered {}", rate(covered));
    assert!(
        rate(missed_percentile) > rate(missed) + 0.05,
        "percentile {} simultaneous {}",
        rate(missed_percentile),
        rate(missed)
    );
}

/// Every run alike: every replicate is the same, so the interval has zero width and the
/// bias-corrected estimate is the estimate (to rounding).
#[test]
fn a_constant_sample_gives_a_zero_width_interval() {
    let run = RunSummary {
        moments: vec![Matrix6::identity() * 0.8; 3],
        nees: vec![6.0; 3],
    };
    let runs = vec![run; 50];
    let i = worst_interval(&runs, 1);
    // Zero width up to the rounding of the replicates' sums (about 1e-16 per run added) and
    // of the normal lower bound built on their standard error.
    assert!(i.upper - i.lower <= 1e-12, "{i:?}");
    assert!((i.lower - 0.8).abs() < 1e-12, "{i:?}");
    assert!((i.bias_corrected - 0.8).abs() < 1e-12, "{i:?}");
    assert_eq!(i.verdict(), Verdict::Met);
}

/// The replicates are a function of the seeds alone: the same on a pool of 1 and of 3 threads.
#[test]
fn replicates_do_not_depend_on_the_thread_count() {
    let runs = synthetic_runs(&mut ChaCha8Rng::seed_from_u64(3), 80, 2);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| worst_interval(&runs, 5))
    };
    assert_eq!(on(1), on(3));
}
