//! A deterministic hand-made archive for the explorer's tests (not the live worker).

use crate::eval::{Architecture, BaselineEvaluation, Evaluation, baseline_structure};
use crate::model::{Design, Scenario, SensorConfig, Topology};
use crate::simulate::{
    BaselineValidation, DesignVerdict, FilterValidation, Interval, SimulationReport, UavValidation,
    Verdict,
};
use crate::worker::{ArchiveMember, RunState, Snapshot};
use std::sync::Arc;
use std::time::Duration;

/// A design on 3 UAVs: every measurement the hardware allows, with the given filter hosts
/// (0-based) per baseline.
fn design(gnss: [u8; 3], uwb: [u8; 3], vision: [u8; 3], hosts: [[usize; 3]; 2]) -> Design {
    let mut topologies = Vec::new();
    for h in hosts {
        let mut t = Topology::empty(3);
        for layer in 0..3 {
            for i in 0..3 {
                for j in 0..3 {
                    t.set_mt(layer, i, j, layer == 0 || i != j);
                }
            }
        }
        t.host = h.to_vec();
        topologies.push(t);
    }
    let mut d = Design {
        sc: SensorConfig {
            gnss: gnss.to_vec(),
            uwb: uwb.to_vec(),
            vision: vision.to_vec(),
        },
        topologies,
    };
    d.apply_hardware_mask();
    d
}

/// Six mutually non-dominated members with hand-set objective values and ratios.
pub fn archive() -> Vec<ArchiveMember> {
    let sc = Scenario::paper();
    let rows: [(Design, [f64; 3], [f64; 3]); 6] = [
        (
            design([1, 1, 1], [0, 0, 0], [0, 0, 0], [[0, 1, 2], [0, 1, 2]]),
            [850.0, 12.0, 1900.0],
            [0.91, 0.88, 0.95],
        ),
        (
            design([1, 0, 1], [1, 1, 1], [0, 0, 0], [[0, 0, 2], [0, 1, 2]]),
            [1000.0, 9.5, 1500.0],
            [0.62, 0.97, 0.71],
        ),
        (
            design([2, 0, 0], [1, 1, 1], [1, 0, 0], [[0, 0, 0], [0, 0, 0]]),
            [1200.0, 7.1, 1058.4],
            [0.55, 0.83, 0.99],
        ),
        (
            design([1, 1, 0], [2, 0, 2], [0, 0, 1], [[0, 1, 0], [0, 1, 0]]),
            [1200.0, 9.5, 900.0],
            [0.74, 0.69, 0.93],
        ),
        (
            design([3, 0, 0], [3, 3, 3], [1, 1, 0], [[0, 1, 2], [0, 0, 2]]),
            [1600.0, 5.0, 2500.0],
            [0.31, 0.58, 0.64],
        ),
        (
            design([3, 3, 0], [3, 3, 3], [2, 2, 2], [[0, 0, 0], [0, 1, 1]]),
            [2100.0, 3.0, 3000.0],
            [0.22, 0.27, 0.41],
        ),
    ];
    rows.into_iter()
        .map(|(design, o, ratios)| {
            let baselines = design
                .topologies
                .iter()
                .enumerate()
                .map(|(b, t)| {
                    let s = baseline_structure(&sc, &design.sc, t);
                    let scale = if b == 0 { 1.0 } else { 0.9 };
                    let uav_ratio: Vec<f64> = ratios.iter().map(|r| r * scale).collect();
                    BaselineEvaluation {
                        architecture: s.architecture,
                        communication_cost: s.communication_cost,
                        computation_complexity: s.computation_complexity,
                        worst_ratio: uav_ratio.iter().copied().fold(0.0, f64::max),
                        worst_variance: uav_ratio.iter().map(|r| [r * 0.2; 6]).collect(),
                        uav_ratio,
                    }
                })
                .collect();
            ArchiveMember {
                design,
                evaluation: Evaluation {
                    sensor_cost: o[0],
                    communication_cost: o[1],
                    computation_complexity: o[2],
                    baselines,
                },
            }
        })
        .collect()
}

/// A running snapshot holding [`archive`].
pub fn snapshot() -> Snapshot {
    Snapshot {
        scenario: Arc::new(Scenario::paper()),
        archive: Arc::new(archive()),
        temperature: 123.4,
        step: 42,
        total_steps: 148,
        polish: None,
        evaluated: 4200,
        planned: 14_800,
        acceptance_rate: 0.31,
        feasible_rate: 0.12,
        insertions: 17,
        hypervolume: 1.234e6,
        reference_point: [2500.0, 15.0, 4000.0],
        evals_per_sec: 850.0,
        elapsed: Duration::from_secs(5),
        state: RunState::Running,
        effort: (String::new(), 0),
        convergence: None,
    }
}

