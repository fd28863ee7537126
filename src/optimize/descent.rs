//! Cost descents of the sensor configuration: part of the start-up of a multi-chain annealing
//! run (docs/model.md, "Cost descents").
//!
//! A descent looks for a cheap sensor configuration (SC) that can meet the requirements at
//! all. It tests an SC by its *richest completion*: every measurement its hardware allows
//! switched on, one filter on UAV 1 in every baseline. More measurements never make a
//! covariance larger, so an SC whose richest completion misses a requirement misses it with
//! every topology; the feasible SCs are therefore closed under raising a level.
//!
//! From the richest design a descent takes, in a random order, one-step *lowerings* of the SC
//! (a GNSS or vision level down by one, the UWB of one UAV removed, the common UWB level down
//! by one) and moves to the first one that is feasible, until no lowering is: a minimal
//! feasible SC. Then it is kicked a few times (iterated local search): two random one-step
//! raises, then the same descent; the kicked descent's end replaces the descent's result when
//! it is no dearer. Every analysis is a step of its own, so the annealer can run descents in
//! parallel and in a fixed order, like the start-up repair.

use super::encoding::{Encoding, GeneKind};
use crate::eval::Evaluation;
use crate::model::{Design, Scenario};
use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Kicks (random raises followed by a descent) after the first descent.
pub const KICKS: usize = 3;
/// One-step raises per kick.
const RAISES_PER_KICK: usize = 2;

/// What the next analysis of a descent is for.
#[derive(Debug, Clone, PartialEq)]
enum Stage {
    /// Lowering `walk`; the genomes still to try are in `untried`.
    Lowering,
    /// A kicked genome is to be analysed.
    Kicked(Vec<u8>),
    Finished,
}

/// One cost descent: its own random stream and where it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct Descent {
    rng: ChaCha8Rng,
    stage: Stage,
    /// The feasible genome being lowered (raw: the MT bits of missing hardware stay on, so
    /// a raise restores the richest completion), its SC cost and evaluation.
    walk: Option<(Vec<u8>, f64, Evaluation)>,
    /// Lowerings of `walk` not tried yet, in the order they will be tried.
    untried: Vec<Vec<u8>>,
    /// The cheapest end of a descent so far (the point the kicks start from); the richest
    /// design before the first descent has ended.
    home: (Vec<u8>, f64, Evaluation),
    kicks_left: usize,
}

impl Descent {
    /// A descent drawing from `rng`, starting at the richest design ([`richest_genome`]),
    /// whose evaluation (feasible: the run checked it) is `richest`.
    pub fn new(
        mut rng: ChaCha8Rng,
        scenario: &Scenario,
        encoding: &Encoding,
        richest: Evaluation,
    ) -> Self {
        let genome = richest_genome(encoding);
        let design = encoding.decode(&genome);
        let mut untried = lowerings(encoding, &genome);
        untried.shuffle(&mut rng);
        let top = (genome, design.sc.cost(scenario), richest);
        Self {
            rng,
            stage: Stage::Lowering,
            walk: Some(top.clone()),
            untried,
            home: top,
            kicks_left: KICKS,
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

    /// The cheapest feasible design the descent has reached: canonical genome and evaluation.
    pub fn result(&self, encoding: &Encoding) -> (Vec<u8>, Evaluation) {
        let cheapest = match &self.walk {
            Some(w) if w.1 < self.home.1 => w,
            _ => &self.home,
        };
        (
            encoding.encode(&encoding.decode(&cheapest.0)),
            cheapest.2.clone(),
        )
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
                Stage::Kicked(g) => g.clone(),
                Stage::Lowering => match self.untried.pop() {
                    Some(g) => g,
                    None => {
                        self.end_of_descent(encoding);
                        continue;
                    }
                },
            };
            let design = encoding.decode(&genome);
            let canonical = encoding.encode(&design);
            let evaluation = analyse(&design);
            match (&self.stage, &evaluation) {
                (_, Some(e)) => {
                    let cost = design.sc.cost(scenario);
                    self.walk = Some((genome.clone(), cost, e.clone()));
                    self.untried = lowerings(encoding, &genome);
                    self.untried.shuffle(&mut self.rng);
                    self.stage = Stage::Lowering;
                }
                (Stage::Kicked(_), None) => self.next_kick(encoding),
                (_, None) => {}
            }
            return Some((canonical, evaluation));
        }
    }

