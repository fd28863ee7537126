//! The start-up stage: the designs the annealing starts from. (The paper redraws random
//! designs until one is feasible, which almost never happens here, hence the repair.)
//!
//! 1. The richest design ([`Design::richest`]) is evaluated when the run is created; if it is
//!    infeasible, no design is feasible and [`AnnealError::Infeasible`] reports its worst
//!    ratio per baseline.
//! 2. `normalization_samples` (at least 1) feasible designs are drawn by *random draw and
//!    repair*: a uniformly random genome is evaluated; while it is infeasible, a few random
//!    *enrichments* are applied ([`super::repair`]) and it is evaluated again. With one chain
//!    the samples are drawn one after the other from the run's stream; with several, each
//!    sample has its own stream and they are repaired in parallel, ahead of the run
//!    ([`super::startup_ahead`]). From [`STRUCTURED_FROM`] UAVs a sample is a structured
//!    design repaired up its ladder instead ([`crate::optimize::structured`]). Beside the samples, a multi-chain annealing run does
//!    `descents` cost descents of the sensor configuration ([`crate::optimize::descent`]), in
//!    parallel in the same way: the 1st, 3rd, ... try the lowering that saves the most first,
//!    the others a random order, and those are lean descents when the scenario has lean hosts
//!    ([`crate::optimize::lean_hosts`], up to N = 5); they may do up to a third of the
//!    schedule's candidates in analyses, which replace the first levels.
//! 3. Energy weights: 1 / the sample standard deviation of each objective over those
//!    designs (1 / max(|mean|, 1) when the deviation is 0 or there is one sample).
//! 4. The warm-start designs (when the run is created), the samples and the descents' ends
//!    are offered to the archive. With one chain the current design is the first sample, or
//!    a random archive member when warm-started; with several, each chain starts as after a
//!    level; an `nsga2` population starts from the samples and the warm-start members.

use super::parallel::OnThread;
use super::polish_stage::{DESCENTS_AND_POLISH_SHARE, POLISH_SHARE};
use super::repair::repair_round;
use super::{AnnealError, Annealer, Stage, Strategy, direction};
use crate::eval::{Evaluation, is_cancelled};
use crate::model::{Design, Scenario};
use crate::optimize::chain::{Chain, stream};
use crate::optimize::descent::Descent;
use crate::optimize::encoding::Encoding;
use crate::optimize::genetic::{Member, Population};
use crate::optimize::structured::{STRUCTURED_FROM, Shape};
use crate::sync::panic_message;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Repair steps a start-up sample of a multi-chain run takes ahead of the run at most.
const REPAIR_AHEAD: usize = 16;
/// Steps a cost descent takes ahead of the run at most: one, because its designs are the
/// richest and dearest to analyse, and a step of the run must stay short.
const DESCENT_AHEAD: usize = 1;
/// The cost descents may do at most this share of the schedule's candidates
/// (1 / DESCENT_SHARE); where they end sooner, the annealing keeps the rest.
const DESCENT_SHARE: u64 = 3;

/// The designs a step analysed, in order: canonical genome and evaluation (`None`: found
/// infeasible without a full evaluation, counted but not stored).
pub(super) type Evaluated = Vec<(Vec<u8>, Option<Evaluation>)>;

/// The state of the start-up stage.
#[derive(Debug)]
pub(super) struct Startup {
    /// The samples being drawn, then the cost descents.
    pub(super) tasks: Vec<StartupTask>,
    /// Per task (several chains), the steps it has taken ahead of the run: the task after
    /// each and what it evaluated ([`Annealer::take_repair_step`]).
    pub(super) ahead: Vec<VecDeque<(StartupTask, Evaluated)>>,
    /// The run was given warm-start designs.
    pub(super) warm_given: bool,
    /// Analyses done by the cost descents (the non-cooperative designs' too).
    pub(super) descent_analyses: u64,
    /// The feasible non-cooperative designs (canonical genome, evaluation), offered after the
    /// descents' ends when the start-up ends.
    pub(super) non_cooperative: Vec<(Vec<u8>, Evaluation)>,
}

/// What the start-up shows of itself ([`super::Progress`]).
#[derive(Debug, Default)]
pub(super) struct StartupProgress {
    pub(super) samples_found: usize,
    pub(super) descents_done: usize,
    pub(super) descents: usize,
    pub(super) evaluations_ahead: u64,
}

