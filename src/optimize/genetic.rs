//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan, 2002) on coopnav's genome: the `nsga2`
//! algorithm of `[optimizer] algorithm` (docs/model.md#the-nsga2-algorithm). Pure data and
//! functions; the annealer's run loop evaluates the children (in parallel) and calls back.
//!
//! - **Population**: `population` feasible designs (the start-up's repaired random designs).
//! - **Children**: parents drawn by binary tournament on rank, then crowding distance. With
//!   probability [`CROSSOVER`] the child takes the SC block from either parent and each
//!   baseline's MT/FT block from either parent (*block crossover*: a baseline's block keeps its
//!   meaning with the SC it came with or the other parent's, and a baseline's cost and
//!   feasibility depend only on the SC and that block). Then the adaptive move
//!   ([`adaptive_move`]), redrawn up to [`REDRAWS`] times while the child is a design the run
//!   has already analysed.
//! - **Constraint**: an infeasible child never enters the population (the population is always
//!   feasible, so Deb's constrained domination reduces to this).
//! - **Survival**: the elitist NSGA-II survival on rank and crowding distance over parents and
//!   feasible children.
//!
//! Everything random comes from the population's own stream, drawn in a fixed order, so the
//! children of a generation do not depend on the order or the threads in which they are
//! evaluated.

use super::archive::dominates;
use super::encoding::Encoding;
use super::neighbourhood::adaptive_move;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Probability that a child is a block crossover of its two parents.
pub const CROSSOVER: f64 = 0.9;
/// How often a child that repeats an analysed design is moved again.
pub const REDRAWS: usize = 20;

/// A population member: a feasible design's genome and objectives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Member {
    pub genome: Vec<u8>,
    pub objectives: [f64; 3],
}