/// A hand-made Monte Carlo report for the paper scenario (3 UAVs, 2 baselines): the first
/// baseline consistent and met, the second with an inconsistent UAV and a missed requirement.
/// A 95% interval of 0.98 x to 1.02 x around the estimate x.
pub fn interval(x: f64) -> Interval {
    Interval {
        lower: 0.98 * x,
        upper: 1.02 * x,
        bias_corrected: x,
        std_error: 0.01 * x,
    }
}

/// A Monte Carlo verdict with this simulated worst ratio, its interval [`interval`].
pub fn verdict(simulated_worst_ratio: f64) -> DesignVerdict {
    let worst_ratio_interval = interval(simulated_worst_ratio);
    DesignVerdict {
        baselines: Vec::new(),
        predicted_worst_ratio: 0.9,
        simulated_worst_ratio,
        requirement_met: simulated_worst_ratio <= 1.0,
        consistent: true,
        runs: 100,
        verdict: worst_ratio_interval.verdict(),
        worst_ratio_interval,
    }
}

/// A Monte Carlo report of one design, two baselines.
pub fn simulation_report() -> SimulationReport {
    let uav = |rms: f64, predicted: f64, nees: f64, sample: f64, ratio: f64| UavValidation {
        rms_position: rms,
        predicted_position_std: predicted,
        filter_position_std: predicted * 1.01,
        rms_velocity: rms / 4.0,
        predicted_velocity_std: predicted / 4.0,
        filter_velocity_std: predicted / 4.0,
        excess: sample - ratio,
        nees_mean: nees,
        nees_max: nees * 1.2,
        nees_inside: 0.95,
        nees_above: 0.02,
        nees_by_epoch: vec![nees; 3],
        consistent: nees <= 6.73,
        sample_ratio: sample,
        predicted_ratio: ratio,
        ratio_interval: interval(sample),
        nees_interval: interval(nees),
        predicted_mean_ratio: ratio,
    };
    let filter = |host: usize, consistent: bool| FilterValidation {
        host,
        members: vec![host],
        interaction: true,
        consistent,
    };
    SimulationReport {
        runs: 100,
        seed: 1,
        first_epoch: 40,
        last_epoch: 80,
        nees_lower: 5.35,
        nees_upper: 6.73,
        baselines: vec![
            BaselineValidation {
                name: "cruise".to_string(),
                architecture: Architecture::FullyDecentralized,
                uavs: vec![
                    uav(0.412, 0.398, 6.02, 0.93, 0.91),
                    uav(0.385, 0.391, 5.87, 0.86, 0.88),
                    uav(0.431, 0.420, 6.21, 0.97, 0.95),
                ],
                filters: vec![filter(0, true), filter(1, true), filter(2, true)],
                consistent: true,
                requirement_met: true,
                predicted_requirement_met: true,
                window: None,
                runs: 100,
                nees_lower: 5.35,
                nees_upper: 6.73,
                ratio_interval: interval(0.97),
                verdict: Verdict::Met,
            },
            BaselineValidation {
                name: "approach".to_string(),
                architecture: Architecture::LocallyCentralized,
                uavs: vec![
                    uav(0.301, 0.288, 6.40, 0.82, 0.82),
                    uav(0.655, 0.402, 9.84, 1.31, 0.79),
                    uav(0.322, 0.317, 6.11, 0.88, 0.86),
                ],
                filters: vec![filter(0, false), filter(2, true)],
                consistent: false,
                requirement_met: false,
                predicted_requirement_met: true,
                window: None,
                runs: 100,
                nees_lower: 5.35,
                nees_upper: 6.73,
                ratio_interval: interval(1.31),
                verdict: Verdict::Missed,
            },
        ],
        worst_ratio_interval: interval(1.31),
        verdict: Verdict::Missed,
    }
}

/// The paper scenario grown to 12 UAVs on a 4×3 grid (10 m apart, the first three at their
/// paper positions' spacing), for layout tests at many UAVs.
pub fn twelve_uav_scenario() -> Scenario {
    let mut sc = Scenario::paper();
    let template = sc.agents[0].clone();
    sc.agents.clear();
    for k in 0..12 {
        let mut a = template.clone();
        a.name = format!("UAV{}", k + 1);
        a.state[0] = 10.0 * (k % 4) as f64;
        a.state[3] = 10.0 * (k / 4) as f64;
        a.estimate = a.state;
        sc.agents.push(a);
    }
    sc
}

