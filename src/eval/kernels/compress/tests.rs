#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// J = H^T R^-1 H of `rows` on the 2 n position slots, dense.
fn information(rows: &[Row], members: usize) -> Vec<f64> {
    let npos = 2 * members;
    let slot = |state: usize| 2 * (state / 6) + usize::from(state % 6 == 3);
    let mut j = vec![0.0; npos * npos];
    for (h, var) in rows {
        for &(a, va) in h {
            for &(b, vb) in h {
                j[slot(a) * npos + slot(b)] += va * vb / var;
            }
        }
    }
    j
}

#[test]
fn compressed_rows_carry_the_information_of_the_originals() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..200 {
        let members = 1 + case % 6;
        let npos = 2 * members;
        let count = npos + 1 + case % 7;
        let rows: Vec<Row> = (0..count)
            .map(|_| {
                // One or two members' positions, as GNSS, UWB and bearing rows touch.
                let touched: Vec<usize> = (0..members)
                    .filter(|_| rng.random_bool(0.5))
                    .take(2)
                    .collect();
                let mut h: Vec<(usize, f64)> = Vec::new();
                for u in touched {
                    h.push((6 * u, rng.random_range(-1.0..1.0)));
                    h.push((6 * u + 3, rng.random_range(-1.0..1.0)));
                }
                if h.is_empty() {
                    h.push((0, 1.0));
                }
                (h, rng.random_range(0.5..2.0))
            })
            .collect();
        let mut packed = Vec::new();
        assert!(compress_rows(&rows, members, &mut packed), "case {case}");
        assert!(packed.len() <= npos, "case {case}: {} rows", packed.len());
        assert!(packed.iter().all(|(h, var)| *var == 1.0
            && h.windows(2).all(|w| w[0].0 < w[1].0)
            && h.iter().all(|&(s, _)| s % 6 == 0 || s % 6 == 3)));
        let (want, got) = (information(&rows, members), information(&packed, members));
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (w, g) in want.iter().zip(&got) {
            assert!((w - g).abs() <= 1e-13 * scale, "case {case}: {w} vs {g}");
        }
    }
}

#[test]
fn rows_that_see_one_direction_compress_to_one_row() {
    // Five ranges along x between members 1 and 2: information sum(1/var) (e1 - e2)(e1 - e2)^T.
    let vars = [0.5, 1.0, 2.0, 4.0, 8.0];
    let rows: Vec<Row> = vars
        .iter()
        .map(|&v| (vec![(0, 1.0), (6, -1.0)], v))
        .collect();
    // Stale rows in the buffer are replaced.
    let mut packed = vec![(vec![(3, 7.0)], 2.0); 3];
    assert!(compress_rows(&rows, 2, &mut packed));
    let root = vars.iter().map(|v| 1.0 / v).sum::<f64>().sqrt();
    assert_eq!(packed.len(), 1);
    let (h, var) = &packed[0];
    assert_eq!(*var, 1.0);
    assert_eq!(h.iter().map(|&(s, _)| s).collect::<Vec<_>>(), vec![0, 6]);
    assert!((h[0].1.abs() - root).abs() <= 1e-15 * root);
    assert_eq!(h[0].1, -h[1].1);
}

#[test]
fn rows_of_spread_scales_or_not_finite_are_kept() {
    let spread: Vec<Row> = (0..3)
        .map(|i| (vec![(0, 1.0)], 1e-4 * 1e4f64.powi(i)))
        .collect();
    assert!(!compress_rows(&spread, 1, &mut Vec::new()));
    let huge: Vec<Row> = (0..3)
        .map(|_| (vec![(0, 1e200), (3, 1e200)], 1.0))
        .collect();
    assert!(!compress_rows(&huge, 1, &mut Vec::new()));
}

#[test]
fn the_rows_are_the_columns_of_the_pivoted_factor() {
    // Two fixes of variance 1 on x and one of 0.25 on y: J = diag(2, 4). The largest pivot
    // (y, 4) goes first, as the row 2 e_y; then x, as sqrt(2) e_x; both of unit variance.
    let rows: Vec<Row> = vec![
        (vec![(0, 1.0)], 1.0),
        (vec![(3, 1.0)], 0.25),
        (vec![(0, 1.0)], 1.0),
    ];
    let mut packed = Vec::new();
    assert!(compress_rows(&rows, 1, &mut packed));
    assert_eq!(
        packed,
        vec![(vec![(3, 2.0)], 1.0), (vec![(0, 2f64.sqrt())], 1.0)]
    );
    // No more rows than position states: nothing to compress.
    assert!(!compress_rows(&rows[..2], 1, &mut packed));
}
