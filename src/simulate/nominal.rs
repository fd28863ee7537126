//! The flight plan a Monte Carlo run follows: every UAV's nominal state per epoch, and the
//! feed-forward that keeps a UAV on a path.

use super::run::propagate;
use crate::model::Scenario;
use crate::model::scenario::path_state;

/// The nominal state of every UAV at epochs 0..=horizon: F-propagated from its `state`, or
/// read off its path.
pub(super) fn nominal_states(scenario: &Scenario, f3: &[[f64; 3]; 3]) -> Vec<Vec<[f64; 6]>> {
    let d = &scenario.dynamics;
    let mut state: Vec<[f64; 6]> = scenario.agents.iter().map(|a| a.state).collect();
    let mut nominal = Vec::with_capacity(d.horizon_steps + 1);
    nominal.push(state.clone());
    for k in 1..=d.horizon_steps {
        for (s, a) in state.iter_mut().zip(&scenario.agents) {
            *s = match &a.path {
                Some(path) => path_state(path, k as f64 * d.dt),
                None => propagate(f3, s, [0.0; 3], [0.0; 2]),
            };
        }
        nominal.push(state.clone());
    }
    nominal
}

/// Per epoch and UAV on a path, x_nom(k) - F x_nom(k - 1): the increment the plan adds to the
/// motion model (epoch 0 has none).
pub(super) fn feed_forward(
    scenario: &Scenario,
    f3: &[[f64; 3]; 3],
    nominal: &[Vec<[f64; 6]>],
) -> Vec<Vec<Option<[f64; 6]>>> {
    (0..nominal.len())
        .map(|k| {
            let on_path = scenario.agents.iter().enumerate();
            on_path
                .map(|(i, a)| {
                    (k > 0 && a.path.is_some()).then(|| {
                        let moved = propagate(f3, &nominal[k - 1][i], [0.0; 3], [0.0; 2]);
                        std::array::from_fn(|r| nominal[k][i][r] - moved[r])
                    })
                })
                .collect()
        })
        .collect()
}
