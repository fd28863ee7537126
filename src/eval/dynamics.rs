//! The per-axis constant-acceleration model, the nominal trajectory and measurement Jacobians.

use super::structure::{Measurement, MeasurementKind};
use crate::model::Scenario;
use std::f64::consts::PI;

/// F for one axis, [p, v, a].
pub use crate::model::scenario::transition;

/// Two UAVs closer than this (m) skip their relative measurements at that epoch.
pub const MIN_SEPARATION: f64 = 1e-9;

/// Q = q g g^T for one axis, g = [dt^2/2, dt, 1].
pub fn process_noise(dt: f64, q: f64) -> [[f64; 3]; 3] {
    let g = [dt * dt / 2.0, dt, 1.0];
    let mut out = [[0.0; 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = q * g[r] * g[c];
        }
    }
    out
}

/// Nominal positions: `positions[k][i]` = (px, py) of UAV i at epoch k, k = 0..=horizon.
pub fn nominal_positions(scenario: &Scenario) -> Vec<Vec<[f64; 2]>> {
    scenario.nominal_flight().positions
}

/// One nonzero of a Jacobian row: (UAV, state index 0..6, value).
pub type Entry = (usize, usize, f64);

/// The Jacobian rows of `m` at the positions `p` (bearing frames `headings`, read only with a
/// field of view), each with its noise variance, or `None` when the measurement is not fused
/// there: the two UAVs are closer than `m.min_distance` ([`MIN_SEPARATION`] unless the
/// scenario's `[analysis] min_separation` asks for more), farther apart than `m.max_distance`,
/// or the target is outside the observer's field of view. Rows have at most four nonzeros.
pub fn jacobian(
    m: &Measurement,
    p: &[[f64; 2]],
    headings: &[f64],
) -> Option<Vec<(Vec<Entry>, f64)>> {
    let mut rows = Vec::with_capacity(2);
    let fused = for_each_jacobian_row(m, p, headings, |entries, var| {
        rows.push((entries.to_vec(), var))
    });
    fused.then_some(rows)
}

/// Whether relative measurement `m` is within its sensor's range and field of view at the
/// positions `p` and bearing frames `headings` (always true for a GNSS fix and without
/// limits).
pub fn within_limits(m: &Measurement, p: &[[f64; 2]], headings: &[f64]) -> bool {
    let (a, b) = match m.kind {
        MeasurementKind::Gnss { .. } => return true,
        MeasurementKind::Range { a, b } => (a, b),
        MeasurementKind::Bearing { observer, target } => (observer, target),
    };
    let (dx, dy) = (p[b][0] - p[a][0], p[b][1] - p[a][1]);
    if dx.hypot(dy) > m.max_distance {
        return false;
    }
    let bearing = matches!(m.kind, MeasurementKind::Bearing { .. });
    !(bearing && m.half_view.is_finite() && !within_angle(dy.atan2(dx) - headings[a], m.half_view))
}

/// Whether the angle `a` (rad) lies within `half` of 0, modulo 2 pi.
pub fn within_angle(a: f64, half: f64) -> bool {
    ((a + PI).rem_euclid(2.0 * PI) - PI).abs() <= half
}

/// Calls `row` with each of [`jacobian`]'s rows (entries, variance) without allocating; false
/// (and no call) when the measurement is not fused at `p`.
#[inline(always)]
pub fn for_each_jacobian_row(
    m: &Measurement,
    p: &[[f64; 2]],
    headings: &[f64],
    mut row: impl FnMut(&[Entry], f64),
) -> bool {
    match m.kind {
        MeasurementKind::Gnss { uav } => {
            row(&[(uav, 0, 1.0)], m.variance);
            row(&[(uav, 3, 1.0)], m.variance);
        }
        MeasurementKind::Range { a, b } => {
            let dx = p[a][0] - p[b][0];
            let dy = p[a][1] - p[b][1];
            let r = dx.hypot(dy);
            if r < m.min_distance || r > m.max_distance {
                return false;
            }
            let (ux, uy) = (dx / r, dy / r);
            row(
                &[(a, 0, ux), (a, 3, uy), (b, 0, -ux), (b, 3, -uy)],
                m.variance,
            );
        }
        MeasurementKind::Bearing { observer, target } => {
            let dx = p[target][0] - p[observer][0];
            let dy = p[target][1] - p[observer][1];
            let r = dx.hypot(dy);
            if r < m.min_distance || r > m.max_distance {
                return false;
            }
            if m.half_view.is_finite()
                && !within_angle(dy.atan2(dx) - headings[observer], m.half_view)
            {
                return false;
            }
            let r2 = r * r;
            let (gx, gy) = (-dy / r2, dx / r2);
            row(
                &[
                    (target, 0, gx),
                    (target, 3, gy),
                    (observer, 0, -gx),
                    (observer, 3, -gy),
                ],
                m.variance,
            );
        }
    }
    true
}

/// Whether the relative geometry of UAVs `a` and `b` is constant on the nominal trajectory
/// (both fly constant-acceleration lines with fixed bearing frames, and with the same velocity
/// and acceleration on both axes, exactly), so their relative measurements have the same
/// Jacobian, and are fused or not, at every epoch.
pub fn rigid_pair(scenario: &Scenario, a: usize, b: usize) -> bool {
    let (sa, sb) = (&scenario.agents[a].state, &scenario.agents[b].state);
    scenario.flies_straight(a)
        && scenario.flies_straight(b)
        && [1, 2, 4, 5].iter().all(|&d| sa[d] == sb[d])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_trajectory_is_constant_acceleration() {
        let s = Scenario::paper();
        let p = nominal_positions(&s);
        let t = 200.0 * 0.1;
        // UAV1: px0 = 1, vx = 0, ax = 1; py0 = 1.5, vy = 1, ay = 1.
        assert!((p[200][0][0] - (1.0 + 0.5 * t * t)).abs() < 1e-9);
        assert!((p[200][0][1] - (1.5 + t + 0.5 * t * t)).abs() < 1e-9);
        assert!(rigid_pair(&s, 0, 2));
    }

    #[test]
    fn process_noise_is_rank_one() {
        let q = process_noise(0.1, 0.01);
        assert!((q[0][0] - 0.01 * 0.005 * 0.005).abs() < 1e-18);
        assert!((q[1][2] - 0.01 * 0.1).abs() < 1e-15);
        assert!((q[2][2] - 0.01).abs() < 1e-15);
    }
}
