//! Neighbourhood operators: the paper's (docs/spec.md §6) and coopnav's default `Adaptive`.
//!
//! **Paper**: every gene changes independently with probability `p_nbhd`; a bit flips, a
//! multi-valued gene takes one of its other values uniformly. With 58 genes (the paper's
//! scenario) and `p_nbhd = 0.35` about 20 genes change per move, so a candidate is nearly a
//! random design and most candidates are infeasible.
//!
//! **Adaptive** (the default): a small move. The number of changed genes is `1 + G`, where `G`
//! is geometric with mean `m − 1` and `m = clamp(L / 24, 1.5, 4)` for a genome of `L` genes
//! (m ≈ 2.4 for the paper's 58 genes): mostly one or two genes, occasionally more, growing
//! slowly with the problem size. The genes are drawn without repetition among the *live* genes
//! only ([`Encoding::is_live`]: MT bits whose hardware is fitted, UWB presence bits while the
//! common UWB level is non-zero, and every level and host gene), so no candidate is wasted on a
//! change the hardware mask would erase. Each drawn gene takes one of its other values
//! uniformly, except sensor levels, which move by one step up or down (a level rarely jumps
//! from 0 to the top and back), keeping most candidates near the feasible region.

use super::encoding::{Encoding, GeneKind};
use crate::model::Neighbourhood;
use rand::Rng;

/// The paper's operator on `genome` with change probability `p`.
pub fn paper_move(encoding: &Encoding, genome: &[u8], p: f64, rng: &mut impl Rng) -> Vec<u8> {
    let mut out = genome.to_vec();
    for (g, v) in out.iter_mut().enumerate() {
        let draw: f64 = rng.random();
        if draw < p {
            *v = other_value(encoding.cardinality(g), *v, rng);
        }
    }
    out
}

/// Mean number of genes the adaptive operator changes for a genome of `len` genes.
pub fn adaptive_mean(len: usize) -> f64 {
    (len as f64 / 24.0).clamp(1.5, 4.0)
}

/// The adaptive operator on `genome` (see the module documentation).
pub fn adaptive_move(encoding: &Encoding, genome: &[u8], rng: &mut impl Rng) -> Vec<u8> {
    let mut out = genome.to_vec();
    let mut live: Vec<usize> = (0..encoding.len())
        .filter(|&g| encoding.cardinality(g) > 1 && encoding.is_live(genome, g))
        .collect();
    if live.is_empty() {
        return out;
    }
    // 1 + geometric(mean m - 1): continue with probability q = (m - 1) / m.
    let m = adaptive_mean(encoding.len());
    let q = (m - 1.0) / m;
    let mut count = 1;
    while count < live.len() && rng.random::<f64>() < q {
        count += 1;
    }
    for _ in 0..count {
        let k = rng.random_range(0..live.len());
        let g = live.swap_remove(k);
        let card = encoding.cardinality(g);
        out[g] = match encoding.kind(g) {
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_) | GeneKind::UwbLevel => {
                step_level(out[g], card, rng)
            }
            _ => other_value(card, out[g], rng),
        };
    }
    out
}

/// One step of the chosen operator.
pub fn neighbour(
    kind: Neighbourhood,
    encoding: &Encoding,
    genome: &[u8],
    p_nbhd: f64,
    rng: &mut impl Rng,
) -> Vec<u8> {
    match kind {
        Neighbourhood::Paper => paper_move(encoding, genome, p_nbhd, rng),
        Neighbourhood::Adaptive => adaptive_move(encoding, genome, rng),
    }
}

/// A value of `0..card` other than `v`, uniformly (`v` itself when there is no other).
fn other_value(card: u8, v: u8, rng: &mut impl Rng) -> u8 {
    if card < 2 {
        return v;
    }
    let w = rng.random_range(0..card - 1);
    if w >= v { w + 1 } else { w }
}

/// A level one step up or down (up from 0, down from the top).
fn step_level(v: u8, card: u8, rng: &mut impl Rng) -> u8 {
    let top = card.saturating_sub(1);
    if v == 0 {
        1.min(top)
    } else if v >= top {
        top - 1
    } else if rng.random_bool(0.5) {
        v + 1
    } else {
        v - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn other_value_never_returns_the_same() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for card in 2..6u8 {
            for v in 0..card {
                for _ in 0..50 {
                    let w = other_value(card, v, &mut rng);
                    assert!(w < card && w != v);
                }
            }
        }
    }

    #[test]
    fn adaptive_changes_at_least_one_live_gene() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..300 {
            let g = e.random(&mut rng);
            let h = adaptive_move(&e, &g, &mut rng);
            let changed: Vec<usize> = (0..e.len()).filter(|&k| g[k] != h[k]).collect();
            assert!(!changed.is_empty());
            assert!(changed.iter().all(|&k| e.is_live(&g, k)));
        }
    }

    #[test]
    fn step_level_moves_by_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for v in 0..4u8 {
            for _ in 0..20 {
                let w = step_level(v, 4, &mut rng);
                assert_eq!((i16::from(w) - i16::from(v)).abs(), 1);
            }
        }
    }
}
