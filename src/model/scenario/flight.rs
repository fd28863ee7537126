//! The nominal flight (docs/spec.md §1 and §4): where every UAV is planned to be at each epoch,
//! its velocity and the heading of its bearing frame, from its `state` (a constant-acceleration
//! line) or its path (linear interpolation between waypoints).

use super::types::{Agent, Heading, Scenario};

/// F of one axis [p, v, a] of the discrete Wiener-process acceleration model.
pub fn transition(dt: f64) -> [[f64; 3]; 3] {
    [[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]]
}

/// The nominal state [px, vx, ax, py, vy, ay] at time `t` of a path `[t, x, y]`: the linear
/// interpolation of its segment (the last one that starts at or before `t`), that segment's
/// velocity, no acceleration.
pub fn path_state(path: &[[f64; 3]], t: f64) -> [f64; 6] {
    let last = path.len().saturating_sub(2);
    let i = path[..=last]
        .partition_point(|p| p[0] <= t)
        .saturating_sub(1);
    let (a, b) = (path[i], path[(i + 1).min(path.len() - 1)]);
    let span = b[0] - a[0];
    let (vx, vy) = if span > 0.0 {
        ((b[1] - a[1]) / span, (b[2] - a[2]) / span)
    } else {
        (0.0, 0.0)
    };
    let s = t - a[0];
    [a[1] + vx * s, vx, 0.0, a[2] + vy * s, vy, 0.0]
}

/// The nominal flight epoch by epoch, k = 0..=horizon_steps: every UAV's state. A UAV with a
/// `state` is propagated by x_k = F x_{k-1} (noise-free), one with a path is read off it at
/// t = k dt.
pub struct NominalEpochs<'a> {
    agents: &'a [Agent],
    dt: f64,
    f: [[f64; 3]; 3],
    next: usize,
    horizon: usize,
    states: Vec<[f64; 6]>,
}

impl<'a> NominalEpochs<'a> {
    /// The epochs of `scenario`'s flight.
    pub fn new(scenario: &'a Scenario) -> Self {
        Self::of(
            &scenario.agents,
            scenario.dynamics.dt,
            scenario.dynamics.horizon_steps,
        )
    }

    pub(super) fn of(agents: &'a [Agent], dt: f64, horizon: usize) -> Self {
        Self {
            agents,
            dt,
            f: transition(dt),
            next: 0,
            horizon,
            states: agents.iter().map(|a| a.state).collect(),
        }
    }
}

impl Iterator for NominalEpochs<'_> {
    /// (epoch k, the state of every UAV at k).
    type Item = (usize, Vec<[f64; 6]>);

    fn next(&mut self) -> Option<Self::Item> {
        let k = self.next;
        if k > self.horizon {
            return None;
        }
        if k > 0 {
            let t = k as f64 * self.dt;
            for (s, a) in self.states.iter_mut().zip(self.agents) {
                match &a.path {
                    Some(path) => *s = path_state(path, t),
                    None => step(&self.f, s),
                }
            }
        }
        self.next += 1;
        Some((k, self.states.clone()))
    }
}

/// x <- F x on both axes, in the order of products the analyses have always used.
fn step(f: &[[f64; 3]; 3], s: &mut [f64; 6]) {
    for axis in 0..2 {
        let x = [s[3 * axis], s[3 * axis + 1], s[3 * axis + 2]];
        for (r, row) in f.iter().enumerate() {
            s[3 * axis + r] = row[0] * x[0] + row[1] * x[1] + row[2] * x[2];
        }
    }
}

/// The heading of a UAV's bearing frame in nominal state `s`: its fixed heading, or the
/// direction of its velocity.
pub fn heading_at(heading: Heading, s: &[f64; 6]) -> f64 {
    match heading {
        Heading::Fixed(h) => h,
        Heading::Course => s[4].atan2(s[1]),
    }
}

/// The nominal geometry the analyses linearise on.
#[derive(Debug, Clone, PartialEq)]
pub struct NominalFlight {
    /// `positions[k][i]`: (px, py) of UAV i at epoch k = 0..=horizon.
    pub positions: Vec<Vec<[f64; 2]>>,
    /// `headings[k][i]`: the heading of UAV i's bearing frame at epoch k; empty when no
    /// number depends on it (no field of view is set).
    pub headings: Vec<Vec<f64>>,
}

impl Scenario {
    /// The nominal positions (and, with a field of view, headings) of every epoch.
    pub fn nominal_flight(&self) -> NominalFlight {
        let keep_headings = self.sensors.vision.field_of_view.is_some();
        let mut positions = Vec::with_capacity(self.dynamics.horizon_steps + 1);
        let mut headings = Vec::new();
        for (_, states) in NominalEpochs::new(self) {
            positions.push(states.iter().map(|s| [s[0], s[3]]).collect());
            if keep_headings {
                let h = states.iter().zip(&self.agents);
                headings.push(h.map(|(s, a)| heading_at(a.heading, s)).collect());
            }
        }
        NominalFlight {
            positions,
            headings,
        }
    }

    /// Whether UAV `i` flies a constant-acceleration line with a fixed bearing frame (so the
    /// relative geometry with another such UAV of equal velocity and acceleration is constant).
    pub fn flies_straight(&self, i: usize) -> bool {
        let a = &self.agents[i];
        let frame_fixed =
            matches!(a.heading, Heading::Fixed(_)) || self.sensors.vision.field_of_view.is_none();
        a.path.is_none() && frame_fixed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_is_interpolated_with_its_segment_velocity() {
        let path = [[0.0, 0.0, 0.0], [2.0, 4.0, 0.0], [4.0, 4.0, 2.0]];
        assert_eq!(path_state(&path, 0.0), [0.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(path_state(&path, 1.0), [2.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        // At a waypoint the segment that starts there holds.
        assert_eq!(path_state(&path, 2.0), [4.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert_eq!(path_state(&path, 4.0), [4.0, 0.0, 0.0, 2.0, 1.0, 0.0]);
    }
}
