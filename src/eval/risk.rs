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
//! when its chain has a weak link, or when no chain reaches it.
//!
//! A UAV without its own fix is also at risk when an interaction range or bearing of its filter
//! (one with a UAV whose state another filter holds) is weak at an epoch of the baseline's
//! window: the filter linearises it at the two local estimates, which that update never
//! corrects, so the relative standard deviation that counts is that of the two local
//! posteriors of the analysis (steps 1-2 of docs/spec.md §4), not the prior. It changes no
//! number.

use super::dynamics::jacobian;
use super::reference::local_position_history;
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
    /// Its weakest interaction range or bearing in the window, when shorter than
    /// [`LINK_RATIO`] relative standard deviations.
    pub interaction: Option<InteractionLink>,
}

/// An interaction range or bearing of a UAV without its own fix, at the window epoch where it
/// is shortest relative to the standard deviation of the two local estimates it is linearised
/// at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InteractionLink {
    /// The other UAV, whose state another filter holds.
    pub other: usize,
    /// The epoch, and its time k dt (s).
    pub epoch: usize,
    /// The time of `epoch`, s.
    pub time: f64,
    /// Nominal distance at that epoch, m.
    pub length: f64,
    /// sqrt of the largest eigenvalue of the sum of both UAVs' local posterior position
    /// covariances (different filters: no cross term), m.
    pub relative_std: f64,
    /// A range is fused on it.
    pub range: bool,
    /// A bearing is fused on it.
    pub bearing: bool,
}

impl InteractionLink {
    /// Length over relative standard deviation.
    pub fn ratio(&self) -> f64 {
        self.length / self.relative_std
    }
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

    /// Its chain is weak: shorter than [`LINK_RATIO`] relative standard deviations somewhere,
    /// or absent.
    pub fn weak_chain(&self) -> bool {
        let weakest = self
            .chain
            .iter()
            .map(Link::ratio)
            .fold(f64::INFINITY, f64::min);
        self.chain.is_empty() || weakest < LINK_RATIO
    }

    /// The sentence shown to people, 1-based: `UAV 5 has no absolute fix; ...`.
    pub fn reason(&self) -> String {
        let chain = self.weak_chain().then(|| self.chain_reason());
        let interaction = self.interaction.map(|l| interaction_reason(&l));
        match (chain, interaction) {
            (Some(c), Some(i)) => format!("{c}; and its reported position {i}"),
            (Some(c), None) => c,
            (None, Some(i)) => format!(
                "UAV {} has no absolute fix; its reported position {i}",
                self.uav + 1
            ),
            (None, None) => String::new(),
        }
    }

