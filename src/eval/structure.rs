//! Per baseline: the physical measurements a design switches on, the filters, the split of each
//! filter's measurements into local and interaction ones (docs/spec.md §3), the communication and
//! computation counts (§5) and the architecture class.

use super::dynamics::MIN_SEPARATION;
use crate::model::design::{LAYER_LOWER, LAYER_RANGE, LAYER_UPPER};
use crate::model::{Design, Scenario, SensorConfig, Topology};

/// What a physical measurement observes (0-based UAV indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeasurementKind {
    /// GNSS fix of `uav`: z = p_uav (two rows, x and y).
    Gnss { uav: usize },
    /// UWB range between `a` < `b`: z = |p_a - p_b|.
    Range { a: usize, b: usize },
    /// Bearing taken by `observer` of `target`.
    Bearing { observer: usize, target: usize },
}

/// One physical measurement of a baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub kind: MeasurementKind,
    /// The UAVs it is used to estimate (the columns of its set MT bits), as a bit mask.
    pub used_for: u64,
    /// Noise variance (per axis for GNSS).
    pub variance: f64,
    /// The sensor level that gives `variance`.
    pub level: u8,
    /// A relative measurement is skipped at an epoch when its two UAVs are closer than this
    /// (m): [`MIN_SEPARATION`], or the scenario's opt-in `[analysis] min_separation`.
    pub min_distance: f64,
    /// A relative measurement is skipped at an epoch when its two UAVs are farther apart than
    /// this (m): its sensor's `max_range`, or infinity.
    pub max_distance: f64,
    /// A bearing is skipped at an epoch when the target lies more than this (rad) off the
    /// observer's heading: half the camera's `field_of_view`, or infinity (no check).
    pub half_view: f64,
}

impl Measurement {
    /// The same measurement without the sensors' range and field of view: what the simulated
    /// filters linearise at their estimates, once the flight plan has let it through.
    pub fn without_limits(&self) -> Measurement {
        Measurement {
            max_distance: f64::INFINITY,
            half_view: f64::INFINITY,
            ..*self
        }
    }
}

impl Measurement {
    /// The UAVs it involves, as a bit mask.
    pub fn involved(&self) -> u64 {
        match self.kind {
            MeasurementKind::Gnss { uav } => bit(uav),
            MeasurementKind::Range { a, b } => bit(a) | bit(b),
            MeasurementKind::Bearing { observer, target } => bit(observer) | bit(target),
        }
    }

    /// Whether the measurement is taken on (available at) `uav`.
    pub fn available_on(&self, uav: usize) -> bool {
        match self.kind {
            MeasurementKind::Gnss { uav: u } => u == uav,
            MeasurementKind::Range { a, b } => a == uav || b == uav,
            MeasurementKind::Bearing { observer, .. } => observer == uav,
        }
    }

    /// Number of scalar rows (2 for a GNSS fix).
    pub fn rows(&self) -> usize {
        match self.kind {
            MeasurementKind::Gnss { .. } => 2,
            _ => 1,
        }
    }

    /// A short human name, 1-based: `GNSS(1)`, `UWB{1,2}`, `VIS(1->3)`.
    pub fn label(&self) -> String {
        match self.kind {
            MeasurementKind::Gnss { uav } => format!("GNSS({})", uav + 1),
            MeasurementKind::Range { a, b } => format!("UWB{{{},{}}}", a + 1, b + 1),
            MeasurementKind::Bearing { observer, target } => {
                format!("VIS({}->{})", observer + 1, target + 1)
            }
        }
    }
}

/// The bit of UAV `i` in a UAV mask.
pub fn bit(i: usize) -> u64 {
    1u64 << i
}

/// The UAVs of a mask, ascending.
pub fn members(mask: u64) -> Vec<usize> {
    (0..64).filter(|&i| mask & bit(i) != 0).collect()
}

/// The physical measurements a baseline's topology switches on (docs/spec.md §3). Bits whose
/// hardware is missing are ignored, as the optimizer's decoding mask would clear them.
pub fn measurements(scenario: &Scenario, sc: &SensorConfig, t: &Topology) -> Vec<Measurement> {
    let n = scenario.n();
    let s = &scenario.sensors;
    let min_distance = scenario.analysis.min_separation.max(MIN_SEPARATION);
    let unlimited = f64::INFINITY;
    let uwb_range = s.uwb.max_range.unwrap_or(unlimited);
    let vision_range = s.vision.max_range.unwrap_or(unlimited);
    let half_view = s.vision.field_of_view.map_or(unlimited, |w| w / 2.0);
    let mut out = Vec::new();
    for i in 0..n {
        if t.mt(LAYER_RANGE, i, i) && sc.gnss[i] > 0 {
            out.push(Measurement {
                kind: MeasurementKind::Gnss { uav: i },
                used_for: bit(i),
                variance: s.gnss.variance(sc.gnss[i]),
                level: sc.gnss[i],
                min_distance,
                max_distance: unlimited,
                half_view: unlimited,
            });
        }
    }
    let uwb_level = sc.uwb_level();
    for a in 0..n {
        for b in a + 1..n {
            if sc.uwb[a] == 0 || sc.uwb[b] == 0 {
                continue;
            }
            let used = (if t.mt(LAYER_RANGE, a, b) { bit(b) } else { 0 })
                | (if t.mt(LAYER_RANGE, b, a) { bit(a) } else { 0 });
            if used != 0 {
                out.push(Measurement {
                    kind: MeasurementKind::Range { a, b },
                    used_for: used,
                    variance: s.uwb.variance(uwb_level),
                    level: uwb_level,
                    min_distance,
                    max_distance: uwb_range,
                    half_view: unlimited,
                });
            }
        }
    }
    for a in 0..n {
        for b in a + 1..n {
            // Layer 2: taken by a (the lower index) of b; layer 3: taken by b of a.
            for (layer, observer, target) in [(LAYER_LOWER, a, b), (LAYER_UPPER, b, a)] {
                if sc.vision[observer] == 0 {
                    continue;
                }
                let used = (if t.mt(layer, a, b) { bit(b) } else { 0 })
                    | (if t.mt(layer, b, a) { bit(a) } else { 0 });
                if used != 0 {
                    out.push(Measurement {
                        kind: MeasurementKind::Bearing { observer, target },
                        used_for: used,
                        variance: s.vision.variance(sc.vision[observer]),
                        level: sc.vision[observer],
                        min_distance,
                        max_distance: vision_range,
                        half_view,
                    });
                }
            }
        }
    }
    out
}

