use super::look_ahead::{ChainStep, Job, Workers, look_ahead};
use super::parallel::{ItemFailure, OnThread, par_guarded};
use super::startup::Startup;
use super::startup_ahead::{TaskWork, tasks_ahead};
use super::*;
use crate::optimize::chain::StepContext;
use crate::optimize::non_cooperative;
use std::collections::VecDeque;

/// The start-up of a run still in it.
fn startup(a: &Annealer) -> &Startup {
    match &a.stage {
        Stage::Startup(s) => s,
        _ => panic!("the run is past its start-up"),
    }
}

/// Chain 0's look-ahead at the first level of a paper run with 5 steps per chain, from
/// `stale` as the steps it had taken before.
fn chain_zero_ahead(a: &Annealer, stale: VecDeque<ChainStep>) -> VecDeque<ChainStep> {
    let job = Job {
        c: 0,
        chain: a.chains[0].clone(),
        steps: 5,
        next_steps: 0,
        stale,
    };
    let ctx = StepContext {
        scenario: &a.scenario,
        encoding: &a.encoding,
        weights: &a.weights,
        archive: &a.archive,
        temperature: a.temperature,
        neighbourhood: a.neighbourhood,
        order: a.order,
    };
    let workers = Workers {
        pool: &a.pool,
        per_thread: &a.per_thread,
        time: a.step_time,
    };
    let mut taken = look_ahead(&workers, &ctx, None, &[job]).level;
    match taken.pop() {
        Some((0, Ok(steps))) => steps,
        other => panic!("{other:?}"),
    }
}

#[test]
fn stale_steps_are_kept_only_after_a_step_that_ends_in_their_state() {
    let mut s = Scenario::paper();
    s.optimizer.inner_iterations = 40;
    let options = AnnealOptions {
        threads: 2,
        ..AnnealOptions::new(3, Neighbourhood::Adaptive)
    };
    let mut a = Annealer::new(&s, options).expect("the paper scenario is satisfiable");
    while a.phase() == Phase::Sampling {
        assert_eq!(a.step(), Ok(true));
    }
    let fresh = chain_zero_ahead(&a, VecDeque::new());
    assert_eq!(fresh.len(), 5);
    // Stale steps marked (their counters say 99 candidates): after a first step that ends
    // in the state they follow from, they are kept.
    let mut marked = fresh.clone();
    for step in marked.iter_mut().skip(1) {
        step.outcome.stats.candidates = 99;
    }
    let kept = chain_zero_ahead(&a, marked.clone());
    assert_eq!(kept, marked);
    // The same stale steps after a first step whose state differs (another energy):
    // they are dropped and taken again.
    marked[0].chain.energy += 1.0;
    let retaken = chain_zero_ahead(&a, marked);
    assert_eq!(retaken, fresh);
}

#[test]
fn paper_schedule_has_149_levels() {
    assert_eq!(count_levels(1000.0, 0.5, 0.95), 149);
    assert_eq!(count_levels(1.0, 2.0, 0.95), 0);
    assert_eq!(count_levels(1.0, 1.0, 1.5), 1);
}

#[test]
fn the_level_cap_cuts_only_schedules_longer_than_it() {
    // From 10 to 1 at cooling 1 - 1e-6: ln 10 / 1e-6, about 2.3 million levels.
    let cooling = 1.0 - 1e-6;
    assert!(level_cap_cuts(10.0, 1.0, cooling));
    assert_eq!(count_levels(10.0, 1.0, cooling), MAX_LEVELS);
    // From 10 to 2: about 1.6 million; to 5: about 0.69 million, under the cap.
    assert!(level_cap_cuts(10.0, 2.0, cooling));
    assert!(!level_cap_cuts(10.0, 5.0, cooling));
    assert!(count_levels(10.0, 5.0, cooling) < MAX_LEVELS);
    assert!(!level_cap_cuts(1000.0, 0.5, 0.95));
}

#[test]
fn a_panicking_start_up_task_is_reported_by_its_index() {
    let s = Scenario::paper();
    let mut a = match Annealer::new(&s, AnnealOptions::new(7, Neighbourhood::Adaptive)) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    let work = |bad: &[usize]| -> Vec<TaskWork> {
        (0..4)
            .map(|k| {
                let mut task = startup(&a).tasks[k].clone();
                if bad.contains(&k) {
                    // A genome too short to decode: its step panics.
                    task.genome = Some(Vec::new());
                }
                TaskWork {
                    task,
                    ahead: 0,
                    taken: Vec::new(),
                    busy: false,
                }
            })
            .collect()
    };
    let on = OnThread(&a.per_thread);
    let r = tasks_ahead(
        &a.pool,
        &a.scenario,
        &a.encoding,
        &on,
        work(&[2]),
        LOOK_AHEAD_TIME,
    );
    match r {
        Err((k, _)) => assert_eq!(k, 2),
        Ok(_) => panic!("the panic was not reported"),
    }
    // Without a bad task every task gets at least one step, each its own.
    let r = tasks_ahead(
        &a.pool,
        &a.scenario,
        &a.encoding,
        &on,
        work(&[]),
        Duration::from_secs(5),
    );
    match r {
        Ok(w) => assert!(w.iter().all(|x| !x.taken.is_empty() && !x.busy)),
        Err((k, m)) => panic!("task {k}: {m}"),
    }
    assert_eq!(a.step(), Ok(true));
}