    /// `walk` is a minimal feasible SC: it becomes `home` when no dearer, then the next kick.
    fn end_of_descent(&mut self, encoding: &Encoding) {
        if let Some(w) = self.walk.take()
            && w.1 <= self.home.1
        {
            self.home = w;
        }
        self.next_kick(encoding);
    }

    fn next_kick(&mut self, encoding: &Encoding) {
        if self.kicks_left == 0 {
            self.stage = Stage::Finished;
            return;
        }
        self.kicks_left -= 1;
        let mut g = self.home.0.clone();
        for _ in 0..RAISES_PER_KICK {
            raise(encoding, &mut g, &mut self.rng);
        }
        self.walk = None;
        self.stage = Stage::Kicked(g);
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

/// Every one-step lowering of the SC of `genome` that changes the design (MT bits and hosts
/// kept: the richest completion), in gene order.
fn lowerings(encoding: &Encoding, genome: &[u8]) -> Vec<Vec<u8>> {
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

    /// Every lowering lowers exactly one SC gene by one and leaves the topology genes alone.
    #[test]
    fn lowerings_lower_one_sc_gene() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let top = richest_genome(&enc);
        assert_eq!(enc.decode(&top), Design::richest(&sc));
        let lows = lowerings(&enc, &top);
        // 3 GNSS, 3 UWB presence, 3 vision, the common UWB level.
        assert_eq!(lows.len(), 10);
        for l in &lows {
            let diff: Vec<usize> = (0..top.len()).filter(|&g| l[g] != top[g]).collect();
            assert_eq!(diff.len(), 1);
            assert_eq!(l[diff[0]] + 1, top[diff[0]]);
            assert!(diff[0] < 3 * sc.n() + 1, "an SC gene");
        }
    }

    /// A finished descent ends at a minimal feasible SC: its richest completion is feasible
    /// and that of every one-step lowering is not (checked by the plain evaluator).
    #[test]
    fn a_descent_without_kicks_ends_at_a_minimal_feasible_sc() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        for seed in 1..4 {
            let top = ev.evaluate(&Design::richest(&sc));
            let mut d = Descent::new(stream(seed, 7), &sc, &enc, top);
            d.kicks_left = 0;
            let mut analyses = 0;
            while d
                .step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x))
                .is_some()
            {
                analyses += 1;
            }
            let (genome, evaluation) = d.result(&enc);
            assert!(evaluation.feasible());
            assert!(analyses > 1);
            let design = enc.decode(&genome);
            let mut rich = Design::richest(&sc);
            rich.sc = design.sc.clone();
            rich.apply_hardware_mask();
            assert_eq!(design, rich, "the richest completion of its SC");
            for l in lowerings(&enc, &genome) {
                assert!(!ev.evaluate(&enc.decode(&l)).feasible());
            }
        }
    }

    /// Kicks never make the result dearer, and a descent is a function of its stream.
    #[test]
    fn kicks_keep_the_cheapest_end_and_descents_repeat() {
        let sc = paper();
        let enc = Encoding::new(&sc);
        let mut ev = Evaluator::new(&sc);
        let run = |kicks: usize, ev: &mut Evaluator| {
            let top = ev.evaluate(&Design::richest(&sc));
            let mut d = Descent::new(stream(5, 3), &sc, &enc, top);
            d.kicks_left = kicks;
            let mut ends = Vec::new();
            while let Some((g, e)) = d.step(&sc, &enc, &mut |x| ev.evaluate_if_feasible(x)) {
                ends.push((g, e.is_some()));
            }
            let (g, _) = d.result(&enc);
            (enc.decode(&g).sc.cost(&sc), ends)
        };
        let (no_kicks, first) = run(0, &mut ev);
        let (kicked, with_kicks) = run(KICKS, &mut ev);
        assert!(kicked <= no_kicks);
        assert_eq!(&with_kicks[..first.len()], &first[..]);
        assert_eq!(run(KICKS, &mut ev).1, with_kicks);
    }
}
