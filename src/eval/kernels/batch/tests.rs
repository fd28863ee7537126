#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use crate::eval::kernels::bits;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

/// A random covariance of `n` UAVs (dim = 6 n) with its upper triangle in `p` and NaN
/// below (never read), the same matrix whole, and 1 to 3 n random rows on position states.
fn case(rng: &mut impl Rng, n: usize) -> (Vec<f64>, DMatrix<f64>, Vec<Row>) {
    let dim = 6 * n;
    let a = DMatrix::from_fn(dim, dim, |_, _| rng.random_range(-1.0..1.0));
    let whole = &a * a.transpose() + DMatrix::identity(dim, dim) * 0.5;
    let p = (0..dim * dim)
        .map(|i| {
            let (r, c) = (i / dim, i % dim);
            if c >= r { whole[(r, c)] } else { f64::NAN }
        })
        .collect();
    let position =
        |rng: &mut dyn rand::RngCore| 6 * rng.random_range(0..n) + 3 * rng.random_range(0..2);
    let rows = (0..rng.random_range(1..=3 * n))
        .map(|_| {
            let h = (0..rng.random_range(1..=4))
                .map(|_| (position(rng), rng.random_range(-2.0..2.0)))
                .collect();
            (h, rng.random_range(0.05..2.0))
        })
        .collect();
    (p, whole, rows)
}

/// P - P H^T (H P H^T + R)^-1 H P with dense matrices, the rows stacked.
fn stacked(whole: &DMatrix<f64>, rows: &[Row]) -> DMatrix<f64> {
    let dim = whole.nrows();
    let mut h = DMatrix::zeros(rows.len(), dim);
    let mut r = DMatrix::zeros(rows.len(), rows.len());
    for (q, (entries, var)) in rows.iter().enumerate() {
        for &(c, v) in entries {
            h[(q, c)] += v;
        }
        r[(q, q)] = *var;
    }
    let s = &h * whole * h.transpose() + r;
    let gain = whole * h.transpose() * s.try_inverse().unwrap();
    whole - &gain * &h * whole
}

#[test]
fn the_batch_is_the_stacked_update_and_keeps_off_the_lower_triangle() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut fused = 0;
    for k in 0..300 {
        let n = rng.random_range(1..=9);
        let dim = 6 * n;
        let (mut p, whole, rows) = case(&mut rng, n);
        let expected = stacked(&whole, &rows);
        let before = p.clone();
        let mut w = BatchScratch::new(false);
        if !batch_update_upper(&mut p, dim, &rows, &mut w) {
            // Declined: P untouched (bit for bit; NaN below the diagonal).
            assert_eq!(bits(&p), bits(&before), "case {k}");
            continue;
        }
        fused += 1;
        let scale = whole.amax();
        for r in 0..dim {
            for c in 0..dim {
                let x = p[r * dim + c];
                if c < r {
                    assert!(x.is_nan(), "case {k}: ({r}, {c}) written");
                } else {
                    let err = (x - expected[(r, c)]).abs() / scale;
                    assert!(err < 1e-12, "case {k}: ({r}, {c}) off by {err:e}");
                }
            }
        }
    }
    // Most random cases are well conditioned: the test must exercise the batch.
    assert!(fused > 200, "{fused}");
}

#[test]
fn it_declines_a_prior_far_above_the_noise() {
    // One UAV with a 1e9 prior, measured to 1e-3: spread 1e12 > JOSEPH_SCALAR_SPREAD.
    let dim = 6;
    let mut p = vec![0.0; dim * dim];
    for d in 0..dim {
        p[d * dim + d] = 1e9;
    }
    let rows: Vec<Row> = vec![(vec![(0, 1.0)], 1e-3), (vec![(3, 1.0)], 1e-3)];
    let before = p.clone();
    assert!(!batch_update_upper(
        &mut p,
        dim,
        &rows,
        &mut BatchScratch::new(false)
    ));
    assert_eq!(p, before);
    // The same at a prior of 1: fused, variance 1 * 1e-3 / (1 + 1e-3) along each axis.
    for d in 0..dim {
        p[d * dim + d] = 1.0;
    }
    assert!(batch_update_upper(
        &mut p,
        dim,
        &rows,
        &mut BatchScratch::new(false)
    ));
    let expected = 1e-3 / (1.0 + 1e-3);
    assert!((p[0] - expected).abs() < 1e-15 && (p[3 * dim + 3] - expected).abs() < 1e-15);
    assert_eq!(p[dim + 1], 1.0);
}

#[test]
fn the_avx2_tiles_give_the_portable_bits() {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    for k in 0..100 {
        let n = rng.random_range(1..=9);
        let dim = 6 * n;
        let (p, _, rows) = case(&mut rng, n);
        let (mut portable, mut wide) = (p.clone(), p);
        let a = batch_update_upper(&mut portable, dim, &rows, &mut BatchScratch::new(false));
        let b = batch_update_upper(&mut wide, dim, &rows, &mut BatchScratch::new(true));
        assert_eq!(a, b, "case {k}");
        assert_eq!(bits(&portable), bits(&wide), "case {k}");
    }
}

#[test]
fn a_tile_has_the_bits_of_the_plain_sums() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
    for _ in 0..50 {
        // A^T B at rows i0.. and columns j0.., with rows of A and B of different strides.
        let (count, sa, sb) = (rng.random_range(1..12), 11, 17);
        let (i0, j0) = (rng.random_range(0..sa - 3), rng.random_range(0..sb - 8));
        let a: Vec<f64> = (0..count * sa)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let b: Vec<f64> = (0..count * sb)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let tile = product_tile(&a, sa, i0, &b, sb, j0, count, false);
        for (t, sums) in tile.iter().enumerate() {
            for (u, s) in sums.iter().enumerate() {
                let plain: f64 = (0..count)
                    .map(|r| a[r * sa + i0 + t] * b[r * sb + j0 + u])
                    .sum();
                assert_eq!(s.to_bits(), plain.to_bits(), "({t}, {u})");
            }
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            let wide = product_tile(&a, sa, i0, &b, sb, j0, count, true);
            assert_eq!(wide.map(|r| bits(&r)), tile.map(|r| bits(&r)));
        }
    }
}
