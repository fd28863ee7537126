use super::*;
use crate::eval::Evaluator;
use crate::eval::baseline_structure;
use crate::model::Topology;
use crate::optimize::chain::stream;

fn paper() -> Scenario {
    Scenario::from_toml_str(crate::model::scenario::PAPER_SCENARIO, "paper-3uav.toml")
        .expect("the embedded paper scenario parses")
}

/// A walk ends in a block from which no further measurement can be removed (checked by
/// analysing every removal), and every block it reports is feasible by a fresh analysis.
#[test]
fn a_walk_ends_at_a_minimal_feasible_block() {
    let s = paper();
    let w = s.normalized_weights();
    let mut ev = Evaluator::new(&s);
    let sc = SensorConfig {
        gnss: vec![3, 3, 3],
        uwb: vec![2, 2, 2],
        vision: vec![1, 0, 2],
    };
    for host in [vec![0, 0, 0], vec![0, 1, 2], vec![1, 1, 2]] {
        let mut walk = Walk::new(0, &sc, &host, 2, &mut stream(3, 0));
        let mut found = Vec::new();
        while !walk.finished() {
            let step = walk.step(&s, &w, |d| ev.feasible_baselines(d));
            found.extend(step.found);
        }
        if host == [0, 0, 0] {
            // This SC's richest completion (centralized) meets both requirements, so the
            // walk thins both baselines and removes something.
            assert_eq!(walk.live, vec![true, true]);
            assert!(found.len() > 2, "{} blocks", found.len());
        }
        let mut check = Evaluator::new(&s);
        for (b, block) in &found {
            let mut d = Design {
                sc: sc.clone(),
                topologies: vec![block.topology.clone(); 2],
            };
            d.topologies[*b] = block.topology.clone();
            let e = check.evaluate(&d);
            assert!(e.baselines[*b].feasible());
            assert_eq!(e.baselines[*b], block.result);
        }
        for b in 0..2 {
            if !walk.live[b] {
                continue;
            }
            let t = &walk.current[b];
            for layer in 0..3 {
                for i in 0..3 {
                    for j in 0..3 {
                        if !t.mt(layer, i, j) {
                            continue;
                        }
                        let mut thinner = t.clone();
                        thinner.set_mt(layer, i, j, false);
                        let cost =
                            |t: &Topology| baseline_structure(&s, &sc, t).computation_complexity;
                        if cost(&thinner) == cost(t) {
                            continue; // the same fusions
                        }
                        let mut d = Design {
                            sc: sc.clone(),
                            topologies: vec![t.clone(); 2],
                        };
                        d.topologies[b] = thinner;
                        assert!(
                            !check.evaluate(&d).baselines[b].feasible(),
                            "hosts {host:?}, baseline {b}: bit {layer},{i},{j} could go"
                        );
                    }
                }
            }
        }
    }
}

/// Every combination offered is a design whose fresh evaluation gives the same numbers;
/// an extra SC, which no member has, is walked too.
#[test]
fn combined_designs_evaluate_to_their_numbers() {
    let s = paper();
    let w = s.normalized_weights();
    let mut ev = Evaluator::new(&s);
    let richest = Design::richest(&s);
    let e = ev.evaluate(&richest);
    // A 2100-cost SC of a long run's front.
    let extra = SensorConfig {
        gnss: vec![3, 3, 3],
        uwb: vec![2, 2, 2],
        vision: vec![1, 0, 1],
    };
    let extras = [extra.clone(), richest.sc.clone()];
    let mut p = Polish::new(&s, &[(&richest, &e)], &extras, 8, 400, 4, &mut stream(1, 0));
    assert_eq!(p.scs, vec![richest.sc.clone(), extra.clone()]);
    while !p.finished() {
        let mut walks = p.next_walks();
        let steps: Vec<WalkStep> = walks
            .iter_mut()
            .map(|walk| walk.step(&s, &w, |d| ev.feasible_baselines(d)))
            .collect();
        p.commit(walks, steps, 4);
    }
    assert!(p.spent <= 400);
    let designs = p.designs(&s, &w);
    assert!(designs.len() > 1, "{} designs", designs.len());
    assert!(designs.iter().any(|(d, _)| d.sc == extra));
    let mut check = Evaluator::new(&s);
    for (d, e) in designs {
        let fresh = check.evaluate(&d);
        assert!(fresh.feasible());
        assert_eq!(
            fresh.objectives().map(f64::to_bits),
            e.objectives().map(f64::to_bits)
        );
    }
}