    /// The sentence of a weak or missing chain.
    fn chain_reason(&self) -> String {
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

/// What a weak interaction link rests the reported position on, after "its reported position".
fn interaction_reason(l: &InteractionLink) -> String {
    let kind = match (l.range, l.bearing) {
        (true, true) => "range and bearing",
        (true, false) => "range",
        _ => "bearing",
    };
    format!(
        "rests on an interaction {kind} with UAV {}, whose state another filter holds, \
         linearised at the two filters' local estimates: at t = {:.1} s it is {:.1} m long \
         under a {:.1} m relative standard deviation of those estimates ({:.2} relative \
         standard deviations, below {LINK_RATIO})",
        l.other + 1,
        l.time,
        l.length,
        l.relative_std,
        l.ratio()
    )
}

/// The UAVs at risk in one baseline, ascending; `first` holds the nominal positions at the
/// first epoch, `window` the baseline's first and last epoch (docs/spec.md §4).
pub fn baseline_risk(
    scenario: &Scenario,
    st: &BaselineStructure,
    first: &[[f64; 2]],
    window: (usize, usize),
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
    let unfixed: Vec<bool> = hops.iter().map(|&h| h != 0).collect();
    let interaction = weak_interactions(scenario, st, &unfixed, window);
    (0..n)
        .filter(|&i| unfixed[i] && (width[i] < LINK_RATIO || interaction[i].is_some()))
        .map(|i| UavRisk {
            uav: i,
            chain: chain_to(i, &via),
            initial_std: scenario.agents[i].initial_variance.sqrt(),
            interaction: interaction[i],
        })
        .collect()
}

/// Per UAV, its weakest interaction range or bearing over the epochs of `window` at which the
/// analysis fuses it, when shorter than [`LINK_RATIO`] relative standard deviations; only
/// UAVs marked `unfixed` are looked at. The local covariances are computed only when such a
/// UAV has an interaction range or bearing.
fn weak_interactions(
    scenario: &Scenario,
    st: &BaselineStructure,
    unfixed: &[bool],
    window: (usize, usize),
) -> Vec<Option<InteractionLink>> {
    let n = scenario.n();
    let mut out: Vec<Option<InteractionLink>> = vec![None; n];
    let candidates: Vec<(usize, usize, usize)> = (0..n)
        .filter(|&i| unfixed[i])
        .flat_map(|i| {
            let f = &st.filters[st.host_filter[i]];
            f.interaction.iter().filter_map(move |&k| {
                let other = match st.measurements[k].kind {
                    MeasurementKind::Gnss { .. } => return None,
                    MeasurementKind::Range { a, b } => pair_other(i, a, b)?,
                    MeasurementKind::Bearing { observer, target } => {
                        pair_other(i, observer, target)?
                    }
                };
                Some((i, other, k))
            })
        })
        .collect();
    if candidates.is_empty() {
        return out;
    }
    let (from, last) = window;
    let local = local_position_history(scenario, st, last);
    let flight = scenario.nominal_flight();
    for &(i, j, k) in &candidates {
        let m = &st.measurements[k];
        let range = matches!(m.kind, MeasurementKind::Range { .. });
        for epoch in from.max(1)..=last.min(local.len()) {
            let pos = &flight.positions[epoch];
            let headings = flight.headings.get(epoch).map_or(&[][..], Vec::as_slice);
            if jacobian(m, pos, headings).is_none() {
                continue;
            }
            let (a, b) = (local[epoch - 1][i], local[epoch - 1][j]);
            let sum = [a[0][0] + b[0][0], a[0][1] + b[0][1], a[1][1] + b[1][1]];
            let length = (pos[i][0] - pos[j][0]).hypot(pos[i][1] - pos[j][1]);
            let link = InteractionLink {
                other: j,
                epoch,
                time: epoch as f64 * scenario.dynamics.dt,
                length,
                relative_std: largest_eigenvalue(sum).sqrt(),
                range,
                bearing: !range,
            };
            let weaker = out[i].is_none_or(|w| link.ratio() < w.ratio());
            if link.ratio() < LINK_RATIO && weaker {
                out[i] = Some(link);
            }
        }
    }
    // Both kinds between the same two UAVs are named together.
    for &(i, j, k) in &candidates {
        if let Some(l) = out[i].as_mut().filter(|l| l.other == j) {
            let range = matches!(st.measurements[k].kind, MeasurementKind::Range { .. });
            l.range |= range;
            l.bearing |= !range;
        }
    }
    out
}

/// The other UAV of a pair (a, b) that involves `uav`.
fn pair_other(uav: usize, a: usize, b: usize) -> Option<usize> {
    match (a == uav, b == uav) {
        (true, _) => Some(b),
        (_, true) => Some(a),
        _ => None,
    }
}

/// The largest eigenvalue of the symmetric 2x2 matrix [[xx, xy], [xy, yy]] given as
/// [xx, xy, yy].
fn largest_eigenvalue([xx, xy, yy]: [f64; 3]) -> f64 {
    (xx + yy) / 2.0 + ((xx - yy) / 2.0).hypot(xy)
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
        .enumerate()
        .map(|(b, t)| {
            let st = baseline_structure(scenario, &design.sc, t);
            baseline_risk(scenario, &st, &first, scenario.window(b))
        })
        .collect()
}
