#![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

use super::*;
use rand::{Rng, SeedableRng};

#[test]
fn the_joseph_blocks_have_the_bits_of_the_whole_products() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let x = |rng: &mut rand_chacha::ChaCha8Rng| rng.random_range(-2.0..2.0);
    for _ in 0..50 {
        let dim = 6 * rng.random_range(1..5);
        let m = rng.random_range(1..7);
        let mut pl = vec![0.0; dim * dim];
        for i in 0..dim {
            for j in i..dim {
                let v = x(&mut rng);
                pl[i * dim + j] = v;
                pl[j * dim + i] = v;
            }
        }
        let mut w = Scratch {
            pht: (0..m * dim).map(|_| x(&mut rng)).collect(),
            kt: (0..m * dim).map(|_| x(&mut rng)).collect(),
            noise: (0..m * m).map(|_| x(&mut rng)).collect(),
            ..Scratch::default()
        };
        let own_rows: Vec<Vec<(usize, f64)>> = (0..m)
            .map(|_| {
                (0..rng.random_range(0..4))
                    .map(|_| (rng.random_range(0..dim), x(&mut rng)))
                    .collect()
            })
            .collect();
        // The whole products, entry by entry, each sum in the order q = 0..m.
        let sum = |f: &dyn Fn(usize) -> f64| (0..m).map(f).sum::<f64>();
        let (kt, pht, noise) = (&w.kt, &w.pht, &w.noise);
        let a: Vec<f64> = (0..dim * dim)
            .map(|e| {
                let (i, j) = (e / dim, e % dim);
                pl[e] - sum(&|q| kt[q * dim + i] * pht[q * dim + j])
            })
            .collect();
        let aht: Vec<f64> = (0..m * dim)
            .map(|e| {
                let (q, i) = (e / dim, e % dim);
                own_rows[q].iter().map(|&(c, v)| a[i * dim + c] * v).sum()
            })
            .collect();
        let kn: Vec<f64> = (0..m * dim)
            .map(|e| {
                let (t, i) = (e / dim, e % dim);
                sum(&|q| kt[q * dim + i] * noise[q * m + t])
            })
            .collect();
        let mut full: Vec<f64> = (0..dim * dim)
            .map(|e| {
                let (i, j) = (e / dim, e % dim);
                a[e] + sum(&|q| (kn[q * dim + i] - aht[q * dim + i]) * kt[q * dim + j])
            })
            .collect();
        for i in 0..dim {
            for j in i + 1..dim {
                let v = 0.5 * (full[i * dim + j] + full[j * dim + i]);
                full[i * dim + j] = v;
                full[j * dim + i] = v;
            }
        }
        joseph_blocks(&pl, dim, m, &own_rows, &mut w);
        for i in 0..dim {
            for j in 0..dim {
                let want = if i / 6 == j / 6 {
                    full[i * dim + j]
                } else {
                    0.0
                };
                assert_eq!(w.out[i * dim + j].to_bits(), want.to_bits(), "{i} {j}");
            }
        }
    }
}