/// A snapshot of three hand-made 12-UAV designs: the richest with filters in four groups of
/// three, the same with every UAV its own filter, and GNSS only on every UAV.
pub fn twelve_uav_snapshot() -> Snapshot {
    let sc = twelve_uav_scenario();
    let rich = Design::richest(&sc);
    let mut grouped = rich.clone();
    for t in &mut grouped.topologies {
        t.host = (0..12).map(|i| i / 3 * 3).collect();
    }
    let mut own = rich.clone();
    for t in &mut own.topologies {
        t.host = (0..12).collect();
    }
    let mut gnss = rich;
    gnss.sc.uwb = vec![0; 12];
    gnss.sc.vision = vec![0; 12];
    for t in &mut gnss.topologies {
        t.host = (0..12).collect();
    }
    gnss.apply_hardware_mask();
    let members = [
        (grouped, [9000.0, 60.0, 250_000.0], 0.55),
        (own, [9000.0, 40.0, 12_345.0], 0.8),
        (gnss, [4000.0, 0.0, 432.0], 0.97),
    ]
    .into_iter()
    .map(|(design, o, worst)| {
        let baselines = design
            .topologies
            .iter()
            .map(|t| {
                let s = baseline_structure(&sc, &design.sc, t);
                let uav_ratio: Vec<f64> = (0..12)
                    .map(|i| worst * (0.6 + 0.4 * i as f64 / 11.0))
                    .collect();
                BaselineEvaluation {
                    architecture: s.architecture,
                    communication_cost: s.communication_cost,
                    computation_complexity: s.computation_complexity,
                    worst_ratio: worst,
                    worst_variance: uav_ratio.iter().map(|r| [r * 0.01; 6]).collect(),
                    uav_ratio,
                }
            })
            .collect();
        ArchiveMember {
            design,
            evaluation: Evaluation {
                sensor_cost: o[0],
                communication_cost: o[1],
                computation_complexity: o[2],
                baselines,
            },
        }
    })
    .collect();
    let mut s = snapshot();
    s.scenario = Arc::new(sc);
    s.archive = Arc::new(members);
    s
}

/// Two UAVs, dt = 1 s: UAV 1 hovers at the origin facing +x, UAV 2 flies away along +x
/// from x = 5 at 5 m/s, so they are 5 + 5k m apart at epoch k. UWB ranges 17 m; the
/// cameras see 90 degrees about +x.
const TWO_UAV_MISSION: &str = r#"
name = "two"
[dynamics]
dt = 1.0
accel_noise = 0.01
horizon_steps = 4
settle_steps = 1
[[agent]]
name = "A"
waypoints = [[0, 0, 0], [4, 0, 0]]
heading = 0.0
initial_variance = 1.0
[[agent]]
name = "B"
waypoints = [[0, 5, 0], [4, 25, 0]]
heading = 0.0
initial_variance = 1.0
[sensors.gnss]
cost = [0, 1]
reference_variance = 1.0
[sensors.uwb]
cost = [0, 1]
reference_variance = 0.05
max_range = 17.0
[sensors.vision]
cost = [0, 1]
reference_variance = 0.001
field_of_view = 1.5707963267948966
[[baseline]]
name = "cruise"
weight = 1.0
requirement = 1.0
window = [1.0, 2.0]
[[baseline]]
name = "approach"
weight = 1.0
requirement = 1.0
window = [2.0, 4.0]
"#;

/// [`TWO_UAV_MISSION`]'s scenario: UAV 1 hovers, UAV 2 flies out of UWB range after epoch 2.
pub fn two_uav_mission() -> Scenario {
    Scenario::from_toml_str(TWO_UAV_MISSION, "two-uav.toml").unwrap()
}

/// A running snapshot of `scenario` whose archive is `design` alone (hand-set objectives and
/// ratios).
pub fn one_design_snapshot(scenario: Scenario, design: Design) -> Snapshot {
    let baselines = design
        .topologies
        .iter()
        .map(|t| {
            let s = baseline_structure(&scenario, &design.sc, t);
            BaselineEvaluation {
                architecture: s.architecture,
                communication_cost: s.communication_cost,
                computation_complexity: s.computation_complexity,
                worst_ratio: 0.5,
                uav_ratio: vec![0.5; scenario.n()],
                worst_variance: vec![[0.1; 6]; scenario.n()],
            }
        })
        .collect();
    let member = ArchiveMember {
        evaluation: Evaluation {
            sensor_cost: design.sc.cost(&scenario),
            communication_cost: 2.0,
            computation_complexity: 100.0,
            baselines,
        },
        design,
    };
    Snapshot {
        scenario: Arc::new(scenario),
        archive: Arc::new(vec![member]),
        ..snapshot()
    }
}
