//! The linear-algebra kernels of the evaluator's analysis, one file per kernel:
//! - [`packed`]: operations on a symmetric P stored in its upper triangle (propagation, the
//!   scalar update in both forms, mirroring);
//! - [`cholesky`]: the Cholesky factor of S and the solves with it (and the pseudo-inverse
//!   solve when S is not positive definite through rounding);
//! - [`compress`]: a local update's rows compressed to at most two per member;
//! - [`batch`]: every row of an epoch fused at once.
//!
//! Every kernel adds each sum's terms in the order of the plain formula it stands for, so a
//! vectorised loop gives the bits of one entry at a time; each file's tests check that bit for
//! bit. A new kernel gets its own file here, with such a test against a plain computation.
//! The kernels are `#[inline(always)]`: the analysis calls them from its AVX2 twin, and a call
//! that is not inlined would run the portable code there.

pub(super) mod batch;
pub(super) mod cholesky;
pub(super) mod compress;
pub(super) mod packed;

/// Cholesky pivot spread of S above which the interaction update uses the Joseph form (and the
/// batch update declines).
pub(super) const JOSEPH_PIVOT_SPREAD: f64 = 1e4;
/// Spread h^T P h / var above which a scalar local update uses the Joseph form (short form's
/// relative error along h: about epsilon times the spread).
pub(super) const JOSEPH_SCALAR_SPREAD: f64 = 1e6;

/// The neutral element `Iterator::sum` starts an f64 sum from (negative zero, so that a sum of
/// negative zeros stays one); the row-wise sums start there too and give the same bits.
pub(super) const SUM_START: f64 = -0.0;

/// One scalar measurement row: sparse Jacobian entries (filter state index, value) and the
/// noise variance.
pub(super) type Row = (Vec<(usize, f64)>, f64);

/// Element `n` of `buffer` (a new default one when `n` is its length), for rewriting it in
/// place: its allocations are reused from epoch to epoch.
#[inline(always)]
pub(super) fn reused<T: Default>(buffer: &mut Vec<T>, n: usize) -> &mut T {
    if n == buffer.len() {
        buffer.push(T::default());
    }
    &mut buffer[n]
}

/// The bit patterns of `x`, for tests that compare numbers bit for bit (NaN included).
#[cfg(test)]
pub(super) fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}
