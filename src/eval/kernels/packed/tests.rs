#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use crate::eval::dynamics::{process_noise, transition};
use crate::eval::kernels::bits;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random symmetric positive definite dim x dim matrix, whole, and its upper triangle with
/// NaN below (which a kernel must not read).
fn upper_case(rng: &mut ChaCha8Rng, dim: usize) -> (DMatrix<f64>, Vec<f64>) {
    let a = DMatrix::from_fn(dim, dim, |_, _| rng.random_range(-1.0..1.0));
    let whole = &a * a.transpose() + DMatrix::identity(dim, dim) * 0.5;
    let upper = (0..dim * dim)
        .map(|e| {
            let (r, c) = (e / dim, e % dim);
            if c >= r { whole[(r, c)] } else { f64::NAN }
        })
        .collect();
    (whole, upper)
}

#[test]
fn the_propagation_has_the_bits_of_the_block_by_block_product() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (f, q) = (transition(0.1), process_noise(0.1, 0.3));
    let (a, b, c) = (f[0][1], f[0][2], f[1][2]);
    for _ in 0..50 {
        let dim = 6 * rng.random_range(1..5);
        let (whole, mut p) = upper_case(&mut rng, dim);
        let before = p.clone();
        propagate_upper(&mut p, dim, &f, &q);
        // Per 3 x 3 block B_IJ (I <= J): T = F B by rows, then T F^T by columns, + Q when
        // I = J, with F = [[1, a, b], [0, 1, c], [0, 0, 1]].
        for bi in 0..dim / 3 {
            for bj in bi..dim / 3 {
                let x = |r: usize, cc: usize| {
                    let (i, j) = (3 * bi + r, 3 * bj + cc);
                    whole[(i.min(j), i.max(j))]
                };
                let t: Vec<[f64; 3]> = (0..3)
                    .map(|cc| {
                        [
                            x(0, cc) + (a * x(1, cc) + b * x(2, cc)),
                            x(1, cc) + c * x(2, cc),
                            x(2, cc),
                        ]
                    })
                    .collect();
                for r in 0..3 {
                    let u = [
                        t[0][r] + (a * t[1][r] + b * t[2][r]),
                        t[1][r] + c * t[2][r],
                        t[2][r],
                    ];
                    for (cc, &v) in u.iter().enumerate() {
                        let (i, j) = (3 * bi + r, 3 * bj + cc);
                        if i > j {
                            continue;
                        }
                        let want = if bi == bj { v + q[r][cc] } else { v };
                        assert_eq!(p[i * dim + j].to_bits(), want.to_bits(), "({i}, {j})");
                    }
                }
            }
        }
        // The lower triangle is left alone (NaN bits unchanged).
        for i in 0..dim {
            for j in 0..i {
                assert_eq!(p[i * dim + j].to_bits(), before[i * dim + j].to_bits());
            }
        }
        // And it is F P F^T + Q, to rounding.
        let mut phi = DMatrix::zeros(dim, dim);
        let mut qq = DMatrix::zeros(dim, dim);
        for blk in 0..dim / 3 {
            for r in 0..3 {
                for cc in 0..3 {
                    phi[(3 * blk + r, 3 * blk + cc)] = f[r][cc];
                    qq[(3 * blk + r, 3 * blk + cc)] = q[r][cc];
                }
            }
        }
        let dense = &phi * &whole * phi.transpose() + qq;
        for i in 0..dim {
            for j in i..dim {
                assert!((p[i * dim + j] - dense[(i, j)]).abs() <= 1e-12 * dense.amax());
            }
        }
    }
}

#[test]
fn the_grouped_product_gives_the_bits_of_one_entry_at_a_time() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let dim = 18;
    for _ in 0..200 {
        // A random upper triangle (the lower one holds garbage that must not be read)
        // and a row of 1 to 9 entries in any order, columns possibly repeated.
        let p: Vec<f64> = (0..dim * dim)
            .map(|i| {
                if i % dim >= i / dim {
                    rng.random_range(-3.0..3.0)
                } else {
                    f64::NAN
                }
            })
            .collect();
        let h: Vec<(usize, f64)> = (0..rng.random_range(1..10))
            .map(|_| (rng.random_range(0..dim), rng.random_range(-2.0..2.0)))
            .collect();
        let mut plain = vec![0.0; dim];
        for &(c, v) in &h {
            for (r, out) in plain.iter_mut().enumerate() {
                *out += p[r.min(c) * dim + r.max(c)] * v;
            }
        }
        let mut grouped = vec![1.0; dim];
        gather_upper(&p, dim, &h, &mut grouped);
        assert_eq!(bits(&grouped), bits(&plain), "{h:?}");
    }
}

