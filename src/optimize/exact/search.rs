//! The exact search of a scenario (docs/model.md#exact-search): the raised SCs first (their
//! relaxations bound the others), then every other SC of the part from the cheapest, in
//! batches decided against the front as it stood when the batch began, so every count and
//! the front are the same whatever the thread count.

use super::counts::{Counts, PhaseCounts};
use super::phase::PhaseSearch;
use super::space::{ScCounts, SpaceSize, physical_scs, raised};
use super::state::ExactState;
use crate::eval::{CancelFlag, Evaluation, Evaluator};
use crate::model::scenario::{PRECISION_SPREAD_ACCURATE, precision_spread};
use crate::model::{Design, Scenario, SensorConfig};
use crate::optimize::Archive;
use crate::optimize::encoding::Encoding;
use crate::optimize::polish::{Block, combine_blocks, every_host_assignment};
use rayon::prelude::*;
use std::collections::HashMap;

/// SCs decided against the same state of the front, then searched in parallel.
const BATCH: usize = 64;

/// Options of a search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExactOptions {
    /// This search is part `part` (1-based) of `parts`: it owns the SCs whose position in the
    /// cost order is `part - 1` modulo `parts`.
    pub part: u64,
    pub parts: u64,
    /// Test only: a wrong rule that ends a host assignment at its first feasible block.
    #[cfg(test)]
    pub wrong_stop: bool,
    /// Test only: SCs per batch (small, so that a tiny scenario has several batches).
    #[cfg(test)]
    pub batch: usize,
}

impl ExactOptions {
    /// Part `part` (1-based) of `parts`.
    pub fn part(part: u64, parts: u64) -> Self {
        Self {
            part,
            parts,
            #[cfg(test)]
            wrong_stop: false,
            #[cfg(test)]
            batch: BATCH,
        }
    }

    /// SCs decided against one state of the front.
    fn batch(&self) -> usize {
        #[cfg(test)]
        return self.batch.max(1);
        #[cfg(not(test))]
        BATCH
    }
}

/// How a search runs: where it starts, when it stops, what it reports.
#[derive(Default)]
pub struct Session<'a> {
    /// When set, the search ends after the batch under way (the raised SCs are one batch):
    /// the front is then exact for the SCs decided, and `sc_unsearched` counts the others.
    pub stop: Option<&'a CancelFlag>,
    /// Continue from this state (a checkpoint's) instead of from the start.
    pub resume: Option<&'a ExactState>,
    /// Called with the state at the end of every batch (to write a checkpoint).
    pub on_batch: Option<&'a mut (dyn FnMut(&ExactState) + Send)>,
}

impl Default for ExactOptions {
    fn default() -> Self {
        Self::part(1, 1)
    }
}

/// Why a search was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExactError {
    #[error(
        "the design space has {genomes:.3e} genomes ({phase:.3e} topologies per phase); exact \
         search takes at most {limit:.3e} topologies per phase (4 UAVs)",
        genomes = .0.genomes, phase = .0.phase_genomes, limit = super::space::MAX_PHASE_GENOMES
    )]
    TooLarge(SpaceSize),
    #[error(
        "the precision spread is {0:.3e}, above {limit:.0e}: the analyses are not accurate to \
         the 1e-6 margin the pruning proofs need (docs/model.md#exact-search-one-phase)",
        limit = PRECISION_SPREAD_ACCURATE
    )]
    Imprecise(f64),
    #[error("part {0} of {1}: a part is 1 to the number of parts")]
    BadPart(u64, u64),
    /// A state to resume from that this search cannot have written.
    #[error("{0}")]
    BadState(String),
}

/// The result: the exact front of the part (non-dominated, one design per objective vector)
/// and the counts.
#[derive(Debug, Clone)]
pub struct ExactFront {
    pub front: Vec<(Design, Evaluation)>,
    pub counts: Counts,
}

/// What the search of one SC found.
struct ScSearch {
    /// Per phase, the feasible blocks of its front.
    fronts: Vec<Vec<Block>>,
    /// The relaxation: weighted (communication, computation) that no possibly feasible design
    /// of the SC can beat (docs/model.md#exact-search-raised-scs).
    relaxed: Vec<[f64; 2]>,
    counts: PhaseCounts,
    skipped: u64,
}

/// The checks a search runs before any work: the space is small enough and the analyses
/// accurate enough for the proofs' margin.
pub fn check(scenario: &Scenario, options: &ExactOptions) -> Result<SpaceSize, ExactError> {
    let size = SpaceSize::of(scenario);
    if !size.searchable() {
        return Err(ExactError::TooLarge(size));
    }
    let p0 = scenario
        .agents
        .iter()
        .map(|a| a.initial_variance)
        .fold(0.0, f64::max);
    let spread = precision_spread(p0, &scenario.dynamics, &scenario.sensors);
    if spread > PRECISION_SPREAD_ACCURATE {
        return Err(ExactError::Imprecise(spread));
    }
    if options.part == 0 || options.part > options.parts {
        return Err(ExactError::BadPart(options.part, options.parts));
    }
    Ok(size)
}

