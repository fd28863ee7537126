//! The exact hypervolume against inclusion–exclusion and a grid count.

use coopnav::optimize::hypervolume;
use proptest::prelude::*;

/// Inclusion–exclusion over all non-empty subsets: the union of the boxes [p, r].
fn inclusion_exclusion(points: &[[f64; 3]], r: [f64; 3]) -> f64 {
    let n = points.len();
    let mut total = 0.0;
    for mask in 1u32..(1 << n) {
        let mut corner = [f64::NEG_INFINITY; 3];
        for (i, p) in points.iter().enumerate() {
            if mask & (1 << i) != 0 {
                for k in 0..3 {
                    corner[k] = corner[k].max(p[k]);
                }
            }
        }
        let vol: f64 = (0..3).map(|k| (r[k] - corner[k]).max(0.0)).product();
        if mask.count_ones() % 2 == 1 {
            total += vol;
        } else {
            total -= vol;
        }
    }
    total
}

/// Counts the unit cells of an integer grid dominated by some point.
fn grid(points: &[[f64; 3]], r: [f64; 3]) -> f64 {
    let mut count = 0;
    for x in 0..r[0] as i32 {
        for y in 0..r[1] as i32 {
            for z in 0..r[2] as i32 {
                let c = [f64::from(x), f64::from(y), f64::from(z)];
                if points.iter().any(|p| (0..3).all(|k| p[k] <= c[k])) {
                    count += 1;
                }
            }
        }
    }
    f64::from(count)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn matches_inclusion_exclusion(
        pts in prop::collection::vec((0.0f64..10.0, 0.0f64..10.0, 0.0f64..10.0), 0..9),
    ) {
        let points: Vec<[f64; 3]> = pts.iter().map(|&(a, b, c)| [a, b, c]).collect();
        let r = [8.0, 9.0, 10.0];
        let exact = hypervolume(&points, r);
        let brute = inclusion_exclusion(&points, r);
        prop_assert!((exact - brute).abs() <= 1e-9 * brute.abs().max(1.0), "{exact} vs {brute}");
    }

    #[test]
    fn matches_a_grid_count(pts in prop::collection::vec((0u8..7, 0u8..7, 0u8..7), 0..12)) {
        let points: Vec<[f64; 3]> = pts
            .iter()
            .map(|&(a, b, c)| [f64::from(a), f64::from(b), f64::from(c)])
            .collect();
        let r = [6.0, 7.0, 6.0];
        prop_assert_eq!(hypervolume(&points, r), grid(&points, r));
    }
}

#[test]
fn dominated_and_duplicate_points_add_nothing() {
    let r = [4.0, 4.0, 4.0];
    let a = hypervolume(&[[1.0, 1.0, 1.0]], r);
    let b = hypervolume(&[[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [1.0, 1.0, 1.0]], r);
    assert_eq!(a, 27.0);
    assert_eq!(a, b);
}
