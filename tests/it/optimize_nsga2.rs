//! The `nsga2` algorithm: the archive depends on the seed and the population size only (not
//! on the thread count), the run spends exactly the annealing schedule's budget of analyses,
//! every design it keeps is what the evaluator says, the archive is the Pareto front of every
//! feasible design it analysed, and a run resumed from its state ends as the uninterrupted one.

use crate::util::cli;
use crate::util::{self, SmallScenario};

use coopnav::eval::Evaluator;
use coopnav::model::{Algorithm, Design, Neighbourhood, Scenario};
use coopnav::optimize::archive::dominates;
use coopnav::optimize::genetic::Member;
use coopnav::optimize::{AnnealOptions, Annealer, Phase, Stats};

fn nsga2(mut s: Scenario, population: usize) -> Scenario {
    s.optimizer.algorithm = Algorithm::Nsga2;
    s.optimizer.population = population;
    s
}

struct Outcome {
    archive: Vec<(Design, [f64; 3])>,
    population: Vec<Member>,
    stats: Stats,
}

fn options(seed: u64, threads: usize) -> AnnealOptions {
    AnnealOptions {
        threads,
        ..AnnealOptions::new(seed, Neighbourhood::Adaptive)
    }
}

fn outcome(a: &Annealer) -> Outcome {
    Outcome {
        archive: a
            .archive()
            .members()
            .iter()
            .map(|m| (m.item.design.clone(), m.objectives))
            .collect(),
        population: a
            .population()
            .map(|p| p.members.clone())
            .unwrap_or_default(),
        stats: a.stats(),
    }
}

fn run(s: &Scenario, seed: u64, threads: usize) -> Outcome {
    let mut a = Annealer::new(s, options(seed, threads)).unwrap();
    a.run().unwrap();
    assert!(a.finished());
    assert_eq!(a.algorithm(), Algorithm::Nsga2);
    outcome(&a)
}

#[test]
fn the_thread_count_does_not_change_anything() {
    let s = nsga2(util::small_scenario(), 12);
    let one = run(&s, 4, 1);
    assert!(!one.archive.is_empty());
    assert_eq!(one.population.len(), 12);
    for threads in [2, 3] {
        let other = run(&s, 4, threads);
        assert_eq!(other.archive, one.archive, "{threads} threads");
        assert_eq!(other.population, one.population, "{threads} threads");
        assert_eq!(other.stats, one.stats, "{threads} threads");
    }
    // Another seed is another run.
    assert_ne!(run(&s, 5, 2).population, one.population);
}

#[test]
fn the_run_spends_the_schedules_budget_and_goes_through_generations() {
    // 11 levels of 20 candidates: 220 analyses, the start-up's included.
    let s = nsga2(util::small_scenario(), 10);
    let mut a = Annealer::new(&s, options(2, 2)).unwrap();
    assert_eq!(a.total_candidates(), 220);
    assert_eq!(a.progress().samples_wanted, 10);
    let mut generations = Vec::new();
    while a.step().unwrap() {
        let p = a.progress();
        if p.phase == Phase::Annealing && generations.last() != Some(&p.level) {
            generations.push(p.level);
        }
    }
    let stats = a.stats();
    assert_eq!(stats.evaluations, 220);
    let start_up = stats.evaluations - stats.candidates;
    let planned = (220 - start_up).div_ceil(10) as usize;
    assert_eq!(a.total_levels(), planned);
    assert_eq!(generations, (0..planned).collect::<Vec<_>>());
    assert_eq!(a.level(), planned);
    assert_eq!(a.progress().candidates, 220);
}

#[test]
fn every_kept_design_is_what_the_evaluator_says_and_nothing_feasible_is_lost() {
    for s in [
        nsga2(util::small_scenario(), 8),
        nsga2(
            {
                let mut p = Scenario::paper();
                p.optimizer.inner_iterations = 4;
                p
            },
            16,
        ),
    ] {
        let mut a = Annealer::new(&s, options(7, 2)).unwrap();
        a.run().unwrap();
        let mut ev = Evaluator::new(&s);
        let encoding = coopnav::optimize::Encoding::new(&s);
        for m in a.archive().members() {
            let e = ev.evaluate(&m.item.design);
            assert!(e.feasible(), "{}: an infeasible archive member", s.name);
            assert_eq!(e.objectives(), m.objectives);
        }
        let pop = a.population().unwrap();
        assert_eq!(pop.members.len(), s.optimizer.population);
        for m in &pop.members {
            let e = ev.evaluate(&encoding.decode(&m.genome));
            assert!(e.feasible(), "{}: an infeasible population member", s.name);
            assert_eq!(e.objectives(), m.objectives);
        }
        // The archive is the front of every feasible design analysed (the store holds them):
        // each stored feasible design is matched or dominated by a member, and no member by
        // a stored one.
        let archive: Vec<[f64; 3]> = a.archive().points();
        let front: Vec<[f64; 3]> = a
            .store()
            .front()
            .iter()
            .map(|f| f.evaluation.objectives())
            .collect();
        assert_eq!(front.len(), archive.len(), "{}", s.name);
        for p in &front {
            assert!(
                archive.contains(p),
                "{}: {p:?} of the store is missing",
                s.name
            );
        }
        for (i, p) in archive.iter().enumerate() {
            for (j, q) in archive.iter().enumerate() {
                assert!(i == j || !dominates(q, p));
            }
        }
    }
}