/// The exact front of `scenario` (of the part `options` names), run as `session` says. A
/// resumed search ends with the front and the counts of the search that was not stopped.
pub fn exact_front(
    scenario: &Scenario,
    options: &ExactOptions,
    mut session: Session<'_>,
) -> Result<ExactFront, ExactError> {
    let size = check(scenario, options)?;
    let sc_counts = ScCounts::of(scenario);
    let (owned, raised_scs) = owned_scs(scenario, options);
    let counts = Counts {
        genomes: size.genomes,
        sc_genomes: size.sc_genomes,
        sc_physical: sc_counts.physical,
        sc_repeated: sc_counts.repeated,
        sc_lone_uwb: sc_counts.lone_uwb,
        part: options.part,
        parts: options.parts,
        sc_owned: owned.len() as u64,
        ..Counts::default()
    };
    let rest: Vec<&SensorConfig> = owned.iter().filter(|s| !raised_scs.contains(s)).collect();
    let mut search = Search {
        scenario,
        weights: scenario.normalized_weights(),
        base: Evaluator::new(scenario),
        hosts: every_host_assignment(scenario.n()).collect(),
        #[cfg(test)]
        wrong_stop: options.wrong_stop,
        encoding: Encoding::new(scenario),
        archive: Archive::new(),
        relaxations: HashMap::new(),
        counts,
    };
    let batch = options.batch();
    let mut decided = match session.resume {
        Some(state) => {
            search
                .restore(state, &raised_scs, rest.len(), batch)
                .map_err(ExactError::BadState)?;
            usize::try_from(state.decided).unwrap_or(usize::MAX)
        }
        None => {
            search.raised(&raised_scs, &owned);
            search.report(&mut session, 0, &raised_scs);
            0
        }
    };
    for chunk in rest[decided..].chunks(batch) {
        if session.stop.is_some_and(CancelFlag::is_set) {
            search.counts.sc_unsearched += chunk.len() as u64;
        } else {
            search.batch(chunk);
            decided += chunk.len();
            search.report(&mut session, decided, &raised_scs);
        }
    }
    let mut front: Vec<(Design, Evaluation)> = search
        .archive
        .members()
        .iter()
        .map(|m| m.item.clone())
        .collect();
    front.sort_by(|a, b| {
        crate::model::archive_file::objective_order(&a.1.objectives(), &b.1.objectives())
    });
    search.counts.front = front.len() as u64;
    Ok(ExactFront {
        front,
        counts: search.counts,
    })
}

/// The part's SCs in cost order, and their raised SCs in order of first appearance.
fn owned_scs(
    scenario: &Scenario,
    options: &ExactOptions,
) -> (Vec<SensorConfig>, Vec<SensorConfig>) {
    let mut scs = physical_scs(scenario);
    scs.sort_by(|a, b| a.cost(scenario).total_cmp(&b.cost(scenario)));
    let owned: Vec<SensorConfig> = scs
        .into_iter()
        .enumerate()
        .filter(|(i, _)| *i as u64 % options.parts == options.part - 1)
        .map(|(_, sc)| sc)
        .collect();
    let top = scenario.sensors.max_level();
    let mut raised_scs: Vec<SensorConfig> = Vec::new();
    for sc in &owned {
        let r = raised(sc, top);
        if !raised_scs.contains(&r) {
            raised_scs.push(r);
        }
    }
    (owned, raised_scs)
}

/// The state of a search.
struct Search<'a> {
    scenario: &'a Scenario,
    weights: Vec<f64>,
    /// The evaluator whose caches every thread shares.
    base: Evaluator,
    hosts: Vec<Vec<usize>>,
    #[cfg(test)]
    wrong_stop: bool,
    /// The genomes of the states reported.
    encoding: Encoding,
    archive: Archive<(Design, Evaluation)>,
    /// Per raised SC, its relaxation.
    relaxations: HashMap<SensorConfig, Vec<[f64; 2]>>,
    counts: Counts,
}

