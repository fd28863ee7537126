//! Several annealing chains: the archive depends on the seed and the chain count only (not on
//! the thread count), the lazy constraint changes the work but not the result, and one chain
//! is exactly the single-chain annealer coopnav ran before chains existed.

use crate::util;

use coopnav::model::{Design, Neighbourhood, Scenario};
use coopnav::optimize::{AnnealOptions, Annealer, Chain, Encoding, Phase, Stats};
use std::fmt::Write as _;

struct Outcome {
    archive: Vec<(Design, [f64; 3])>,
    chains: Vec<Chain>,
    stats: Stats,
}

fn anneal(s: &Scenario, seed: u64, nb: Neighbourhood, threads: usize, lazy: bool) -> Outcome {
    let options = AnnealOptions {
        threads,
        lazy,
        ..AnnealOptions::new(seed, nb)
    };
    anneal_with(s, options)
}

fn anneal_with(s: &Scenario, options: AnnealOptions) -> Outcome {
    let threads = options.threads;
    let mut a = Annealer::new(s, options).unwrap();
    assert_eq!(a.threads(), threads);
    a.run().unwrap();
    assert!(a.finished());
    Outcome {
        archive: util::archive_points(&a),
        chains: a.chains().to_vec(),
        stats: a.stats(),
    }
}

fn with_chains(mut s: Scenario, chains: usize) -> Scenario {
    s.optimizer.chains = chains;
    s
}

#[test]
fn the_thread_count_does_not_change_anything() {
    for chains in [3, 8] {
        let s = with_chains(util::small_scenario(), chains);
        let one = anneal(&s, 5, Neighbourhood::Adaptive, 1, true);
        assert!(!one.archive.is_empty());
        assert_eq!(one.chains.len(), chains);
        for threads in [2, 3] {
            let other = anneal(&s, 5, Neighbourhood::Adaptive, threads, true);
            assert_eq!(
                other.archive, one.archive,
                "{chains} chains, {threads} threads"
            );
            assert_eq!(other.chains, one.chains);
            assert_eq!(other.stats, one.stats);
        }
    }
}

#[test]
fn the_step_time_does_not_change_anything() {
    // A zero step time makes every step compute as little ahead as it can (one repair step
    // of one sample, one step per chain), against about 50 ms of work per step by default.
    let mut paper = with_chains(Scenario::paper(), 4);
    paper.optimizer.inner_iterations = 8;
    paper.optimizer.descents = 3;
    for s in [with_chains(util::small_scenario(), 3), paper] {
        let options = AnnealOptions {
            threads: 2,
            ..AnnealOptions::new(4, Neighbourhood::Adaptive)
        };
        let default = anneal_with(&s, options.clone());
        let starved = anneal_with(
            &s,
            AnnealOptions {
                step_time: std::time::Duration::ZERO,
                ..options
            },
        );
        assert!(!default.archive.is_empty());
        assert_eq!(starved.archive, default.archive);
        assert_eq!(starved.chains, default.chains);
        assert_eq!(starved.stats, default.stats);
    }
}

#[test]
fn chains_spend_the_scenario_budget() {
    let mut s = with_chains(util::small_scenario(), 3);
    // Cost descents and the polish's budget would take the place of the first levels (see
    // the next test).
    s.optimizer.descents = 0;
    s.optimizer.polish = false;
    let o = anneal(&s, 2, Neighbourhood::Adaptive, 2, true);
    // 11 levels of 20 candidates, shared 7 + 7 + 6 per level.
    assert_eq!(o.stats.candidates, 11 * 20);
    let per_chain: Vec<u64> = o.chains.iter().map(|c| c.stats.candidates).collect();
    assert_eq!(per_chain, vec![77, 77, 66]);
    // Each chain has its own stream: no two chains end in the same random state.
    assert!(o.chains[0].rng != o.chains[1].rng && o.chains[1].rng != o.chains[2].rng);
}

