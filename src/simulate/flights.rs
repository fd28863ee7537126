//! Flying the runs of one design in batches: every baseline's first batch, then (with
//! [`Settings::max_runs`]) more batches of the baselines whose verdict is undecided, until
//! every verdict is decided or the cap is reached.
//!
//! Run r of baseline b always draws the same generator (seeded from (seed, b, r)) and is added
//! to the statistics in run order, so a baseline flown to R runs in batches gives the figures
//! of R runs flown at once, whatever the number of threads.

use super::intervals::{Interval, Replicate, Verdict, acceleration, jackknife, replicates};
use super::sums::{Sums, uav_statistics};
use super::{
    BaselineValidation, CHUNK, Cancelled, FilterValidation, FlightDeviation, Settings,
    SimulationReport, UavValidation, Validation, nees_bounds, run, run_seed, splitmix,
};
use crate::eval::reference::covariance_history;
use crate::eval::{BaselineStructure, baseline_structure, ratio};
use crate::model::{Baseline, Design, Scenario};
use nalgebra::Matrix6;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Counts the runs flown and the runs planned, for a progress callback `(done, total)` whose
/// total grows when a design flies another batch.
pub(super) struct Counter<'a> {
    done: AtomicUsize,
    total: AtomicUsize,
    progress: &'a (dyn Fn(usize, usize) + Sync),
}

impl<'a> Counter<'a> {
    /// `total` runs planned so far.
    pub fn new(total: usize, progress: &'a (dyn Fn(usize, usize) + Sync)) -> Counter<'a> {
        Counter {
            done: AtomicUsize::new(0),
            total: AtomicUsize::new(total),
            progress,
        }
    }

    fn plan(&self, more: usize) {
        self.total.fetch_add(more, Ordering::Relaxed);
    }

    fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.progress)(done, self.total.load(Ordering::Relaxed));
    }
}

/// The run count after `runs`: double it, at most `cap`; `None` at or beyond the cap.
pub(super) fn next_batch(runs: usize, cap: usize) -> Option<usize> {
    (runs < cap).then(|| runs.saturating_mul(2).min(cap))
}

/// Flies the runs of `design` by `settings` and validates its filters (see the module
/// documentation). `counter` has the first batch of every baseline planned already.
pub(super) fn validate_counted(
    scenario: &Scenario,
    design: &Design,
    settings: &Settings,
    counter: &Counter,
    cancel: &AtomicBool,
) -> Result<Validation, Cancelled> {
    let d = &scenario.dynamics;
    let first = d.settle_steps.max(1);
    let flights = Flights {
        scenario,
        settings,
        counter,
        cancel,
        first,
    };
    let structures: Vec<BaselineStructure> = design
        .topologies
        .iter()
        .map(|t| baseline_structure(scenario, &design.sc, t))
        .collect();
    let mut flown: Vec<Flown> = structures
        .iter()
        .enumerate()
        .map(|(b, st)| flights.prepare(b, st))
        .collect();
    let mut results: Vec<Option<Outcome>> = flown.iter().map(|_| None).collect();
    let mut todo: Vec<usize> = (0..flown.len()).collect();
    let mut target = settings.runs;
    let worst = loop {
        for &b in &todo {
            flights.fly(&mut flown[b], target)?;
            results[b] = Some(flights.outcome(&flown[b]));
        }
        let done: Vec<&Outcome> = results.iter().flatten().collect();
        let worst = worst_interval(&done);
        let undecided: Vec<usize> = (0..done.len())
            .filter(|&b| done[b].validation.verdict == Verdict::Undecided)
            .collect();
        todo = match (undecided.is_empty(), worst.verdict()) {
            (false, _) => undecided,
            (true, Verdict::Undecided) => (0..done.len()).collect(),
            (true, _) => Vec::new(),
        };
        match settings.max_runs.and_then(|cap| next_batch(target, cap)) {
            Some(next) if !todo.is_empty() => {
                counter.plan((next - target) * todo.len());
                target = next;
            }
            _ => break worst,
        }
    };
    let (baselines, flight): (Vec<_>, Vec<_>) = results
        .into_iter()
        .flatten()
        .map(|o| (o.validation, o.flight))
        .unzip();
    let runs = baselines
        .iter()
        .map(|b| b.runs)
        .max()
        .unwrap_or(settings.runs);
    let (lower, upper) = nees_bounds(runs, 6);
    Ok(Validation {
        truth: settings.truth,
        min_separation: settings.min_separation,
        update: settings.update,
        report: SimulationReport {
            runs,
            seed: settings.seed,
            first_epoch: first,
            last_epoch: d.horizon_steps,
            nees_lower: lower,
            nees_upper: upper,
            verdict: worst.verdict(),
            worst_ratio_interval: worst,
            baselines,
        },
        flight,
    })
}

