//! Failed local recursions remembered as evidence: a recursion with the same members whose
//! local measurements are each among a failed one's, at a level no higher, fails too
//! (docs/model.md#covered-failures).
//!
//! Why it holds: the local recursion is a Kalman covariance recursion from the same prior with
//! the same dynamics, and dropping a measurement or raising its noise (a lower level has the
//! variance reference / level) never decreases a posterior in the Loewner order. Every ratio
//! (the largest whitened variance, or the Loewner ratio) is monotone in that order, so at the
//! failed recursion's epoch the covered one's ratio is at least as large. Only failures whose
//! ratio clears the requirement by [`FAILURE_MARGIN`] are remembered, far above the analysis'
//! rounding, so the covered recursion's computed ratio would fail too.

use std::collections::HashMap;

/// A local measurement as the memo compares them: (kind code, level). Lists are sorted.
pub(super) type Fitted = (u64, u64);

/// Relative margin by which a remembered failure's ratio exceeds 1 (the analyses agree to
/// about 1e-10 with each other and with exact arithmetic; docs/model.md#precision).
pub(super) const FAILURE_MARGIN: f64 = 1e-6;

/// Most failures remembered per filter (members and baseline); the oldest goes first. The
/// look-up reads them all, so this bounds its cost.
const FAILURES_PER_FILTER: usize = 64;

/// One remembered failure.
#[derive(Debug)]
struct Failure {
    measurements: Vec<Fitted>,
    /// The member (slot in the filter's member order) that failed, and its ratio.
    slot: usize,
    ratio: f64,
}

/// Failed local recursions by filter members (a UAV mask) and baseline, bounded by bytes and
/// emptied whole when full, as the other caches are.
#[derive(Debug)]
pub(super) struct FailureMemo {
    map: HashMap<(u64, usize), Vec<Failure>>,
    bytes: usize,
    limit: usize,
}

impl FailureMemo {
    /// An empty memo of at most about `limit` bytes.
    pub(super) fn new(limit: usize) -> Self {
        Self {
            map: HashMap::new(),
            bytes: 0,
            limit,
        }
    }

    /// A remembered failure of a recursion with members `mask` for baseline `baseline` that
    /// covers one with `measurements` (sorted): its failing member's slot and ratio, a lower
    /// bound on that member's ratio in the covered recursion.
    pub(super) fn covering(
        &self,
        mask: u64,
        baseline: usize,
        measurements: &[Fitted],
    ) -> Option<(usize, f64)> {
        self.map
            .get(&(mask, baseline))?
            .iter()
            .find(|f| covers(&f.measurements, measurements))
            .map(|f| (f.slot, f.ratio))
    }

    /// Remembers that the recursion with members `mask` and `measurements` (sorted) fails
    /// `baseline`: member `slot` reaches `ratio` in the window. A ratio that does not exceed
    /// 1 by [`FAILURE_MARGIN`] (or is not finite) is not remembered. The failures it covers
    /// are forgotten: it answers for them.
    pub(super) fn record(
        &mut self,
        mask: u64,
        baseline: usize,
        measurements: &[Fitted],
        slot: usize,
        ratio: f64,
    ) {
        if !(ratio.is_finite() && ratio > 1.0 + FAILURE_MARGIN) {
            return;
        }
        let size = record_bytes(measurements);
        if size > self.limit {
            return;
        }
        if self.bytes + size > self.limit {
            self.clear();
        }
        let list = self.map.entry((mask, baseline)).or_default();
        let mut freed = 0;
        list.retain(|f| {
            let keep = !covers(measurements, &f.measurements);
            if !keep {
                freed += record_bytes(&f.measurements);
            }
            keep
        });
        if list.len() >= FAILURES_PER_FILTER {
            freed += record_bytes(&list.remove(0).measurements);
        }
        list.push(Failure {
            measurements: measurements.to_vec(),
            slot,
            ratio,
        });
        self.bytes = self.bytes + size - freed;
    }

    /// Forgets everything.
    pub(super) fn clear(&mut self) {
        self.map.clear();
        self.bytes = 0;
    }
}

