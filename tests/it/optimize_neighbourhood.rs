//! The paper's neighbourhood operator changes each gene with probability p_nbhd, to one of its
//! other values uniformly; the adaptive operator makes small moves.

use crate::util;

use coopnav::model::Scenario;
use coopnav::optimize::Encoding;
use coopnav::optimize::neighbourhood::{adaptive_mean, adaptive_move, paper_move};

#[test]
fn paper_operator_changes_each_gene_with_probability_p() {
    let s = Scenario::paper();
    let e = Encoding::new(&s);
    let mut rng = util::rng(11);
    let trials = 4000;
    for &p in &[0.35, 0.1] {
        let mut changed = vec![0u32; e.len()];
        for _ in 0..trials {
            let g = e.random(&mut rng);
            let h = paper_move(&e, &g, p, &mut rng);
            for k in 0..e.len() {
                if g[k] != h[k] {
                    changed[k] += 1;
                }
            }
        }
        // Binomial(trials, p): 6 standard deviations is a sane, non-flaky bound per gene
        // (the seed is fixed; a wrong probability such as p(1 - 1/card) fails for level genes).
        let sd = (p * (1.0 - p) / trials as f64).sqrt();
        for (k, c) in changed.iter().enumerate() {
            let f = f64::from(*c) / trials as f64;
            assert!((f - p).abs() < 6.0 * sd, "gene {k}: frequency {f}, p {p}");
        }
        let mean = changed.iter().map(|&c| f64::from(c)).sum::<f64>() / (trials * e.len()) as f64;
        assert!((mean - p).abs() < 0.01, "mean frequency {mean}");
    }
}

#[test]
fn paper_operator_picks_other_values_uniformly() {
    let s = Scenario::paper();
    let e = Encoding::new(&s);
    let mut rng = util::rng(5);
    // Gene 0 is UAV 1's GNSS level (4 values); from 1 it must go to 0, 2 or 3 evenly.
    let mut g = e.random(&mut rng);
    g[0] = 1;
    let mut counts = [0u32; 4];
    let mut total = 0;
    for _ in 0..6000 {
        let h = paper_move(&e, &g, 0.5, &mut rng);
        if h[0] != g[0] {
            counts[usize::from(h[0])] += 1;
            total += 1;
        }
    }
    assert_eq!(counts[1], 0);
    for v in [0, 2, 3] {
        let f = f64::from(counts[v]) / f64::from(total);
        assert!((f - 1.0 / 3.0).abs() < 0.04, "value {v}: {f}");
    }
}

#[test]
fn adaptive_operator_changes_few_live_genes() {
    let s = Scenario::paper();
    let e = Encoding::new(&s);
    let mut rng = util::rng(9);
    let trials = 3000;
    let mut total = 0usize;
    for _ in 0..trials {
        let g = e.random(&mut rng);
        let h = adaptive_move(&e, &g, &mut rng);
        let changed = (0..e.len()).filter(|&k| g[k] != h[k]).count();
        assert!(changed >= 1);
        total += changed;
    }
    let mean = total as f64 / trials as f64;
    let expected = adaptive_mean(e.len());
    assert!(
        (mean - expected).abs() < 0.15,
        "mean {mean}, expected {expected}"
    );
}