#[test]
fn the_lazy_constraint_changes_the_work_not_the_result() {
    let mut paper = with_chains(Scenario::paper(), 4);
    paper.optimizer.inner_iterations = 8;
    for s in [with_chains(util::small_scenario(), 4), paper] {
        let lazy = anneal(&s, 3, Neighbourhood::Adaptive, 2, true);
        let full = anneal(&s, 3, Neighbourhood::Adaptive, 2, false);
        assert_eq!(lazy.archive, full.archive);
        let strip = |c: &[Chain]| -> Vec<Chain> {
            c.iter()
                .map(|c| {
                    let mut c = c.clone();
                    c.stats = Stats::default();
                    c
                })
                .collect()
        };
        assert_eq!(strip(&lazy.chains), strip(&full.chains));
        assert_eq!(full.stats.skipped, 0);
        assert!(lazy.stats.skipped > 0, "nothing was skipped");
        assert_eq!(
            lazy.stats.evaluations + lazy.stats.skipped,
            full.stats.evaluations
        );
        assert_eq!(lazy.stats.accepted, full.stats.accepted);
        assert_eq!(lazy.stats.insertions, full.stats.insertions);
    }
}

#[test]
fn progress_goes_through_the_phases() {
    let s = with_chains(util::small_scenario(), 4);
    let mut a = Annealer::new(&s, AnnealOptions::new(1, Neighbourhood::Adaptive)).unwrap();
    let p = a.progress();
    assert_eq!(p.phase, Phase::Sampling);
    assert_eq!((p.samples_found, p.samples_wanted), (0, 5));
    assert_eq!((p.level, p.total_levels), (0, 11));
    assert_eq!(p.total_candidates, 220);
    assert_eq!((p.descents_done, p.descents), (0, 15));
    let mut seen_levels = Vec::new();
    let mut start_up_analyses = 0;
    // Analyses when the polish began (the step that ends the last level starts it).
    let (mut polish_steps, mut annealed, mut budget) = (0, None, 0);
    while a.step().unwrap() {
        let p = a.progress();
        assert!(p.samples_found <= p.samples_wanted);
        if p.phase == Phase::Sampling {
            assert!(p.descents_done <= p.descents);
            start_up_analyses = p.evaluations;
        }
        if p.phase == Phase::Annealing && seen_levels.last() != Some(&p.level) {
            seen_levels.push(p.level);
        }
        if p.phase == Phase::Polishing {
            annealed.get_or_insert(p.evaluations);
            assert_eq!(p.level, 11, "the polish follows the last level");
            // The descents' share is 220 / 3 = 73 analyses; they stop after the round (one
            // analysis of each of the 15) that reaches it, so they do 73 to 87. The polish
            // may do 220 / 3 = 73, but with the descents at most 220 / 2 = 110: 23 to 37.
            assert!((23..=37).contains(&p.polish_budget), "{}", p.polish_budget);
            budget = p.polish_budget;
            assert!(p.polish_analyses <= p.polish_budget);
            polish_steps += 1;
        }
    }
    assert!(polish_steps > 0, "no polish step");
    let polished = a.progress().evaluations - annealed.unwrap();
    assert!(
        (1..=budget).contains(&polished),
        "{polished} polish analyses"
    );
    // The descents and the polish take the place of the first levels: one level of 20
    // candidates per 20 analyses, rounded. Together they take 110 analyses (above): 5.5
    // levels, level 6.
    let first = seen_levels[0];
    assert_eq!(first, 6, "annealing started at level {first}");
    assert!(
        start_up_analyses > 73,
        "samples and descents: {start_up_analyses} analyses"
    );
    assert_eq!(seen_levels, (first..11).collect::<Vec<_>>());
    let p = a.progress();
    assert_eq!(p.phase, Phase::Finished);
    assert_eq!((p.level, p.candidates), (11, 20 * (11 - first as u64)));
    assert_eq!(p.samples_found, 5);
}

/// The archives of annealers with `chains` chains on two small scenarios, both operators and
/// seeds 1–3, with their analysis counts and store sizes (several chains: no cost descents).
fn archives_record(chains: usize) -> String {
    let mut out = String::new();
    let mut paper = Scenario::paper();
    paper.optimizer.inner_iterations = 10;
    for (name, s) in [("small", util::small_scenario()), ("paper-inner10", paper)] {
        let mut s = with_chains(s, chains);
        if chains > 1 {
            // The record predates the cost descents and the topology polish; without them the
            // annealer is unchanged. One chain keeps the defaults: it never runs either
            // (Algorithm 1 exactly).
            s.optimizer.descents = 0;
            s.optimizer.polish = false;
        }
        let enc = Encoding::new(&s);
        for nb in [Neighbourhood::Adaptive, Neighbourhood::Paper] {
            for seed in 1..=3u64 {
                let options = AnnealOptions {
                    threads: 2,
                    ..AnnealOptions::new(seed, nb)
                };
                let mut a = Annealer::new(&s, options).unwrap();
                a.run().unwrap();
                writeln!(
                    out,
                    "run {name} {} {seed} evaluations {} store {}",
                    nb.key(),
                    a.stats().evaluations,
                    a.store().len()
                )
                .unwrap();
                for m in a.archive().members() {
                    let g: String = enc
                        .encode(&m.item.design)
                        .iter()
                        .map(|x| char::from(b'0' + x))
                        .collect();
                    writeln!(
                        out,
                        "{:?} {:?} {:?} {g}",
                        m.objectives[0], m.objectives[1], m.objectives[2]
                    )
                    .unwrap();
                }
            }
        }
    }
    out
}

