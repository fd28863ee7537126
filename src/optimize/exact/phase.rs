//! One phase (baseline) of one SC: the exact 2-D (communication, computation) front of its
//! feasible blocks (docs/model.md#exact-search-one-phase).
//!
//! Under fixed hosts a block is, for the analysis and the costs, the set of its *fusions*:
//! (filter, physical measurement) pairs. Each fusion is set by one canonical MT bit; the other
//! MT settings repeat a fusion set. The search is a depth-first branch and bound over the
//! fusions in order (exclude first): a subtree is the sets between its included fusions and
//! its *top* (included plus undecided). It is cut when
//! - its top is proven infeasible (a failing ratio above 1 + [`PROOF_MARGIN`]): every set of
//!   the subtree is a subset of the top, so infeasible too;
//! - the costs of its included fusions are matched by a block of the front so far: every set
//!   of the subtree costs at least as much in both.

use super::counts::PhaseCounts;
use crate::eval::{BaselineEvaluation, Evaluator, baseline_structure};
use crate::model::design::{LAYER_LOWER, LAYER_RANGE, LAYER_UPPER};
use crate::model::{Design, Scenario, SensorConfig, Topology};
use crate::optimize::polish::{Block, insert_block};

/// A failing ratio proves every subset infeasible only above `1 +` this: ten thousand times
/// the analyses' agreement with exact arithmetic, as for covered failures
/// (docs/model.md#covered-failures).
pub const PROOF_MARGIN: f64 = 1e-6;

/// One MT bit: (layer, i, j), 0-based.
pub type Bit = (usize, usize, usize);

/// The fusions of `sc` under `host`, one canonical MT bit each: GNSS(i); per pair a < b the
/// range and the two bearings, each once into the filter of a and once into that of b (once
/// when one filter estimates both).
pub fn fusions(sc: &SensorConfig, host: &[usize]) -> Vec<Bit> {
    let n = sc.n();
    let mut out = Vec::new();
    for i in 0..n {
        if sc.gnss[i] > 0 {
            out.push((LAYER_RANGE, i, i));
        }
    }
    for a in 0..n {
        for b in a + 1..n {
            let present = [
                (LAYER_RANGE, sc.uwb[a] > 0 && sc.uwb[b] > 0),
                (LAYER_LOWER, sc.vision[a] > 0),
                (LAYER_UPPER, sc.vision[b] > 0),
            ];
            for (layer, on) in present {
                if !on {
                    continue;
                }
                // MT(a, b, layer) is used for b, MT(b, a, layer) for a.
                out.push((layer, a, b));
                if host[a] != host[b] {
                    out.push((layer, b, a));
                }
            }
        }
    }
    out
}

/// The block of `host` with the fusions of `set` (bit k: `bits[k]`).
pub fn block_topology(n: usize, host: &[usize], bits: &[Bit], set: u64) -> Topology {
    let mut t = Topology::empty(n);
    t.host = host.to_vec();
    for (k, &(layer, i, j)) in bits.iter().enumerate() {
        if set >> k & 1 == 1 {
            t.set_mt(layer, i, j, true);
        }
    }
    t
}

/// What an analysis proved about a set of fusions.
enum Check {
    Feasible(BaselineEvaluation),
    /// Infeasible, but not by the margin (or not a number): its subsets must be analysed.
    Unproven,
    /// A failing ratio above 1 + [`PROOF_MARGIN`]: every subset is infeasible.
    Infeasible,
}

/// The search of one phase of one SC over every host assignment.
pub struct PhaseSearch<'a> {
    scenario: &'a Scenario,
    evaluator: &'a mut Evaluator,
    /// The SC, with placeholder topologies (the evaluator reads only the SC).
    design: Design,
    b: usize,
    /// The front so far: feasible blocks no other beats in (communication, computation).
    pub front: Vec<Block>,
    /// Costs of the blocks whose infeasibility is not proven (ratios within the margin):
    /// the relaxation of [`super::bound`] counts them as feasible.
    pub unproven: Vec<(u64, u64)>,
    pub counts: PhaseCounts,
    /// Test only: a wrong rule that ends a host assignment at its first feasible block.
    #[cfg(test)]
    pub wrong_stop: bool,
    #[cfg(test)]
    stop: bool,
}

