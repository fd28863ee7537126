//! How the explorer shows the archive: the projection, the table's sort key, the baseline and
//! pane shown, the topology drawing's view and filter, the mission's time cursor, scrolling and
//! the plot marker. Changing one of them never changes the archive or the background jobs.

use crate::worker::ArchiveMember;

use super::archive_view::worst_ratio;

/// The table's sort key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SortKey {
    /// Sensor cost, ascending.
    SensorCost,
    /// Weighted communication cost, ascending.
    Communication,
    /// Weighted computation complexity, ascending.
    Computation,
    /// Largest worst ratio over the baselines (least margin first).
    WorstRatio,
}

impl SortKey {
    /// The next key in the cycle.
    pub fn next(self) -> Self {
        match self {
            SortKey::SensorCost => SortKey::Communication,
            SortKey::Communication => SortKey::Computation,
            SortKey::Computation => SortKey::WorstRatio,
            SortKey::WorstRatio => SortKey::SensorCost,
        }
    }

    /// Short name for the table title.
    pub fn name(self) -> &'static str {
        match self {
            SortKey::SensorCost => "sensor cost",
            SortKey::Communication => "communication",
            SortKey::Computation => "computation",
            SortKey::WorstRatio => "worst ratio",
        }
    }

    pub(super) fn value(self, m: &ArchiveMember) -> f64 {
        match self {
            SortKey::SensorCost => m.evaluation.sensor_cost,
            SortKey::Communication => m.evaluation.communication_cost,
            SortKey::Computation => m.evaluation.computation_complexity,
            SortKey::WorstRatio => worst_ratio(m),
        }
    }
}

/// The detail pane: beside the Pareto plot below 120×36 (every pane), under \[Details\] from
/// 120×36 on (SC+MT, FT, Topology; the table and details are always shown there).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pane {
    /// The archive table.
    Archive,
    /// The selected design's objectives and margins, or its comparison with the pinned one.
    Details,
    /// The SC and MT panels.
    Design,
    /// The FT panel with the baseline's class, costs and ratios.
    Baseline,
    /// The topology drawing.
    Topology,
    /// The nominal paths with the links fused at the time cursor.
    Mission,
}

impl Pane {
    /// Every pane, in Tab order.
    pub const ALL: [Pane; 6] = [
        Pane::Archive,
        Pane::Details,
        Pane::Design,
        Pane::Baseline,
        Pane::Topology,
        Pane::Mission,
    ];
    /// The panes of the wide layout's switched area, in Tab order.
    pub const WIDE: [Pane; 4] = [Pane::Design, Pane::Baseline, Pane::Topology, Pane::Mission];

    /// The tab title.
    pub fn title(self) -> &'static str {
        match self {
            Pane::Archive => "Archive",
            Pane::Details => "Details",
            Pane::Design => "SC+MT",
            Pane::Baseline => "FT",
            Pane::Topology => "Topo",
            // "Mission" would not fit the tab line at 80 columns.
            Pane::Mission => "Map",
        }
    }
}

/// What \[Topology\] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopologyView {
    /// Every measurement.
    All,
    /// UWB ranges only.
    Uwb,
    /// Vision bearings only.
    Vision,
    /// A list of filters and measurements instead of the drawing.
    List,
}

impl TopologyView {
    /// The next view in the cycle.
    pub fn next(self) -> Self {
        match self {
            TopologyView::All => TopologyView::Uwb,
            TopologyView::Uwb => TopologyView::Vision,
            TopologyView::Vision => TopologyView::List,
            TopologyView::List => TopologyView::All,
        }
    }

    /// Its name, for the panel title.
    pub fn name(self) -> &'static str {
        match self {
            TopologyView::All => "all",
            TopologyView::Uwb => "UWB",
            TopologyView::Vision => "vision",
            TopologyView::List => "list",
        }
    }
}

/// The explorer's view options.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The projection shown (index into [`PROJECTIONS`](super::PROJECTIONS)).
    pub projection: usize,
    /// The table's sort key.
    pub sort: SortKey,
    /// The baseline shown.
    pub baseline: usize,
    /// The detail pane shown below 120×36.
    pub pane: Pane,
    /// The terminal is at least 120×36 (set by the event loop from the frame size).
    pub wide: bool,
    /// Scroll offset (rows) of the help and Monte Carlo popups.
    pub scroll: u16,
    /// What \[Topology\] draws.
    pub topology_view: TopologyView,
    /// The one filter (host UAV index) \[Topology\] shows, or every filter.
    pub topology_filter: Option<usize>,
    /// Draw plots with plain dots instead of Braille.
    pub dot_marker: bool,
    /// The epoch of \[Mission\]'s time cursor (`<` `>`), 0..=horizon_steps.
    pub epoch: usize,
}

impl ViewOptions {
    /// The options a fresh explorer starts with; the time cursor at `epoch`.
    pub fn new(dot_marker: bool, epoch: usize) -> Self {
        ViewOptions {
            projection: 0,
            sort: SortKey::SensorCost,
            baseline: 0,
            pane: Pane::Archive,
            wide: false,
            scroll: 0,
            topology_view: TopologyView::All,
            topology_filter: None,
            dot_marker,
            epoch,
        }
    }
}