/// The record of [`archives_record`] with `chains` chains must equal `tests/data/<file>`.
fn assert_recorded(chains: usize, file: &str) {
    let path = format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"));
    let recorded = std::fs::read_to_string(path).unwrap();
    assert!(recorded.lines().filter(|l| l.starts_with("run ")).count() == 12);
    assert_eq!(archives_record(chains), recorded);
}

#[test]
fn one_chain_is_the_annealer_from_before_chains() {
    assert_recorded(1, "one-chain-archives.txt");
}

/// Eight chains give the recorded archives (`tests/data/multi-chain-archives.txt`): how the
/// steps are scheduled, which thread's evaluator analyses them and which of them are taken
/// again never changes a result.
#[test]
fn eight_chains_give_the_recorded_archives() {
    assert_recorded(8, "multi-chain-archives.txt");
}

/// The text of the small scenario with `key = value` in its `[optimizer]` table.
fn small_with(key: &str, value: &str) -> String {
    util::SmallScenario::new()
        .optimizer(&format!("{key} = {value}"))
        .text()
}

#[test]
fn the_chains_key_is_read_and_checked() {
    assert_eq!(util::small_scenario().optimizer.chains, 8);
    let with = |v: &str| small_with("chains", v);
    let s = Scenario::from_toml_str(&with("3"), "x.toml").unwrap();
    assert_eq!(s.optimizer.chains, 3);
    for bad in ["0", "-1", "5000", "\"many\""] {
        let e = Scenario::from_toml_str(&with(bad), "x.toml").unwrap_err();
        assert!(e.to_string().contains("optimizer.chains"), "{bad}: {e}");
    }
}

#[test]
fn the_polish_key_is_read_and_checked() {
    assert!(util::small_scenario().optimizer.polish);
    let with = |v: &str| small_with("polish", v);
    for (text, on) in [("false", false), ("true", true)] {
        let s = Scenario::from_toml_str(&with(text), "x.toml").unwrap();
        assert_eq!(s.optimizer.polish, on);
    }
    for bad in ["0", "1", "\"yes\""] {
        let e = Scenario::from_toml_str(&with(bad), "x.toml").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("polish") && text.contains("x.toml"),
            "{bad}: {text}"
        );
    }
}

#[test]
fn the_descents_key_is_read_and_checked() {
    assert_eq!(util::small_scenario().optimizer.descents, 15);
    let with = |v: &str| small_with("descents", v);
    for (text, n) in [("0", 0), ("40", 40)] {
        let s = Scenario::from_toml_str(&with(text), "x.toml").unwrap();
        assert_eq!(s.optimizer.descents, n);
    }
    for bad in ["-1", "10001", "1.5", "\"some\""] {
        let e = Scenario::from_toml_str(&with(bad), "x.toml").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("optimizer.descents") && text.contains("x.toml"),
            "{bad}: {text}"
        );
    }
}

/// The SC one step lower than `sc` in each way a descent lowers one (docs/model.md#cost-descents).
fn one_step_lower(sc: &coopnav::model::SensorConfig) -> Vec<coopnav::model::SensorConfig> {
    let mut out = Vec::new();
    for i in 0..sc.n() {
        for field in 0..3 {
            let mut x = sc.clone();
            let v = match field {
                0 => &mut x.gnss,
                1 => &mut x.uwb,
                _ => &mut x.vision,
            };
            if v[i] > 0 {
                v[i] = if field == 1 { 0 } else { v[i] - 1 };
                out.push(x);
            }
        }
    }
    if sc.uwb.iter().any(|&u| u > 0) {
        let mut x = sc.clone();
        for u in &mut x.uwb {
            *u = u.saturating_sub(1);
        }
        out.push(x);
    }
    out
}

