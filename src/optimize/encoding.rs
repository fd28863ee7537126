//! The genome of docs/spec.md §6: a flat sequence of small integers.
//!
//! Layout for N UAVs and B baselines:
//! - `3N + 1` SC genes: per UAV i, GNSS level, UWB presence (0/1), vision level; then the
//!   common UWB level;
//! - per baseline, `3N² − 2N` MT bits (layer 1 all N² entries row by row, then layers 2 and 3
//!   row by row without their diagonals) followed by N FT genes (the 0-based host of each UAV).
//!
//! Decoding applies the hardware mask: a UWB presence bit with common level 0 means no UWB,
//! and MT bits whose hardware is missing are cleared.

use crate::model::{Design, Scenario, SensorConfig, Topology};
use rand::Rng;

/// What one gene is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeneKind {
    /// GNSS level of a UAV (0..=top).
    GnssLevel(usize),
    /// UWB fitted on a UAV (0/1).
    UwbPresence(usize),
    /// Vision level of a UAV (0..=top).
    VisionLevel(usize),
    /// The common UWB level (0..=top).
    UwbLevel,
    /// MT(i, j, layer) of a baseline (0-based).
    Mt {
        baseline: usize,
        layer: usize,
        i: usize,
        j: usize,
    },
    /// The host (0-based) of UAV `uav` in a baseline.
    Host { baseline: usize, uav: usize },
}

/// The genome layout of one scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Encoding {
    n: usize,
    baselines: usize,
    top: u8,
    kinds: Vec<GeneKind>,
    /// Per UAV, the highest GNSS, UWB and vision level its airframe takes (`sensors`).
    limits: Vec<[u8; 3]>,
}

impl Encoding {
    /// The layout for `scenario` (its number of UAVs, baselines and sensor levels).
    pub fn new(scenario: &Scenario) -> Self {
        let n = scenario.n();
        let baselines = scenario.baselines.len();
        let mut kinds = Vec::new();
        for i in 0..n {
            kinds.push(GeneKind::GnssLevel(i));
            kinds.push(GeneKind::UwbPresence(i));
            kinds.push(GeneKind::VisionLevel(i));
        }
        kinds.push(GeneKind::UwbLevel);
        for baseline in 0..baselines {
            for layer in 0..3 {
                for i in 0..n {
                    for j in 0..n {
                        if layer == 0 || i != j {
                            kinds.push(GeneKind::Mt {
                                baseline,
                                layer,
                                i,
                                j,
                            });
                        }
                    }
                }
            }
            for uav in 0..n {
                kinds.push(GeneKind::Host { baseline, uav });
            }
        }
        Self {
            n,
            baselines,
            top: scenario.sensors.max_level(),
            kinds,
            limits: scenario.agents.iter().map(|a| a.max_levels).collect(),
        }
    }

    /// Number of genes: `3N + 1 + B (3N² − 2N + N)`.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Always false (a scenario has at least one UAV).
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The kind of gene `g`.
    pub fn kind(&self, g: usize) -> GeneKind {
        self.kinds[g]
    }

    /// Every gene's kind, in genome order.
    pub fn kinds(&self) -> &[GeneKind] {
        &self.kinds
    }

    /// Number of baselines.
    pub fn baselines(&self) -> usize {
        self.baselines
    }

    /// Index of the first FT gene (host of UAV 1) of baseline `b`.
    pub fn host_offset(&self, b: usize) -> usize {
        self.baseline_offset(b) + 3 * self.n * self.n - 2 * self.n
    }

    /// Index of the first gene of baseline `b`'s block.
    pub fn baseline_offset(&self, b: usize) -> usize {
        3 * self.n + 1 + b * (3 * self.n * self.n - 2 * self.n + self.n)
    }

