#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use crate::eval::dynamics::{process_noise, transition};

/// One UAV's local recursion (6 states) with the given rows on its position states.
fn step_with(rows: Vec<Row>) -> impl Fn(&mut [f64], &mut LocalScratch) {
    let (f3, q3) = (transition(0.1), process_noise(0.1, 0.01));
    move |p: &mut [f64], w: &mut LocalScratch| {
        propagate_upper(p, 6, &f3, &q3);
        fuse_local(p, 6, &rows, None, 0.0, w);
    }
}

/// The posterior after `k` epochs from 5 I, mirrored.
fn after(step: &impl Fn(&mut [f64], &mut LocalScratch), k: usize) -> Vec<f64> {
    let mut p = vec![0.0; 36];
    for d in 0..6 {
        p[7 * d] = 5.0;
    }
    let mut w = LocalScratch::new(6, false);
    for _ in 0..k {
        step(&mut p, &mut w);
    }
    mirror_upper(&mut p, 6);
    p
}

fn smallest_eigenvalue(m: &[f64]) -> f64 {
    let m = nalgebra::DMatrix::from_row_slice(6, 6, m);
    m.symmetric_eigenvalues().min()
}

#[test]
fn a_bounded_tail_stays_below_its_first_epochs_for_thousands_of_epochs() {
    // GNSS fixes of 0.5 m^2 on both axes: observable, P falls from 5 I towards its limit.
    let step = step_with(vec![(vec![(0, 1.0)], 0.5), (vec![(3, 1.0)], 0.5)]);
    let settle = 100;
    let first = after(&step, settle);
    assert!(tail_is_bounded(
        &first,
        6,
        &step,
        &mut LocalScratch::new(6, false)
    ));
    // The claim, checked by brute force: (1 + slack) P_(settle + i) - P_k >= 0 for every
    // later k, with i = (k - settle) mod BOUND_EPOCHS (to rounding).
    let window: Vec<Vec<f64>> = (0..BOUND_EPOCHS)
        .map(|i| after(&step, settle + i))
        .collect();
    let mut p = first.clone();
    let mut w = LocalScratch::new(6, false);
    for k in settle + 1..settle + 3000 {
        step(&mut p, &mut w);
        mirror_upper(&mut p, 6);
        let bound = &window[(k - settle) % BOUND_EPOCHS];
        let gap: Vec<f64> = bound
            .iter()
            .zip(&p)
            .map(|(b, x)| b * (1.0 + BOUND_SLACK) - x)
            .collect();
        assert!(smallest_eigenvalue(&gap) >= -1e-15, "epoch {k}");
    }
}

#[test]
fn a_growing_covariance_is_never_bounded() {
    // No fix at all: every variance grows without bound.
    let blind = step_with(Vec::new());
    assert!(!tail_is_bounded(
        &after(&blind, 100),
        6,
        &blind,
        &mut LocalScratch::new(6, false)
    ));
    // Fixes on x only: y drifts, however well x is known.
    let half = step_with(vec![(vec![(0, 1.0)], 0.5)]);
    assert!(!tail_is_bounded(
        &after(&half, 100),
        6,
        &half,
        &mut LocalScratch::new(6, false)
    ));
    // Not a number, or a variance at 0, proves nothing.
    let gnss = step_with(vec![(vec![(0, 1.0)], 0.5), (vec![(3, 1.0)], 0.5)]);
    let mut broken = after(&gnss, 100);
    broken[7] = f64::NAN;
    assert!(!tail_is_bounded(
        &broken,
        6,
        &gnss,
        &mut LocalScratch::new(6, false)
    ));
}
