//! Structured start designs for large swarms (docs/model.md#structured-start): where a
//! uniformly random genome of N UAVs almost never meets a requirement and costs a dense
//! analysis of filters with hundreds of measurements, the start-up draws designs built the
//! way an engineer would sketch one: every UAV with GNSS, UWB and vision, ranges and bearings
//! only between near neighbours, and small filters of nearby UAVs.
//!
//! A [`Shape`] names such a design: the three sensor levels (the same on every UAV), how
//! many neighbours each UAV measures, and the filters' size. Its repair ([`Shape::enriched`])
//! raises the levels to the top, then widens the neighbourhood, then doubles the filters'
//! size until one filter holds everyone; every rung is richer than the one before, so the
//! ladder ends, after at most `log2(N) + 3` analyses, at a design that a caller follows with
//! the richest design (checked feasible when the run was created).

use crate::model::design::{LAYER_LOWER, LAYER_RANGE, LAYER_UPPER};
use crate::model::{Design, Scenario, SensorConfig, Topology};
use rand::Rng;

/// Swarms of at least this many UAVs start from structured designs; smaller ones draw random
/// genomes and repair them (docs/model.md#start-up). Every shipped scenario below it
/// keeps the start-up it always had.
pub const STRUCTURED_FROM: usize = 24;

/// Neighbours each UAV measures on the first rung of the neighbourhood, and on the second.
const NEIGHBOURS: [usize; 2] = [4, 8];

/// The filters' sizes a drawn shape starts from.
const CLUSTER_SIZES: [usize; 3] = [1, 2, 4];

/// A structured design (docs/model.md#structured-start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// GNSS, UWB and vision level of every UAV (each at least 1).
    pub levels: [u8; 3],
    /// Rung of the neighbourhood: each UAV measures its `NEIGHBOURS[reach]` nearest UAVs.
    pub reach: usize,
    /// UAVs per filter (the last filter may hold fewer).
    pub cluster: usize,
}

impl Shape {
    /// A shape drawn from `rng`: each level uniform in 1..=Lmax, the first neighbourhood, a
    /// filter size from `CLUSTER_SIZES`.
    pub fn draw(scenario: &Scenario, rng: &mut impl Rng) -> Self {
        let top = scenario.sensors.max_level().max(1);
        let mut levels = [0; 3];
        for l in &mut levels {
            *l = rng.random_range(1..=top);
        }
        let cluster = CLUSTER_SIZES[rng.random_range(0..CLUSTER_SIZES.len())];
        Self {
            levels,
            reach: 0,
            cluster,
        }
    }

    /// The next rung of the repair: the levels at the top, then the wider neighbourhood, then
    /// filters twice the size; `None` once one filter holds every UAV.
    pub fn enriched(self, scenario: &Scenario) -> Option<Self> {
        let top = scenario.sensors.max_level().max(1);
        if self.levels.iter().any(|&l| l < top) {
            return Some(Self {
                levels: [top; 3],
                ..self
            });
        }
        if self.reach + 1 < NEIGHBOURS.len() {
            return Some(Self {
                reach: self.reach + 1,
                ..self
            });
        }
        (self.cluster < scenario.n()).then(|| Self {
            cluster: (self.cluster * 2).min(scenario.n()),
            ..self
        })
    }

