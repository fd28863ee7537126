//! The flight-risk flag (docs/spec.md §4, "Flight risk"; why: docs/model.md#flight-risk): per
//! baseline, the UAVs whose position the covariance analysis credits through a chain of ranges
//! and bearings that a filter starting from the prior cannot linearise fairly.
//!
//! A UAV whose own filter fuses its GNSS fix is anchored. Any other UAV is reached from the
//! anchored ones through links: a range or bearing between it and another UAV that its filter
//! fuses. Its chain is a route of fewest links from an anchored UAV, the widest such route
//! (the one whose weakest link is strongest). A link of nominal length r at the first epoch
//! between UAVs of initial variances v_a and v_b is weak when r < [`LINK_RATIO`] sigma, sigma
//! = sqrt(v_a + v_b), the standard deviation of their initial relative position: the filter
//! then linearises it at a line of sight off by about sigma / r > 1/3 rad. The UAV is at risk
//! when its chain has a weak link, or when no chain reaches it. It changes no number.

use super::structure::{BaselineStructure, MeasurementKind, baseline_structure};
use crate::model::scenario::NominalEpochs;
use crate::model::{Design, Scenario};

/// A link shorter than this many standard deviations of the initial relative position is weak.
pub const LINK_RATIO: f64 = 3.0;

/// One UAV at risk in one baseline (0-based indices).
#[derive(Debug, Clone, PartialEq)]
pub struct UavRisk {
    /// The UAV.
    pub uav: usize,
    /// Its chain, from the anchored UAV to it; empty when no chain reaches it.
    pub chain: Vec<Link>,
    /// The standard deviation of its initial position per axis, m.
    pub initial_std: f64,
}

/// One link of a chain: the measurements between two UAVs that the second one's filter fuses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// The UAV nearer the anchor.
    pub from: usize,
    /// The UAV it informs.
    pub to: usize,
    /// Nominal distance at the first epoch, m.
    pub length: f64,
    /// sqrt of the sum of both UAVs' initial variances, m.
    pub relative_std: f64,
    /// A range is fused on it.
    pub range: bool,
    /// A bearing is fused on it.
    pub bearing: bool,
}

impl Link {
    /// Length over relative standard deviation: below [`LINK_RATIO`] the link is weak.
    pub fn ratio(&self) -> f64 {
        self.length / self.relative_std
    }
}

impl UavRisk {
    /// The anchored UAV its chain starts from.
    pub fn anchor(&self) -> Option<usize> {
        self.chain.first().map(|l| l.from)
    }

    /// The shortest and longest link of its chain, m.
    pub fn link_lengths(&self) -> (f64, f64) {
        let lengths = self.chain.iter().map(|l| l.length);
        let shortest = lengths.clone().fold(f64::INFINITY, f64::min);
        (shortest, lengths.fold(0.0, f64::max))
    }

    /// Every link of its chain is a range alone: a mirror image of the chain fits as well.
    pub fn ranges_only(&self) -> bool {
        !self.chain.is_empty() && self.chain.iter().all(|l| !l.bearing)
    }

    /// The sentence shown to people, 1-based: `UAV 5 has no absolute fix; ...`.
    pub fn reason(&self) -> String {
        let uav = self.uav + 1;
        let std = format!("{:.1} m", self.initial_std);
        let Some(anchor) = self.anchor() else {
            return format!(
                "UAV {uav} has no absolute fix, and no chain of ranges and bearings reaches \
                 one: its position rests on its {std} initial standard deviation"
            );
        };
        let kinds = match (
            self.chain.iter().any(|l| l.range),
            self.chain.iter().any(|l| l.bearing),
        ) {
            (true, true) => "ranges and bearings",
            (true, false) => "ranges",
            _ => "bearings",
        };
        let (short, long) = self.link_lengths();
        let lengths = if long - short < 0.05 {
            format!("{short:.1} m")
        } else {
            format!("{short:.1}-{long:.1} m")
        };
        let hops = self.chain.len();
        let mirror = if self.ranges_only() {
            "; ranges alone also fit its mirror image"
        } else {
            ""
        };
        let weakest = self
            .chain
            .iter()
            .map(Link::ratio)
            .fold(f64::INFINITY, f64::min);
        format!(
            "UAV {uav} has no absolute fix; its position rests on {kinds} of {lengths} \
             ({hops} hop{} from UAV {}'s GNSS) under a {std} initial standard deviation \
             (weakest link {weakest:.2} relative standard deviations long, below \
             {LINK_RATIO}){mirror}",
            if hops == 1 { "" } else { "s" },
            anchor + 1
        )
    }
}

