//! Running sums over the runs of one baseline (added in run order, so a seed gives the same
//! figures whatever the number of threads), the per-run summaries the intervals resample, and
//! the statistics of a UAV drawn from them.

use super::intervals::{Interval, RunSummary};
use super::{Deviation, FlightDeviation, PairDeviation, UavValidation, run};
use crate::eval::ratio;
use nalgebra::Matrix6;

/// Running sums over the runs of one baseline, added in run order.
pub(super) struct Sums {
    n: usize,
    epochs: usize,
    /// Runs added so far.
    pub runs: usize,
    /// One summary per run, in run order.
    pub per_run: Vec<RunSummary>,
    /// Per UAV: sum of e e^T.
    second_moment: Vec<Matrix6<f64>>,
    /// Per UAV and window epoch: sum of the NEES over the runs.
    nees: Vec<Vec<f64>>,
    /// Per UAV: sums of the reported position and velocity variances.
    reported: Vec<[f64; 2]>,
    /// Per UAV: sum of squares and largest position deviation.
    position: Vec<[f64; 2]>,
    /// Per pair: the same for the distance and the bearing deviations.
    distance: Vec<[f64; 2]>,
    bearing: Vec<[f64; 2]>,
}

impl Sums {
    pub fn new(n: usize, epochs: usize) -> Sums {
        let pairs = n * n.saturating_sub(1) / 2;
        Sums {
            n,
            epochs,
            runs: 0,
            per_run: Vec::new(),
            second_moment: vec![Matrix6::zeros(); n],
            nees: vec![vec![0.0; epochs]; n],
            reported: vec![[0.0; 2]; n],
            position: vec![[0.0; 2]; n],
            distance: vec![[0.0; 2]; pairs],
            bearing: vec![[0.0; 2]; pairs],
        }
    }

    /// Adds run `o` (the next in run order).
    pub fn add(&mut self, o: &run::RunOutcome) {
        let accumulate = |acc: &mut [f64; 2], x: f64| {
            acc[0] += x * x;
            acc[1] = acc[1].max(x.abs());
        };
        for w in 0..self.epochs {
            for i in 0..self.n {
                let at = w * self.n + i;
                let e = &o.errors[at];
                self.second_moment[i] += e * e.transpose();
                self.nees[i][w] += o.nees[at];
                self.reported[i][0] += o.variances[at][0];
                self.reported[i][1] += o.variances[at][1];
                accumulate(&mut self.position[i], o.position_deviation[at]);
            }
            let pairs = self.distance.len();
            for p in 0..pairs {
                accumulate(&mut self.distance[p], o.distance_deviation[w * pairs + p]);
                accumulate(&mut self.bearing[p], o.bearing_deviation[w * pairs + p]);
            }
        }
        self.per_run.push(self.summary(o));
        self.runs += 1;
    }

    /// The window means of run `o` (its own sums, apart from the running ones, so that these
    /// keep their order of addition).
    fn summary(&self, o: &run::RunOutcome) -> RunSummary {
        let mut moments = vec![Matrix6::zeros(); self.n];
        let mut nees = vec![0.0; self.n];
        for w in 0..self.epochs {
            for i in 0..self.n {
                let e = &o.errors[w * self.n + i];
                moments[i] += e * e.transpose();
                nees[i] += o.nees[w * self.n + i];
            }
        }
        let epochs = self.epochs as f64;
        RunSummary {
            moments: moments.into_iter().map(|m| m / epochs).collect(),
            nees: nees.into_iter().map(|s| s / epochs).collect(),
        }
    }

    /// The flight's deviations from the nominal trajectory over the runs added.
    pub fn flight(&self, nominal_distances: &[f64]) -> FlightDeviation {
        let samples = (self.runs * self.epochs) as f64;
        let deviation = |acc: &[f64; 2]| Deviation {
            rms: (acc[0] / samples).sqrt(),
            max: if self.runs == 0 { f64::NAN } else { acc[1] },
        };
        FlightDeviation {
            uavs: self.position.iter().map(deviation).collect(),
            pairs: run::pairs(self.n)
                .into_iter()
                .enumerate()
                .map(|(p, (a, b))| PairDeviation {
                    a,
                    b,
                    nominal_distance: nominal_distances[p],
                    distance: deviation(&self.distance[p]),
                    bearing: deviation(&self.bearing[p]),
                })
                .collect(),
        }
    }
}