#[test]
fn repair_reaches_feasible_designs() {
    let s = Scenario::paper();
    let mut s2 = s.clone();
    s2.optimizer.normalization_samples = 3;
    s2.optimizer.initial_temperature = 1.0;
    s2.optimizer.min_temperature = 1.0;
    s2.optimizer.inner_iterations = 5;
    let mut a = match Annealer::new(&s2, AnnealOptions::new(7, Neighbourhood::Adaptive)) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(a.phase(), Phase::Sampling);
    assert!(a.archive().is_empty());
    while a.phase() == Phase::Sampling {
        assert_eq!(a.step(), Ok(true));
    }
    assert!(!a.archive().is_empty());
    assert!(
        a.archive()
            .members()
            .iter()
            .all(|m| m.item.evaluation.feasible())
    );
    assert_eq!(a.run(), Ok(()));
    assert!(a.finished());
    assert_eq!(a.stats().candidates, 5);
}

#[test]
fn a_panicking_item_is_reported_after_all_items_ran() {
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(2).build() {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    let mut items = vec![0u32; 6];
    let r = par_guarded(&pool, &mut items, |k, x| {
        *x += 1;
        assert!(k != 3 && k != 4, "item {k} fails");
        k
    });
    assert_eq!(r, Err(ItemFailure::Panicked(3, "item 3 fails".to_string())));
    assert_eq!(items, vec![1; 6]);
    let ok = par_guarded(&pool, &mut items, |k, _| 2 * k);
    assert_eq!(ok, Ok(vec![0, 2, 4, 6, 8, 10]));
}

#[test]
fn directions_are_spread_and_sum_to_three() {
    assert_eq!(direction(0, 8), [1.0; 3]);
    let ds: Vec<[f64; 3]> = (0..8).map(|c| direction(c, 8)).collect();
    for d in &ds {
        assert!((d.iter().sum::<f64>() - 3.0).abs() < 1e-12);
        assert!(d.iter().all(|&x| x >= 3.0 * 0.05 - 1e-12));
    }
    // Every objective is the heaviest of some chain.
    for k in 0..3 {
        assert!(ds.iter().any(|d| (0..3).all(|j| j == k || d[k] > d[j])));
    }
}

#[test]
fn impossible_requirement_is_reported() {
    let mut s = Scenario::paper();
    s.baselines[1].requirement = [1e-6; 6];
    match Annealer::new(&s, AnnealOptions::new(1, Neighbourhood::Paper)) {
        Err(AnnealError::Infeasible { worst_ratio }) => {
            assert_eq!(worst_ratio.len(), 2);
            assert!(worst_ratio[1] > 1.0);
            assert!(worst_ratio[0] <= 1.0);
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

/// With descents, the start-up analyses the non-cooperative designs and offers the
/// cheapest feasible one, which then stays in the archive (no design communicates less);
/// with `descents = 0` it analyses none.
#[test]
fn the_start_up_offers_the_cheapest_non_cooperative_design() {
    let mut s = Scenario::paper();
    for b in &mut s.baselines {
        // Loose enough for GNSS alone.
        b.requirement = [3.0; 6];
    }
    let mut ev = Evaluator::new(&s);
    let (design, e) = non_cooperative::analyse(&s, |d| ev.evaluate(d))
        .into_iter()
        .filter(|(_, e)| e.feasible())
        .min_by(|a, b| a.1.sensor_cost.total_cmp(&b.1.sensor_cost))
        .expect("GNSS alone meets these requirements");
    let mut a = match Annealer::new(&s, AnnealOptions::new(3, Neighbourhood::Adaptive)) {
        Ok(a) => a,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(
        startup(&a).non_cooperative.len(),
        3,
        "every level feasible, all uniform"
    );
    while a.phase() == Phase::Sampling {
        assert_eq!(a.step(), Ok(true));
    }
    let member = a
        .archive()
        .members()
        .iter()
        .find(|m| m.item.design == design)
        .expect("the cheapest non-cooperative design is in the archive");
    assert_eq!(member.objectives, e.objectives());
    assert_eq!(e.communication_cost, 0.0);
    s.optimizer.descents = 0;
    match Annealer::new(&s, AnnealOptions::new(3, Neighbourhood::Adaptive)) {
        Ok(a) => assert!(startup(&a).non_cooperative.is_empty()),
        Err(e) => panic!("{e}"),
    }
}
