//! Cost descents of the sensor configuration: part of the start-up of a multi-chain annealing
//! run (docs/model.md#cost-descents).
//!
//! A descent looks for a cheap sensor configuration (SC) that can meet the requirements at
//! all. It tests an SC by its *richest completion*: every measurement its hardware allows
//! switched on, one filter on UAV 1 in every baseline. More measurements never make a
//! covariance larger, so an SC whose richest completion misses a requirement misses it with
//! every topology; the feasible SCs are therefore closed under raising a level.
//!
//! From the richest design a descent takes one-step *lowerings* of the SC (a GNSS or vision
//! level down by one, the UWB of one UAV removed, the common UWB level down by one) and moves
//! to the first one that is feasible, until no lowering is: a minimal feasible SC. It takes
//! them in one of two orders ([`LoweringOrder`]): at random, or the one that saves the most
//! first, where a GNSS or vision level can also be dropped to 0 in one step (the big savings
//! of a sensor removed). Then it is kicked a few times (iterated local search): three random
//! one-step raises, then the same descent; the kicked descent's end is where the next kick
//! starts when it is no dearer. Every end (a minimal feasible SC) is offered to the archive.
//! Every analysis is a step of its own, so the annealer can run descents in parallel and in a
//! fixed order, like the start-up repair.
//!
//! A descent remembers what it has analysed and uses the same closure to skip analyses: an SC
//! below (or equal to) one found infeasible is infeasible, an SC found feasible is not analysed
//! again, and a kicked SC (a raise of a feasible one) is feasible. About half of the analyses
//! of a kicked descent would be such repeats, so skipping them lets the same budget carry more
//! kicks.

use super::encoding::{Encoding, GeneKind};
use crate::eval::Evaluation;
use crate::model::{Design, Scenario, SensorConfig};
use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Kicks (random raises followed by a descent) after the first descent.
pub const KICKS: usize = 15;
/// One-step raises per kick.
const RAISES_PER_KICK: usize = 3;

/// The order in which a descent tries the lowerings of its point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoweringOrder {
    /// The one-step lowerings and the drops, the one that saves the most first, equal
    /// savings in a random order.
    LargestSavingFirst,
    /// The one-step lowerings in a random order.
    Random,
}

/// Where a descent stands.
#[derive(Debug, Clone, PartialEq)]
enum Stage {
    /// Lowering `walk`; the genomes still to try are in `untried`.
    Lowering,
    Finished,
}

/// One cost descent: its own random stream and where it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct Descent {
    rng: ChaCha8Rng,
    stage: Stage,
    /// The feasible genome being lowered (raw: the MT bits of missing hardware stay on, so
    /// a raise restores the richest completion), its SC cost and evaluation (`None` for a
    /// kicked genome: feasible by the closure, not analysed).
    walk: Option<(Vec<u8>, f64, Option<Evaluation>)>,
    /// Lowerings of `walk` not tried yet, in the order they will be tried.
    untried: Vec<Vec<u8>>,
    /// The cheapest end of a descent so far (the point the kicks start from); the richest
    /// design before the first descent has ended.
    home: (Vec<u8>, f64, Evaluation),
    kicks_left: usize,
    /// The minimal feasible SCs the descent has ended at, each once, in the order reached
    /// (raw genomes).
    ends: Vec<(Vec<u8>, Evaluation)>,
    /// The SCs analysed and found infeasible: every SC below one of them is infeasible too.
    infeasible: Vec<SensorConfig>,
    /// The SCs analysed and found feasible, with their evaluations.
    feasible: Vec<(SensorConfig, Evaluation)>,
    /// The order in which it tries its lowerings.
    order: LoweringOrder,
}

/// Every level of `a` is at most that of `b` (UWB per UAV): `a`'s richest completion has a
/// subset of `b`'s measurements, each no more precise.
fn below(a: &SensorConfig, b: &SensorConfig) -> bool {
    let le = |x: &[u8], y: &[u8]| x.iter().zip(y).all(|(p, q)| p <= q);
    le(&a.gnss, &b.gnss) && le(&a.uwb, &b.uwb) && le(&a.vision, &b.vision)
}

impl Descent {
    /// A descent drawing from `rng`, starting at the richest design ([`richest_genome`]),
    /// whose evaluation (feasible: the run checked it) is `richest`.
    pub fn new(
        rng: ChaCha8Rng,
        scenario: &Scenario,
        encoding: &Encoding,
        richest: Evaluation,
        order: LoweringOrder,
    ) -> Self {
        Self::from_genome(
            rng,
            scenario,
            encoding,
            richest_genome(encoding),
            richest,
            order,
        )
    }

