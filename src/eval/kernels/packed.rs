//! Operations on a symmetric P stored in its upper triangle (row-major, dim x dim; the lower
//! triangle is not read until [`mirror_upper`] copies the upper one onto it): the propagation
//! F P F^T + Q, the scalar measurement update in its short and Joseph forms, and the few
//! reductions that pick between them.

use super::JOSEPH_SCALAR_SPREAD;
use super::Row;
use crate::eval::worst;

/// P <- F P F^T + Q on the upper triangle of the symmetric P, with F and Q acting on each
/// 3-state axis block: every 3x3 block B_IJ (I <= J) becomes F B_IJ F^T (+ Q when I = J).
/// Off the diagonal, T = F B runs along the block row's three rows (contiguous) and then
/// T F^T along each row; every entry sees the same operations as in a block-by-block product.
#[inline(always)]
pub(in crate::eval) fn propagate_upper(
    p: &mut [f64],
    dim: usize,
    f: &[[f64; 3]; 3],
    q: &[[f64; 3]; 3],
) {
    let (a, b, c) = (f[0][1], f[0][2], f[1][2]);
    for bi in 0..dim / 3 {
        let i0 = 3 * bi;
        // The diagonal block, its lower part read from the upper one.
        let mut blk = [[0.0; 3]; 3];
        for (r, row) in blk.iter_mut().enumerate() {
            for (cc, x) in row.iter_mut().enumerate() {
                let (i, j) = (i0 + r.min(cc), i0 + r.max(cc));
                *x = p[i * dim + j];
            }
        }
        let [r0, r1, r2] = &mut blk;
        for ((x0, x1), x2) in r0.iter_mut().zip(r1.iter_mut()).zip(r2.iter()) {
            *x0 += a * *x1 + b * x2;
            *x1 += c * x2;
        }
        for row in &mut blk {
            row[0] += a * row[1] + b * row[2];
            row[1] += c * row[2];
        }
        for (r, row) in blk.iter().enumerate() {
            for (cc, x) in row.iter().enumerate().skip(r) {
                p[(i0 + r) * dim + i0 + cc] = x + q[r][cc];
            }
        }
        // The blocks right of it: T = F B, then T F^T.
        let from = i0 + 3;
        if from >= dim {
            continue;
        }
        let (upper, lower) = p.split_at_mut((i0 + 1) * dim);
        let (row1, row2) = lower.split_at_mut(dim);
        let x0s = &mut upper[i0 * dim + from..];
        for ((x0, x1), x2) in x0s.iter_mut().zip(&mut row1[from..]).zip(&row2[from..dim]) {
            *x0 += a * *x1 + b * x2;
            *x1 += c * x2;
        }
        for i in i0..i0 + 3 {
            for t in p[i * dim + from..(i + 1) * dim].chunks_exact_mut(3) {
                t[0] += a * t[1] + b * t[2];
                t[1] += c * t[2];
            }
        }
    }
}

/// Fuses one scalar measurement row h (sparse) with noise `var`: P <- P - P h h^T P / s,
/// reading and writing only the upper triangle of the symmetric P (see [`mirror_upper`]).
#[inline(always)]
pub(in crate::eval) fn scalar_update_upper(
    p: &mut [f64],
    dim: usize,
    h: &[(usize, f64)],
    var: f64,
    ph: &mut [f64],
) {
    if h.is_empty() {
        return;
    }
    gather_upper(p, dim, h, ph);
    let hph: f64 = h.iter().map(|&(c, v)| ph[c] * v).sum();
    let s = hph + var;
    if s <= 0.0 || !s.is_finite() {
        return;
    }
    if hph > JOSEPH_SCALAR_SPREAD * var {
        joseph_scalar_upper(p, dim, h, var, ph, s);
        return;
    }
    for r in 0..dim {
        let pr = ph[r] / s;
        if pr == 0.0 {
            continue;
        }
        let row = &mut p[r * dim + r..(r + 1) * dim];
        for (x, &pc) in row.iter_mut().zip(&ph[r..]) {
            *x -= pr * pc;
        }
    }
}