/// The interval of a design's worst ratio over every UAV of every baseline
/// ([`Interval::of_largest`]): replicate k of the worst is the largest of the baselines'
/// replicates k (the baselines are flown independently, so resampling each one's runs on its
/// own is a resample of the whole design).
fn worst_interval(outcomes: &[&Outcome]) -> Interval {
    let parts: Vec<(f64, Interval)> = outcomes
        .iter()
        .flat_map(|o| {
            o.validation
                .uavs
                .iter()
                .map(|u| (u.sample_ratio, u.ratio_interval))
        })
        .collect();
    let Some(first) = outcomes.first() else {
        return Interval::NONE;
    };
    let worst: Vec<f64> = (0..first.worst.len())
        .map(|k| {
            let at = outcomes.iter().map(|o| o.worst.get(k).copied());
            at.map(|x| x.unwrap_or(f64::NAN))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    Interval::of_largest(&parts, &worst)
}

/// The flights of one design: what every baseline's runs share.
struct Flights<'a> {
    scenario: &'a Scenario,
    settings: &'a Settings,
    counter: &'a Counter<'a>,
    cancel: &'a AtomicBool,
    /// First epoch of the window.
    first: usize,
}

/// One baseline being flown: its plan, its predicted covariances and its sums so far.
struct Flown<'a> {
    b: usize,
    base: &'a Baseline,
    st: &'a BaselineStructure,
    plan: run::Plan<'a>,
    /// Per UAV, the predicted covariance at every window epoch.
    predicted: Vec<Vec<Matrix6<f64>>>,
    sums: Sums,
}

/// The statistics of one baseline after its runs so far.
struct Outcome {
    validation: BaselineValidation,
    flight: FlightDeviation,
    /// The bootstrap replicates of its worst ratio over UAVs.
    worst: Vec<f64>,
}

/// The jackknife of UAV `i`'s mean NEES: without run r, for every r.
fn nees_jackknife(runs: &[super::RunSummary], i: usize) -> Vec<f64> {
    if runs.len() < 2 {
        return Vec::new();
    }
    let total: f64 = runs.iter().map(|r| r.nees[i]).sum();
    let rest = (runs.len() - 1) as f64;
    runs.iter().map(|r| (total - r.nees[i]) / rest).collect()
}

impl<'a> Flights<'a> {
    /// The epochs (first, last) of baseline `b`'s statistics: its `window`, or the report's.
    fn window(&self, b: usize) -> (usize, usize) {
        match self.scenario.baselines[b].window {
            Some(_) => self.scenario.window(b),
            None => (self.first, self.scenario.dynamics.horizon_steps),
        }
    }