/// Bytes one failure holds, as accounted (its list, the record and map overhead).
fn record_bytes(measurements: &[Fitted]) -> usize {
    std::mem::size_of_val(measurements) + std::mem::size_of::<Failure>() + 32
}

/// Whether every measurement of `b` is in `a` at a level at least as high (both sorted by
/// kind code, each kind once).
pub(super) fn covers(a: &[Fitted], b: &[Fitted]) -> bool {
    let mut i = 0;
    for &(kind, level) in b {
        while i < a.len() && a[i].0 < kind {
            i += 1;
        }
        match a.get(i) {
            Some(&(k, l)) if k == kind && l >= level => i += 1,
            _ => return false,
        }
    }
    true
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // tests panic on a broken invariant

    use super::*;

    #[test]
    fn a_failure_covers_fewer_and_worse_measurements_only() {
        let a = [(1, 2), (5, 1), (9, 3)];
        assert!(covers(&a, &a));
        assert!(covers(&a, &[]));
        assert!(covers(&a, &[(1, 1), (9, 3)]));
        assert!(covers(&a, &[(5, 1)]));
        // A better level, or a measurement the failure lacked, is not covered.
        assert!(!covers(&a, &[(1, 3)]));
        assert!(!covers(&a, &[(1, 2), (7, 1)]));
        assert!(!covers(&a, &[(10, 1)]));
        assert!(!covers(&[], &[(1, 1)]));
    }

    #[test]
    fn only_clear_failures_are_remembered_and_a_wider_one_replaces_those_it_covers() {
        let mut m = FailureMemo::new(1 << 20);
        m.record(3, 0, &[(1, 1)], 0, 1.0 + 1e-9);
        m.record(3, 0, &[(2, 1)], 0, f64::NAN);
        m.record(3, 0, &[(2, 1)], 0, f64::INFINITY);
        assert_eq!(m.covering(3, 0, &[(1, 1)]), None);
        assert_eq!(m.covering(3, 0, &[(2, 1)]), None);
        m.record(3, 0, &[(1, 1)], 1, 1.5);
        m.record(3, 0, &[(2, 2)], 0, 2.0);
        assert_eq!(m.covering(3, 0, &[(1, 1)]), Some((1, 1.5)));
        assert_eq!(m.covering(3, 0, &[(2, 1)]), Some((0, 2.0)));
        // Other members or another baseline: nothing known.
        assert_eq!(m.covering(7, 0, &[(1, 1)]), None);
        assert_eq!(m.covering(3, 1, &[(1, 1)]), None);
        let before = m.bytes;
        m.record(3, 0, &[(1, 1), (2, 3)], 2, 1.2);
        assert_eq!(m.map[&(3, 0)].len(), 1);
        assert!(m.bytes < before);
        assert_eq!(m.covering(3, 0, &[(2, 2)]), Some((2, 1.2)));
    }

    #[test]
    fn the_memo_stays_within_its_bounds() {
        let mut m = FailureMemo::new(4096);
        for k in 0..1000u64 {
            m.record(1, 0, &[(k, 1), (k + 1000, 1)], 0, 2.0);
            assert!(m.bytes <= 4096);
            assert!(m.map.values().all(|l| l.len() <= FAILURES_PER_FILTER));
        }
        // The newest is always there.
        assert!(m.covering(1, 0, &[(999, 1)]).is_some());
        let mut m = FailureMemo::new(1 << 20);
        for k in 0..200u64 {
            m.record(1, 0, &[(k, 1)], 0, 2.0);
        }
        assert_eq!(m.map[&(1, 0)].len(), FAILURES_PER_FILTER);
        assert!(m.covering(1, 0, &[(199, 1)]).is_some());
        assert!(m.covering(1, 0, &[(0, 1)]).is_none());
        let total: usize = m.map[&(1, 0)]
            .iter()
            .map(|f| record_bytes(&f.measurements))
            .sum();
        assert_eq!(m.bytes, total);
    }
}
