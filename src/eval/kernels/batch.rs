//! The batch form of a filter's local update: every scalar row of an epoch fused at once,
//! `P <- P - W^T W` with `W = L^-1 H P` and `L L^T = S = H P H^T + R`, on the upper triangle
//! of the symmetric P. The same posterior as the rows one by one (their information adds),
//! with P read and written once instead of once per row.
//!
//! The rows read only the few states in `C` (the members' positions), so `H P = H_C P_C` with
//! `P_C` the rows of P at C: S needs only `P_CC`, `U = L^-1 H_C` is small, and the two large
//! products `W = U P_C` and `W^T W` run in tiles of 3 x 8 entries whose sums stay in registers
//! ([`product_tile`]).
//!
//! The short form loses accuracy when a row's prior variance is far above its noise or when S
//! is ill-conditioned; [`batch_update_upper`] then declines and the caller fuses the rows one
//! by one (docs/model.md#batch-local-update). The result differs from the row-by-row one by
//! rounding only.

use super::cholesky::{cholesky, forward_substitute};
use super::{JOSEPH_PIVOT_SPREAD, JOSEPH_SCALAR_SPREAD, Row, SUM_START};

/// Buffers reused across epochs by [`batch_update_upper`].
#[derive(Debug, Default)]
pub(in crate::eval) struct BatchScratch {
    /// Whether the CPU has AVX2 and the evaluator may use it.
    avx2: bool,
    /// Per state index, its place in `cols` (usize::MAX when no row reads it).
    slot: Vec<usize>,
    /// C: the distinct state indices the rows read.
    cols: Vec<usize>,
    /// P_C: the rows of P at C, whole (both triangles), [`padded`]`(dim)` wide.
    full: Vec<f64>,
    /// P_CC (|C| x |C|).
    pcc: Vec<f64>,
    /// H_C (m x |C|), then U = L^-1 H_C; H_C^T.
    hc: Vec<f64>,
    hct: Vec<f64>,
    /// U^T (|C| x [`padded`]`(m)`).
    ut: Vec<f64>,
    /// H_C P_CC (m x |C|).
    t: Vec<f64>,
    /// S (m x m) and its Cholesky factor.
    s: Vec<f64>,
    chol: Vec<f64>,
    /// W (m x [`padded`]`(dim)`).
    w: Vec<f64>,
}

impl BatchScratch {
    /// Empty buffers; `avx2` only when the CPU running this has AVX2.
    pub(in crate::eval) fn new(avx2: bool) -> Self {
        Self {
            avx2,
            ..Self::default()
        }
    }
}

/// Width of a row that [`product_tile`] reads 8 columns of from any multiple of 4 below `n`:
/// n rounded up to a multiple of 4, plus 4 (the extra columns are zero).
#[inline(always)]
fn padded(n: usize) -> usize {
    n.div_ceil(4) * 4 + 4
}

/// Fuses all `rows` into P (upper triangle) at once and returns true, or leaves P untouched
/// and returns false when the batch short form would not be accurate to rounding: a row whose
/// prior `h^T P h` exceeds its variance more than [`JOSEPH_SCALAR_SPREAD`] times (where the
/// scalar update switches to the Joseph form), an S whose Cholesky pivots spread more than
/// [`JOSEPH_PIVOT_SPREAD`] (where the interaction update does), or an S that is not a
/// positive definite number.
#[inline(always)]
pub(in crate::eval) fn batch_update_upper(
    p: &mut [f64],
    dim: usize,
    rows: &[Row],
    w: &mut BatchScratch,
) -> bool {
    gather_read_states(p, dim, rows, w);
    if !factor_innovation(dim, rows, w) {
        return false;
    }
    gain_rows(dim, rows.len(), w);
    subtract_gram(p, dim, rows.len(), w);
    true
}

