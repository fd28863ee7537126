//! The store's front for an edited scenario equals the front of a fresh evaluation of every
//! stored design under that scenario.

use crate::util;

use coopnav::eval::Evaluator;
use coopnav::model::{Neighbourhood, Scenario};
use coopnav::optimize::archive::{Archive, same_objectives};
use coopnav::optimize::{AnnealOptions, Annealer, Encoding, Store};

fn brute_front(store: &Store, s: &Scenario) -> Vec<[f64; 3]> {
    let enc = Encoding::new(s);
    let mut ev = Evaluator::new(s);
    let mut a = Archive::new();
    for g in store.genomes() {
        let e = ev.evaluate(&enc.decode(g));
        a.insert(e.objectives(), e.feasible(), ());
    }
    a.points()
}

fn same_set(a: &[[f64; 3]], b: &[[f64; 3]]) -> bool {
    a.len() == b.len() && a.iter().all(|p| b.iter().any(|q| same_objectives(p, q)))
}

#[test]
fn front_for_matches_fresh_evaluation_of_every_stored_design() {
    let s = util::small_scenario();
    let mut a = Annealer::new(&s, AnnealOptions::new(2, Neighbourhood::Adaptive)).unwrap();
    a.run().unwrap();
    let store = a.store();
    assert!(store.len() > 50);
    // Unedited: the store's front is the run's archive (every analysed candidate was stored).
    let own: Vec<[f64; 3]> = store
        .front_for(&s)
        .unwrap()
        .iter()
        .map(|m| m.evaluation.objectives())
        .collect();
    assert!(same_set(&own, &a.archive().points()));
    for edit in 0..4 {
        let mut e = s.clone();
        match edit {
            0 => e.baselines[0].weight = 3.0,
            1 => e.baselines[1].requirement = [0.45; 6],
            2 => e.baselines[0].requirement = [0.9, 0.8, 0.7, 0.9, 0.8, 0.7],
            _ => e.sensors.gnss.cost = vec![0.0, 50.0, 400.0, 900.0],
        }
        let front = store.front_for(&e).unwrap();
        let got: Vec<[f64; 3]> = front.iter().map(|m| m.evaluation.objectives()).collect();
        assert!(front.iter().all(|m| m.evaluation.feasible()), "edit {edit}");
        assert!(same_set(&got, &brute_front(store, &e)), "edit {edit}");
    }
    let mut other = s.clone();
    other.agents.pop();
    assert!(store.front_for(&other).is_err());
}