    /// Baseline `b` (structure `st`) before its first run.
    fn prepare(&self, b: usize, st: &'a BaselineStructure) -> Flown<'a> {
        let (scenario, settings) = (self.scenario, self.settings);
        let window = self.window(b);
        let plan = run::Plan::new(
            scenario,
            st,
            window,
            settings.truth,
            settings.min_separation,
            settings.update,
        );
        let history = covariance_history(scenario, st);
        let window = history.get(window.0 - 1..window.1).unwrap_or(&[]);
        let predicted = (0..scenario.n())
            .map(|i| window.iter().map(|blocks| blocks[i]).collect())
            .collect();
        Flown {
            b,
            base: &scenario.baselines[b],
            st,
            plan,
            predicted,
            sums: Sums::new(scenario.n(), window.len()),
        }
    }

    /// Flies runs `f.sums.runs..to` of `f`, [`CHUNK`] runs at a time in parallel, and adds
    /// them to its sums in run order.
    fn fly(&self, f: &mut Flown, to: usize) -> Result<(), Cancelled> {
        let mut start = f.sums.runs;
        while start < to {
            let end = (start + CHUNK).min(to);
            let outcomes: Vec<Option<run::RunOutcome>> = (start..end)
                .into_par_iter()
                .map(|r| {
                    if self.cancel.load(Ordering::Relaxed) {
                        return None;
                    }
                    let seed = run_seed(self.settings.seed, f.b, r);
                    let outcome = f.plan.run(&mut ChaCha8Rng::seed_from_u64(seed));
                    self.counter.tick();
                    Some(outcome)
                })
                .collect();
            for o in outcomes {
                f.sums.add(&o.ok_or(Cancelled)?);
            }
            start = end;
        }
        Ok(())
    }

    /// The validation of `f` after its runs so far, with the bootstrap intervals.
    fn outcome(&self, f: &Flown) -> Outcome {
        let runs = f.sums.runs;
        let bounds = nees_bounds(runs, 6);
        let base = f.base;
        let mut uavs: Vec<UavValidation> = (0..self.scenario.n())
            .map(|i| uav_statistics(&f.sums, i, &f.predicted[i], base, runs, bounds))
            .collect();
        let seed = self.settings.seed;
        let ratio_of = |_: usize, m: &Matrix6<f64>| ratio(m, &base.requirement, base.criterion);
        let reps: Vec<Replicate> = replicates(
            &f.sums.per_run,
            &|k| bootstrap_seed(seed, f.b, k),
            &ratio_of,
        );
        let jack = jackknife(&f.sums.per_run, &ratio_of);
        for (i, u) in uavs.iter_mut().enumerate() {
            let ratios: Vec<f64> = reps.iter().map(|r| r.ratios[i]).collect();
            let nees: Vec<f64> = reps.iter().map(|r| r.nees[i]).collect();
            let a = jack.get(i).map_or(0.0, |j| acceleration(&[j]));
            u.ratio_interval = Interval::from_replicates(u.sample_ratio, &ratios, a);
            let a = acceleration(&[&nees_jackknife(&f.sums.per_run, i)]);
            u.nees_interval = Interval::from_replicates(u.nees_mean, &nees, a);
        }
        let max = |xs: &mut dyn Iterator<Item = f64>| xs.fold(f64::NEG_INFINITY, f64::max);
        let worst: Vec<f64> = reps
            .iter()
            .map(|r| max(&mut r.ratios.iter().copied()))
            .collect();
        let parts: Vec<(f64, Interval)> = uavs
            .iter()
            .map(|u| (u.sample_ratio, u.ratio_interval))
            .collect();
        let ratio_interval = Interval::of_largest(&parts, &worst);
        let filters: Vec<FilterValidation> =
            f.st.filters
                .iter()
                .map(|flt| {
                    let members = flt.members();
                    FilterValidation {
                        host: flt.host,
                        consistent: members.iter().all(|&i| uavs[i].consistent),
                        members,
                        interaction: !flt.interaction.is_empty(),
                    }
                })
                .collect();
        let validation = BaselineValidation {
            name: base.name.clone(),
            architecture: f.st.architecture,
            consistent: filters.iter().all(|flt| flt.consistent),
            requirement_met: uavs.iter().all(|u| u.sample_ratio <= 1.0),
            predicted_requirement_met: uavs.iter().all(|u| u.predicted_ratio <= 1.0),
            window: base.window.map(|_| self.window(f.b)),
            runs,
            nees_lower: bounds.0,
            nees_upper: bounds.1,
            verdict: ratio_interval.verdict(),
            ratio_interval,
            uavs,
            filters,
        };
        Outcome {
            validation,
            flight: f.sums.flight(&f.plan.nominal_distances()),
            worst,
        }
    }
}

/// The seed of bootstrap replicate `k` of baseline `b` (a stream apart from the runs').
fn bootstrap_seed(seed: u64, b: usize, k: usize) -> u64 {
    splitmix(run_seed(seed, b, k) ^ 0xB007_5742_0000_0001)
}

#[cfg(test)]
mod tests {
    use super::next_batch;

    #[test]
    fn batches_double_up_to_the_cap() {
        let mut runs = 100;
        let mut seen = vec![runs];
        while let Some(next) = next_batch(runs, 3200) {
            runs = next;
            seen.push(runs);
        }
        assert_eq!(seen, [100, 200, 400, 800, 1600, 3200]);
        assert_eq!(next_batch(100, 250), Some(200));
        assert_eq!(next_batch(200, 250), Some(250));
        assert_eq!(next_batch(250, 250), None);
    }
}