/// ph = P h for the symmetric P stored in its upper triangle: column c read as rows r < c
/// from column c, rows r >= c from row c. Each entry of ph adds its terms in the order of h,
/// the same bits as a loop over h's entries one at a time.
#[inline(always)]
fn gather_upper(p: &[f64], dim: usize, h: &[(usize, f64)], ph: &mut [f64]) {
    // The entries go in groups of four: above the group's smallest column, the four terms of
    // a row are added in one pass over the rows, reading each row once.
    ph.fill(0.0);
    for group in h.chunks(4) {
        let from = match *group {
            [(c0, v0), (c1, v1), (c2, v2), (c3, v3)] => {
                let top = c0.min(c1).min(c2).min(c3);
                for (out, row) in ph[..top].iter_mut().zip(p.chunks_exact(dim)) {
                    *out = *out + row[c0] * v0 + row[c1] * v1 + row[c2] * v2 + row[c3] * v3;
                }
                top
            }
            _ => 0,
        };
        for &(c, v) in group {
            for (r, out) in ph.iter_mut().enumerate().take(c).skip(from) {
                *out += p[r * dim + c] * v;
            }
            for (out, x) in ph[c..].iter_mut().zip(&p[c * dim + c..(c + 1) * dim]) {
                *out += x * v;
            }
        }
    }
}

/// The scalar update of [`scalar_update_upper`] in the Joseph form
/// `(I - k h^T) P (I - k h^T)^T + var k k^T`, k = P h / s, on the upper triangle; `ph` holds P h.
/// Used when the prior variance along h exceeds `var` by more than [`JOSEPH_SCALAR_SPREAD`]: the
/// short form `P - P h h^T P / s` then computes the posterior variance along h, about `var`, as
/// the difference of two numbers near h^T P h, and loses it (to 0 or a negative number) when the
/// spread approaches 1 / epsilon. Here the rounding errors of `B = P - P h k^T` along h are
/// removed again by the second factor (first-order insensitivity), and `var k k^T` carries the
/// posterior along h.
#[inline(always)]
fn joseph_scalar_upper(
    p: &mut [f64],
    dim: usize,
    h: &[(usize, f64)],
    var: f64,
    ph: &[f64],
    s: f64,
) {
    let k: Vec<f64> = ph.iter().map(|x| x / s).collect();
    // c = h^T B, B_cj = P_cj - ph_c k_j, with P_cj read from the upper triangle.
    let upper = |p: &[f64], i: usize, j: usize| {
        if i <= j {
            p[i * dim + j]
        } else {
            p[j * dim + i]
        }
    };
    let c: Vec<f64> = (0..dim)
        .map(|j| {
            h.iter()
                .map(|&(r, v)| v * (upper(p, r, j) - ph[r] * k[j]))
                .sum()
        })
        .collect();
    for i in 0..dim {
        for j in i..dim {
            let b = p[i * dim + j] - ph[i] * k[j];
            p[i * dim + j] = b - k[i] * c[j] + var * k[i] * k[j];
        }
    }
}

/// The largest diagonal entry of P (NaN when one is NaN).
#[inline(always)]
pub(in crate::eval) fn max_diagonal(p: &[f64], dim: usize) -> f64 {
    (0..dim).fold(0.0f64, |m, i| worst(m, p[i * dim + i]))
}

/// The largest h^T P h / var over `rows` (P symmetric, read from its upper triangle): how many
/// times the prior along a measured direction exceeds the measurement's variance.
#[inline(always)]
pub(in crate::eval) fn prior_spread(p: &[f64], dim: usize, rows: &[Row]) -> f64 {
    rows.iter().fold(0.0f64, |m, (h, var)| {
        let mut x = 0.0;
        for &(a, va) in h {
            for &(b, vb) in h {
                x += va * vb * p[a.min(b) * dim + a.max(b)];
            }
        }
        worst(m, x / var)
    })
}

/// Copies the upper triangle of P onto the lower one.
#[inline(always)]
pub(in crate::eval) fn mirror_upper(p: &mut [f64], dim: usize) {
    for r in 1..dim {
        for c in 0..r {
            p[r * dim + c] = p[c * dim + r];
        }
    }
}

#[cfg(test)]
mod tests;