/// Non-dominated sorting: the fronts of `points` as index lists, best first ([`dominates`]:
/// objective vectors equal within its tolerance share a front).
pub fn fronts(points: &[[f64; 3]]) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut beaten_by = vec![0usize; n];
    let mut beats: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..n {
            if i != j && dominates(&points[i], &points[j]) {
                beats[i].push(j);
                beaten_by[j] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| beaten_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &beats[i] {
                beaten_by[j] -= 1;
                if beaten_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        out.push(current);
        current = next;
    }
    out
}

/// The crowding distance of each member of `front` (indices into `points`): infinite at the
/// ends of every objective, otherwise the sum over objectives of the normalised gap between
/// the two neighbours.
pub fn crowding(points: &[[f64; 3]], front: &[usize]) -> Vec<f64> {
    let mut d = vec![0.0; front.len()];
    for k in [0, 1, 2] {
        let key = |i: usize| points[front[i]][k];
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
        let (Some(&first), Some(&last)) = (order.first(), order.last()) else {
            continue;
        };
        d[first] = f64::INFINITY;
        d[last] = f64::INFINITY;
        let span = key(last) - key(first);
        if span > 0.0 {
            for w in 1..order.len().saturating_sub(1) {
                d[order[w]] += (key(order[w + 1]) - key(order[w - 1])) / span;
            }
        }
    }
    d
}

/// Rank (front number) and crowding distance of every point.
pub fn rank_and_crowding(points: &[[f64; 3]]) -> (Vec<usize>, Vec<f64>) {
    let mut rank = vec![0; points.len()];
    let mut crowd = vec![0.0; points.len()];
    for (r, front) in fronts(points).iter().enumerate() {
        for (k, d) in crowding(points, front).into_iter().enumerate() {
            rank[front[k]] = r;
            crowd[front[k]] = d;
        }
    }
    (rank, crowd)
}

/// NSGA-II survival: the indices of the `size` points kept (whole fronts, best first; the
/// front that does not fit by decreasing crowding distance), in increasing order.
pub fn survivors(points: &[[f64; 3]], size: usize) -> Vec<usize> {
    let mut kept = Vec::with_capacity(size.min(points.len()));
    for front in fronts(points) {
        if kept.len() + front.len() <= size {
            kept.extend_from_slice(&front);
            continue;
        }
        let d = crowding(points, &front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&x, &y| d[y].total_cmp(&d[x]).then(x.cmp(&y)));
        let room = size - kept.len();
        kept.extend(order.into_iter().take(room).map(|k| front[k]));
        break;
    }
    kept.sort_unstable();
    kept
}

/// A 64-bit FNV-1a hash of a canonical genome (stable across builds, for checkpoints).
pub fn genome_hash(canonical: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in canonical {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The state of an NSGA-II run between two steps (plain data: checkpoints hold it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Population {
    /// The population size.
    pub size: usize,
    /// The current (feasible) population.
    pub members: Vec<Member>,
    /// The stream every draw comes from.
    pub rng: ChaCha8Rng,
    /// This generation's children (raw genomes), all drawn before any is evaluated.
    pub children: Vec<Vec<u8>>,
    /// The objectives of the children evaluated so far, in order (`None`: infeasible).
    pub results: Vec<Option<[f64; 3]>>,
    /// Hashes ([`genome_hash`]) of every canonical genome analysed or drawn as a child.
    pub seen: BTreeSet<u64>,
    /// Generations completed.
    pub generation: usize,
}

impl Population {
    /// A population of `members` (at most `size` are kept, by survival) drawing from `rng`.
    pub fn new(size: usize, members: Vec<Member>, rng: ChaCha8Rng, encoding: &Encoding) -> Self {
        let seen = members
            .iter()
            .map(|m| genome_hash(&encoding.canonical(&m.genome)))
            .collect();
        let mut p = Self {
            size: size.max(2),
            members,
            rng,
            children: Vec::new(),
            results: Vec::new(),
            seen,
            generation: 0,
        };
        p.cut_to_size();
        p
    }

    fn cut_to_size(&mut self) {
        if self.members.len() > self.size {
            let points: Vec<[f64; 3]> = self.members.iter().map(|m| m.objectives).collect();
            let keep = survivors(&points, self.size);
            let mut all = std::mem::take(&mut self.members);
            let mut k = 0;
            all.retain(|_| {
                let kept = keep.binary_search(&k).is_ok();
                k += 1;
                kept
            });
            self.members = all;
        }
    }

    /// Whether a generation is under way (children drawn, not all evaluated).
    pub fn breeding(&self) -> bool {
        !self.children.is_empty()
    }

    /// Draws the next generation's `count` children (see the module documentation).
    pub fn breed(&mut self, encoding: &Encoding, count: usize) {
        self.children.clear();
        self.results.clear();
        let n = self.members.len();
        if n == 0 || count == 0 {
            return;
        }
        let points: Vec<[f64; 3]> = self.members.iter().map(|m| m.objectives).collect();
        let (rank, crowd) = rank_and_crowding(&points);
        let nb = encoding.baselines();
        let bounds: Vec<usize> = std::iter::once(0)
            .chain((0..nb).map(|b| encoding.baseline_offset(b)))
            .chain([encoding.len()])
            .collect();
        let rng = &mut self.rng;
        for _ in 0..count {
            let mut pick = || {
                let a = rng.random_range(0..n);
                let b = rng.random_range(0..n);
                if rank[a] < rank[b] || (rank[a] == rank[b] && crowd[a] > crowd[b]) {
                    a
                } else {
                    b
                }
            };
            let (a, b) = (pick(), pick());
            let mut child = self.members[a].genome.clone();
            if rng.random::<f64>() < CROSSOVER {
                for w in bounds.windows(2) {
                    if rng.random_bool(0.5) {
                        child[w[0]..w[1]].copy_from_slice(&self.members[b].genome[w[0]..w[1]]);
                    }
                }
            }
            let mut candidate = adaptive_move(encoding, &child, rng);
            let mut hash = genome_hash(&encoding.canonical(&candidate));
            for _ in 0..REDRAWS {
                if !self.seen.contains(&hash) {
                    break;
                }
                candidate = adaptive_move(encoding, &candidate, rng);
                hash = genome_hash(&encoding.canonical(&candidate));
            }
            self.seen.insert(hash);
            self.children.push(candidate);
        }
    }

    /// Indices of the children not evaluated yet, at most `max` of them, in order.
    pub fn pending(&self, max: usize) -> std::ops::Range<usize> {
        let start = self.results.len();
        start..(start + max).min(self.children.len())
    }

    /// Records the results of the next children in order; when the generation is complete,
    /// applies the survival and returns true.
    pub fn record(&mut self, results: impl IntoIterator<Item = Option<[f64; 3]>>) -> bool {
        self.results.extend(results);
        if self.results.len() < self.children.len() {
            return false;
        }
        let children = std::mem::take(&mut self.children);
        for (genome, r) in children.into_iter().zip(std::mem::take(&mut self.results)) {
            if let Some(objectives) = r {
                self.members.push(Member { genome, objectives });
            }
        }
        self.cut_to_size();
        self.generation += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;
    use proptest::prelude::*;
    use rand::SeedableRng;

    fn brute_rank(points: &[[f64; 3]]) -> Vec<usize> {
        // Rank r: dominated only by points of rank < r (peeling, by brute force).
        let n = points.len();
        let mut rank = vec![usize::MAX; n];
        let mut r = 0;
        while rank.contains(&usize::MAX) {
            let layer: Vec<usize> = (0..n)
                .filter(|&i| rank[i] == usize::MAX)
                .filter(|&i| {
                    !(0..n).any(|j| rank[j] == usize::MAX && dominates(&points[j], &points[i]))
                })
                .collect();
            for i in layer {
                rank[i] = r;
            }
            r += 1;
        }
        rank
    }

    proptest! {
        #[test]
        fn fronts_are_the_peeled_layers(
            pts in prop::collection::vec((0u8..6, 0u8..6, 0u8..6), 0..40)
        ) {
            let points: Vec<[f64; 3]> = pts
                .iter()
                .map(|&(a, b, c)| [f64::from(a), f64::from(b), f64::from(c)])
                .collect();
            let (rank, _) = rank_and_crowding(&points);
            prop_assert_eq!(rank, brute_rank(&points));
        }

        #[test]
        fn survival_keeps_whole_better_fronts(
            pts in prop::collection::vec((0u8..6, 0u8..6, 0u8..6), 1..40),
            size in 1usize..40
        ) {
            let points: Vec<[f64; 3]> = pts
                .iter()
                .map(|&(a, b, c)| [f64::from(a), f64::from(b), f64::from(c)])
                .collect();
            let kept = survivors(&points, size);
            prop_assert_eq!(kept.len(), size.min(points.len()));
            prop_assert!(kept.windows(2).all(|w| w[0] < w[1]));
            let rank = brute_rank(&points);
            let worst_kept = kept.iter().map(|&i| rank[i]).max().unwrap_or(0);
            for (i, &r) in rank.iter().enumerate() {
                if r < worst_kept {
                    prop_assert!(kept.contains(&i), "point {} of a better front dropped", i);
                }
            }
        }
    }

    #[test]
    fn crowding_of_a_line_by_hand() {
        // Four points on a line: ends infinite, inner ones (gap / span) summed over 3 axes.
        let points = [
            [0.0, 3.0, 0.0],
            [1.0, 2.0, 0.0],
            [3.0, 1.0, 0.0],
            [4.0, 0.0, 0.0],
        ];
        let d = crowding(&points, &[0, 1, 2, 3]);
        assert!(d[0].is_infinite() && d[3].is_infinite());
        // Point 1: x (3-0)/4, y (3-1)/3, z span 0.
        assert!((d[1] - (0.75 + 2.0 / 3.0)).abs() < 1e-12);
        assert!((d[2] - ((4.0 - 1.0) / 4.0 + (2.0 - 0.0) / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn children_are_new_and_drawn_from_the_stream_alone() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let members: Vec<Member> = (0..10)
            .map(|k| Member {
                genome: e.random(&mut rng),
                objectives: [k as f64, 10.0 - k as f64, 1.0],
            })
            .collect();
        let mut a = Population::new(8, members.clone(), ChaCha8Rng::seed_from_u64(5), &e);
        assert_eq!(a.members.len(), 8);
        let mut b = a.clone();
        a.breed(&e, 30);
        b.breed(&e, 30);
        assert_eq!(a.children, b.children);
        assert_eq!(a.children.len(), 30);
        for m in &members {
            let h = genome_hash(&e.canonical(&m.genome));
            let repeats = a
                .children
                .iter()
                .filter(|c| genome_hash(&e.canonical(c)) == h)
                .count();
            assert_eq!(repeats, 0, "a child repeats a member");
        }
        // Results recorded in two batches or one give the same population.
        let results: Vec<Option<[f64; 3]>> = (0..30)
            .map(|k| (k % 3 != 0).then_some([0.5 * k as f64, 20.0 - k as f64, 0.5]))
            .collect();
        let mut c = a.clone();
        assert!(!a.record(results[..11].iter().copied()));
        assert!(a.record(results[11..].iter().copied()));
        assert!(c.record(results.iter().copied()));
        assert_eq!(a, c);
        assert_eq!(a.generation, 1);
        assert_eq!(a.members.len(), 8);
        assert!(!a.breeding());
    }
}
