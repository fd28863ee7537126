//! What each cached result depends on, as exact keys (`Vec<u64>`): a filter's local
//! recursion, and the interaction update of a filter. The baseline's key is
//! [`Evaluator::baseline_key`](super::Evaluator).

use super::failures::Fitted;
use crate::eval::structure::{BaselineStructure, MeasurementKind};

/// What a filter's local recursion depends on: its members and its local measurements with
/// their levels.
pub(super) fn local_key(st: &BaselineStructure, fi: usize) -> Vec<u64> {
    let f = &st.filters[fi];
    let mut key = Vec::with_capacity(1 + 2 * f.local.len());
    key.push(f.mask);
    for &k in &f.local {
        let m = &st.measurements[k];
        key.extend([kind_code(m.kind), u64::from(m.level)]);
    }
    key
}

/// Filter `fi`'s local measurements as the failure memo compares them, sorted.
pub(super) fn fitted_measurements(st: &BaselineStructure, fi: usize) -> Vec<Fitted> {
    let mut list: Vec<Fitted> = st.filters[fi]
        .local
        .iter()
        .map(|&k| {
            let m = &st.measurements[k];
            (kind_code(m.kind), u64::from(m.level))
        })
        .collect();
    list.sort_unstable();
    list
}

/// What filter `fi`'s interaction update for baseline `b` depends on: its local run (key
/// `keys[fi]`), its interaction measurements and the local runs of the filters hosting its
/// foreign UAVs (`partners`).
pub(super) fn interaction_key(
    st: &BaselineStructure,
    b: usize,
    fi: usize,
    keys: &[Vec<u64>],
    partners: &[usize],
) -> Vec<u64> {
    let filter = &st.filters[fi];
    let mut key = vec![b as u64, keys[fi].len() as u64];
    key.extend(&keys[fi]);
    key.push(filter.interaction.len() as u64);
    for &k in &filter.interaction {
        let m = &st.measurements[k];
        key.extend([kind_code(m.kind), u64::from(m.level)]);
    }
    for &g in partners {
        key.push(keys[g].len() as u64);
        key.extend(&keys[g]);
    }
    key
}

/// A measurement's kind and UAVs as one number.
pub(super) fn kind_code(kind: MeasurementKind) -> u64 {
    match kind {
        MeasurementKind::Gnss { uav } => uav as u64,
        MeasurementKind::Range { a, b } => (1 << 32) | ((a as u64) << 16) | b as u64,
        MeasurementKind::Bearing { observer, target } => {
            (2 << 32) | ((observer as u64) << 16) | target as u64
        }
    }
}