impl Startup {
    /// The start-up of `tasks` (the samples; the descents join when the run is created).
    pub(super) fn new(tasks: Vec<StartupTask>, warm_given: bool) -> Self {
        Self {
            ahead: vec![VecDeque::new(); tasks.len()],
            tasks,
            warm_given,
            descent_analyses: 0,
            non_cooperative: Vec::new(),
        }
    }

    pub(super) fn progress(&self) -> StartupProgress {
        let descents = self
            .tasks
            .iter()
            .filter_map(|s| s.descent.as_ref().map(Descent::finished));
        let (descents_done, descents) =
            descents.fold((0, 0), |(d, t), f| (d + usize::from(f), t + 1));
        StartupProgress {
            samples_found: self.tasks.iter().map(|s| s.found.len()).sum::<usize>(),
            descents_done,
            descents,
            evaluations_ahead: self
                .ahead
                .iter()
                .flatten()
                .map(|(_, done)| done.len() as u64)
                .sum(),
        }
    }
}

/// A start-up task: a sample's random draws, repaired until it has `wanted` feasible
/// designs, or a cost descent.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct StartupTask {
    pub(super) rng: ChaCha8Rng,
    wanted: usize,
    /// The raw genome being repaired.
    pub(super) genome: Option<Vec<u8>>,
    pub(super) found: Vec<(Vec<u8>, Evaluation)>,
    /// A cost descent's task instead of a sample's (its `rng` is unused).
    pub(super) descent: Option<Descent>,
    /// The structured design being repaired, in a swarm of [`STRUCTURED_FROM`] UAVs or more.
    shape: Option<Shape>,
}

impl StartupTask {
    /// Samples drawn from `rng` until `wanted` are feasible.
    pub(super) fn new(rng: ChaCha8Rng, wanted: usize) -> Self {
        Self {
            rng,
            wanted,
            genome: None,
            found: Vec::new(),
            descent: None,
            shape: None,
        }
    }

    /// The task of `descent` (`rng`: the stream it was drawn from).
    pub(super) fn descent(rng: ChaCha8Rng, descent: Descent) -> Self {
        Self {
            descent: Some(descent),
            ..Self::new(rng, 0)
        }
    }

    pub(super) fn done(&self) -> bool {
        match &self.descent {
            Some(d) => d.finished(),
            None => self.found.len() >= self.wanted,
        }
    }

    /// Steps the task may take ahead of the run.
    pub(super) fn ahead_limit(&self) -> usize {
        if self.descent.is_some() {
            DESCENT_AHEAD
        } else {
            REPAIR_AHEAD
        }
    }

    /// One step of the task: a descent's analysis, or a sample's repair step.
    pub(super) fn step(
        &mut self,
        scenario: &Scenario,
        encoding: &Encoding,
        on: &OnThread,
    ) -> Evaluated {
        match &mut self.descent {
            Some(d) => d
                .step(scenario, encoding, &mut |x| {
                    on.with(|e| e.evaluate_if_feasible(x))
                })
                .into_iter()
                .collect(),
            None => self.repair_step(scenario, encoding, &mut |x| on.with(|e| e.evaluate(x))),
        }
    }

    /// One evaluation of the repair (two when the repair runs out of enrichments); returns
    /// what was evaluated, for the store.
    fn repair_step(
        &mut self,
        scenario: &Scenario,
        encoding: &Encoding,
        evaluate: &mut dyn FnMut(&Design) -> Evaluation,
    ) -> Evaluated {
        if scenario.n() >= STRUCTURED_FROM {
            return self.structured_step(scenario, encoding, evaluate);
        }
        let mut genome = match self.genome.take() {
            Some(g) => g,
            None => encoding.random(&mut self.rng),
        };
        let design = encoding.decode(&genome);
        let mut out = Vec::new();
        if self.record(encoding, &design, evaluate, &mut out, false) {
            return out;
        }
        // Enrich the raw genome (not the canonical one): a UWB presence bit set while the
        // common level is still 0 must survive until the level is raised.
        if !repair_round(encoding, &mut genome, &mut self.rng) {
            // Everything on and one filter per baseline: the richest design's covariance,
            // which was checked feasible; reached only if the evaluator disagrees.
            self.record(
                encoding,
                &Design::richest(scenario),
                evaluate,
                &mut out,
                true,
            );
            return out;
        }
        self.genome = Some(genome);
        out
    }
}

