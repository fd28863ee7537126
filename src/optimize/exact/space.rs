//! The design space of exact search: its size as the genome counts it (docs/spec.md §6), and
//! the physical sensor configurations (SCs) the search visits
//! (docs/model.md#exact-search-redundant-genes).

use crate::model::{Scenario, SensorConfig};

/// Per phase, at most this many topology genomes (MT bits and FT genes): `2^40 * 4^4`, four
/// UAVs. Above it a phase's block space cannot be searched exactly in reasonable time.
pub const MAX_PHASE_GENOMES: f64 = 1_099_511_627_776.0 * 256.0;

/// The size of a scenario's design space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpaceSize {
    /// Genomes of docs/spec.md §6 (SC genes and every phase's MT and FT genes), as a float:
    /// it can exceed every integer type (10^50 at four UAVs and three phases).
    pub genomes: f64,
    /// SC genomes (the `3N + 1` SC genes).
    pub sc_genomes: u64,
    /// Topology genomes of one phase (`2^(3N^2 - 2N) N^N`).
    pub phase_genomes: f64,
}

impl SpaceSize {
    /// The space of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        let n = scenario.n() as i32;
        let levels = f64::from(scenario.sensors.max_level()) + 1.0;
        let sc = levels.powi(2 * n + 1) * 2f64.powi(n);
        let phase = 2f64.powi(3 * n * n - 2 * n) * f64::from(n).powi(n);
        Self {
            genomes: sc * phase.powi(scenario.baselines.len() as i32),
            // At most 64 UAVs and 256 levels: the float is exact when the search accepts it.
            sc_genomes: if sc < 1.8e19 { sc as u64 } else { u64::MAX },
            phase_genomes: phase,
        }
    }

    /// Whether exact search takes the scenario: a phase's topologies at most
    /// [`MAX_PHASE_GENOMES`].
    pub fn searchable(&self) -> bool {
        self.phase_genomes <= MAX_PHASE_GENOMES
    }
}

/// The physical SCs: every GNSS and vision level per UAV, and for UWB either none or a common
/// level on a set of at least two UAVs. The SC genomes left out are redundant: a UWB presence
/// bit under the common level 0, or a common level with no UAV present, is the SC without UWB
/// (the same design); UWB on one UAV alone enables no measurement, so it is the SC without it
/// at a cost no lower (counted as [`ScCounts::lone_uwb`]).
pub fn physical_scs(scenario: &Scenario) -> Vec<SensorConfig> {
    let n = scenario.n();
    let top = scenario.sensors.max_level();
    let mut uwb_options: Vec<Vec<u8>> = vec![vec![0; n]];
    for level in 1..=top {
        for mask in 1u64..(1 << n) {
            if mask.count_ones() >= 2 {
                uwb_options.push(
                    (0..n)
                        .map(|i| if mask >> i & 1 == 1 { level } else { 0 })
                        .collect(),
                );
            }
        }
    }
    let mut out = Vec::new();
    for_each_levels(n, top, &mut |gnss| {
        for_each_levels(n, top, &mut |vision| {
            for uwb in &uwb_options {
                out.push(SensorConfig {
                    gnss: gnss.to_vec(),
                    uwb: uwb.clone(),
                    vision: vision.to_vec(),
                });
            }
        });
    });
    out
}

/// Calls `f` with every vector of `n` levels in `0..=top`, the first entry fastest.
fn for_each_levels(n: usize, top: u8, f: &mut dyn FnMut(&[u8])) {
    let mut v = vec![0u8; n];
    loop {
        f(&v);
        let mut k = 0;
        while k < n && v[k] == top {
            v[k] = 0;
            k += 1;
        }
        if k == n {
            return;
        }
        v[k] += 1;
    }
}

/// How the SC genomes divide (their sum is [`SpaceSize::sc_genomes`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ScCounts {
    /// Physical SCs (one genome each, the canonical one).
    pub physical: u64,
    /// Genomes that repeat a physical SC (UWB presence under level 0, a level with no UWB).
    pub repeated: u64,
    /// Genomes with UWB on exactly one UAV (no measurement; the SC without it is no dearer).
    pub lone_uwb: u64,
}

impl ScCounts {
    /// The counts for `scenario` (closed form).
    pub fn of(scenario: &Scenario) -> Self {
        let n = scenario.n() as u32;
        let levels = u64::from(scenario.sensors.max_level()) + 1;
        let gv = levels.pow(2 * n);
        let top = levels - 1;
        let pairs_or_more = (1u64 << n) - 1 - u64::from(n);
        let physical = gv * (1 + top * pairs_or_more);
        let lone_uwb = gv * top * u64::from(n);
        let all = gv * (1u64 << n) * levels;
        Self {
            physical,
            repeated: all - physical - lone_uwb,
            lone_uwb,
        }
    }
}

/// `sc` with every fitted sensor raised to the top level: it carries every design of `sc`
/// (the same measurements, each at least as accurate).
pub fn raised(sc: &SensorConfig, top: u8) -> SensorConfig {
    let up = |v: &[u8]| v.iter().map(|&l| if l > 0 { top } else { 0 }).collect();
    SensorConfig {
        gnss: up(&sc.gnss),
        uwb: up(&sc.uwb),
        vision: up(&sc.vision),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_space() {
        let s = Scenario::paper();
        let size = SpaceSize::of(&s);
        assert_eq!(size.sc_genomes, 4u64.pow(7) * 8);
        assert_eq!(size.phase_genomes, f64::from(1u32 << 21) * 27.0);
        assert!(size.searchable());
        let c = ScCounts::of(&s);
        assert_eq!(c.physical + c.repeated + c.lone_uwb, size.sc_genomes);
        assert_eq!(physical_scs(&s).len() as u64, c.physical);
    }

    #[test]
    fn physical_scs_are_distinct_and_canonical() {
        let s = Scenario::paper();
        let scs = physical_scs(&s);
        let set: std::collections::HashSet<_> = scs.iter().collect();
        assert_eq!(set.len(), scs.len());
        for sc in &scs {
            let fitted = sc.uwb.iter().filter(|&&l| l > 0).count();
            assert!(fitted != 1);
            assert!(sc.uwb.iter().all(|&l| l == 0 || l == sc.uwb_level()));
        }
    }
}