#[test]
fn a_resumed_run_ends_as_the_uninterrupted_one() {
    // A population larger than a step's largest batch (64 children per thread), so that
    // some steps end inside a generation.
    let mut s = nsga2(util::small_scenario(), 70);
    s.optimizer.inner_iterations = 200;
    let whole = run(&s, 3, 2);
    assert!(whole.stats.candidates >= 3 * 70, "{:?}", whole.stats);
    // One state of each kind: during the start-up (none: it is redone), between two
    // generations, inside one; each resumed from its text form and finished.
    let mut a = Annealer::new(&s, options(3, 1)).unwrap();
    let (mut between, mut inside) = (None, None);
    let mut sampling_had_no_state = false;
    while a.step().unwrap() {
        match a.population() {
            None => sampling_had_no_state |= a.checkpoint_state().is_none(),
            Some(p) if p.breeding() && !p.results.is_empty() => {
                inside = inside.or_else(|| a.checkpoint_state());
            }
            Some(p) if !p.breeding() && p.generation >= 1 => {
                between = between.or_else(|| a.checkpoint_state());
            }
            Some(_) => {}
        }
    }
    assert!(sampling_had_no_state);
    for (kind, state) in [("between", between), ("inside", inside)] {
        let state = state.unwrap_or_else(|| panic!("no state {kind} generations"));
        let text = serde_json::to_string(&state).unwrap();
        let back: coopnav::optimize::checkpoint::AnnealerState =
            serde_json::from_str(&text).unwrap();
        assert_eq!(back, state);
        let mut resumed = Annealer::resume(&s, options(3, 2), &back).unwrap();
        resumed.run().unwrap();
        let r = outcome(&resumed);
        assert_eq!(r.archive, whole.archive, "resumed {kind} generations");
        assert_eq!(r.population, whole.population, "resumed {kind} generations");
        assert_eq!(r.stats, whole.stats, "resumed {kind} generations");
    }
    // A state of one algorithm does not resume the other.
    let mut a = Annealer::new(&s, options(3, 1)).unwrap();
    while a.phase() == Phase::Sampling {
        a.step().unwrap();
    }
    let state = a.checkpoint_state().unwrap();
    let mut annealing = s.clone();
    annealing.optimizer.algorithm = Algorithm::Annealing;
    let e = Annealer::resume(&annealing, options(3, 1), &state).unwrap_err();
    assert!(e.contains("population"), "{e}");
}

#[test]
fn the_keys_and_flags_are_read_and_checked() {
    let base = SmallScenario::new().text();
    let with = |extra: &str| SmallScenario::new().optimizer(extra).text();
    let s =
        Scenario::from_toml_str(&with("algorithm = \"nsga2\"\npopulation = 30"), "x.toml").unwrap();
    assert_eq!(s.optimizer.algorithm, Algorithm::Nsga2);
    assert_eq!(s.optimizer.population, 30);
    let s = Scenario::from_toml_str(&base, "x.toml").unwrap();
    assert_eq!(s.optimizer.algorithm, Algorithm::Annealing);
    assert_eq!(s.optimizer.population, 200);
    for (extra, key, says) in [
        (
            "algorithm = \"ga\"",
            "optimizer.algorithm",
            "\"annealing\" or \"nsga2\"",
        ),
        ("population = 3", "optimizer.population", "from 4"),
        (
            "population = 100001",
            "optimizer.population",
            "at most 100000",
        ),
    ] {
        let e = Scenario::from_toml_str(&with(extra), "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml:") && e.contains(key) && e.contains(says),
            "{e}"
        );
    }

    let dir = tempfile::tempdir().unwrap();
    let scenario = cli::write(&dir, "s.toml", &base);
    let out = dir.path().join("a.toml").display().to_string();
    let o = cli::coopnav(&[
        "run",
        "--scenario",
        &scenario,
        "--algorithm",
        "nsga2",
        "--population",
        "8",
        "--out",
        &out,
        "--json",
    ]);
    assert!(o.status.success(), "{}", cli::stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&cli::stdout(&o)).unwrap();
    assert_eq!(j["algorithm"], "nsga2");
    assert_eq!(j["population"], 8);
    assert_eq!(j["evaluations"], 220);
    for bad in [
        vec!["--algorithm", "ga"],
        vec!["--population", "2"],
        vec!["--population", "x"],
    ] {
        let mut args = vec!["run", "--scenario", &scenario, "--out", &out, "--force"];
        args.extend(bad.iter().copied());
        let o = cli::coopnav(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        let e = cli::stderr(&o);
        assert!(e.contains(bad[0]), "{bad:?}: {e}");
    }
}
