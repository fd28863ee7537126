//! The state of an exact search between two batches (docs/spec.md#exact-checkpoints): what a
//! search needs to continue exactly as it would have gone on, and its checks on resume.

use super::counts::Counts;
use crate::eval::{Evaluation, Evaluator};
use crate::model::Design;
use crate::optimize::Archive;
use crate::optimize::encoding::Encoding;
use serde::{Deserialize, Serialize};

/// The state after a batch: which SCs are decided, the relaxations of the raised SCs, the
/// front so far (the bounds compare against it) and the counts so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactState {
    /// The part's SCs after the raised ones, in cost order, already decided (whole batches).
    pub decided: u64,
    /// Per raised SC, in the order they were searched, its relaxation.
    pub relaxations: Vec<Vec<[f64; 2]>>,
    /// The front's members in member order.
    pub front: Vec<FrontMember>,
    /// The counts so far (`sc_unsearched` is 0: the SCs not decided are still to come).
    pub counts: Counts,
}

/// A member of the front: its genome ([`Encoding`]) and its objectives, which its
/// re-evaluation on resume must give bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrontMember {
    pub genome: Vec<u8>,
    pub objectives: [f64; 3],
}

impl ExactState {
    /// The state of a search: `decided` SCs after the raised ones, and the rest as given.
    pub(super) fn of(
        encoding: &Encoding,
        decided: usize,
        relaxations: Vec<Vec<[f64; 2]>>,
        archive: &Archive<(Design, Evaluation)>,
        counts: &Counts,
    ) -> Self {
        let front = archive
            .members()
            .iter()
            .map(|m| FrontMember {
                genome: encoding.encode(&m.item.0),
                objectives: m.objectives,
            })
            .collect();
        let mut counts = counts.clone();
        counts.front = archive.len() as u64;
        Self {
            decided: decided as u64,
            relaxations,
            front,
            counts,
        }
    }

    /// Checks the state against the search it continues (`fresh`: the counts a search of the
    /// same scenario and part starts with; `raised` raised SCs, of which `raised_owned` are
    /// the part's; `rest` SCs after them, decided in batches of `batch`). The message names
    /// the key that does not fit.
    pub(super) fn check(
        &self,
        fresh: &Counts,
        raised: usize,
        rest: usize,
        batch: usize,
    ) -> Result<(), String> {
        let c = &self.counts;
        let same_space = c.genomes == fresh.genomes
            && c.sc_genomes == fresh.sc_genomes
            && c.sc_physical == fresh.sc_physical
            && c.sc_repeated == fresh.sc_repeated
            && c.sc_lone_uwb == fresh.sc_lone_uwb
            && c.sc_owned == fresh.sc_owned;
        if !same_space || c.part != fresh.part || c.parts != fresh.parts {
            return Err(damaged("counts", "are not those of this scenario and part"));
        }
        let decided = usize::try_from(self.decided).unwrap_or(usize::MAX);
        if decided > rest || (decided % batch != 0 && decided != rest) {
            return Err(damaged(
                "decided",
                format!("({decided}) is not a number of whole batches of the {rest} SCs"),
            ));
        }
        if self.relaxations.len() != raised {
            return Err(damaged(
                "relaxations",
                format!("has {} SCs, the search {raised}", self.relaxations.len()),
            ));
        }
        let owned_settled = c.sc_searched + c.sc_no_design + c.sc_bounded;
        // The identities hold once the SCs still to come are counted as not reached.
        let mut whole = c.clone();
        whole.sc_unsearched = c.sc_owned.saturating_sub(owned_settled);
        let settled = owned_settled + c.sc_for_bounds;
        if !whole.consistent() || c.sc_unsearched != 0 || settled != (raised + decided) as u64 {
            return Err(damaged("counts", "do not add up to the SCs decided"));
        }
        Ok(())
    }

    /// The front re-evaluated and re-inserted in member order; each member must enter with
    /// its recorded objectives.
    pub(super) fn front(
        &self,
        encoding: &Encoding,
        ev: &mut Evaluator,
    ) -> Result<Archive<(Design, Evaluation)>, String> {
        let mut archive = Archive::new();
        for (k, m) in self.front.iter().enumerate() {
            let fits = m.genome.len() == encoding.len()
                && m.genome
                    .iter()
                    .enumerate()
                    .all(|(g, &x)| x < encoding.cardinality(g));
            let key = format!("front[{k}]");
            if !fits {
                return Err(damaged(&key, "does not fit the scenario"));
            }
            let design = encoding.decode(&m.genome);
            let e = ev.evaluate(&design);
            if e.objectives() != m.objectives {
                return Err(damaged(&key, "does not have the objectives it records"));
            }
            if !archive
                .insert(m.objectives, e.feasible(), (design, e))
                .entered()
            {
                return Err(damaged(&key, "is not a feasible, non-dominated design"));
            }
        }
        Ok(archive)
    }
}

/// The message of a value no search writes: names the key.
fn damaged(key: &str, what: impl std::fmt::Display) -> String {
    format!("the checkpoint is damaged: `state.{key}` {what}")
}
