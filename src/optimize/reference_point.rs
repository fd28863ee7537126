//! The hypervolume reference point of a run, fixed by the scenario alone (never by what the
//! run finds), so runs on one scenario are comparable.
//!
//! - sensor cost: 1.1 × the cost of every sensor at the top level on every UAV;
//! - communication and computation: 1.1 × the largest value over extreme designs, all with
//!   every sensor at the top level and every measurement on, and with the fusion topologies:
//!   fully centralized on each UAV in turn, fully decentralized (every UAV its own filter),
//!   and every UAV estimated by the filter of the next UAV (i → i+1 mod N; every estimate is
//!   sent back and every measurement is remote). The values are per baseline and identical
//!   across baselines for these designs, so the weighted values equal them.
//!
//! Designs beyond the point in an objective add nothing to the hypervolume.

use crate::eval::baseline_structure;
use crate::model::{Design, Scenario};

/// Margin applied to each extreme value.
pub const MARGIN: f64 = 1.1;

/// The reference point (sensor cost, communication, computation) of `scenario`.
pub fn reference_point(scenario: &Scenario) -> [f64; 3] {
    let rich = Design::richest(scenario);
    let n = scenario.n();
    let mut hosts: Vec<Vec<usize>> = (0..n).map(|h| vec![h; n]).collect();
    hosts.push((0..n).collect());
    hosts.push((0..n).map(|i| (i + 1) % n).collect());
    let mut comm: f64 = 0.0;
    let mut comp: f64 = 0.0;
    if let Some(t0) = rich.topologies.first() {
        for h in hosts {
            let mut t = t0.clone();
            t.host = h;
            let st = baseline_structure(scenario, &rich.sc, &t);
            comm = comm.max(st.communication_cost as f64);
            comp = comp.max(st.computation_complexity as f64);
        }
    }
    [
        MARGIN * rich.sc.cost(scenario),
        MARGIN * comm.max(1.0),
        MARGIN * comp.max(1.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_reference_point_bounds_the_paper_table() {
        let r = reference_point(&Scenario::paper());
        assert!((r[0] - 1.1 * 2700.0).abs() < 1e-9);
        assert!(r[1] > 19.8 && r[2] > 2268.0);
    }
}
