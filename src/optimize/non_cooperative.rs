//! The non-cooperative designs (docs/model.md#the-non-cooperative-designs): every UAV carries
//! GNSS and nothing else and estimates itself from its own fix, so nothing is communicated.
//! Where such a design meets the requirements it is the front's corner of no communication
//! and the least computation, which the walks from cooperative designs rarely reach (it is
//! several sensor removals away from any of them).
//!
//! With every UAV its own host and no measurement between UAVs, each UAV's filter is on its
//! own: its covariance depends on its own GNSS level only. So one analysis per GNSS level
//! (the same level on every UAV) gives, per UAV, the levels that meet its requirement in
//! every baseline, and the cheapest of them, taken per UAV, make the cheapest
//! non-cooperative design. It is analysed too, so what is offered is always an exact
//! evaluation.

use crate::eval::Evaluation;
use crate::model::design::LAYER_RANGE;
use crate::model::{Design, Scenario, SensorConfig, Topology};

/// The non-cooperative design of `levels` (one GNSS level per UAV, at least 1): GNSS only,
/// every UAV its own host, only the UAVs' own GNSS fixes on, in every baseline.
pub fn design(scenario: &Scenario, levels: &[u8]) -> Design {
    let n = levels.len();
    let mut t = Topology::empty(n);
    for i in 0..n {
        t.set_mt(LAYER_RANGE, i, i, true);
    }
    let mut d = Design {
        sc: SensorConfig {
            gnss: levels.to_vec(),
            uwb: vec![0; n],
            vision: vec![0; n],
        },
        topologies: vec![t; scenario.baselines.len()],
    };
    // A UAV whose airframe takes less GNSS gets its highest level (none: no fix).
    if scenario.has_sensor_limits() {
        d.sc.clamp_to_limits(scenario);
        d.apply_hardware_mask();
    }
    d
}

