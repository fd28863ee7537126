//! The plain covariance analysis of docs/spec.md §4: dense matrices, stacked updates, every
//! epoch. It is the yardstick the evaluator ([`super::evaluator`]) is tested against, and
//! gives the per-epoch covariances that the Monte Carlo validation compares with.

use super::dynamics::{jacobian, process_noise, transition};
use super::structure::{BaselineStructure, Filter, bit};
use crate::model::Scenario;
use nalgebra::{DMatrix, Matrix6};

/// The 6x6 covariance block of every UAV at every epoch: `blocks[k - 1][i]` for k = 1..=K.
pub fn covariance_history(scenario: &Scenario, st: &BaselineStructure) -> Vec<Vec<Matrix6<f64>>> {
    let n = scenario.n();
    let order: Vec<Vec<usize>> = st.filters.iter().map(Filter::members).collect();
    let mut history = Vec::with_capacity(scenario.dynamics.horizon_steps);
    for_each_local_posterior(scenario, st, &order, usize::MAX, |epoch, local| {
        // 3. Interaction updates from the other filters' local posteriors.
        let mut full = local.to_vec();
        for (fi, filter) in st.filters.iter().enumerate() {
            if let Some(p) = interaction_update(n, fi, filter, st, epoch, &order, local) {
                full[fi] = p;
            }
        }
        history.push(
            (0..n)
                .map(|i| {
                    let fi = st.host_filter[i];
                    let s = slot(&order[fi], i);
                    full[fi].fixed_view::<6, 6>(6 * s, 6 * s).into_owned()
                })
                .collect(),
        );
    });
    history
}

/// The position block `[[xx, xy], [xy, yy]]` of every UAV in its filter's local posterior
/// (steps 1-2 of docs/spec.md §4: what the filter propagates, before its interaction update)
/// at every epoch: `blocks[k - 1][i]` for k = 1..=last.
pub fn local_position_history(
    scenario: &Scenario,
    st: &BaselineStructure,
    last: usize,
) -> Vec<Vec<[[f64; 2]; 2]>> {
    let order: Vec<Vec<usize>> = st.filters.iter().map(Filter::members).collect();
    let mut history = Vec::with_capacity(last);
    for_each_local_posterior(scenario, st, &order, last, |_, local| {
        history.push(
            (0..scenario.n())
                .map(|i| {
                    let fi = st.host_filter[i];
                    let o = 6 * slot(&order[fi], i);
                    let p = &local[fi];
                    [
                        [p[(o, o)], p[(o, o + 3)]],
                        [p[(o + 3, o)], p[(o + 3, o + 3)]],
                    ]
                })
                .collect(),
        );
    });
    history
}

/// Steps 1-2 of docs/spec.md §4 (propagate, then fuse the local measurements, filter by
/// filter) for epochs 1..=last of the horizon; `visit` sees each epoch's geometry and every
/// filter's local posterior.
fn for_each_local_posterior(
    scenario: &Scenario,
    st: &BaselineStructure,
    order: &[Vec<usize>],
    last: usize,
    mut visit: impl FnMut(&Epoch, &[DMatrix<f64>]),
) {
    let dyn_ = &scenario.dynamics;
    let f3 = transition(dyn_.dt);
    let q3 = process_noise(dyn_.dt, dyn_.accel_noise);
    let flight = scenario.nominal_flight();
    let mut local: Vec<DMatrix<f64>> = order
        .iter()
        .map(|m| initial_covariance(scenario, m))
        .collect();
    for (k, pos) in flight.positions.iter().enumerate().skip(1).take(last) {
        let headings = flight.headings.get(k).map_or(&[][..], Vec::as_slice);
        let epoch = Epoch { pos, headings };
        for (fi, filter) in st.filters.iter().enumerate() {
            let prior = propagate(&local[fi], &f3, &q3);
            local[fi] = local_update(prior, filter, st, &epoch, &order[fi]);
        }
        visit(&epoch, &local);
    }
}

/// The nominal geometry of one epoch: every UAV's position and bearing frame (the frames are
/// empty when no field of view reads them).
struct Epoch<'a> {
    pos: &'a [[f64; 2]],
    headings: &'a [f64],
}

/// The initial covariance of a filter with `members`: each one's initial variance on its six
/// states.
fn initial_covariance(scenario: &Scenario, members: &[usize]) -> DMatrix<f64> {
    let mut p = DMatrix::zeros(6 * members.len(), 6 * members.len());
    for (s, &i) in members.iter().enumerate() {
        for d in 0..6 {
            p[(6 * s + d, 6 * s + d)] = scenario.agents[i].initial_variance;
        }
    }
    p
}

/// Phi P Phi^T + Q with F and Q on every 3-state axis block.
fn propagate(p: &DMatrix<f64>, f3: &[[f64; 3]; 3], q3: &[[f64; 3]; 3]) -> DMatrix<f64> {
    let dim = p.nrows();
    let mut phi = DMatrix::zeros(dim, dim);
    let mut q = DMatrix::zeros(dim, dim);
    for blk in 0..dim / 3 {
        for r in 0..3 {
            for c in 0..3 {
                phi[(3 * blk + r, 3 * blk + c)] = f3[r][c];
                q[(3 * blk + r, 3 * blk + c)] = q3[r][c];
            }
        }
    }
    &phi * p * phi.transpose() + q
}