    /// A descent drawing from `rng` that starts at `genome`, a design with every sensor at
    /// the top level and every MT bit on, whose evaluation (feasible) is `evaluation`; its
    /// host genes stay as they are in every design it analyses (a lean descent's hosts,
    /// [`super::lean_hosts`]).
    pub fn from_genome(
        mut rng: ChaCha8Rng,
        scenario: &Scenario,
        encoding: &Encoding,
        genome: Vec<u8>,
        evaluation: Evaluation,
        order: LoweringOrder,
    ) -> Self {
        let richest = evaluation;
        let design = encoding.decode(&genome);
        let untried = ordered_lowerings(scenario, encoding, &genome, order, &mut rng);
        let top = (genome, design.sc.cost(scenario), richest);
        Self {
            rng,
            stage: Stage::Lowering,
            walk: Some((top.0.clone(), top.1, Some(top.2.clone()))),
            untried,
            feasible: vec![(design.sc, top.2.clone())],
            home: top,
            kicks_left: KICKS,
            infeasible: Vec::new(),
            ends: Vec::new(),
            order,
        }
    }

    /// No analysis is left to do.
    pub fn finished(&self) -> bool {
        self.stage == Stage::Finished
    }

    /// Stops the descent where it stands (the run's share of analyses for descents is spent).
    pub fn stop(&mut self) {
        self.stage = Stage::Finished;
    }

    /// The feasible designs the descent offers the archive (canonical genomes and
    /// evaluations): every minimal feasible SC it ended at, in the order reached, then the
    /// point it stopped at when that is cheaper than all of them (or the richest design, when
    /// it has neither).
    pub fn results(&self, encoding: &Encoding) -> Vec<(Vec<u8>, Evaluation)> {
        let mut out: Vec<(&[u8], &Evaluation)> =
            self.ends.iter().map(|(g, e)| (g.as_slice(), e)).collect();
        match &self.walk {
            Some((g, cost, Some(e))) if *cost < self.home.1 => out.push((g, e)),
            _ if out.is_empty() => out.push((&self.home.0, &self.home.2)),
            _ => {}
        }
        out.into_iter()
            .map(|(g, e)| (encoding.encode(&encoding.decode(g)), e.clone()))
            .collect()
    }

    /// One analysis: the genome analysed (canonical) and its evaluation when it is feasible
    /// (`analyse` returns `None` for an infeasible design, as
    /// [`crate::eval::Evaluator::evaluate_if_feasible`] does). `None` when finished.
    pub fn step(
        &mut self,
        scenario: &Scenario,
        encoding: &Encoding,
        analyse: &mut dyn FnMut(&Design) -> Option<Evaluation>,
    ) -> Option<(Vec<u8>, Option<Evaluation>)> {
        loop {
            let genome = match &self.stage {
                Stage::Finished => return None,
                Stage::Lowering => match self.untried.pop() {
                    Some(g) => g,
                    None => {
                        self.end_of_descent(scenario, encoding);
                        continue;
                    }
                },
            };
            let design = encoding.decode(&genome);
            if self.infeasible.iter().any(|b| below(&design.sc, b)) {
                continue;
            }
            if let Some((_, e)) = self.feasible.iter().find(|(f, _)| *f == design.sc) {
                let e = e.clone();
                self.move_to(
                    scenario,
                    genome,
                    design.sc.cost(scenario),
                    Some(e),
                    encoding,
                );
                continue;
            }
            let canonical = encoding.encode(&design);
            let evaluation = analyse(&design);
            match &evaluation {
                Some(e) => {
                    self.feasible.push((design.sc.clone(), e.clone()));
                    let cost = design.sc.cost(scenario);
                    self.move_to(scenario, genome, cost, Some(e.clone()), encoding);
                }
                None => self.infeasible.push(design.sc),
            }
            return Some((canonical, evaluation));
        }
    }

    /// Makes the feasible `genome` the walk's point and lowers it next.
    fn move_to(
        &mut self,
        scenario: &Scenario,
        genome: Vec<u8>,
        cost: f64,
        evaluation: Option<Evaluation>,
        encoding: &Encoding,
    ) {
        self.untried = ordered_lowerings(scenario, encoding, &genome, self.order, &mut self.rng);
        self.walk = Some((genome, cost, evaluation));
        self.stage = Stage::Lowering;
    }