/// The UAVs at risk in one baseline, ascending; `first` holds the nominal positions at the
/// first epoch.
pub fn baseline_risk(
    scenario: &Scenario,
    st: &BaselineStructure,
    first: &[[f64; 2]],
) -> Vec<UavRisk> {
    let n = scenario.n();
    let links = links_by_uav(scenario, st, first);
    // Breadth first from the anchored UAVs; per UAV the widest route among the fewest-link ones.
    let mut hops = vec![usize::MAX; n];
    let mut width = vec![f64::NEG_INFINITY; n];
    let mut via: Vec<Option<Link>> = vec![None; n];
    for &k in st.filters.iter().flat_map(|f| &f.local) {
        if let MeasurementKind::Gnss { uav } = st.measurements[k].kind {
            hops[uav] = 0;
            width[uav] = f64::INFINITY;
        }
    }
    for h in 1..n {
        let mut reached = false;
        for i in 0..n {
            if hops[i] != usize::MAX && hops[i] != h {
                continue;
            }
            for l in &links[i] {
                if hops[l.from] != h - 1 {
                    continue;
                }
                let w = width[l.from].min(l.ratio());
                if w > width[i] {
                    (hops[i], width[i], via[i]) = (h, w, Some(*l));
                    reached = true;
                }
            }
        }
        if !reached {
            break;
        }
    }
    (0..n)
        .filter(|&i| hops[i] != 0 && width[i] < LINK_RATIO)
        .map(|i| UavRisk {
            uav: i,
            chain: chain_to(i, &via),
            initial_std: scenario.agents[i].initial_variance.sqrt(),
        })
        .collect()
}

/// Per UAV, its links: the relative measurements its filter fuses, merged per other UAV.
fn links_by_uav(scenario: &Scenario, st: &BaselineStructure, first: &[[f64; 2]]) -> Vec<Vec<Link>> {
    let n = scenario.n();
    let mut links: Vec<Vec<Link>> = vec![Vec::new(); n];
    for i in 0..n {
        let f = &st.filters[st.host_filter[i]];
        for &k in f.local.iter().chain(&f.interaction) {
            let (a, b, range) = match st.measurements[k].kind {
                MeasurementKind::Gnss { .. } => continue,
                MeasurementKind::Range { a, b } => (a, b, true),
                MeasurementKind::Bearing { observer, target } => (observer, target, false),
            };
            let other = if i == a {
                b
            } else if i == b {
                a
            } else {
                continue;
            };
            if let Some(l) = links[i].iter_mut().find(|l| l.from == other) {
                l.range |= range;
                l.bearing |= !range;
                continue;
            }
            let [dx, dy] = [first[i][0] - first[other][0], first[i][1] - first[other][1]];
            let v = scenario.agents[i].initial_variance + scenario.agents[other].initial_variance;
            links[i].push(Link {
                from: other,
                to: i,
                length: dx.hypot(dy),
                relative_std: v.sqrt(),
                range,
                bearing: !range,
            });
        }
    }
    links
}

/// The chain that reached `uav`, from its anchor.
fn chain_to(uav: usize, via: &[Option<Link>]) -> Vec<Link> {
    let mut chain = Vec::new();
    let mut at = uav;
    // Each step goes one hop nearer an anchor (hop counts fall by one), so it ends.
    while let Some(l) = via[at] {
        chain.push(l);
        at = l.from;
    }
    chain.reverse();
    chain
}

/// The nominal positions at the first epoch (epoch 0 when the horizon has none).
pub fn first_epoch_positions(scenario: &Scenario) -> Vec<[f64; 2]> {
    NominalEpochs::new(scenario)
        .take(2)
        .last()
        .map(|(_, states)| states.iter().map(|s| [s[0], s[3]]).collect())
        .unwrap_or_default()
}

/// Per baseline of `design`, its UAVs at risk.
pub fn design_risk(scenario: &Scenario, design: &Design) -> Vec<Vec<UavRisk>> {
    let first = first_epoch_positions(scenario);
    design
        .topologies
        .iter()
        .map(|t| {
            baseline_risk(
                scenario,
                &baseline_structure(scenario, &design.sc, t),
                &first,
            )
        })
        .collect()
}
