//! What exact search did, as counts that add up (docs/model.md#exact-search-certificate):
//! every candidate of the space is either removed by a named rule or evaluated.

use serde::{Deserialize, Serialize};

/// The blocks of the phases searched (one SC, one phase, every host assignment; summed over
/// the searches). `topologies = repeated + infeasible + bound + leaves`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhaseCounts {
    /// Topology genomes (MT bits and FT genes) searched.
    pub topologies: u128,
    /// Genomes that repeat a set of fusions (bits without hardware, a second bit of a
    /// measurement into the same filter): docs/model.md#exact-search-redundant-genes.
    pub repeated: u128,
    /// Fusion sets under a top proven infeasible (docs/model.md#exact-search-one-phase).
    pub infeasible: u128,
    /// Fusion sets whose costs a block already found matches or beats.
    pub bound: u128,
    /// Fusion sets reached whole: each is its own analysis's answer.
    pub leaves: u128,
    /// Leaves found feasible.
    pub feasible: u128,
    /// Analyses (one baseline each).
    pub analyses: u128,
}

impl PhaseCounts {
    /// Adds `other` to these counts.
    pub fn add(&mut self, other: &PhaseCounts) {
        self.topologies += other.topologies;
        self.repeated += other.repeated;
        self.infeasible += other.infeasible;
        self.bound += other.bound;
        self.leaves += other.leaves;
        self.feasible += other.feasible;
        self.analyses += other.analyses;
    }

    /// The rules and the leaves account for every topology.
    pub fn consistent(&self) -> bool {
        self.repeated + self.infeasible + self.bound + self.leaves == self.topologies
            && self.feasible <= self.leaves
    }
}

/// The counts of one exact search (or of a part of one).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Genomes of the whole space (docs/spec.md §6), a float (it can exceed 10^38).
    pub genomes: f64,
    /// SC genomes of the whole space; `= sc_physical + sc_repeated + sc_lone_uwb`.
    pub sc_genomes: u64,
    pub sc_physical: u64,
    pub sc_repeated: u64,
    pub sc_lone_uwb: u64,
    /// The part: `part` of `parts` (1-based), and the physical SCs it owns;
    /// `sc_owned = sc_searched + sc_no_design + sc_bounded + sc_unsearched`.
    pub part: u64,
    pub parts: u64,
    pub sc_owned: u64,
    /// Owned SCs searched phase by phase.
    pub sc_searched: u64,
    /// Owned SCs with no feasible design: their raised SC has none (relaxation).
    pub sc_no_design: u64,
    /// Owned SCs whose every design the front so far matches or beats (relaxation).
    pub sc_bounded: u64,
    /// Owned SCs not reached: the search was stopped (a signal) before their batch.
    pub sc_unsearched: u64,
    /// SCs of other parts searched only for their relaxation (raised SCs).
    pub sc_for_bounds: u64,
    /// Blocks of every phase searched (owned and for bounds).
    pub phases: PhaseCounts,
    /// Phases not searched: an earlier phase of the same SC has no possibly feasible block.
    pub phases_skipped: u64,
    /// Per SC searched, the combinations of its phases' fronts (the product of their sizes),
    /// and those on its own front after the weighted Minkowski sum.
    pub combinations: u128,
    pub combinations_kept: u128,
    /// Designs offered to the 3-D front, and the front's size at the end.
    pub offered: u64,
    pub front: u64,
}

impl Counts {
    /// Every identity of the counts holds.
    pub fn consistent(&self) -> bool {
        let scs = self.sc_physical + self.sc_repeated + self.sc_lone_uwb == self.sc_genomes;
        let owned = self.sc_searched + self.sc_no_design + self.sc_bounded + self.sc_unsearched
            == self.sc_owned;
        let part = self.parts >= 1 && (1..=self.parts).contains(&self.part);
        scs && owned
            && part
            && self.phases.consistent()
            && self.combinations_kept <= self.combinations
            && self.front <= self.offered
    }
}
