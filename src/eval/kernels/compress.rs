//! A local update's rows compressed to at most two per member: the update depends on the rows
//! only through their information, which lives on the members' position states, and the
//! columns of its pivoted Cholesky factor carry the same information in fewer rows
//! (docs/model.md#compressed-rows).

use super::{Row, reused};

/// Largest ratio between the information scales of rows that [`compress_rows`] merges.
const COMPRESS_SCALE_SPREAD: f64 = 1e6;
/// Pivot, relative to J's largest diagonal entry, at or below which [`compress_rows`] stops:
/// above the rounding left in the pivots after n steps (LAPACK's pivoted Cholesky stops at n
/// unit roundoffs, 4.4e-15 for the 40 position states of 20 UAVs).
const COMPRESS_PIVOT_FLOOR: f64 = 1e-14;

/// At most 2 n rows equivalent to `rows`, into `out`, when there are more (else false): the local
/// update depends on the rows only through the information J = H^T R^-1 H, which lives on the
/// 2 n position states of the n members. The columns l_i of J's pivoted Cholesky factor
/// (J = sum of l_i l_i^T), as rows l_i^T of unit variance, carry the same information; the
/// factorization stops where the largest remaining pivot is at most [`COMPRESS_PIVOT_FLOOR`]
/// times J's largest diagonal entry (what is left there is rounding, not information).
///
/// The factor's rounding error is about epsilon times J's largest entries, so rows are
/// compressed only when their information scales |h|^2 / var lie within
/// [`COMPRESS_SCALE_SPREAD`] of each other; otherwise they are kept and fused one by one
/// (a UWB variance of 1e-15 beside a GNSS one of 1 m^2 would lose the GNSS information).
#[inline(always)]
pub(in crate::eval) fn compress_rows(rows: &[Row], members: usize, out: &mut Vec<Row>) -> bool {
    let npos = 2 * members;
    if rows.len() <= npos {
        return false;
    }
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), (h, var)| {
            let scale = h.iter().map(|&(_, v)| v * v).sum::<f64>() / var;
            (lo.min(scale), hi.max(scale))
        });
    if hi.is_nan() || hi > COMPRESS_SCALE_SPREAD * lo {
        return false;
    }
    // Position state of filter state index s: 6 u + 0 -> 2 u, 6 u + 3 -> 2 u + 1.
    let slot = |state: usize| 2 * (state / 6) + usize::from(state % 6 == 3);
    let mut j = vec![0.0f64; npos * npos];
    for (h, var) in rows.iter() {
        for &(a, va) in h {
            for &(b, vb) in h {
                j[slot(a) * npos + slot(b)] += va * vb / var;
            }
        }
    }
    let state = |i: usize| 6 * (i / 2) + 3 * (i % 2);
    if j.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let floor = COMPRESS_PIVOT_FLOOR * (0..npos).fold(0.0f64, |m, i| m.max(j[i * npos + i]));
    let mut open: Vec<usize> = (0..npos).collect();
    let mut column = vec![0.0f64; npos];
    let mut n = 0;
    while let Some((at, &q)) = open
        .iter()
        .enumerate()
        .max_by(|x, y| j[x.1 * npos + x.1].total_cmp(&j[y.1 * npos + y.1]))
    {
        let pivot = j[q * npos + q];
        if pivot <= floor {
            break;
        }
        open.swap_remove(at);
        let root = pivot.sqrt();
        column[q] = root;
        for &i in &open {
            column[i] = j[i * npos + q] / root;
        }
        // The Schur complement of q on the open indices.
        for &a in &open {
            for &b in &open {
                j[a * npos + b] -= column[a] * column[b];
            }
        }
        let (h, var) = reused(out, n);
        h.clear();
        h.extend(
            std::iter::once(q)
                .chain(open.iter().copied())
                .filter(|&i| column[i] != 0.0)
                .map(|i| (state(i), column[i])),
        );
        h.sort_unstable_by_key(|&(s, _)| s);
        *var = 1.0;
        n += 1;
    }
    out.truncate(n);
    true
}

#[cfg(test)]
mod tests;