    /// Number of values gene `g` can take (values are `0..cardinality`).
    pub fn cardinality(&self, g: usize) -> u8 {
        match self.kinds[g] {
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_) | GeneKind::UwbLevel => {
                self.top.saturating_add(1)
            }
            GeneKind::UwbPresence(_) | GeneKind::Mt { .. } => 2,
            GeneKind::Host { .. } => u8::try_from(self.n).unwrap_or(u8::MAX),
        }
    }

    /// A uniformly random genome (every gene uniform over its values).
    pub fn random(&self, rng: &mut impl Rng) -> Vec<u8> {
        (0..self.len())
            .map(|g| rng.random_range(0..self.cardinality(g)))
            .collect()
    }

    /// The genome of a design. For a design that satisfies the hardware rules,
    /// `decode(&encode(d)) == d`.
    pub fn encode(&self, design: &Design) -> Vec<u8> {
        let uwb_level = design.sc.uwb_level();
        self.kinds
            .iter()
            .map(|k| match *k {
                GeneKind::GnssLevel(i) => design.sc.gnss[i],
                GeneKind::UwbPresence(i) => u8::from(design.sc.uwb[i] > 0),
                GeneKind::VisionLevel(i) => design.sc.vision[i],
                GeneKind::UwbLevel => uwb_level,
                GeneKind::Mt {
                    baseline,
                    layer,
                    i,
                    j,
                } => u8::from(design.topologies[baseline].mt(layer, i, j)),
                GeneKind::Host { baseline, uav } => {
                    u8::try_from(design.topologies[baseline].host[uav]).unwrap_or(0)
                }
            })
            .collect()
    }

    /// The design of a genome, with the hardware mask applied. Out-of-range values are clamped
    /// (a host outside 0..N becomes the UAV itself).
    pub fn decode(&self, genome: &[u8]) -> Design {
        let n = self.n;
        let uwb_level = genome.get(3 * n).copied().unwrap_or(0).min(self.top);
        let gene = |g: usize| genome.get(g).copied().unwrap_or(0);
        // Levels above an airframe's limit decode to the limit (a UWB level above it to no
        // UWB): the optimizer never proposes more than a UAV can carry.
        let limit = |i: usize, r: usize| self.limits.get(i).map_or(self.top, |l| l[r]);
        let sc = SensorConfig {
            gnss: (0..n)
                .map(|i| gene(3 * i).min(self.top).min(limit(i, 0)))
                .collect(),
            uwb: (0..n)
                .map(|i| {
                    let fitted = gene(3 * i + 1) > 0 && uwb_level <= limit(i, 1);
                    if fitted { uwb_level } else { 0 }
                })
                .collect(),
            vision: (0..n)
                .map(|i| gene(3 * i + 2).min(self.top).min(limit(i, 2)))
                .collect(),
        };
        let mut topologies = vec![Topology::empty(n); self.baselines];
        for (g, k) in self.kinds.iter().enumerate() {
            match *k {
                GeneKind::Mt {
                    baseline,
                    layer,
                    i,
                    j,
                } => topologies[baseline].set_mt(layer, i, j, gene(g) > 0),
                GeneKind::Host { baseline, uav } => {
                    let h = usize::from(gene(g));
                    topologies[baseline].host[uav] = if h < n { h } else { uav };
                }
                _ => {}
            }
        }
        let mut design = Design { sc, topologies };
        design.apply_hardware_mask();
        design
    }

    /// The canonical genome of a genome: `encode(decode(genome))` (masked genes cleared).
    pub fn canonical(&self, genome: &[u8]) -> Vec<u8> {
        self.encode(&self.decode(genome))
    }

    /// Whether changing gene `g` of `genome` can change the decoded design: false for an MT bit
    /// whose hardware is missing, and for UWB presence bits while the common level is 0.
    pub fn is_live(&self, genome: &[u8], g: usize) -> bool {
        let n = self.n;
        let gene = |x: usize| genome.get(x).copied().unwrap_or(0);
        let uwb_on = |u: usize| gene(3 * u + 1) > 0 && gene(3 * n) > 0;
        match self.kinds[g] {
            GeneKind::UwbPresence(_) => gene(3 * n) > 0,
            GeneKind::Mt { layer: 0, i, j, .. } if i == j => gene(3 * i) > 0,
            GeneKind::Mt { layer: 0, i, j, .. } => uwb_on(i) && uwb_on(j),
            GeneKind::Mt { layer, i, j, .. } => {
                let observer = if layer == 1 { i.min(j) } else { i.max(j) };
                gene(3 * observer + 2) > 0
            }
            GeneKind::Host { .. } => n > 1,
            _ => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn length_is_as_in_model() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        assert_eq!(e.len(), 10 + 2 * (27 - 6 + 3));
        assert_eq!(e.baseline_offset(1), 10 + 24);
        assert_eq!(
            e.kind(10),
            GeneKind::Mt {
                baseline: 0,
                layer: 0,
                i: 0,
                j: 0
            }
        );
        assert_eq!(
            e.kind(10 + 9),
            GeneKind::Mt {
                baseline: 0,
                layer: 1,
                i: 0,
                j: 1
            }
        );
        assert_eq!(
            e.kind(10 + 21),
            GeneKind::Host {
                baseline: 0,
                uav: 0
            }
        );
    }

    #[test]
    fn uwb_presence_without_level_means_no_uwb() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut g = vec![1u8; e.len()];
        g[9] = 0;
        let d = e.decode(&g);
        assert_eq!(d.sc.uwb, vec![0, 0, 0]);
        assert!(!d.topologies[0].mt(0, 0, 1));
        assert!(d.topologies[0].mt(0, 0, 0));
    }

    #[test]
    fn canonical_is_idempotent() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let g = e.random(&mut rng);
            let c = e.canonical(&g);
            assert_eq!(e.canonical(&c), c);
            assert_eq!(e.decode(&c), e.decode(&g));
        }
    }
}