/// C (the distinct states the rows read, in the order first read), P_C and H_C into `w`.
#[inline(always)]
fn gather_read_states(p: &[f64], dim: usize, rows: &[Row], w: &mut BatchScratch) {
    let m = rows.len();
    w.slot.clear();
    w.slot.resize(dim, usize::MAX);
    w.cols.clear();
    for &(c, _) in rows.iter().flat_map(|(h, _)| h) {
        if w.slot[c] == usize::MAX {
            w.slot[c] = w.cols.len();
            w.cols.push(c);
        }
    }
    let nc = w.cols.len();
    let stride = padded(dim);
    // P_C: row c of the symmetric P is column c above the diagonal, row c from it.
    w.full.clear();
    w.full.resize(nc * stride, 0.0);
    for (&c, out) in w.cols.iter().zip(w.full.chunks_exact_mut(stride)) {
        for (i, o) in out.iter_mut().enumerate().take(c) {
            *o = p[i * dim + c];
        }
        out[c..dim].copy_from_slice(&p[c * dim + c..(c + 1) * dim]);
    }
    // H_C, entries of a row at the same state added in its order.
    w.hc.clear();
    w.hc.resize(m * nc, 0.0);
    for ((h, _), out) in rows.iter().zip(w.hc.chunks_exact_mut(nc)) {
        for &(c, v) in h {
            out[w.slot[c]] += v;
        }
    }
}

/// S = H_C P_CC H_C^T + R and its Cholesky factor into `w`, or false when the batch must
/// decline (a prior too far above its noise, an S that is not a number, or pivots spread
/// too far).
#[inline(always)]
fn factor_innovation(dim: usize, rows: &[Row], w: &mut BatchScratch) -> bool {
    let (m, nc, stride) = (rows.len(), w.cols.len(), padded(dim));
    // P_CC, H_C^T; T = H_C P_CC, then S = T H_C^T + R, each row a combination of rows (in
    // the order of k).
    w.pcc.clear();
    for prow in w.full.chunks_exact(stride) {
        w.pcc.extend(w.cols.iter().map(|&c| prow[c]));
    }
    transpose(&w.hc, nc, &mut w.hct, m);
    w.t.clear();
    w.t.resize(m * nc, SUM_START);
    for (hq, tq) in w.hc.chunks_exact(nc).zip(w.t.chunks_exact_mut(nc)) {
        for (&a, pk) in hq.iter().zip(w.pcc.chunks_exact(nc)) {
            if a != 0.0 {
                for (x, &y) in tq.iter_mut().zip(pk) {
                    *x += a * y;
                }
            }
        }
    }
    w.s.clear();
    w.s.resize(m * m, SUM_START);
    for (tq, sq) in w.t.chunks_exact(nc).zip(w.s.chunks_exact_mut(m)) {
        for (&a, hk) in tq.iter().zip(w.hct.chunks_exact(m)) {
            for (x, &y) in sq.iter_mut().zip(hk) {
                *x += a * y;
            }
        }
    }
    for (q, (_, var)) in rows.iter().enumerate() {
        let prior = w.s[q * m + q];
        // A NaN prior fails this too.
        if prior.is_nan() || prior > JOSEPH_SCALAR_SPREAD * var {
            return false;
        }
        w.s[q * m + q] = prior + var;
    }
    if w.s.iter().any(|x| !x.is_finite()) {
        return false;
    }
    matches!(cholesky(&w.s, m, &mut w.chol), Some(spread) if spread < JOSEPH_PIVOT_SPREAD)
}

/// W = U P_C with U = L^-1 H_C into `w.w`: entry (q, j) sums U_qk P_kj over k in order.
#[inline(always)]
fn gain_rows(dim: usize, m: usize, w: &mut BatchScratch) {
    let nc = w.cols.len();
    let (stride, mstride) = (padded(dim), padded(m));
    // U = L^-1 H_C, stored transposed for the product W = U P_C.
    forward_substitute(&w.chol, m, &mut w.hc, nc);
    transpose(&w.hc, nc, &mut w.ut, mstride);
    w.w.clear();
    w.w.resize(m * stride, 0.0);
    for q0 in (0..m).step_by(3) {
        for j0 in (0..dim).step_by(8) {
            let tile = product_tile(&w.ut, mstride, q0, &w.full, stride, j0, nc, w.avx2);
            for (t, sums) in tile.iter().enumerate().take(m - q0) {
                let row = (q0 + t) * stride + j0;
                let end = (dim - j0).min(8);
                w.w[row..row + end].copy_from_slice(&sums[..end]);
            }
        }
    }
}