#[test]
fn the_short_scalar_update_has_the_bits_of_the_plain_formula() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    for _ in 0..100 {
        let dim = 6 * rng.random_range(1..4);
        let (whole, mut p) = upper_case(&mut rng, dim);
        let h: Vec<(usize, f64)> = (0..rng.random_range(1..4))
            .map(|_| (rng.random_range(0..dim), rng.random_range(-1.0..1.0)))
            .collect();
        // A noise large enough for the short form: P - P h h^T P / s, s = h^T P h + var.
        let var = rng.random_range(0.5..2.0);
        let mut ph = vec![0.0; dim];
        for &(cc, v) in &h {
            for (r, out) in ph.iter_mut().enumerate() {
                *out += whole[(r.min(cc), r.max(cc))] * v;
            }
        }
        let s = h.iter().map(|&(cc, v)| ph[cc] * v).sum::<f64>() + var;
        let before = p.clone();
        scalar_update_upper(&mut p, dim, &h, var, &mut vec![0.0; dim]);
        for i in 0..dim {
            for j in 0..dim {
                let want = if j >= i {
                    whole[(i, j)] - ph[i] / s * ph[j]
                } else {
                    before[i * dim + j]
                };
                assert_eq!(p[i * dim + j].to_bits(), want.to_bits(), "({i}, {j})");
            }
        }
    }
}

#[test]
fn a_prior_far_above_the_noise_keeps_its_posterior_in_the_joseph_form() {
    // One UAV known to 1e9, measured to 1e-3 on x: spread 1e12 > JOSEPH_SCALAR_SPREAD. The
    // posterior along x is var prior / (prior + var), the other states keep their prior.
    let dim = 6;
    let (prior, var) = (1e9, 1e-3);
    let mut p = vec![0.0; dim * dim];
    for d in 0..dim {
        p[d * dim + d] = prior;
    }
    scalar_update_upper(&mut p, dim, &[(0, 1.0)], var, &mut vec![0.0; dim]);
    let want = var * prior / (prior + var);
    assert!((p[0] - want).abs() <= 1e-12 * want, "{} vs {want}", p[0]);
    assert!((1..dim).all(|d| p[d * dim + d] == prior && p[d] == 0.0));
    // On a random P it is the dense Joseph form, to rounding.
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    for _ in 0..20 {
        let (whole, mut p) = upper_case(&mut rng, 12);
        let h = [(0, 1.0), (3, -0.5)];
        let hv = DMatrix::from_fn(1, 12, |_, c| {
            if c == 0 {
                1.0
            } else if c == 3 {
                -0.5
            } else {
                0.0
            }
        });
        let var = 1e-9;
        let s = (&hv * &whole * hv.transpose())[(0, 0)] + var;
        let k = &whole * hv.transpose() / s;
        let ikh = DMatrix::identity(12, 12) - &k * &hv;
        let dense = &ikh * &whole * ikh.transpose() + &k * k.transpose() * var;
        scalar_update_upper(&mut p, 12, &h, var, &mut [0.0; 12]);
        for i in 0..12 {
            for j in i..12 {
                let err = (p[i * 12 + j] - dense[(i, j)]).abs();
                assert!(err <= 1e-9 * whole.amax(), "({i}, {j}): {err:e}");
            }
        }
    }
}

#[test]
fn the_reductions_read_the_upper_triangle_and_keep_a_nan() {
    // P = [[2, ., ., 0.5], ., ., [., ., ., 3]] on the x and y positions of one UAV.
    let dim = 6;
    let mut p = vec![f64::NAN; dim * dim];
    for i in 0..dim {
        for j in i..dim {
            p[i * dim + j] = 0.0;
        }
        p[i * dim + i] = 1.0;
    }
    p[0] = 2.0;
    p[3] = 0.5;
    p[3 * dim + 3] = 3.0;
    // h^T P h = 2 + 0.5 + 0.5 + 3 = 6 for h = e0 + e3; over var 0.5: 12.
    let rows: Vec<Row> = vec![(vec![(0, 1.0), (3, 1.0)], 0.5), (vec![(1, 1.0)], 1.0)];
    assert_eq!(prior_spread(&p, dim, &rows), 12.0);
    assert_eq!(max_diagonal(&p, dim), 3.0);
    mirror_upper(&mut p, dim);
    assert_eq!(p[3 * dim], 0.5);
    assert!((0..dim * dim).all(|e| p[e] == p[(e % dim) * dim + e / dim]));
    p[7] = f64::NAN;
    assert!(max_diagonal(&p, dim).is_nan());
}
