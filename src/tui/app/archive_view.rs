//! The archive shown: the latest snapshot, its members with their stable numbers and the knee,
//! the hypervolume's history, the table's rows (sorted and filtered), the selection and the
//! pinned design. Moving the selection and answering "which design is where" live here.

use super::options::SortKey;
use super::{HV_HISTORY, PROJECTIONS};
use crate::model::Scenario;
use crate::tui::front::{Numbering, TableFilter, knee};
use crate::tui::keys::Direction;
use crate::worker::{ArchiveMember, RunState, Snapshot};
use std::path::PathBuf;
use std::sync::Arc;

/// The largest worst ratio of a member over its baselines.
pub fn worst_ratio(m: &ArchiveMember) -> f64 {
    m.evaluation
        .baselines
        .iter()
        .map(|b| b.worst_ratio)
        .fold(0.0, f64::max)
}

/// The pinned design A: its number and a copy (kept when it leaves the archive).
#[derive(Debug, Clone)]
pub struct Pinned {
    /// Its stable design number.
    pub number: u64,
    /// The design and its evaluation.
    pub member: ArchiveMember,
}

/// The archive the explorer shows and the user's place in it.
#[derive(Debug, Clone)]
pub struct ArchiveView {
    /// The scenario of the run shown.
    pub scenario: Arc<Scenario>,
    /// The latest snapshot.
    pub snapshot: Option<Snapshot>,
    /// The archive shown (the latest snapshot's).
    pub members: Arc<Vec<ArchiveMember>>,
    /// The stable design number of each archive member (same order as `members`).
    pub ids: Vec<u64>,
    numbering: Numbering,
    /// The knee of the front (archive index).
    pub knee: Option<usize>,
    /// The hypervolume after each change (latest last, at most [`HV_HISTORY`]).
    pub hv_history: Vec<f64>,
    /// Archive indices in the table's order.
    pub order: Vec<usize>,
    /// The selected archive index.
    pub selected: Option<usize>,
    /// The table filter (the plot still shows every design).
    pub filter: Option<TableFilter>,
    /// The pinned design A.
    pub pinned: Option<Pinned>,
    /// The archive file the explorer was opened on (`--archive`).
    pub opened: Option<PathBuf>,
}

impl ArchiveView {
    /// An empty view of `scenario`, before any snapshot.
    pub fn new(scenario: Scenario) -> Self {
        ArchiveView {
            scenario: Arc::new(scenario),
            snapshot: None,
            members: Arc::new(Vec::new()),
            ids: Vec::new(),
            numbering: Numbering::default(),
            knee: None,
            hv_history: Vec::new(),
            order: Vec::new(),
            selected: None,
            filter: None,
            pinned: None,
            opened: None,
        }
    }

    /// The stable number of archive member `k`.
    pub fn number(&self, k: usize) -> u64 {
        self.ids.get(k).copied().unwrap_or(0)
    }

    /// The pinned design's archive index, when it is still in the archive.
    pub fn pinned_index(&self) -> Option<usize> {
        let p = self.pinned.as_ref()?;
        self.members
            .iter()
            .position(|m| m.design == p.member.design)
    }

    /// The selected member.
    pub fn selected_member(&self) -> Option<&ArchiveMember> {
        self.selected.and_then(|k| self.members.get(k))
    }

    /// The run state of the latest snapshot.
    pub fn state(&self) -> Option<&RunState> {
        self.snapshot.as_ref().map(|s| &s.state)
    }

    /// Takes the scenario, archive and hypervolume of snapshot `s` and keeps it as the latest
    /// (the table's order and the selection follow with [`Self::sort_order`] and
    /// [`Self::reselect`]).
    pub fn receive(&mut self, s: Snapshot) {
        self.scenario = Arc::clone(&s.scenario);
        if !Arc::ptr_eq(&self.members, &s.archive) {
            self.members = Arc::clone(&s.archive);
            let numbering = &mut self.numbering;
            self.ids = self.members.iter().map(|m| numbering.number(m)).collect();
            self.knee = knee(&self.members);
        }
        if self.hv_history.last() != Some(&s.hypervolume) && s.hypervolume > 0.0 {
            self.hv_history.push(s.hypervolume);
            if self.hv_history.len() > HV_HISTORY {
                self.hv_history.remove(0);
            }
        }
        self.snapshot = Some(s);
    }

    /// Selects again, in a new archive, the design `previous` that was selected (number
    /// `previous_number`), or the nearest one when it left; returns the message that says
    /// it left.
    pub fn reselect(
        &mut self,
        previous: Option<ArchiveMember>,
        previous_number: Option<u64>,
    ) -> Option<String> {
        let mut left = None;
        self.selected = match previous {
            _ if self.members.is_empty() => None,
            None => self.order.first().copied().or(Some(0)),
            Some(p) => match self.members.iter().position(|m| m.design == p.design) {
                Some(k) => Some(k),
                None => {
                    let k = self.nearest_to(&p.evaluation.objectives());
                    if let (Some(k), Some(n)) = (k, previous_number) {
                        left = Some(format!(
                            "design #{n} left the archive (dominated); selected #{}, the nearest",
                            self.number(k)
                        ));
                    }
                    k
                }
            },
        };
        left
    }