    /// The design of this shape (within the airframes' limits, as the encoding decodes it).
    pub fn design(&self, scenario: &Scenario) -> Design {
        let n = scenario.n();
        let positions: Vec<[f64; 2]> = (scenario.agents.iter())
            .map(|a| [a.state[0], a.state[3]])
            .collect();
        let near = neighbours(&positions, NEIGHBOURS[self.reach.min(NEIGHBOURS.len() - 1)]);
        let sensors = &scenario.sensors;
        let uwb_reach = sensors.uwb.max_range.unwrap_or(f64::INFINITY);
        let vision_reach = sensors.vision.max_range.unwrap_or(f64::INFINITY);
        let mut t = Topology::empty(n);
        t.host = clusters(&positions, self.cluster.max(1));
        for i in 0..n {
            t.set_mt(LAYER_RANGE, i, i, true);
            for j in 0..n {
                if i == j || !(near[i * n + j] || near[j * n + i]) {
                    continue;
                }
                let d = distance(positions[i], positions[j]);
                t.set_mt(LAYER_RANGE, i, j, d <= uwb_reach);
                t.set_mt(LAYER_LOWER, i, j, d <= vision_reach);
                t.set_mt(LAYER_UPPER, i, j, d <= vision_reach);
            }
        }
        let [gnss, uwb, vision] = self.levels;
        let mut d = Design {
            sc: SensorConfig {
                gnss: vec![gnss; n],
                uwb: vec![uwb; n],
                vision: vec![vision; n],
            },
            topologies: vec![t; scenario.baselines.len()],
        };
        if scenario.has_sensor_limits() {
            d.sc.clamp_to_limits(scenario);
            d.apply_hardware_mask();
        }
        d
    }
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// `near[i * n + j]`: j is among the `k` nearest UAVs of i at the start (every UAV as near as
/// the k-th nearest counts too, so that a regular grid is measured symmetrically).
fn neighbours(positions: &[[f64; 2]], k: usize) -> Vec<bool> {
    let n = positions.len();
    let mut near = vec![false; n * n];
    for i in 0..n {
        let mut d: Vec<f64> = (0..n)
            .filter(|&j| j != i)
            .map(|j| distance(positions[i], positions[j]))
            .collect();
        d.sort_by(f64::total_cmp);
        let Some(&kth) = d.get(k.min(d.len()).saturating_sub(1)) else {
            continue;
        };
        for j in (0..n).filter(|&j| j != i) {
            near[i * n + j] = distance(positions[i], positions[j]) <= kth * (1.0 + 1e-9);
        }
    }
    near
}

/// The host of every UAV in filters of `size` nearby UAVs: in index order, the first UAV not
/// yet in a filter hosts itself and its `size - 1` nearest UAVs not yet in one (ties by
/// index).
fn clusters(positions: &[[f64; 2]], size: usize) -> Vec<usize> {
    let n = positions.len();
    let mut host: Vec<Option<usize>> = vec![None; n];
    for leader in 0..n {
        if host[leader].is_some() {
            continue;
        }
        host[leader] = Some(leader);
        let mut free: Vec<usize> = (0..n).filter(|&j| host[j].is_none()).collect();
        free.sort_by(|&a, &b| {
            let (da, db) = (
                distance(positions[leader], positions[a]),
                distance(positions[leader], positions[b]),
            );
            da.total_cmp(&db).then(a.cmp(&b))
        });
        for &j in free.iter().take(size - 1) {
            host[j] = Some(leader);
        }
    }
    // Every UAV was given a host above: each is a leader or joined one.
    host.into_iter().map(|h| h.unwrap_or(0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: usize, cols: usize) -> Vec<[f64; 2]> {
        (0..rows * cols)
            .map(|k| [4.0 * (k % cols) as f64, 4.0 * (k / cols) as f64])
            .collect()
    }

    #[test]
    fn grid_neighbours_are_the_four_adjacent_uavs_then_the_diagonals() {
        let p = grid(3, 3);
        let near = neighbours(&p, 4);
        // The centre (index 4) of a 3 x 3 grid: its four adjacent UAVs, no diagonal.
        let of_centre: Vec<usize> = (0..9).filter(|&j| near[4 * 9 + j]).collect();
        assert_eq!(of_centre, vec![1, 3, 5, 7]);
        let near = neighbours(&p, 8);
        let of_centre: Vec<usize> = (0..9).filter(|&j| near[4 * 9 + j]).collect();
        assert_eq!(of_centre, vec![0, 1, 2, 3, 5, 6, 7, 8]);
    }

    #[test]
    fn clusters_partition_the_swarm_into_filters_of_the_size_asked() {
        let p = grid(4, 4);
        for size in [1, 2, 4, 16] {
            let host = clusters(&p, size);
            let mut count = vec![0; 16];
            for &h in &host {
                count[h] += 1;
                // A host is a leader: it hosts itself.
                assert_eq!(host[h], h);
            }
            assert!(
                count.iter().all(|&c| c == 0 || c == size),
                "{size}: {count:?}"
            );
        }
        // Pairs of a 4 x 4 grid: UAV 0 with its nearest, UAV 1 (ties by index).
        assert_eq!(clusters(&p, 2)[1], 0);
    }
}