    /// `walk` is a minimal feasible SC: it becomes `home` when no dearer, then the next kick.
    fn end_of_descent(&mut self, scenario: &Scenario, encoding: &Encoding) {
        if let Some((g, cost, Some(e))) = self.walk.take() {
            if !self.ends.iter().any(|(x, _)| *x == g) {
                self.ends.push((g.clone(), e.clone()));
            }
            if cost <= self.home.1 {
                self.home = (g, cost, e);
            }
        }
        self.next_kick(scenario, encoding);
    }

    /// Raises `home` at random and lowers from there (the raise of a feasible SC is feasible:
    /// not analysed); finished when no kick is left.
    fn next_kick(&mut self, scenario: &Scenario, encoding: &Encoding) {
        if self.kicks_left == 0 {
            self.stage = Stage::Finished;
            return;
        }
        self.kicks_left -= 1;
        let mut g = self.home.0.clone();
        for _ in 0..RAISES_PER_KICK {
            raise(encoding, &mut g, &mut self.rng);
        }
        let cost = encoding.decode(&g).sc.cost(scenario);
        self.move_to(scenario, g, cost, None, encoding);
    }
}

/// The richest design's genome: every sensor at the top level, every MT bit on, every UAV
/// hosted by UAV 1 (it decodes to [`Design::richest`]).
pub fn richest_genome(encoding: &Encoding) -> Vec<u8> {
    encoding
        .kinds()
        .iter()
        .enumerate()
        .map(|(g, k)| match k {
            GeneKind::Host { .. } => 0,
            _ => encoding.cardinality(g) - 1,
        })
        .collect()
}

/// The SC genes of a genome and the common UWB level's gene.
fn sc_genes(encoding: &Encoding) -> (Vec<usize>, usize) {
    let kinds = encoding.kinds();
    let genes: Vec<usize> = (0..kinds.len())
        .filter(|&g| {
            matches!(
                kinds[g],
                GeneKind::GnssLevel(_)
                    | GeneKind::UwbPresence(_)
                    | GeneKind::VisionLevel(_)
                    | GeneKind::UwbLevel
            )
        })
        .collect();
    let level = genes
        .iter()
        .copied()
        .find(|&g| kinds[g] == GeneKind::UwbLevel)
        .unwrap_or(0);
    (genes, level)
}

/// The lowerings of `genome` ([`lowerings`], drops only for the largest saving first) in
/// the order `order`, the last to be tried first.
fn ordered_lowerings(
    scenario: &Scenario,
    encoding: &Encoding,
    genome: &[u8],
    order: LoweringOrder,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<u8>> {
    let drops = order == LoweringOrder::LargestSavingFirst;
    let mut untried = lowerings(encoding, genome, drops);
    untried.shuffle(rng);
    if order == LoweringOrder::Random {
        return untried;
    }
    let mut priced: Vec<(f64, Vec<u8>)> = untried
        .into_iter()
        .map(|g| (encoding.decode(&g).sc.cost(scenario), g))
        .collect();
    // Stable: equal costs keep their random order. Dearest first, so the cheapest is popped.
    priced.sort_by(|a, b| b.0.total_cmp(&a.0));
    priced.into_iter().map(|(_, g)| g).collect()
}

/// Every lowering of the SC of `genome` that changes the design (MT bits and hosts kept: the
/// richest completion), in gene order: each lowers one SC gene by one step, and with `drops`
/// a GNSS or vision level above 1 is also dropped to 0 (the sensor removed).
fn lowerings(encoding: &Encoding, genome: &[u8], drops: bool) -> Vec<Vec<u8>> {
    let (genes, level) = sc_genes(encoding);
    let uwb_fitted = genome[level] > 0;
    let mut out = Vec::new();
    for &g in &genes {
        let lowerable = match encoding.kinds()[g] {
            GeneKind::UwbPresence(_) => uwb_fitted && genome[g] == 1,
            GeneKind::UwbLevel => {
                let present = genes.iter().any(|&p| {
                    matches!(encoding.kinds()[p], GeneKind::UwbPresence(_)) && genome[p] == 1
                });
                present && genome[g] > 0
            }
            _ => genome[g] > 0,
        };
        if lowerable {
            let mut x = genome.to_vec();
            x[g] -= 1;
            out.push(x);
        }
        let droppable = matches!(
            encoding.kinds()[g],
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_)
        ) && genome[g] > 1;
        if drops && droppable {
            let mut x = genome.to_vec();
            x[g] = 0;
            out.push(x);
        }
    }
    out
}