    fn nearest_to(&self, o: &[f64; 3]) -> Option<usize> {
        let scale = self.scales();
        self.members
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let p = m.evaluation.objectives();
                let d: f64 = (0..3).map(|i| ((p[i] - o[i]) / scale[i]).powi(2)).sum();
                (k, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }

    /// The spread of each objective over the archive (1 when flat), for distances.
    fn scales(&self) -> [f64; 3] {
        let mut s = [1.0; 3];
        for (i, scale) in s.iter_mut().enumerate() {
            let (lo, hi) = self
                .members
                .iter()
                .map(|m| m.evaluation.objectives()[i])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
            if hi > lo {
                *scale = hi - lo;
            }
        }
        s
    }

    /// Orders the table's rows: the members the filter accepts, by `key`, then by their
    /// objectives, then by archive index.
    pub fn sort_order(&mut self, key: SortKey) {
        let archive = &self.members;
        let filter = self.filter.as_ref();
        let mut order: Vec<usize> = (0..archive.len())
            .filter(|&k| filter.is_none_or(|f| f.accepts(&archive[k])))
            .collect();
        order.sort_by(|&a, &b| {
            let (ma, mb) = (&archive[a], &archive[b]);
            key.value(ma)
                .total_cmp(&key.value(mb))
                .then_with(|| {
                    ma.evaluation
                        .objectives()
                        .partial_cmp(&mb.evaluation.objectives())
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .then(a.cmp(&b))
        });
        self.order = order;
    }

    /// The filter hosts of the selected design in `baseline`.
    pub fn filter_hosts(&self, baseline: usize) -> Vec<usize> {
        let Some(t) = self
            .selected_member()
            .and_then(|m| m.design.topologies.get(baseline))
        else {
            return Vec::new();
        };
        let mut hosts = t.host.clone();
        hosts.sort_unstable();
        hosts.dedup();
        hosts
    }

    /// Moves the selection `delta` rows of the table, stopping at its ends.
    pub fn step_row(&mut self, delta: isize) {
        if self.order.is_empty() {
            return;
        }
        let row = self
            .selected
            .and_then(|k| self.order.iter().position(|&o| o == k))
            .unwrap_or(0) as isize;
        let n = self.order.len() as isize;
        self.selected = Some(self.order[(row + delta).clamp(0, n - 1) as usize]);
    }

    /// Moves the selection to the nearest design in direction `d` of `projection`: among
    /// designs strictly on that side, the one with the smallest distance along `d` plus twice
    /// the sideways distance (both scaled by the archive's spread).
    pub fn move_selection(&mut self, d: Direction, projection: usize) {
        let Some(current) = self.selected_member() else {
            self.selected = self.order.first().copied();
            return;
        };
        let (xi, yi) = PROJECTIONS[projection];
        let scale = self.scales();
        let c = current.evaluation.objectives();
        let (cx, cy) = (c[xi] / scale[xi], c[yi] / scale[yi]);
        let best = self
            .members
            .iter()
            .enumerate()
            .filter_map(|(k, m)| {
                let o = m.evaluation.objectives();
                let (dx, dy) = (o[xi] / scale[xi] - cx, o[yi] / scale[yi] - cy);
                let (along, across) = match d {
                    Direction::Right => (dx, dy),
                    Direction::Left => (-dx, dy),
                    Direction::Up => (dy, dx),
                    Direction::Down => (-dy, dx),
                };
                (along > 1e-12).then_some((k, along + 2.0 * across.abs()))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, _)) = best {
            self.selected = Some(k);
        }
    }

    /// Archive indices dominated within `projection` (another design is no worse in both
    /// shown objectives and better in one, beyond 1e-9 relative).
    pub fn dominated_in_projection(&self, projection: usize) -> Vec<bool> {
        let (xi, yi) = PROJECTIONS[projection];
        let pts: Vec<(f64, f64)> = self
            .members
            .iter()
            .map(|m| {
                let o = m.evaluation.objectives();
                (o[xi], o[yi])
            })
            .collect();
        let less = |a: f64, b: f64| a < b - 1e-9 * a.abs().max(b.abs());
        let leq = |a: f64, b: f64| !less(b, a);
        pts.iter()
            .map(|&(x, y)| {
                pts.iter()
                    .any(|&(qx, qy)| leq(qx, x) && leq(qy, y) && (less(qx, x) || less(qy, y)))
            })
            .collect()
    }
}