impl StartupTask {
    /// Evaluates `design` and adds it to `out`, and to the designs found when it is feasible
    /// or `found_anyway`; whether it is feasible.
    fn record(
        &mut self,
        encoding: &Encoding,
        design: &Design,
        evaluate: &mut dyn FnMut(&Design) -> Evaluation,
        out: &mut Evaluated,
        found_anyway: bool,
    ) -> bool {
        let evaluation = evaluate(design);
        let canonical = encoding.encode(design);
        let feasible = evaluation.feasible();
        out.push((canonical.clone(), Some(evaluation.clone())));
        if feasible || found_anyway {
            self.found.push((canonical, evaluation));
        }
        feasible
    }

    /// One evaluation of a structured sample's repair (docs/model.md#structured-start): a
    /// drawn [`Shape`], then its richer rungs, then the richest design.
    fn structured_step(
        &mut self,
        scenario: &Scenario,
        encoding: &Encoding,
        evaluate: &mut dyn FnMut(&Design) -> Evaluation,
    ) -> Evaluated {
        let shape = match self.shape.take() {
            Some(s) => s,
            None => Shape::draw(scenario, &mut self.rng),
        };
        // Through the genome, so that the design is the one the optimizer walks from.
        let design = encoding.decode(&encoding.encode(&shape.design(scenario)));
        let mut out = Vec::new();
        if self.record(encoding, &design, evaluate, &mut out, false) {
            return out;
        }
        match shape.enriched(scenario) {
            Some(next) => self.shape = Some(next),
            None => {
                // The richest design, checked feasible when the run was created.
                self.record(
                    encoding,
                    &Design::richest(scenario),
                    evaluate,
                    &mut out,
                    true,
                );
            }
        }
        out
    }
}

impl Annealer {
    /// One step of the start-up stage; when every task is done, the start-up ends.
    pub(super) fn sample_step(&mut self) -> Result<(), AnnealError> {
        let Stage::Startup(mut startup) = std::mem::replace(&mut self.stage, Stage::Finished)
        else {
            return Ok(());
        };
        match self.startup_step(&mut startup) {
            Ok(true) => self.finish_startup(startup),
            Ok(false) => self.stage = Stage::Startup(startup),
            // A cancelled step leaves the start-up as it was (its steps ahead kept).
            Err(AnnealError::Cancelled) => {
                self.stage = Stage::Startup(startup);
                return Err(AnnealError::Cancelled);
            }
            // The run is over ([`Annealer::fail`]).
            Err(e) => return Err(e),
        }
        Ok(())
    }

    /// One repair evaluation of every pending task (one chain: of its one sample), recorded;
    /// whether every task is done.
    fn startup_step(&mut self, startup: &mut Startup) -> Result<bool, AnnealError> {
        let results = if matches!(self.strategy, Strategy::OneChain) {
            vec![self.one_sample_step(&mut startup.tasks[0])?]
        } else {
            match self.take_repair_step(startup)? {
                Some(r) => r,
                None => return Ok(false),
            }
        };
        for (k, step) in results.iter().enumerate() {
            for (canonical, evaluation) in step {
                match evaluation {
                    Some(e) => self.record(canonical, e),
                    None => self.stats.evaluations += 1,
                }
            }
            if startup.tasks[k].descent.is_some() {
                startup.descent_analyses += step.len() as u64;
            }
        }
        if startup.descent_analyses >= self.descent_budget() {
            // The descents' share is spent: each keeps the cheapest design it has reached.
            for (task, ahead) in startup.tasks.iter_mut().zip(&mut startup.ahead) {
                if let Some(d) = &mut task.descent {
                    d.stop();
                    ahead.clear();
                }
            }
        }
        Ok(startup.tasks.iter().all(StartupTask::done))
    }

    /// One repair step of a one-chain run's sample, with the baselines in parallel.
    fn one_sample_step(&mut self, task: &mut StartupTask) -> Result<Evaluated, AnnealError> {
        let (scenario, encoding) = (&self.scenario, &self.encoding);
        // On a copy, so that a cancelled step leaves the sample as it was.
        let (single, mut copy) = (&mut self.single, task.clone());
        let r = self.pool.install(|| {
            catch_unwind(AssertUnwindSafe(|| {
                copy.repair_step(scenario, encoding, &mut |d| single.evaluate(d))
            }))
        });
        match r {
            Ok(v) => {
                *task = copy;
                Ok(v)
            }
            Err(p) if is_cancelled(p.as_ref()) => Err(AnnealError::Cancelled),
            Err(p) => Err(self.fail(0, panic_message(p.as_ref()))),
        }
    }

    /// Analyses the cost descents may do: a third of the schedule's candidates.
    fn descent_budget(&self) -> u64 {
        self.schedule_candidates() / DESCENT_SHARE
    }

