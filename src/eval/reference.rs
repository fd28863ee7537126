//! The plain covariance analysis of docs/spec.md §4: dense matrices, stacked updates, every epoch.
//! It is the yardstick the fast evaluator is tested against, and gives the per-epoch
//! covariances that the Monte Carlo validation compares with.

use super::dynamics::{jacobian, nominal_positions, process_noise, transition};
use super::structure::{BaselineStructure, Filter, bit};
use crate::model::Scenario;
use nalgebra::{DMatrix, Matrix6};

/// The 6x6 covariance block of every UAV at every epoch: `blocks[k - 1][i]` for k = 1..=K.
pub fn covariance_history(scenario: &Scenario, st: &BaselineStructure) -> Vec<Vec<Matrix6<f64>>> {
    let n = scenario.n();
    let dyn_ = &scenario.dynamics;
    let f3 = transition(dyn_.dt);
    let q3 = process_noise(dyn_.dt, dyn_.accel_noise);
    let positions = nominal_positions(scenario);
    let order: Vec<Vec<usize>> = st.filters.iter().map(Filter::members).collect();

    let mut local: Vec<DMatrix<f64>> = order
        .iter()
        .map(|m| {
            let mut p = DMatrix::zeros(6 * m.len(), 6 * m.len());
            for (s, &i) in m.iter().enumerate() {
                for d in 0..6 {
                    p[(6 * s + d, 6 * s + d)] = scenario.agents[i].initial_variance;
                }
            }
            p
        })
        .collect();
    let mut history = Vec::with_capacity(dyn_.horizon_steps);
    for pos in &positions[1..] {
        // 1-2. Propagate and fuse local measurements, filter by filter.
        for (fi, filter) in st.filters.iter().enumerate() {
            let dim = 6 * order[fi].len();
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
            let prior = &phi * &local[fi] * phi.transpose() + q;
            let (h, r) = stack(&filter.local, st, pos, &order[fi], &[]);
            local[fi] = if h.nrows() == 0 {
                prior
            } else {
                let s = &h * &prior * h.transpose() + r;
                let gain = &prior * h.transpose() * inverse(&s);
                let post = &prior - &gain * &h * &prior;
                (&post + post.transpose()) * 0.5
            };
        }
        // 3. Interaction updates from the other filters' local posteriors.
        let mut full = local.clone();
        for (fi, filter) in st.filters.iter().enumerate() {
            if filter.interaction.is_empty() {
                continue;
            }
            let foreign: Vec<usize> = (0..n).filter(|&u| filter.foreign & bit(u) != 0).collect();
            let (h_all, r) = stack(&filter.interaction, st, pos, &order[fi], &foreign);
            if h_all.nrows() == 0 {
                continue;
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
            let pl = &local[fi];
            let noise = &h_for * &p_for * h_for.transpose() + r;
            let s = &h_own * pl * h_own.transpose() + &noise;
            let gain = pl * h_own.transpose() * inverse(&s);
            let ikh = DMatrix::identity(own_dim, own_dim) - &gain * &h_own;
            // The Joseph form of P - P H^T S^-1 H P (see docs/model.md for why).
            let post = &ikh * pl * ikh.transpose() + &gain * &noise * gain.transpose();
            full[fi] = (&post + post.transpose()) * 0.5;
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
    }
    history
}

fn slot(members: &[usize], uav: usize) -> usize {
    members.iter().position(|&m| m == uav).unwrap_or(0)
}

/// S^-1; zero (no update) when S is singular through rounding, NaN when S is not a number.
fn inverse(s: &DMatrix<f64>) -> DMatrix<f64> {
    let n = s.nrows();
    if s.iter().any(|x| !x.is_finite()) {
        return DMatrix::from_element(n, n, f64::NAN);
    }
    s.clone()
        .cholesky()
        .map(|c| c.inverse())
        .or_else(|| s.clone().try_inverse())
        .unwrap_or_else(|| DMatrix::zeros(n, n))
}

/// Stacks the Jacobian rows of measurements `idx` over the states of `own` then `foreign`.
fn stack(
    idx: &[usize],
    st: &BaselineStructure,
    pos: &[[f64; 2]],
    own: &[usize],
    foreign: &[usize],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut rows = Vec::new();
    for &k in idx {
        if let Some(r) = jacobian(&st.measurements[k], pos) {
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
