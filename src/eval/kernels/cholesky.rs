//! The Cholesky factor of a symmetric positive definite S and the solves with it, each sum
//! in the order of the row-by-row recurrence; and the solve with the pseudo-inverse for an S
//! that rounding left not positive definite.

/// X = S^+ B for a symmetric m x m S (row-major) and B given as m rows of length `width`, with
/// the pseudo-inverse of [`crate::eval::pseudo_inverse`].
#[inline(always)]
pub(in crate::eval) fn pseudo_solve(
    s: &[f64],
    m: usize,
    b: &[f64],
    width: usize,
    x: &mut Vec<f64>,
) {
    let inv = crate::eval::pseudo_inverse(&nalgebra::DMatrix::from_row_slice(m, m, s));
    x.clear();
    x.resize(m * width, 0.0);
    for q in 0..m {
        for t in 0..m {
            let f = inv[(q, t)];
            if f != 0.0 {
                for (xi, bi) in x[q * width..(q + 1) * width]
                    .iter_mut()
                    .zip(&b[t * width..(t + 1) * width])
                {
                    *xi += f * bi;
                }
            }
        }
    }
}

/// The Cholesky factor L (row-major, lower) of a symmetric positive definite S (m x m,
/// row-major). Returns the squared spread of its pivots (max L_ii / min L_ii)^2, a cheap lower
/// estimate of S's condition number, or `None` when S is not positive definite.
///
/// Column by column: L_jj from row j, then L_ij = (S_ij - sum_k<j L_ik L_jk) / L_jj for the
/// rows below, four rows at a time (four independent sums, each in the order k = 0..j, so the
/// same bits as the row-by-row recurrence).
#[inline(always)]
pub(in crate::eval) fn cholesky(s: &[f64], m: usize, l: &mut Vec<f64>) -> Option<f64> {
    l.clear();
    l.resize(m * m, 0.0);
    for j in 0..m {
        let mut v = s[j * m + j];
        for k in 0..j {
            v -= l[j * m + k] * l[j * m + k];
        }
        if v.is_nan() || v <= 0.0 || v.is_infinite() {
            return None;
        }
        let d = v.sqrt();
        l[j * m + j] = d;
        let mut i = j + 1;
        while i + 4 <= m {
            let mut v = [0, 1, 2, 3].map(|t| s[(i + t) * m + j]);
            for k in 0..j {
                let b = l[j * m + k];
                for (t, x) in v.iter_mut().enumerate() {
                    *x -= l[(i + t) * m + k] * b;
                }
            }
            for (t, x) in v.iter().enumerate() {
                l[(i + t) * m + j] = x / d;
            }
            i += 4;
        }
        for i in i..m {
            let mut v = s[i * m + j];
            for k in 0..j {
                v -= l[i * m + k] * l[j * m + k];
            }
            l[i * m + j] = v / d;
        }
    }
    let (lo, hi) = (0..m).fold((f64::INFINITY, 0.0f64), |(lo, hi), i| {
        (lo.min(l[i * m + i]), hi.max(l[i * m + i]))
    });
    Some((hi / lo).powi(2))
}

/// X <- L^-1 X for the Cholesky factor L (m x m) and X given as m rows of length `width`.
#[inline(always)]
pub(in crate::eval) fn forward_substitute(l: &[f64], m: usize, x: &mut [f64], width: usize) {
    for i in 0..m {
        for k in 0..i {
            let f = l[i * m + k];
            if f != 0.0 {
                let (done, rest) = x.split_at_mut(i * width);
                for (xi, xk) in rest[..width]
                    .iter_mut()
                    .zip(&done[k * width..(k + 1) * width])
                {
                    *xi -= f * xk;
                }
            }
        }
        let d = l[i * m + i];
        for xi in &mut x[i * width..(i + 1) * width] {
            *xi /= d;
        }
    }
}

/// X <- L^-T X (see [`forward_substitute`]).
#[inline(always)]
pub(in crate::eval) fn back_substitute(l: &[f64], m: usize, x: &mut [f64], width: usize) {
    for i in (0..m).rev() {
        for k in i + 1..m {
            let f = l[k * m + i];
            if f != 0.0 {
                let (head, tail) = x.split_at_mut(k * width);
                for (xi, xk) in head[i * width..(i + 1) * width]
                    .iter_mut()
                    .zip(&tail[..width])
                {
                    *xi -= f * xk;
                }
            }
        }
        let d = l[i * m + i];
        for xi in &mut x[i * width..(i + 1) * width] {
            *xi /= d;
        }
    }
}

#[cfg(test)]
mod tests;