/// The cost descents of the start-up reach a minimal feasible SC and offer it to the archive:
/// its richest completion meets the requirements and that of every one-step lowering does not,
/// by the plain reference evaluator, and the start-up's archive holds it or a member at least
/// as good in every objective (a repaired sample can dominate it). The annealing then starts
/// at a later level; without descents (and without the polish, whose budget also replaces
/// levels) at the first.
#[test]
fn cost_descents_reach_a_minimal_feasible_sc() {
    let mut s = with_chains(Scenario::paper(), 8);
    s.optimizer.descents = 6;
    // The richest completion of an SC: every measurement its hardware allows, one filter.
    let completion = |sc: &coopnav::model::SensorConfig| {
        let mut d = Design::richest(&s);
        d.sc = sc.clone();
        d.apply_hardware_mask();
        d
    };
    let richest = |sc: &coopnav::model::SensorConfig| {
        coopnav::eval::evaluate_reference(&s, &completion(sc)).feasible()
    };
    let mut a = Annealer::new(&s, AnnealOptions::new(4, Neighbourhood::Adaptive)).unwrap();
    while a.phase() == Phase::Sampling {
        a.step().unwrap();
    }
    assert!(
        a.progress().level > 0,
        "the descents' analyses replace levels"
    );
    // A minimal SC the descents reached (its richest completion was analysed, so it is in the
    // store) and offered: it is in the archive or weakly dominated by a member.
    let enc = Encoding::new(&s);
    let mut ev = coopnav::eval::Evaluator::new(&s);
    let reached: Vec<Design> = a
        .store()
        .genomes()
        .map(|g| enc.decode(g))
        .filter(|d| {
            *d == completion(&d.sc)
                && richest(&d.sc)
                && one_step_lower(&d.sc).iter().all(|x| !richest(x))
        })
        .collect();
    assert!(!reached.is_empty(), "no minimal feasible SC reached");
    for d in &reached {
        let o = ev.evaluate(d).objectives();
        let covered = a.archive().members().iter().any(|m| {
            let p = m.item.evaluation.objectives();
            (0..3).all(|k| p[k] <= o[k])
        });
        assert!(
            covered,
            "{:?} is neither in the archive nor dominated",
            d.sc
        );
    }

    s.optimizer.descents = 0;
    s.optimizer.polish = false;
    let mut b = Annealer::new(&s, AnnealOptions::new(4, Neighbourhood::Adaptive)).unwrap();
    while b.phase() == Phase::Sampling {
        b.step().unwrap();
    }
    assert_eq!(b.progress().level, 0);
}

/// The topology polish ends a multi-chain run. A state saved during it resumes to the archive,
/// chains and counters of the uninterrupted run (the polish is taken again from its start), and
/// the polish only adds: every member before it is weakly dominated by one after it.
#[test]
fn a_run_saved_during_the_polish_resumes_to_the_uninterrupted_one() {
    let mut s = with_chains(Scenario::paper(), 4);
    s.optimizer.inner_iterations = 10;
    let options = |threads| AnnealOptions {
        threads,
        ..AnnealOptions::new(2, Neighbourhood::Adaptive)
    };
    let whole = anneal_with(&s, options(2));
    let mut a = Annealer::new(&s, options(1)).unwrap();
    let (mut before, mut saved, mut polish_steps) = (None, None, 0);
    while a.step().unwrap() {
        if a.phase() == Phase::Polishing {
            before.get_or_insert_with(|| a.archive().points());
            polish_steps += 1;
            if polish_steps == 3 {
                saved = a.checkpoint_state();
            }
        }
    }
    assert!(polish_steps > 3, "{polish_steps} polish steps");
    let state = saved.unwrap();
    assert!(!state.finished);
    let text = serde_json::to_string(&state).unwrap();
    let back: coopnav::optimize::checkpoint::AnnealerState = serde_json::from_str(&text).unwrap();
    let mut resumed = Annealer::resume(&s, options(2), &back).unwrap();
    assert_eq!(resumed.phase(), Phase::Polishing);
    resumed.run().unwrap();
    assert_eq!(util::archive_points(&resumed), whole.archive);
    assert_eq!(resumed.chains(), &whole.chains[..]);
    assert_eq!(resumed.stats(), whole.stats);
    let after = a.archive().points();
    for p in before.unwrap() {
        assert!(
            after.iter().any(|q| (0..3).all(|k| q[k] <= p[k])),
            "{p:?} lost by the polish"
        );
    }
}
