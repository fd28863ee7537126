//! The relaxation of an SC (docs/model.md#exact-search-raised-scs): the 2-D front of the
//! weighted sums of its phases' (communication, computation) pairs.

/// The non-dominated weighted sums of one pair per phase (`phases[b]`), summed in phase order
/// from 0 as `Evaluation::from_baselines` sums (rounding is monotone, so a design whose pairs
/// are each no lower sums no lower).
pub fn weighted_sums(phases: &[Vec<(u64, u64)>], weights: &[f64]) -> Vec<[f64; 2]> {
    let mut sums: Vec<[f64; 2]> = vec![[0.0, 0.0]];
    for (pairs, w) in phases.iter().zip(weights) {
        let mut next: Vec<[f64; 2]> = Vec::with_capacity(sums.len() * pairs.len());
        for s in &sums {
            for &(c, p) in pairs {
                next.push([s[0] + w * c as f64, s[1] + w * p as f64]);
            }
        }
        next.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        sums.clear();
        for x in next {
            if sums.last().is_none_or(|k: &[f64; 2]| x[1] < k[1]) {
                sums.push(x);
            }
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against every combination, by brute force.
    #[test]
    fn weighted_sums_keep_exactly_the_undominated_combinations() {
        let phases = vec![
            vec![(1, 9), (3, 4), (2, 9), (6, 1)],
            vec![(0, 5), (4, 0), (1, 5)],
        ];
        let w = [0.7, 0.3];
        let got = weighted_sums(&phases, &w);
        let mut all = Vec::new();
        for a in &phases[0] {
            for b in &phases[1] {
                all.push([
                    w[0] * a.0 as f64 + w[1] * b.0 as f64,
                    w[0] * a.1 as f64 + w[1] * b.1 as f64,
                ]);
            }
        }
        let undominated: Vec<[f64; 2]> = all
            .iter()
            .copied()
            .filter(|x| !all.iter().any(|y| y != x && y[0] <= x[0] && y[1] <= x[1]))
            .collect();
        let mut want = undominated.clone();
        want.sort_by(|a, b| a[0].total_cmp(&b[0]));
        want.dedup();
        assert_eq!(got, want);
    }
}
