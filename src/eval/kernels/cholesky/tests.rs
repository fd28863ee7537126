#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use crate::eval::kernels::bits;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The row-by-row Cholesky recurrence, the plain formula.
fn plain_cholesky(s: &[f64], m: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut v = s[i * m + j];
            for k in 0..j {
                v -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if !(v > 0.0 && v.is_finite()) {
                    return None;
                }
                l[i * m + i] = v.sqrt();
            } else {
                l[i * m + j] = v / l[j * m + j];
            }
        }
    }
    Some(l)
}

#[test]
fn the_cholesky_factor_by_columns_has_the_bits_of_the_row_recurrence() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut factored = 0;
    for trial in 0..300 {
        let m = rng.random_range(1..14);
        // S = B B^T + shift I: positive definite for a positive shift, often not for a
        // negative one.
        let b: Vec<f64> = (0..m * m).map(|_| rng.random_range(-1.0..1.0)).collect();
        let shift = if trial % 3 == 0 { -0.5 } else { 1e-3 };
        let s: Vec<f64> = (0..m * m)
            .map(|x| {
                let (i, j) = (x / m, x % m);
                let dot: f64 = (0..m).map(|k| b[i * m + k] * b[j * m + k]).sum();
                dot + if i == j { shift } else { 0.0 }
            })
            .collect();
        let mut l = Vec::new();
        let by_columns = cholesky(&s, m, &mut l);
        match plain_cholesky(&s, m) {
            Some(plain) => {
                factored += 1;
                assert!(by_columns.is_some(), "m = {m}");
                assert_eq!(bits(&l), bits(&plain), "m = {m}");
            }
            None => assert!(by_columns.is_none(), "m = {m}"),
        }
    }
    assert!((100..300).contains(&factored), "{factored}");
}

/// A random symmetric positive definite m x m S = B B^T + I / 10 (row-major).
fn spd(rng: &mut ChaCha8Rng, m: usize) -> Vec<f64> {
    let b = DMatrix::from_fn(m, m, |_, _| rng.random_range(-1.0..1.0));
    let s = &b * b.transpose() + DMatrix::identity(m, m) * 0.1;
    (0..m * m).map(|x| s[(x / m, x % m)]).collect()
}

#[test]
fn the_solves_have_the_bits_of_the_plain_substitutions_and_solve_s() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..100 {
        let (m, width) = (rng.random_range(1..10), rng.random_range(1..20));
        let s = spd(&mut rng, m);
        let mut l = Vec::new();
        cholesky(&s, m, &mut l).expect("S is positive definite");
        let b: Vec<f64> = (0..m * width)
            .map(|_| rng.random_range(-3.0..3.0))
            .collect();
        // Y = L^-1 B, then X = L^-T Y, each entry a plain recurrence over k in order.
        let mut plain_y = b.clone();
        for i in 0..m {
            for j in 0..width {
                let mut v = plain_y[i * width + j];
                for k in 0..i {
                    v -= l[i * m + k] * plain_y[k * width + j];
                }
                plain_y[i * width + j] = v / l[i * m + i];
            }
        }
        let mut plain_x = plain_y.clone();
        for i in (0..m).rev() {
            for j in 0..width {
                let mut v = plain_x[i * width + j];
                for k in i + 1..m {
                    v -= l[k * m + i] * plain_x[k * width + j];
                }
                plain_x[i * width + j] = v / l[i * m + i];
            }
        }
        let mut x = b.clone();
        forward_substitute(&l, m, &mut x, width);
        assert_eq!(bits(&x), bits(&plain_y), "m = {m}");
        back_substitute(&l, m, &mut x, width);
        assert_eq!(bits(&x), bits(&plain_x), "m = {m}");
        // And X is S^-1 B.
        let want = DMatrix::from_row_slice(m, m, &s)
            .cholesky()
            .expect("S is positive definite")
            .solve(&DMatrix::from_row_slice(m, width, &b));
        for (e, got) in x.iter().enumerate() {
            let w = want[(e / width, e % width)];
            assert!((got - w).abs() <= 1e-9 * (1.0 + w.abs()), "{got} vs {w}");
        }
    }
}

#[test]
fn the_pivot_spread_is_the_squared_ratio_of_the_largest_to_the_smallest_pivot() {
    // S = diag(4, 1, 100): L = diag(2, 1, 10), spread (10 / 1)^2.
    let s = [4.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 100.0];
    let mut l = Vec::new();
    assert_eq!(cholesky(&s, 3, &mut l), Some(100.0));
    assert_eq!(l, [2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 10.0]);
    // A zero, negative or infinite pivot: not positive definite.
    for d in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert_eq!(cholesky(&[d], 1, &mut l), None, "{d}");
    }
}

#[test]
fn the_pseudo_solve_of_a_singular_s_keeps_its_range_only() {
    // S = [[1, 1], [1, 1]]: S^+ = S / 4, and S^+ (2, 2)^T = (1, 1)^T, S^+ (1, -1)^T = 0.
    let s = [1.0, 1.0, 1.0, 1.0];
    let b = [2.0, 1.0, 2.0, -1.0];
    let mut x = Vec::new();
    pseudo_solve(&s, 2, &b, 2, &mut x);
    for (got, want) in x.iter().zip([1.0, 0.0, 1.0, 0.0]) {
        assert!((got - want).abs() <= 1e-15, "{x:?}");
    }
    // A regular S: S^+ = S^-1.
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let s = spd(&mut rng, 5);
    let b: Vec<f64> = (0..15).map(|_| rng.random_range(-1.0..1.0)).collect();
    pseudo_solve(&s, 5, &b, 3, &mut x);
    let want = DMatrix::from_row_slice(5, 5, &s)
        .try_inverse()
        .expect("regular")
        * DMatrix::from_row_slice(5, 3, &b);
    for (e, got) in x.iter().enumerate() {
        let w = want[(e / 3, e % 3)];
        assert!((got - w).abs() <= 1e-9 * (1.0 + w.abs()), "{got} vs {w}");
    }
}