impl<'a> PhaseSearch<'a> {
    /// A search of phase `b` of `sc`.
    pub fn new(
        scenario: &'a Scenario,
        evaluator: &'a mut Evaluator,
        sc: &SensorConfig,
        b: usize,
    ) -> Self {
        Self {
            scenario,
            evaluator,
            design: Design {
                sc: sc.clone(),
                topologies: Vec::new(),
            },
            b,
            front: Vec::new(),
            unproven: Vec::new(),
            counts: PhaseCounts::default(),
            #[cfg(test)]
            wrong_stop: false,
            #[cfg(test)]
            stop: false,
        }
    }

    /// Searches every host assignment (`hosts`, each a host per UAV).
    pub fn run(&mut self, hosts: &[Vec<usize>]) {
        let n = self.scenario.n();
        let genes = 3 * n * n - 2 * n;
        for host in hosts {
            let bits = fusions(&self.design.sc, host);
            let k = bits.len();
            self.counts.topologies += 1u128 << genes;
            self.counts.repeated += (1u128 << genes) - (1u128 << k);
            let full = if k == 64 { u64::MAX } else { (1u64 << k) - 1 };
            match self.check(host, &bits, full) {
                Check::Infeasible => self.counts.infeasible += 1u128 << k,
                top => {
                    #[cfg(test)]
                    {
                        self.stop = false;
                    }
                    self.descend(host, &bits, 0, 0, full, top);
                }
            }
        }
    }

    /// The subtree at depth `d`: fusions below `d` decided (`included` on), the others
    /// undecided; `top` is included plus undecided, and `top_check` what its analysis proved.
    fn descend(
        &mut self,
        host: &[usize],
        bits: &[Bit],
        d: usize,
        included: u64,
        top: u64,
        top_check: Check,
    ) {
        let k = bits.len();
        let size = 1u128 << (k - d);
        #[cfg(test)]
        if self.stop {
            self.counts.bound += size;
            return;
        }
        if d == k {
            self.leaf(host, bits, top, top_check);
            return;
        }
        let (comm, comp) = self.costs(host, bits, included);
        if self
            .front
            .iter()
            .any(|f| f.result.communication_cost <= comm && f.result.computation_complexity <= comp)
        {
            self.counts.bound += size;
            return;
        }
        let without = top & !(1u64 << d);
        match self.check(host, bits, without) {
            Check::Infeasible => self.counts.infeasible += size / 2,
            c => self.descend(host, bits, d + 1, included, without, c),
        }
        self.descend(host, bits, d + 1, included | 1u64 << d, top, top_check);
    }

    /// A set with every fusion decided: its own analysis is `check`.
    fn leaf(&mut self, host: &[usize], bits: &[Bit], set: u64, check: Check) {
        self.counts.leaves += 1;
        match check {
            Check::Feasible(result) => {
                self.counts.feasible += 1;
                let topology = block_topology(self.scenario.n(), host, bits, set);
                insert_block(&mut self.front, Block { topology, result });
                #[cfg(test)]
                {
                    self.stop = self.wrong_stop;
                }
            }
            Check::Unproven => {
                let (c, p) = self.costs(host, bits, set);
                self.unproven.push((c, p));
            }
            Check::Infeasible => {}
        }
    }

    /// The (communication, computation) of a set, from the structure alone.
    fn costs(&self, host: &[usize], bits: &[Bit], set: u64) -> (u64, u64) {
        let t = block_topology(self.scenario.n(), host, bits, set);
        let st = baseline_structure(self.scenario, &self.design.sc, &t);
        (st.communication_cost, st.computation_complexity)
    }

    /// Analyses a set (one evaluation).
    fn check(&mut self, host: &[usize], bits: &[Bit], set: u64) -> Check {
        self.counts.analyses += 1;
        let t = block_topology(self.scenario.n(), host, bits, set);
        let r = self.evaluator.baseline_check(&self.design, self.b, &t);
        if r.feasible() {
            Check::Feasible(r)
        } else if r.worst_ratio > 1.0 + PROOF_MARGIN {
            Check::Infeasible
        } else {
            Check::Unproven
        }
    }
}
