//! Exact search against a plain enumeration of every genome
//! (docs/model.md#exact-search-proof-by-enumeration):
//! on tiny random scenarios both give the same front, and a wrong extra rule is caught.

use super::*;
use crate::eval::{Evaluation, Evaluator};
use crate::model::{Design, Scenario};
use crate::optimize::Encoding;
use crate::optimize::archive::{Archive, same_objectives};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// A random scenario of two UAVs with `levels` sensor levels and `phases` phases, short
/// horizons so that enumerating every genome stays cheap.
fn tiny_scenario(rng: &mut ChaCha8Rng, levels: usize, phases: usize) -> Scenario {
    let mut t = String::from("name = \"tiny\"\n[dynamics]\ndt = 0.1\naccel_noise = 0.01\n");
    t.push_str("horizon_steps = 40\nsettle_steps = 20\n");
    for a in 0..2 {
        let mut state = [0.0; 6];
        for x in &mut state {
            *x = rng.random_range(-3.0..3.0);
        }
        let p0 = rng.random_range(1.0..5.0);
        let _ = writeln!(
            t,
            "[[agent]]\nname = \"U{a}\"\nstate = {state:?}\ninitial_variance = {p0}"
        );
    }
    for (sensor, variance) in [("gnss", 1.0), ("uwb", 0.05), ("vision", 0.001)] {
        let mut cost = vec![0.0];
        for _ in 0..levels {
            let last: f64 = cost[cost.len() - 1];
            cost.push(last + rng.random_range(1..200) as f64);
        }
        let v = variance * rng.random_range(0.5..2.0);
        let _ = writeln!(
            t,
            "[sensors.{sensor}]\ncost = {cost:?}\nreference_variance = {v}"
        );
    }
    // Requirements from the richest design's ratios at 1 m^2, loosened 1.3 to 4 times, so
    // that it meets them with room for many poorer designs.
    let mut probe = t.clone();
    for p in 0..phases {
        let _ = writeln!(
            probe,
            "[[baseline]]\nname = \"p{p}\"\nweight = 1.0\nrequirement = 1.0"
        );
    }
    let s = parse(&probe);
    let rich = Evaluator::new(&s).evaluate(&crate::model::Design::richest(&s));
    for (p, b) in rich.baselines.iter().enumerate() {
        let w = rng.random_range(0.1..1.0);
        let r = b.worst_ratio * rng.random_range(1.3..4.0);
        let _ = writeln!(
            t,
            "[[baseline]]\nname = \"p{p}\"\nweight = {w}\nrequirement = {r}"
        );
    }
    parse(&t)
}

fn parse(t: &str) -> Scenario {
    match Scenario::from_toml_str(t, "tiny.toml") {
        Ok(s) => s,
        Err(e) => panic!("tiny scenario refused: {e}\n{t}"),
    }
}

/// Every genome evaluated, no rule: per SC genome and phase, every block genome (SC genes and
/// that phase's MT and FT genes, decoded with the hardware mask) analysed on the phase alone;
/// a design's evaluation is its phases' results combined (what `Evaluator::evaluate` does),
/// so every combination of feasible blocks is offered. Blocks are grouped only by equal
/// (communication, computation), which gives equal objective vectors.
fn brute_front(s: &Scenario) -> Vec<[f64; 3]> {
    let weights = s.normalized_weights();
    let phases: Vec<(Scenario, Encoding)> = s
        .baselines
        .iter()
        .map(|b| {
            let mut one = s.clone();
            one.baselines = vec![b.clone()];
            let e = Encoding::new(&one);
            (one, e)
        })
        .collect();
    let mut evaluators: Vec<Evaluator> =
        phases.iter().map(|(one, _)| Evaluator::new(one)).collect();
    let enc = &phases[0].1;
    let sc_genes = 3 * s.n() + 1;
    let mut archive: Archive<()> = Archive::new();
    for_each_genome(
        &(0..sc_genes)
            .map(|g| enc.cardinality(g))
            .collect::<Vec<_>>(),
        &mut |scg| {
            let mut per_phase: Vec<Vec<crate::eval::BaselineEvaluation>> = Vec::new();
            for ((_, e), ev) in phases.iter().zip(&mut evaluators) {
                let cards: Vec<u8> = (sc_genes..e.len()).map(|g| e.cardinality(g)).collect();
                let mut found: Vec<crate::eval::BaselineEvaluation> = Vec::new();
                for_each_genome(&cards, &mut |block| {
                    let genome: Vec<u8> = scg.iter().chain(block).copied().collect();
                    let r = ev.evaluate(&e.decode(&genome)).baselines.remove(0);
                    let pair = (r.communication_cost, r.computation_complexity);
                    let seen = found
                        .iter()
                        .any(|f| (f.communication_cost, f.computation_complexity) == pair);
                    if r.feasible() && !seen {
                        found.push(r);
                    }
                });
                per_phase.push(found);
            }
            let sc = enc
                .decode(
                    &scg.iter()
                        .copied()
                        .chain(std::iter::repeat_n(0, enc.len() - sc_genes))
                        .collect::<Vec<_>>(),
                )
                .sc;
            let cost = sc.cost(s);
            offer_every_combination(&mut archive, cost, &per_phase, &weights);
        },
    );
    archive.members().iter().map(|m| m.objectives).collect()
}