/// One random one-step raise of an SC gene (nothing when the drawn gene is at its top); fitting
/// UWB on a UAV while the common level is 0 also raises the level to 1.
fn raise(encoding: &Encoding, genome: &mut [u8], rng: &mut ChaCha8Rng) {
    let (genes, level) = sc_genes(encoding);
    let g = genes[rng.random_range(0..genes.len())];
    if genome[g] + 1 < encoding.cardinality(g) {
        genome[g] += 1;
        if matches!(encoding.kinds()[g], GeneKind::UwbPresence(_)) && genome[level] == 0 {
            genome[level] = 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;
    use crate::optimize::chain::stream;

    fn paper() -> Scenario {
        Scenario::from_toml_str(
            include_str!("../../scenarios/paper-3uav.toml"),
            "paper-3uav.toml",
        )
        .expect("the shipped scenario parses")
    }

    /// Every lowering lowers exactly one SC gene, by one step or (a GNSS or vision level above
    /// 1) to 0, and leaves the topology genes alone.
    #[test]
    fn lowerings_lower_one_sc_gene() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let top = richest_genome(&enc);
        assert_eq!(enc.decode(&top), Design::richest(&sc));
        assert_eq!(lowerings(&enc, &top, false).len(), 10);
        let lows = lowerings(&enc, &top, true);
        // One step: 3 GNSS, 3 UWB presence, 3 vision, the common UWB level; drops: 3 GNSS,
        // 3 vision (every level is at its top, 3).
        assert_eq!(lows.len(), 16);
        let (mut steps, mut drops) = (0, 0);
        for l in &lows {
            let diff: Vec<usize> = (0..top.len()).filter(|&g| l[g] != top[g]).collect();
            assert_eq!(diff.len(), 1);
            let g = diff[0];
            assert!(g < 3 * sc.n() + 1, "an SC gene");
            if l[g] + 1 == top[g] {
                steps += 1;
            } else {
                assert_eq!(l[g], 0);
                assert!(matches!(
                    enc.kinds()[g],
                    GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_)
                ));
                drops += 1;
            }
        }
        assert_eq!((steps, drops), (10, 6));
    }

    /// A descent tries the lowering that saves the most first: where every analysis finds
    /// the design infeasible, the first descent analyses the richest design's lowerings in
    /// order of SC cost, cheapest first, each once (a drop is tried before the one-step
    /// lowering of the same gene, which the closure would otherwise skip it under).
    #[test]
    fn a_descent_tries_the_largest_saving_first() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        let top = ev.evaluate(&Design::richest(&sc));
        let mut expected: Vec<f64> = lowerings(&enc, &richest_genome(&enc), true)
            .iter()
            .map(|g| enc.decode(g).sc.cost(&sc))
            .collect();
        expected.sort_by(f64::total_cmp);
        for seed in 1..4 {
            let mut d = Descent::new(
                stream(seed, 7),
                &sc,
                &enc,
                top.clone(),
                LoweringOrder::LargestSavingFirst,
            );
            d.kicks_left = 0;
            let mut costs = Vec::new();
            while let Some((g, e)) = d.step(&sc, &enc, &mut |_| None) {
                assert!(e.is_none());
                costs.push(enc.decode(&g).sc.cost(&sc));
            }
            assert_eq!(costs, expected);
        }
    }

    const ORDERS: [LoweringOrder; 2] = [LoweringOrder::LargestSavingFirst, LoweringOrder::Random];

    /// Seeds 1 to 3, each with both orders.
    fn seeds_and_orders() -> impl Iterator<Item = (u64, LoweringOrder)> {
        (1..4).flat_map(|seed| ORDERS.map(|order| (seed, order)))
    }

    /// A finished descent ends at a minimal feasible SC: its richest completion is feasible
    /// and that of every one-step lowering is not (checked by the plain evaluator).
    #[test]
    fn a_descent_without_kicks_ends_at_a_minimal_feasible_sc() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        for (seed, order) in seeds_and_orders() {
            let top = ev.evaluate(&Design::richest(&sc));
            let mut d = Descent::new(stream(seed, 7), &sc, &enc, top, order);
            d.kicks_left = 0;
            let mut analyses = 0;
            while d
                .step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x))
                .is_some()
            {
                analyses += 1;
            }
            let results = d.results(&enc);
            assert_eq!(results.len(), 1, "one end without kicks");
            let (genome, evaluation) = results[0].clone();
            assert!(evaluation.feasible());
            assert!(analyses > 1);
            let design = enc.decode(&genome);
            let mut rich = Design::richest(&sc);
            rich.sc = design.sc.clone();
            rich.apply_hardware_mask();
            assert_eq!(design, rich, "the richest completion of its SC");
            for l in lowerings(&enc, &genome, false) {
                assert!(!ev.evaluate(&enc.decode(&l)).feasible());
            }
        }
    }

    /// A lean descent keeps its hosts and ends at an SC that is minimal under them: its
    /// completion under those hosts is feasible, that of every one-step lowering is not
    /// (checked by the plain evaluator), and the evaluation offered is the evaluator's.
    #[test]
    fn a_lean_descent_keeps_its_hosts_and_ends_minimal_under_them() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        let richest = ev.evaluate(&Design::richest(&sc));
        let (lean, lean_evaluation) =
            super::super::lean_hosts::search(&sc, &richest, |d| ev.evaluate(d))
                .lean
                .expect("the paper's richest SC has lean hosts");
        assert_ne!(lean, Design::richest(&sc));
        for (seed, order) in seeds_and_orders() {
            let start = enc.encode(&lean);
            let evaluation = lean_evaluation.clone();
            let mut d = Descent::from_genome(stream(seed, 7), &sc, &enc, start, evaluation, order);
            d.kicks_left = 0;
            while d
                .step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x))
                .is_some()
            {}
            let (genome, evaluation) = d.results(&enc)[0].clone();
            let design = enc.decode(&genome);
            let mut completion = lean.clone();
            completion.sc = design.sc.clone();
            completion.apply_hardware_mask();
            assert_eq!(
                design, completion,
                "seed {seed}: the lean hosts' completion"
            );
            assert_eq!(ev.evaluate(&design), evaluation);
            assert!(
                design.sc.cost(&sc) < lean.sc.cost(&sc),
                "seed {seed}: it descended"
            );
            for l in lowerings(&enc, &genome, false) {
                assert!(!ev.evaluate(&enc.decode(&l)).feasible(), "seed {seed}");
            }
        }
    }

    /// Kicks never make the result dearer, and a descent is a function of its stream.
    #[test]
    fn kicks_keep_the_cheapest_end_and_descents_repeat() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        let run = |kicks: usize, order: LoweringOrder, ev: &mut Evaluator| {
            let top = ev.evaluate(&Design::richest(&sc));
            let mut d = Descent::new(stream(5, 3), &sc, &enc, top, order);
            d.kicks_left = kicks;
            let mut ends = Vec::new();
            while let Some((g, e)) = d.step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x)) {
                ends.push((g, e.is_some()));
            }
            let cheapest = d
                .results(&enc)
                .iter()
                .map(|(g, _)| enc.decode(g).sc.cost(&sc))
                .fold(f64::INFINITY, f64::min);
            (cheapest, ends)
        };
        for order in ORDERS {
            let (no_kicks, first) = run(0, order, &mut ev);
            let (kicked, with_kicks) = run(KICKS, order, &mut ev);
            assert!(kicked <= no_kicks);
            assert_eq!(&with_kicks[..first.len()], &first[..]);
            assert_eq!(run(KICKS, order, &mut ev).1, with_kicks);
        }
    }

    /// With kicks, a descent analyses no SC twice and none that an earlier analysis decides
    /// (below one found infeasible); it offers every end once, each the exact evaluation of a
    /// minimal feasible SC (every lowering checked by the evaluator, the skipped ones too).
    #[test]
    fn kicked_descents_skip_only_what_the_closure_decides() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        let mut fresh = Evaluator::new(&sc);
        for (seed, order) in seeds_and_orders() {
            let top = ev.evaluate(&Design::richest(&sc));
            let mut d = Descent::new(stream(seed, 11), &sc, &enc, top, order);
            let mut analysed: Vec<(SensorConfig, bool)> = Vec::new();
            while let Some((g, e)) = d.step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x)) {
                let x = enc.decode(&g).sc;
                assert!(
                    analysed.iter().all(|(y, _)| *y != x),
                    "seed {seed}: {x:?} analysed twice"
                );
                assert!(
                    !analysed.iter().any(|(y, f)| !f && below(&x, y)),
                    "seed {seed}: {x:?} is below an SC found infeasible"
                );
                analysed.push((x, e.is_some()));
            }
            let results = d.results(&enc);
            assert!(
                results.len() > 1,
                "seed {seed}: the kicks end somewhere new"
            );
            for (k, (g, e)) in results.iter().enumerate() {
                let design = enc.decode(g);
                assert!(
                    results[..k].iter().all(|(h, _)| h != g),
                    "an end offered twice"
                );
                assert_eq!(*e, fresh.evaluate(&design), "seed {seed}: end {k}");
                assert!(e.feasible());
                for l in lowerings(&enc, g, false) {
                    assert!(
                        !fresh.feasible(&enc.decode(&l)),
                        "seed {seed}: end {k} not minimal"
                    );
                }
            }
        }
    }
}