    /// Start-up steps 3 and 4: energy weights, archive, chains (or the nsga2 population).
    fn finish_startup(&mut self, mut startup: Startup) {
        let samples = self.offer_startup_designs(&mut startup);
        self.skip_levels(startup.descent_analyses);
        match self.strategy {
            Strategy::Nsga2(_) => self.start_population(&samples, startup.warm_given),
            Strategy::OneChain => {
                let rng = startup.tasks.swap_remove(0).rng;
                self.start_one_chain(rng, samples, startup.warm_given);
            }
            Strategy::Chains(_) => self.start_chains(&samples[0]),
        }
        self.stage = if self.total_levels == 0 {
            Stage::Finished
        } else {
            Stage::Annealing
        };
    }

    /// Start-up steps 3 and 4 for every strategy: the energy weights of the samples, and the
    /// samples, the descents' ends and the non-cooperative designs offered to the archive, in
    /// that order. Returns the samples.
    fn offer_startup_designs(&mut self, startup: &mut Startup) -> Vec<(Vec<u8>, Evaluation)> {
        let mut samples: Vec<(Vec<u8>, Evaluation)> = Vec::new();
        let mut descended = Vec::new();
        for s in &mut startup.tasks {
            samples.append(&mut s.found);
            if let Some(d) = &s.descent {
                descended.extend(d.results(&self.encoding));
            }
        }
        self.energy_weights = energy_weights(&samples);
        let non_cooperative = std::mem::take(&mut startup.non_cooperative);
        for (g, e) in samples
            .iter()
            .cloned()
            .chain(descended)
            .chain(non_cooperative)
        {
            self.offer(g, e);
        }
        samples
    }

    /// Sets the polish's budget beside the descents' analyses (`descent_analyses`), and skips
    /// the first (hottest) levels, whose place those analyses and that budget take.
    fn skip_levels(&mut self, descent_analyses: u64) {
        if self.polish_budget > 0 {
            let schedule = self.schedule_candidates();
            self.polish_budget = (schedule / POLISH_SHARE)
                .min((schedule / DESCENTS_AND_POLISH_SHARE).saturating_sub(descent_analyses));
        }
        let inner = self.scenario.optimizer.inner_iterations.max(1) as u64;
        let skipped = usize::try_from((descent_analyses + self.polish_budget + inner / 2) / inner)
            .unwrap_or(usize::MAX)
            .min(self.total_levels.saturating_sub(1));
        for _ in 0..skipped {
            self.level += 1;
            self.temperature *= self.scenario.optimizer.cooling;
        }
    }

    /// `nsga2`: the population, the samples then any warm-start members (survival cuts it).
    fn start_population(&mut self, samples: &[(Vec<u8>, Evaluation)], warm_given: bool) {
        let mut members: Vec<Member> = samples
            .iter()
            .map(|(genome, e)| Member {
                genome: genome.clone(),
                objectives: e.objectives(),
            })
            .collect();
        if warm_given {
            members.extend(self.archive.members().iter().map(|m| Member {
                genome: m.item.genome.clone(),
                objectives: m.objectives,
            }));
        }
        let size = self.scenario.optimizer.population.max(2);
        let population = Population::new(size, members, stream(self.seed, 1), &self.encoding);
        if let Strategy::Nsga2(g) = &mut self.strategy {
            g.population = Some(population);
        }
        self.total_levels = self.planned_generations();
    }

    /// One chain: it goes on with the sample's stream `rng`, from the first sample, or from a
    /// random archive member when the run was warm-started.
    fn start_one_chain(
        &mut self,
        mut rng: ChaCha8Rng,
        mut samples: Vec<(Vec<u8>, Evaluation)>,
        warm_given: bool,
    ) {
        let (genome, obj) = if warm_given && !self.archive.is_empty() {
            let k = rng.random_range(0..self.archive.len());
            let m = &self.archive.members()[k];
            (m.item.genome.clone(), m.objectives)
        } else {
            let (g, e) = samples.swap_remove(0);
            (g, e.objectives())
        };
        let mut chain = Chain::new(0, self.energy_weights, rng);
        chain.set_current(&self.encoding, genome, obj);
        self.chains = vec![chain];
    }

    /// Several chains: each with its direction and its own stream, at the first sample, then
    /// restarted as after a level.
    fn start_chains(&mut self, first: &(Vec<u8>, Evaluation)) {
        let (w, count) = (self.energy_weights, self.chain_count());
        self.chains = (0..count)
            .map(|c| {
                let d = direction(c, count);
                let factors = [d[0] * w[0], d[1] * w[1], d[2] * w[2]];
                let mut chain = Chain::new(c, factors, stream(self.seed, 1 + c as u64));
                chain.set_current(&self.encoding, first.0.clone(), first.1.objectives());
                chain
            })
            .collect();
        self.restart_chains();
    }
}