/// The statistics of UAV `i` from the sums over the runs.
pub(super) fn uav_statistics(
    sums: &Sums,
    i: usize,
    predicted: &[Matrix6<f64>],
    base: &crate::model::Baseline,
    runs: usize,
    (lower, upper): (f64, f64),
) -> UavValidation {
    let epochs = predicted.len();
    let samples = (runs * epochs) as f64;
    let c = sums.second_moment[i] / samples;
    let reported = sums.reported[i];
    let p = predicted.iter().fold(Matrix6::zeros(), |acc, m| acc + m) / epochs as f64;
    let nees_by_epoch: Vec<f64> = sums.nees[i].iter().map(|s| s / runs as f64).collect();
    let nees_mean = nees_by_epoch.iter().sum::<f64>() / epochs as f64;
    let fraction = |pred: &dyn Fn(f64) -> bool| {
        nees_by_epoch.iter().filter(|&&v| pred(v)).count() as f64 / epochs as f64
    };
    let mut whitened = c - p;
    for r in 0..6 {
        for col in 0..6 {
            whitened[(r, col)] /= (base.requirement[r] * base.requirement[col]).sqrt();
        }
    }
    UavValidation {
        rms_position: (c[(0, 0)] + c[(3, 3)]).sqrt(),
        predicted_position_std: (p[(0, 0)] + p[(3, 3)]).sqrt(),
        filter_position_std: (reported[0] / samples).sqrt(),
        rms_velocity: (c[(1, 1)] + c[(4, 4)]).sqrt(),
        predicted_velocity_std: (p[(1, 1)] + p[(4, 4)]).sqrt(),
        filter_velocity_std: (reported[1] / samples).sqrt(),
        excess: whitened.symmetric_eigenvalues().max(),
        nees_mean,
        nees_max: nees_by_epoch
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        nees_inside: fraction(&|v| (lower..=upper).contains(&v)),
        nees_above: fraction(&|v| v > upper),
        consistent: nees_mean <= upper,
        sample_ratio: ratio(&c, &base.requirement, base.criterion),
        predicted_ratio: predicted
            .iter()
            .map(|m| ratio(m, &base.requirement, base.criterion))
            .fold(f64::NEG_INFINITY, f64::max),
        nees_by_epoch,
        // Filled in from the bootstrap over runs.
        ratio_interval: Interval::NONE,
        nees_interval: Interval::NONE,
        predicted_mean_ratio: ratio(&p, &base.requirement, base.criterion),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;

    #[test]
    fn the_mean_prediction_averages_the_covariance_and_the_worst_takes_its_worst_epoch() {
        // Requirement 0.5 I, Loewner criterion. Epoch 1 puts variance 1 on x, epoch 2 on y:
        // each epoch's ratio is 1 / 0.5 = 2; their mean has 0.5 on x and on y, ratio 1.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/one-uav-short.toml");
        let s = Scenario::load(std::path::Path::new(path)).expect("a test scenario");
        let mut x = Matrix6::zeros();
        x[(0, 0)] = 1.0;
        let mut y = Matrix6::zeros();
        y[(3, 3)] = 1.0;
        let u = uav_statistics(&Sums::new(1, 2), 0, &[x, y], &s.baselines[0], 1, (5.0, 7.0));
        assert!(
            (u.predicted_ratio - 2.0).abs() < 1e-12,
            "{}",
            u.predicted_ratio
        );
        assert!(
            (u.predicted_mean_ratio - 1.0).abs() < 1e-12,
            "{}",
            u.predicted_mean_ratio
        );
    }
}