/// One filter of a baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Filter {
    /// The UAV it runs on (0-based).
    pub host: usize,
    /// S_f as a mask.
    pub mask: u64,
    /// Indices (into the baseline's measurement list) of its local measurements.
    pub local: Vec<usize>,
    /// Indices of its interaction measurements.
    pub interaction: Vec<usize>,
    /// Its foreign UAVs as a mask.
    pub foreign: u64,
}

impl Filter {
    /// S_f, ascending.
    pub fn members(&self) -> Vec<usize> {
        members(self.mask)
    }

    /// Number of physical measurements it fuses.
    pub fn fused(&self) -> usize {
        self.local.len() + self.interaction.len()
    }
}

/// The architecture class of a baseline (docs/spec.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Architecture {
    FullyCentralized,
    LocallyCentralized,
    LocallyDecentralized,
    FullyDecentralized,
}

impl Architecture {
    /// All classes, from the most to the least centralized.
    pub const ALL: [Architecture; 4] = [
        Architecture::FullyCentralized,
        Architecture::LocallyCentralized,
        Architecture::LocallyDecentralized,
        Architecture::FullyDecentralized,
    ];

    /// The name used in JSON and reports.
    pub fn name(self) -> &'static str {
        match self {
            Architecture::FullyCentralized => "fully-centralized",
            Architecture::LocallyCentralized => "locally-centralized",
            Architecture::LocallyDecentralized => "locally-decentralized",
            Architecture::FullyDecentralized => "fully-decentralized",
        }
    }
}

/// Everything about a baseline's design that does not need the covariance analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineStructure {
    pub measurements: Vec<Measurement>,
    /// Non-empty filters, by host.
    pub filters: Vec<Filter>,
    /// `host_filter[i]` = index into `filters` of the filter estimating UAV i.
    pub host_filter: Vec<usize>,
    pub architecture: Architecture,
    pub communication_cost: u64,
    pub computation_complexity: u64,
}

/// Builds the filters of a baseline and counts its costs.
pub fn baseline_structure(
    scenario: &Scenario,
    sc: &SensorConfig,
    t: &Topology,
) -> BaselineStructure {
    let n = scenario.n();
    let ms = measurements(scenario, sc, t);
    let mut masks = vec![0u64; n];
    for i in 0..n {
        masks[t.host[i]] |= bit(i);
    }
    let mut filters = Vec::new();
    let mut index_of_host = vec![usize::MAX; n];
    for (f, &mask) in masks.iter().enumerate() {
        if mask == 0 {
            continue;
        }
        let mut filter = Filter {
            host: f,
            mask,
            local: Vec::new(),
            interaction: Vec::new(),
            foreign: 0,
        };
        for (k, m) in ms.iter().enumerate() {
            if m.used_for & mask == 0 {
                continue;
            }
            if m.involved() & !mask == 0 {
                filter.local.push(k);
            } else {
                filter.interaction.push(k);
                filter.foreign |= m.involved() & !mask;
            }
        }
        index_of_host[f] = filters.len();
        filters.push(filter);
    }
    let host_filter: Vec<usize> = (0..n).map(|i| index_of_host[t.host[i]]).collect();

    let mut communication = 0u64;
    let mut computation = 0u64;
    for f in &filters {
        for &k in f.local.iter().chain(&f.interaction) {
            if !ms[k].available_on(f.host) {
                communication += 1;
            }
        }
        communication += u64::from(f.foreign.count_ones());
        let dim = 6 * u64::from(f.mask.count_ones());
        computation += dim * dim * f.fused() as u64;
    }
    communication += (0..n).filter(|&i| t.host[i] != i).count() as u64;

    let architecture = if filters.len() == 1 {
        Architecture::FullyCentralized
    } else if filters.iter().all(|f| f.mask.count_ones() == 1) {
        Architecture::FullyDecentralized
    } else if filters.iter().any(|f| !f.interaction.is_empty()) {
        Architecture::LocallyDecentralized
    } else {
        Architecture::LocallyCentralized
    };
    BaselineStructure {
        measurements: ms,
        filters,
        host_filter,
        architecture,
        communication_cost: communication,
        computation_complexity: computation,
    }
}

/// Sensor cost of a design (docs/spec.md §5).
pub fn sensor_cost(scenario: &Scenario, design: &Design) -> f64 {
    design.sc.cost(scenario)
}
