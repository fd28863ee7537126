//! The host assignments a polish walks: groupings, every assignment in index order, and the
//! SCs that cannot couple their UAVs at all.

use crate::model::SensorConfig;
use crate::model::design::missing_hardware;

/// A host assignment that is a *grouping*: every host's own filter runs on itself, so the
/// UAVs fall into groups, each estimated on one of its members (every UAV hosting all and
/// every UAV its own host are groupings; two UAVs hosting each other are not).
pub(crate) fn is_grouping(host: &[usize]) -> bool {
    host.iter().all(|&h| host.get(h) == Some(&h))
}

/// Every host assignment of `n` UAVs (`n^n` of them), in index order: assignment `a` hosts
/// UAV `i` on digit `i` of `a` in base `n`.
pub(crate) fn every_host_assignment(n: usize) -> impl Iterator<Item = Vec<usize>> {
    (0..n.pow(n as u32)).map(move |a| (0..n).map(|i| (a / n.pow(i as u32)) % n).collect())
}

/// The SC can take a measurement between two UAVs (UWB on two of them, or vision on one of
/// at least two).
pub(super) fn relative_hardware(sc: &SensorConfig) -> bool {
    let n = sc.n();
    (0..3).any(|layer| {
        (0..n).any(|i| (0..n).any(|j| i != j && missing_hardware(sc, layer, i, j).is_none()))
    })
}