impl Search<'_> {
    /// Searches the raised SCs (one batch): their relaxations bound the others.
    fn raised(&mut self, raised_scs: &[SensorConfig], owned: &[SensorConfig]) {
        let results = self.search_all(raised_scs);
        for (sc, r) in raised_scs.iter().zip(results) {
            if owned.contains(sc) {
                self.counts.sc_searched += 1;
            } else {
                self.counts.sc_for_bounds += 1;
            }
            self.relaxations.insert(sc.clone(), r.relaxed.clone());
            self.offer(sc, r);
        }
    }

    /// Takes the relaxations, the front and the counts of a state, once they are checked.
    fn restore(
        &mut self,
        state: &ExactState,
        raised_scs: &[SensorConfig],
        rest: usize,
        batch: usize,
    ) -> Result<(), String> {
        state.check(&self.counts, raised_scs.len(), rest, batch)?;
        let mut ev = self.base.sharing_caches();
        self.archive = state.front(&self.encoding, &mut ev)?;
        for (sc, r) in raised_scs.iter().zip(&state.relaxations) {
            self.relaxations.insert(sc.clone(), r.clone());
        }
        self.counts = state.counts.clone();
        Ok(())
    }

    /// Gives the state after `decided` SCs past the raised ones to the session's reporter.
    fn report(&self, session: &mut Session<'_>, decided: usize, raised_scs: &[SensorConfig]) {
        if let Some(on_batch) = session.on_batch.as_mut() {
            let relaxations = raised_scs
                .iter()
                .map(|sc| self.relaxations[sc].clone())
                .collect();
            let state = ExactState::of(
                &self.encoding,
                decided,
                relaxations,
                &self.archive,
                &self.counts,
            );
            on_batch(&state);
        }
    }

    /// Searches `scs` in parallel; results in their order.
    fn search_all(&self, scs: &[SensorConfig]) -> Vec<ScSearch> {
        scs.par_iter()
            .map(|sc| {
                let mut ev = self.base.sharing_caches();
                self.search_sc(&mut ev, sc)
            })
            .collect()
    }

    /// Decides a batch of SCs against the front as it stands, then searches the rest.
    fn batch(&mut self, batch: &[&SensorConfig]) {
        let top = self.scenario.sensors.max_level();
        let mut todo = Vec::new();
        for &sc in batch {
            // Every owned SC's raised SC was searched first, so its relaxation is there.
            let relaxed = &self.relaxations[&raised(sc, top)];
            let cost = sc.cost(self.scenario);
            if relaxed.is_empty() {
                self.counts.sc_no_design += 1;
            } else if relaxed
                .iter()
                .all(|p| !self.archive.would_enter([cost, p[0], p[1]]))
            {
                self.counts.sc_bounded += 1;
            } else {
                todo.push(sc.clone());
            }
        }
        let results = self.search_all(&todo);
        for (sc, r) in todo.iter().zip(results) {
            self.counts.sc_searched += 1;
            self.offer(sc, r);
        }
    }

    /// Offers an SC's designs (the weighted Minkowski sum of its phases' fronts) to the front.
    fn offer(&mut self, sc: &SensorConfig, r: ScSearch) {
        self.counts.phases.add(&r.counts);
        self.counts.phases_skipped += r.skipped;
        if r.fronts.iter().any(Vec::is_empty) {
            return;
        }
        self.counts.combinations += r.fronts.iter().map(|f| f.len() as u128).product::<u128>();
        let designs = combine_blocks(self.scenario, sc, &r.fronts, &self.weights);
        self.counts.combinations_kept += designs.len() as u128;
        for (d, e) in designs {
            self.counts.offered += 1;
            let objectives = e.objectives();
            self.archive.insert(objectives, e.feasible(), (d, e));
        }
    }

    /// Searches every phase of `sc`; stops at a phase with no possibly feasible block (the SC
    /// then has no feasible design, and its relaxation is empty).
    fn search_sc(&self, ev: &mut Evaluator, sc: &SensorConfig) -> ScSearch {
        let nb = self.scenario.baselines.len();
        let mut out = ScSearch {
            fronts: Vec::with_capacity(nb),
            relaxed: Vec::new(),
            counts: PhaseCounts::default(),
            skipped: 0,
        };
        let mut relaxed_phases: Vec<Vec<(u64, u64)>> = Vec::with_capacity(nb);
        for b in 0..nb {
            let mut p = PhaseSearch::new(self.scenario, ev, sc, b);
            #[cfg(test)]
            {
                p.wrong_stop = self.wrong_stop;
            }
            p.run(&self.hosts);
            out.counts.add(&p.counts);
            let mut pairs: Vec<(u64, u64)> = p
                .front
                .iter()
                .map(|f| (f.result.communication_cost, f.result.computation_complexity))
                .collect();
            pairs.extend(p.unproven.iter().copied());
            let empty = pairs.is_empty();
            out.fronts.push(p.front);
            relaxed_phases.push(pairs);
            if empty {
                out.skipped = (nb - b - 1) as u64;
                break;
            }
        }
        if relaxed_phases.len() == nb {
            out.relaxed = super::bound::weighted_sums(&relaxed_phases, &self.weights);
        }
        out
    }
}