/// Analyses, with `evaluate`, the non-cooperative design of every GNSS level (the same on
/// every UAV, from the top down), then, when every UAV meets its requirements at some level
/// and the cheapest such levels differ between UAVs, the design of those levels. Returns
/// every design analysed with its evaluation, in that order (at most one more than the
/// number of levels).
pub fn analyse(
    scenario: &Scenario,
    mut evaluate: impl FnMut(&Design) -> Evaluation,
) -> Vec<(Design, Evaluation)> {
    let n = scenario.n();
    let gnss = &scenario.sensors.gnss;
    let mut out: Vec<(Design, Evaluation)> = Vec::new();
    // Per UAV: the cheapest level so far that meets its requirement in every baseline.
    let mut cheapest: Vec<Option<u8>> = vec![None; n];
    for level in (1..=gnss.max_level()).rev() {
        let d = design(scenario, &vec![level; n]);
        let e = evaluate(&d);
        for (i, best) in cheapest.iter_mut().enumerate() {
            let met = e.baselines.iter().all(|b| {
                b.uav_ratio
                    .get(i)
                    .is_some_and(|r| r.is_finite() && *r <= 1.0)
            });
            if met && best.is_none_or(|l| gnss.cost_of(level) <= gnss.cost_of(l)) {
                *best = Some(level);
            }
        }
        out.push((d, e));
    }
    let levels: Option<Vec<u8>> = cheapest.into_iter().collect();
    if let Some(levels) = levels {
        let d = design(scenario, &levels);
        if out.iter().all(|(o, _)| o.sc != d.sc) {
            let e = evaluate(&d);
            out.push((d, e));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;
    use crate::optimize::Encoding;

    /// Three UAVs in a line whose priors differ (`variances`), checked from epoch 2 on, so
    /// that their cheapest GNSS levels can differ; `baselines` holds the baseline tables.
    fn scenario(variances: [f64; 3], baselines: &str) -> Scenario {
        let agents: String = variances
            .iter()
            .enumerate()
            .map(|(k, v)| {
                format!(
                    "[[agent]]\nname = \"U{k}\"\n\
                     state = [{}.0, 1.0, 0.0, 0.0, 0.5, 0.0]\ninitial_variance = {v}\n",
                    2 * k
                )
            })
            .collect();
        let text = format!(
            "name = \"line\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\n\
             horizon_steps = 4\nsettle_steps = 2\n{agents}\
             [sensors.gnss]\ncost = [0, 100, 200, 300]\nreference_variance = 1.0\n\
             [sensors.uwb]\ncost = [0, 90, 140, 210]\nreference_variance = 0.04\n\
             [sensors.vision]\ncost = [0, 220, 290, 360]\nreference_variance = 0.002\n{baselines}\n"
        );
        Scenario::from_toml_str(&text, "line.toml").expect("the test scenario parses")
    }

    /// Per UAV, the feasibility of each GNSS level alone, checked by analysing a design
    /// where only that UAV's level differs from the top: the brute-force answer the
    /// analysis's per-UAV reading must match.
    fn cheapest_by_brute_force(s: &Scenario) -> Option<Vec<u8>> {
        let mut ev = Evaluator::new(s);
        let top = s.sensors.gnss.max_level();
        (0..s.n())
            .map(|i| {
                (1..=top)
                    .filter(|&l| {
                        let mut levels = vec![top; s.n()];
                        levels[i] = l;
                        ev.evaluate(&design(s, &levels)).feasible()
                    })
                    .min_by(|&a, &b| {
                        s.sensors
                            .gnss
                            .cost_of(a)
                            .total_cmp(&s.sensors.gnss.cost_of(b))
                    })
            })
            .collect()
    }

    /// A baseline table: position entries `position`, loose elsewhere (diagonal criterion).
    fn baseline(name: &str, position: f64) -> String {
        format!(
            "[[baseline]]\nname = \"{name}\"\nweight = 1.0\ncriterion = \"diagonal\"\n\
             requirement = [{position}, 1e6, 1e6, {position}, 1e6, 1e6]\n"
        )
    }

    #[test]
    fn the_cheapest_non_cooperative_design_meets_every_requirement_and_no_cheaper_one_does() {
        let mut mixed = false;
        let mut none = false;
        for variances in [[0.3, 1.0, 3.0], [1.0, 1.0, 1.0], [3.0, 0.3, 30.0]] {
            for position in [0.2, 0.3, 0.4, 0.6, 1.0] {
                let baselines = baseline("a", position) + &baseline("b", 2.0 * position);
                let s = scenario(variances, &baselines);
                let mut ev = Evaluator::new(&s);
                let mut analyses = 0;
                let out = analyse(&s, |d| {
                    analyses += 1;
                    ev.evaluate(d)
                });
                assert_eq!(analyses, out.len());
                assert!(out.len() <= 4);
                let mut check = Evaluator::new(&s);
                let encoding = Encoding::new(&s);
                for (d, e) in &out {
                    // The annealer offers the design as its genome.
                    assert_eq!(encoding.decode(&encoding.encode(d)), *d);
                    let fresh = check.evaluate(d);
                    assert_eq!(fresh.objectives(), e.objectives());
                    assert_eq!(e.communication_cost, 0.0);
                }
                let cheapest = out
                    .iter()
                    .filter(|(_, e)| e.feasible())
                    .min_by(|a, b| a.1.sensor_cost.total_cmp(&b.1.sensor_cost))
                    .map(|(d, _)| d.sc.gnss.clone());
                let expected = cheapest_by_brute_force(&s);
                assert_eq!(cheapest, expected, "{variances:?} {position}");
                mixed |= expected
                    .as_ref()
                    .is_some_and(|l| l.iter().any(|&x| x != l[0]));
                none |= expected.is_none();
            }
        }
        // The cases cover levels that differ between UAVs and no feasible design at all.
        assert!(mixed && none, "mixed {mixed}, none {none}");
    }
}