/// 1 / sample standard deviation of each objective (1 / max(|mean|, 1) when degenerate).
fn energy_weights(samples: &[(Vec<u8>, Evaluation)]) -> [f64; 3] {
    let n = samples.len() as f64;
    let mut w = [1.0; 3];
    for (k, wk) in w.iter_mut().enumerate() {
        let xs: Vec<f64> = samples.iter().map(|(_, e)| e.objectives()[k]).collect();
        let mean = xs.iter().sum::<f64>() / n.max(1.0);
        let var = if samples.len() > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let sd = var.sqrt();
        *wk = if sd > 0.0 && sd.is_finite() {
            1.0 / sd
        } else {
            1.0 / mean.abs().max(1.0)
        };
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;
    use crate::optimize::chain::stream;

    /// A rigid `rows` x `cols` grid 4 m apart with the paper's sensors and phases and a short
    /// flight (so that an analysis stays cheap in a debug build).
    fn grid(rows: usize, cols: usize) -> Scenario {
        let mut text = String::from(
            "name = \"grid\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\n\
             horizon_steps = 30\nsettle_steps = 20\n",
        );
        for k in 0..rows * cols {
            let (x, y) = (4 * (k % cols), 4 * (k / cols));
            text.push_str(&format!(
                "[[agent]]\nname = \"G{k}\"\nstate = [{x}, 0, 1, {y}, 1, 1]\n\
                 initial_variance = 5.0\n"
            ));
        }
        text.push_str(
            "[sensors.gnss]\ncost = [0, 250, 350, 450]\nreference_variance = 1.0\n\
             [sensors.uwb]\ncost = [0, 100, 150, 200]\nreference_variance = 0.05\n\
             [sensors.vision]\ncost = [0, 150, 200, 250]\nreference_variance = 0.001\n\
             [[baseline]]\nname = \"cruise\"\nweight = 0.7\nrequirement = 0.23\n\
             [[baseline]]\nname = \"approach\"\nweight = 0.3\nrequirement = 0.17\n",
        );
        Scenario::from_toml_str(&text, "grid.toml").expect("a valid grid")
    }

    /// No MT bit of `d` links UAVs more than two rows or columns of the 4 m grid apart (a
    /// corner UAV's 8 nearest reach that far).
    fn assert_near_neighbours_only(s: &Scenario, d: &Design) {
        let n = s.n();
        for t in &d.topologies {
            for (layer, i, j) in (0..3).flat_map(|l| (0..n * n).map(move |k| (l, k / n, k % n))) {
                let (a, b) = (&s.agents[i].state, &s.agents[j].state);
                let far = (a[0] - b[0]).abs().max((a[3] - b[3]).abs()) > 8.0 + 1e-9;
                assert!(!(t.mt(layer, i, j) && far), "MT({layer}, {i}, {j}) is on");
            }
        }
    }

    #[test]
    fn a_large_swarm_finds_each_sample_within_its_structured_ladder() {
        let s = grid(4, 6);
        assert!(s.n() >= STRUCTURED_FROM);
        let encoding = Encoding::new(&s);
        let mut evaluator = Evaluator::new(&s);
        let wanted = 3;
        let mut task = StartupTask::new(stream(1, 0), wanted);
        // A sample's ladder: its shape, the levels at the top, the wider neighbourhood, the
        // filter doubled from 1 to 24 UAVs (5 times), then the richest design.
        let ladder = 1 + 1 + 1 + 5 + 1;
        let mut steps = 0;
        let richest = encoding.encode(&Design::richest(&s));
        while !task.done() {
            let done = task.repair_step(&s, &encoding, &mut |d| evaluator.evaluate(d));
            assert!(!done.is_empty());
            // Every design analysed but the richest measures only between near neighbours,
            // so its analysis stays cheap.
            for (genome, _) in done.iter().filter(|(g, _)| *g != richest) {
                let d = encoding.decode(genome);
                assert_near_neighbours_only(&s, &d);
            }
            steps += 1;
            assert!(steps <= wanted * ladder, "{steps} steps");
        }
        assert_eq!(task.found.len(), wanted);
        for (genome, e) in &task.found {
            assert!(e.feasible());
            // What was found is what the evaluator says of that genome's design.
            let again = Evaluator::new(&s).evaluate(&encoding.decode(genome));
            assert_eq!(&again, e);
        }
    }
}