/// A filter's local measurements fused into its `prior`: stacked when S is well conditioned,
/// else one row at a time.
fn local_update(
    prior: DMatrix<f64>,
    filter: &Filter,
    st: &BaselineStructure,
    epoch: &Epoch,
    members: &[usize],
) -> DMatrix<f64> {
    let (h, r) = stack(&filter.local, st, epoch, members, &[]);
    if h.nrows() == 0 {
        prior
    } else if well_conditioned(&h, &prior, &r) {
        joseph_update(&prior, &h, &r)
    } else {
        // The rows' noises are independent: fusing them one at a time is the same
        // update, and keeps each S a well-defined scalar (docs/model.md#precision).
        (0..h.nrows()).fold(prior, |p, row| {
            let hr = h.rows(row, 1).into_owned();
            let rr = r.view((row, row), (1, 1)).into_owned();
            joseph_update(&p, &hr, &rr)
        })
    }
}

/// Filter `fi`'s interaction update from the local posteriors of every filter (`local`), or
/// `None` when it has no interaction row.
fn interaction_update(
    n: usize,
    fi: usize,
    filter: &Filter,
    st: &BaselineStructure,
    epoch: &Epoch,
    order: &[Vec<usize>],
    local: &[DMatrix<f64>],
) -> Option<DMatrix<f64>> {
    if filter.interaction.is_empty() {
        return None;
    }
    let foreign: Vec<usize> = (0..n).filter(|&u| filter.foreign & bit(u) != 0).collect();
    let (h_all, r) = stack(&filter.interaction, st, epoch, &order[fi], &foreign);
    if h_all.nrows() == 0 {
        return None;
    }
    let own_dim = 6 * order[fi].len();
    let h_own = h_all.columns(0, own_dim).into_owned();
    let h_for = h_all.columns(own_dim, 6 * foreign.len()).into_owned();
    let mut p_for = DMatrix::zeros(6 * foreign.len(), 6 * foreign.len());
    for (a, &u) in foreign.iter().enumerate() {
        for (b, &v) in foreign.iter().enumerate() {
            let (gu, gv) = (st.host_filter[u], st.host_filter[v]);
            if gu != gv {
                continue;
            }
            let su = slot(&order[gu], u);
            let sv = slot(&order[gv], v);
            let blk = local[gu].view((6 * su, 6 * sv), (6, 6));
            p_for.view_mut((6 * a, 6 * b), (6, 6)).copy_from(&blk);
        }
    }
    let noise = &h_for * &p_for * h_for.transpose() + r;
    Some(joseph_update(&local[fi], &h_own, &noise))
}

fn slot(members: &[usize], uav: usize) -> usize {
    members.iter().position(|&m| m == uav).unwrap_or(0)
}

/// The update P+ = P - P H^T S^-1 H P with S = H P H^T + N, computed in the Joseph form
/// `(I - K H) P (I - K H)^T + K N K^T`, K = P H^T S^-1, with K from a Cholesky solve (no
/// explicit inverse), symmetrised. Both are for precision (docs/model.md#precision): the
/// Joseph form is first-order insensitive to errors in K and keeps the variance along a
/// measured direction when the prior exceeds the measurement variance by more than float64
/// resolves (the short form then gives 0 or a negative number). NaN when S is not a number.
fn joseph_update(p: &DMatrix<f64>, h: &DMatrix<f64>, noise: &DMatrix<f64>) -> DMatrix<f64> {
    let dim = p.nrows();
    let hp = h * p;
    let s = &hp * h.transpose() + noise;
    let Some(kt) = solve(&s, &hp) else {
        return DMatrix::from_element(dim, dim, f64::NAN);
    };
    let gain = kt.transpose();
    let ikh = DMatrix::identity(dim, dim) - &gain * h;
    let post = &ikh * p * ikh.transpose() + &gain * noise * &kt;
    (&post + post.transpose()) * 0.5
}

/// Whether S = H P H^T + R of a stacked local update is well enough conditioned for one
/// stacked solve: the squared spread of its Cholesky pivots (a lower estimate of its condition
/// number) below [`STACKED_CONDITION`].
fn well_conditioned(h: &DMatrix<f64>, p: &DMatrix<f64>, r: &DMatrix<f64>) -> bool {
    let s = h * p * h.transpose() + r;
    let Some(c) = s.cholesky() else {
        return false;
    };
    let l = c.l();
    let pivots = (0..l.nrows()).map(|i| l[(i, i)]);
    let (lo, hi) = pivots.fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    (hi / lo).powi(2) < STACKED_CONDITION
}

/// Condition of S above which the local update fuses its rows one at a time.
const STACKED_CONDITION: f64 = 1e8;

/// S^-1 B by a Cholesky solve (with the pseudo-inverse of [`super::pseudo_inverse`] when
/// rounding left S not positive definite); `None` when S is not a number (the caller then
/// gives NaN).
fn solve(s: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if s.iter().any(|x| !x.is_finite()) {
        return None;
    }
    match s.clone().cholesky() {
        Some(c) => Some(c.solve(b)),
        None => Some(super::pseudo_inverse(s) * b),
    }
}

/// Stacks the Jacobian rows of measurements `idx` over the states of `own` then `foreign`.
fn stack(
    idx: &[usize],
    st: &BaselineStructure,
    epoch: &Epoch,
    own: &[usize],
    foreign: &[usize],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut rows = Vec::new();
    for &k in idx {
        if let Some(r) = jacobian(&st.measurements[k], epoch.pos, epoch.headings) {
            rows.extend(r);
        }
    }
    let dim = 6 * (own.len() + foreign.len());
    let mut h = DMatrix::zeros(rows.len(), dim);
    let mut r = DMatrix::zeros(rows.len(), rows.len());
    for (row, (entries, var)) in rows.iter().enumerate() {
        r[(row, row)] = *var;
        for &(uav, d, v) in entries {
            if let Some(s) = own.iter().position(|&m| m == uav) {
                h[(row, 6 * s + d)] += v;
            } else if let Some(s) = foreign.iter().position(|&m| m == uav) {
                h[(row, 6 * (own.len() + s) + d)] += v;
            }
        }
    }
    (h, r)
}
