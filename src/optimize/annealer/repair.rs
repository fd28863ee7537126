//! The start-up repair's moves: *enrichments* of a genome, each strictly richer (a sensor level
//! raised by one, UWB fitted on a UAV, a measurement switched on whose hardware is fitted, two
//! filters of a baseline merged into one), `1 + (available enrichments) / 10` per round. Every
//! enrichment strictly increases the richness, so the repair ends, at the latest at a design
//! with everything on and one filter, which has the richest design's covariance and is
//! feasible.

use crate::optimize::encoding::{Encoding, GeneKind};
use rand::Rng;

/// One enrichment of a genome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Enrichment {
    /// Set gene `g` to `value` (a higher level, UWB fitted, a measurement on).
    Set { g: usize, value: u8 },
    /// In baseline `b`, move every UAV hosted by `from` to `to`.
    Merge { b: usize, from: u8, to: u8 },
}

/// One round of the start-up repair on `genome`: `1 + (available enrichments) / 10` of them,
/// drawn without repetition from `rng` and applied. False (and nothing changed) when none is
/// available: everything is on and each baseline has one filter.
pub fn repair_round(encoding: &Encoding, genome: &mut [u8], rng: &mut impl Rng) -> bool {
    let mut moves = enrichments(encoding, genome);
    if moves.is_empty() {
        return false;
    }
    let rounds = 1 + moves.len() / 10;
    for _ in 0..rounds.min(moves.len()) {
        let k = rng.random_range(0..moves.len());
        let m = moves.swap_remove(k);
        apply_enrichment(encoding, genome, m);
    }
    true
}

/// The enrichments available on a genome.
fn enrichments(encoding: &Encoding, genome: &[u8]) -> Vec<Enrichment> {
    let mut out = Vec::new();
    for (g, k) in encoding.kinds().iter().enumerate() {
        let top = encoding.cardinality(g).saturating_sub(1);
        match *k {
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_) | GeneKind::UwbLevel
                if genome[g] < top =>
            {
                out.push(Enrichment::Set {
                    g,
                    value: genome[g] + 1,
                });
            }
            GeneKind::UwbPresence(_) if genome[g] == 0 => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            GeneKind::Mt { .. } if genome[g] == 0 && encoding.is_live(genome, g) => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            _ => {}
        }
    }
    let n = encoding.n();
    for b in 0..encoding.baselines() {
        let at = encoding.host_offset(b);
        let mut hosts: Vec<u8> = genome[at..at + n].to_vec();
        hosts.sort_unstable();
        hosts.dedup();
        for &from in &hosts {
            for &to in &hosts {
                if from != to {
                    out.push(Enrichment::Merge { b, from, to });
                }
            }
        }
    }
    out
}

fn apply_enrichment(encoding: &Encoding, genome: &mut [u8], m: Enrichment) {
    match m {
        Enrichment::Set { g, value } => genome[g] = genome[g].max(value),
        Enrichment::Merge { b, from, to } => {
            let at = encoding.host_offset(b);
            for h in &mut genome[at..at + encoding.n()] {
                if *h == from {
                    *h = to;
                }
            }
        }
    }
}