/// The host assignment of every walk of `p`, in start order.
fn queued_hosts(p: &Polish) -> Vec<Vec<usize>> {
    p.active
        .iter()
        .chain(&p.queue)
        .map(|w| w.current[0].host.clone())
        .collect()
}

/// An SC that cannot measure between UAVs: GNSS, and UWB on one UAV only.
fn uncoupled() -> SensorConfig {
    SensorConfig {
        gnss: vec![2, 1, 3],
        uwb: vec![0, 0, 1],
        vision: vec![0, 0, 0],
    }
}

/// An SC's host assignments (no members here): every UAV hosting all, every UAV its own
/// host, then the groupings before any other assignment, none twice. The counts of
/// groupings (idempotent maps, 10 at N = 3 and 41 at N = 4) are the known sequence
/// 1, 3, 10, 41, 196; beyond N = 5 the assignments are drawn at random, the groupings
/// among them first.
#[test]
fn host_assignments_try_groupings_first() {
    let s = paper();
    for (n, groupings) in [(3usize, Some(10usize)), (4, Some(41)), (7, None)] {
        let sc = SensorConfig {
            gnss: vec![1; n],
            uwb: vec![1; n],
            vision: vec![0; n],
        };
        let p = Polish::new(&s, &[], &[sc], 8, 10_000, 1, &mut stream(5, 0));
        let hosts = queued_hosts(&p);
        assert_eq!(hosts.len(), HOSTS_PER_SC.min(n.pow(n as u32)), "N = {n}");
        for (u, h) in hosts.iter().take(n).enumerate() {
            assert_eq!(*h, vec![u; n], "N = {n}");
        }
        assert_eq!(hosts[n], (0..n).collect::<Vec<_>>(), "N = {n}");
        let mut distinct = hosts.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), hosts.len(), "N = {n}");
        let grouping = |h: &Vec<usize>| h.iter().all(|&x| h[x] == x);
        let first_other = hosts.iter().position(|h| !grouping(h));
        if let Some(count) = groupings {
            assert_eq!(
                first_other.unwrap_or(hosts.len()),
                count.min(hosts.len()),
                "N = {n}"
            );
        }
        assert!(
            hosts[first_other.unwrap_or(hosts.len())..]
                .iter()
                .all(|h| !grouping(h)),
            "N = {n}"
        );
    }
}

/// An SC that cannot measure between UAVs is walked under every UAV its own host only;
/// one UWB more (on a second UAV) or one camera gives it every host assignment again.
#[test]
fn an_sc_without_relative_measurements_is_walked_decentralized_only() {
    let s = paper();
    let alone = uncoupled();
    let mut uwb = alone.clone();
    uwb.uwb[0] = 1;
    let mut camera = alone.clone();
    camera.vision[1] = 1;
    for (sc, walks) in [(alone, 1), (uwb, 27), (camera, 27)] {
        let p = Polish::new(
            &s,
            &[],
            std::slice::from_ref(&sc),
            8,
            10_000,
            1,
            &mut stream(2, 0),
        );
        let hosts = queued_hosts(&p);
        assert_eq!(hosts.len(), walks, "{sc:?}");
        assert_eq!(
            hosts[0],
            if walks == 1 {
                vec![0, 1, 2]
            } else {
                vec![0, 0, 0]
            }
        );
    }
}

/// The reason for the rule above: without a measurement between UAVs, every host
/// assignment gives the same ratios as every UAV its own host, and no less communication
/// or computation (all 27 at N = 3, every measurement the hardware allows).
#[test]
fn without_relative_measurements_every_host_is_no_better_than_its_own() {
    let s = paper();
    let sc = uncoupled();
    let mut ev = Evaluator::new(&s);
    let design = |host: Vec<usize>| {
        let w = Walk::new(0, &sc, &host, 2, &mut stream(1, 0));
        Design {
            sc: sc.clone(),
            topologies: w.current,
        }
    };
    let own = ev.evaluate(&design(vec![0, 1, 2]));
    for a in 0..27 {
        let host = vec![a % 3, (a / 3) % 3, a / 9];
        let e = ev.evaluate(&design(host.clone()));
        for (b, o) in e.baselines.iter().zip(&own.baselines) {
            assert!(b.communication_cost >= o.communication_cost, "{host:?}");
            assert!(
                b.computation_complexity >= o.computation_complexity,
                "{host:?}"
            );
            for (r, q) in b.uav_ratio.iter().zip(&o.uav_ratio) {
                assert!((r - q).abs() <= 1e-9 * q.abs(), "{host:?}: {r} against {q}");
            }
        }
    }
}