/// Offers every combination of one result per phase (`per_phase[b]`) to `archive`.
fn offer_every_combination(
    archive: &mut Archive<()>,
    cost: f64,
    per_phase: &[Vec<crate::eval::BaselineEvaluation>],
    weights: &[f64],
) {
    if per_phase.iter().any(Vec::is_empty) {
        return;
    }
    let cards: Vec<u8> = per_phase
        .iter()
        .map(|f| u8::try_from(f.len()).expect("under 256 distinct pairs per phase"))
        .collect();
    for_each_genome(&cards, &mut |combo| {
        let results = combo
            .iter()
            .zip(per_phase)
            .map(|(&k, f)| f[usize::from(k)].clone())
            .collect();
        let e = Evaluation::from_baselines(cost, results, weights);
        archive.insert(e.objectives(), e.feasible(), ());
    });
}

/// Calls `f` with every vector whose entry g is below `cards[g]`.
fn for_each_genome(cards: &[u8], f: &mut dyn FnMut(&[u8])) {
    let mut v = vec![0u8; cards.len()];
    loop {
        f(&v);
        let mut k = 0;
        while k < v.len() && v[k] + 1 == cards[k] {
            v[k] = 0;
            k += 1;
        }
        if k == v.len() {
            return;
        }
        v[k] += 1;
    }
}

/// The same objective vectors, each matched within the archive's tolerance.
fn same_front(a: &[[f64; 3]], b: &[[f64; 3]]) -> bool {
    a.len() == b.len()
        && a.iter().all(|x| b.iter().any(|y| same_objectives(x, y)))
        && b.iter().all(|x| a.iter().any(|y| same_objectives(x, y)))
}

/// The scenarios of the comparison: levels 1 and 2, one and two phases.
fn tiny_scenarios() -> Vec<Scenario> {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    [(1, 1), (1, 2), (2, 1), (1, 2), (2, 2), (1, 1)]
        .iter()
        .map(|&(levels, phases)| tiny_scenario(&mut rng, levels, phases))
        .collect()
}

fn exact_objectives(s: &Scenario, options: &ExactOptions) -> (Vec<[f64; 3]>, ExactFront) {
    let r = match exact_front(s, options, Session::default()) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    (r.front.iter().map(|(_, e)| e.objectives()).collect(), r)
}

#[test]
fn exact_search_equals_the_enumeration_of_every_genome() {
    let mut several = 0;
    for s in tiny_scenarios() {
        let brute = brute_front(&s);
        let (exact, r) = exact_objectives(&s, &ExactOptions::default());
        assert!(
            same_front(&brute, &exact),
            "brute {brute:?}\nexact {exact:?}\n{:?}",
            r.counts
        );
        assert!(r.counts.consistent(), "{:?}", r.counts);
        let mut ev = Evaluator::new(&s);
        for (d, e) in &r.front {
            assert_eq!(&ev.evaluate(d), e);
        }
        // Every rule of a phase removed sets, so the comparison tests them.
        let p = &r.counts.phases;
        assert!(!brute.is_empty() && p.infeasible > 0 && p.bound > 0 && p.repeated > 0);
        if brute.len() >= 2 {
            several += 1;
        }
    }
    assert!(several >= 2, "only {several} fronts of two or more designs");
}

#[test]
fn a_rule_that_prunes_too_much_is_caught() {
    let wrong = ExactOptions {
        wrong_stop: true,
        ..ExactOptions::default()
    };
    let caught = tiny_scenarios()
        .iter()
        .filter(|s| !same_front(&brute_front(s), &exact_objectives(s, &wrong).0))
        .count();
    assert!(caught >= 1);
}

#[test]
fn a_stopped_search_counts_the_scs_it_did_not_reach() {
    let s = &tiny_scenarios()[4];
    let stop = crate::eval::CancelFlag::new();
    stop.set();
    let session = Session {
        stop: Some(&stop),
        ..Session::default()
    };
    let r = exact_front(s, &ExactOptions::default(), session).unwrap_or_else(|e| panic!("{e}"));
    let c = &r.counts;
    assert!(c.consistent(), "{c:?}");
    assert_eq!(c.sc_unsearched, c.sc_owned - c.sc_searched);
    assert!(c.sc_unsearched > 0 && c.sc_no_design + c.sc_bounded == 0);
}