/// P <- P - W^T W on the upper triangle: tiles of 3 rows from each multiple of 3, 8 columns
/// from the multiple of 4 at or below the diagonal.
#[inline(always)]
fn subtract_gram(p: &mut [f64], dim: usize, m: usize, w: &BatchScratch) {
    let stride = padded(dim);
    for i0 in (0..dim).step_by(3) {
        for j0 in (i0 / 4 * 4..dim).step_by(8) {
            let tile = product_tile(&w.w, stride, i0, &w.w, stride, j0, m, w.avx2);
            for (t, sums) in tile.iter().enumerate() {
                let i = i0 + t;
                let from = i.max(j0);
                let end = dim.min(j0 + 8);
                for (x, s) in p[i * dim + from..i * dim + end]
                    .iter_mut()
                    .zip(&sums[from - j0..])
                {
                    *x -= s;
                }
            }
        }
    }
}

/// least X's number of rows; the columns beyond it zero).
#[inline(always)]
fn transpose(x: &[f64], width: usize, out: &mut Vec<f64>, out_width: usize) {
    out.clear();
    out.resize(width * out_width, 0.0);
    for (q, row) in x.chunks_exact(width).enumerate() {
        for (k, &v) in row.iter().enumerate() {
            out[k * out_width + q] = v;
        }
    }
}

/// The 3 x 8 tile of A^T B at rows i0.. of A^T and columns j0.. of B: entry (t, u) is the sum
/// over r < `count`, in order and from [`SUM_START`], of `a[r * sa + i0 + t] * b[r * sb + j0 +
/// u]`. Rows of A must hold i0 + 3 entries and rows of B j0 + 8. With `avx2` (which the CPU
/// must have) the sums are kept in six 4-wide registers: the same multiplications and
/// additions in the same order, so the same bits.
#[allow(clippy::too_many_arguments)] // two strided matrices and the tile's place in each
#[inline(always)]
fn product_tile(
    a: &[f64],
    sa: usize,
    i0: usize,
    b: &[f64],
    sb: usize,
    j0: usize,
    count: usize,
    avx2: bool,
) -> [[f64; 8]; 3] {
    let (a, b) = (&a[..count * sa], &b[..count * sb]);
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is only true when the CPU running this has AVX2 (the evaluator's
        // flag, set from `is_x86_feature_detected!`).
        return unsafe { product_tile_avx2(a, sa, i0, b, sb, j0) };
    }
    let mut acc = [[SUM_START; 8]; 3];
    for (ra, rb) in a.chunks_exact(sa).zip(b.chunks_exact(sb)) {
        let y = &rb[j0..j0 + 8];
        for (sums, &x) in acc.iter_mut().zip(&ra[i0..i0 + 3]) {
            for (s, &y) in sums.iter_mut().zip(y) {
                *s += x * y;
            }
        }
    }
    acc
}

/// [`product_tile`] in AVX2 registers, over all rows of `a` and `b`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn product_tile_avx2(
    a: &[f64],
    sa: usize,
    i0: usize,
    b: &[f64],
    sb: usize,
    j0: usize,
) -> [[f64; 8]; 3] {
    use std::arch::x86_64::{__m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd};
    use std::arch::x86_64::{_mm256_set1_pd, _mm256_storeu_pd};
    let start = _mm256_set1_pd(SUM_START);
    let mut acc: [[__m256d; 2]; 3] = [[start; 2]; 3];
    for (ra, rb) in a.chunks_exact(sa).zip(b.chunks_exact(sb)) {
        let y = &rb[j0..j0 + 8];
        // SAFETY: `y` has eight entries, read as two groups of four.
        let (y0, y1) = unsafe {
            (
                _mm256_loadu_pd(y.as_ptr()),
                _mm256_loadu_pd(y[4..].as_ptr()),
            )
        };
        for (sums, &x) in acc.iter_mut().zip(&ra[i0..i0 + 3]) {
            let x = _mm256_set1_pd(x);
            sums[0] = _mm256_add_pd(sums[0], _mm256_mul_pd(x, y0));
            sums[1] = _mm256_add_pd(sums[1], _mm256_mul_pd(x, y1));
        }
    }
    let mut out = [[0.0; 8]; 3];
    for (o, sums) in out.iter_mut().zip(&acc) {
        // SAFETY: `o` has eight entries, written as two groups of four.
        unsafe {
            _mm256_storeu_pd(o.as_mut_ptr(), sums[0]);
            _mm256_storeu_pd(o[4..].as_mut_ptr(), sums[1]);
        }
    }
    out
}

#[cfg(test)]
mod tests;