#[test]
fn the_front_and_the_counts_do_not_depend_on_the_threads() {
    let s = &tiny_scenarios()[4];
    let on = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
        let pool = pool.unwrap_or_else(|e| panic!("{e}"));
        pool.install(|| exact_objectives(s, &ExactOptions::default()))
    };
    let (one, r1) = on(1);
    let (three, r3) = on(3);
    assert_eq!(one, three);
    assert_eq!(r1.counts, r3.counts);
}

#[test]
fn a_part_outside_the_split_is_refused() {
    let s = &tiny_scenarios()[0];
    for (part, parts) in [(0, 3), (4, 3)] {
        let e = exact_front(s, &ExactOptions::part(part, parts), Session::default());
        assert_eq!(e.err(), Some(ExactError::BadPart(part, parts)));
    }
}

#[test]
fn parts_divide_the_search_and_their_union_is_the_front() {
    let s = &tiny_scenarios()[4];
    let (whole, r) = exact_objectives(s, &ExactOptions::default());
    let mut union: Archive<()> = Archive::new();
    let mut owned = 0;
    for part in 1..=3 {
        let (front, p) = exact_objectives(s, &ExactOptions::part(part, 3));
        owned += p.counts.sc_owned;
        for x in front {
            union.insert(x, true, ());
        }
    }
    assert_eq!(owned, r.counts.sc_owned);
    let union: Vec<[f64; 3]> = union.members().iter().map(|m| m.objectives).collect();
    assert!(same_front(&whole, &union));
}

/// The search of `s` with batches of `batch` SCs, stopped at the end of its `at`-th batch (the
/// raised SCs are the first); the states it reported, and its result.
fn stopped_search(
    s: &Scenario,
    options: &ExactOptions,
    at: usize,
    resume: Option<&ExactState>,
) -> (Vec<ExactState>, ExactFront) {
    let stop = crate::eval::CancelFlag::new();
    let mut states = Vec::new();
    let mut save = |state: &ExactState| {
        states.push(state.clone());
        if states.len() == at {
            stop.set();
        }
    };
    let session = Session {
        stop: Some(&stop),
        resume,
        on_batch: Some(&mut save),
    };
    let r = exact_front(s, options, session).unwrap_or_else(|e| panic!("{e}"));
    (states, r)
}

/// Designs and objectives of a front, to compare two fronts exactly.
fn designs(r: &ExactFront) -> Vec<(Design, [f64; 3])> {
    r.front
        .iter()
        .map(|(d, e)| (d.clone(), e.objectives()))
        .collect()
}

#[test]
fn a_resumed_search_ends_with_the_front_and_counts_of_one_never_stopped() {
    let mut resumed_some = 0;
    for s in &tiny_scenarios() {
        for parts in [1, 2] {
            let options = ExactOptions {
                batch: 3,
                ..ExactOptions::part(1, parts)
            };
            let whole =
                exact_front(s, &options, Session::default()).unwrap_or_else(|e| panic!("{e}"));
            let (states, _) = stopped_search(s, &options, usize::MAX, None);
            // A stop after the raised SCs, and after a batch in the middle.
            for at in [1, states.len() / 2 + 1]
                .into_iter()
                .filter(|&a| a < states.len())
            {
                let (saved, part) = stopped_search(s, &options, at, None);
                assert!(part.counts.sc_unsearched > 0);
                assert_eq!(saved.len(), at);
                let state = saved.last().unwrap_or_else(|| panic!("no state"));
                // Through the checkpoint's text, as the CLI saves it.
                let text = serde_json::to_string(state).unwrap_or_else(|e| panic!("{e}"));
                let state: ExactState =
                    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
                let (after, resumed) = stopped_search(s, &options, usize::MAX, Some(&state));
                assert_eq!(resumed.counts, whole.counts);
                assert_eq!(designs(&resumed), designs(&whole));
                assert!(after == states[at..], "the states after batch {at} differ");
                resumed_some += 1;
            }
        }
    }
    assert!(resumed_some >= 6, "only {resumed_some} resumes");
}

#[test]
fn a_state_of_another_part_or_a_changed_front_is_refused() {
    let s = &tiny_scenarios()[4];
    let options = ExactOptions {
        batch: 3,
        ..ExactOptions::part(1, 2)
    };
    let (states, _) = stopped_search(s, &options, 2, None);
    let state = &states[1];
    let other = ExactOptions {
        batch: 3,
        ..ExactOptions::part(2, 2)
    };
    let mut changed = state.clone();
    changed.front[0].objectives[0] += 1.0;
    let mut skipped = state.clone();
    skipped.decided += 1;
    for (options, state, key) in [
        (&other, state, "state.counts"),
        (&options, &changed, "state.front[0]"),
        (&options, &skipped, "state.decided"),
    ] {
        let session = Session {
            resume: Some(state),
            ..Session::default()
        };
        match exact_front(s, options, session) {
            Err(ExactError::BadState(e)) => assert!(e.contains(key), "{e}"),
            other => panic!("not refused: {:?}", other.map(|r| r.counts)),
        }
    }
}
