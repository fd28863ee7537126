//! One Monte Carlo run of one baseline: the true flight, the sensor readings and the design's
//! filters (EKFs with the local / interaction split of docs/spec.md §4).

use super::control::Truth;
use super::nominal::{feed_forward, nominal_states};
use crate::eval::BaselineStructure;
use crate::eval::dynamics::{MIN_SEPARATION, jacobian, process_noise, transition, within_limits};
use crate::eval::structure::{self, Measurement, MeasurementKind};
use crate::model::Scenario;
use crate::model::scenario::heading_at;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use rand::Rng;
use serde::Serialize;
use std::f64::consts::PI;

/// What one run leaves for the statistics, on the settle window only: for window epoch `w`
/// (epoch `first + w`) and UAV `i`, entry `w * n + i`.
pub(super) struct RunOutcome {
    /// Reported estimate minus true state.
    pub errors: Vec<Vector6<f64>>,
    /// e^T P^-1 e with the filter's own reported 6x6 covariance block.
    pub nees: Vec<f64>,
    /// Reported position and velocity variances (x plus y).
    pub variances: Vec<[f64; 2]>,
    /// |true position - nominal position| of every UAV, m.
    pub position_deviation: Vec<f64>,
    /// For window epoch `w` and pair `p` (in [`pairs`] order), entry `w * pairs + p`: true
    /// inter-UAV distance minus nominal, m.
    pub distance_deviation: Vec<f64>,
    /// The same for the bearing of the higher-index UAV seen from the lower one (geometric,
    /// without heading), wrapped to (-pi, pi], rad.
    pub bearing_deviation: Vec<f64>,
}

/// Every unordered pair (a, b), a < b, in the order (0,1), (0,2), ..., (1,2), ...
pub(super) fn pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .collect()
}

/// Everything about a baseline that does not change from run to run.
pub(super) struct Plan<'a> {
    scenario: &'a Scenario,
    st: &'a BaselineStructure,
    /// Members of each filter, ascending (the order of its state vector).
    members: Vec<Vec<usize>>,
    /// Foreign UAVs of each filter, ascending.
    foreign: Vec<Vec<usize>>,
    /// slot[i] = position of UAV i in its host filter's state.
    slot: Vec<usize>,
    phi: Vec<DMatrix<f64>>,
    q: Vec<DMatrix<f64>>,
    /// `headings[k][i]`: the bearing frame of UAV i at epoch k (known on board).
    headings: Vec<Vec<f64>>,
    /// First and last epoch of the window.
    first: usize,
    last: usize,
    truth: Truth,
    /// Relative measurements are not fused when the estimated separation is below this, m.
    min_separation: f64,
    /// How the filters apply an update.
    update: Update,
    /// The nominal state of every UAV at epochs 0..=horizon.
    nominal: Vec<Vec<[f64; 6]>>,
    /// `feed_forward[k][i]`: what a UAV on a path adds to F x at epoch k to follow it,
    /// x_nom(k) - F x_nom(k - 1) (`None`: a constant-acceleration flight, which needs none).
    feed_forward: Vec<Vec<Option<[f64; 6]>>>,
    pairs: Vec<(usize, usize)>,
}

impl<'a> Plan<'a> {
    /// Prepares the runs of baseline structure `st` flown with `truth`; statistics are kept
    /// on epochs `window` (first, last); the filters fuse no relative measurement between UAVs whose
    /// estimates are closer than `min_separation` (at least [`MIN_SEPARATION`]) and apply
    /// their updates by `update`.
    pub fn new(
        scenario: &'a Scenario,
        st: &'a BaselineStructure,
        window: (usize, usize),
        truth: Truth,
        min_separation: f64,
        update: Update,
    ) -> Self {
        let n = scenario.n();
        let d = &scenario.dynamics;
        let f3 = transition(d.dt);
        let q3 = process_noise(d.dt, d.accel_noise);
        let members: Vec<Vec<usize>> = st.filters.iter().map(|f| f.members()).collect();
        let foreign = st
            .filters
            .iter()
            .map(|f| structure::members(f.foreign))
            .collect();
        let mut slot = vec![0; n];
        for m in &members {
            for (s, &i) in m.iter().enumerate() {
                slot[i] = s;
            }
        }
        let block = |m: &[[f64; 3]; 3], dim: usize| {
            let mut out = DMatrix::zeros(dim, dim);
            for blk in 0..dim / 3 {
                for r in 0..3 {
                    for c in 0..3 {
                        out[(3 * blk + r, 3 * blk + c)] = m[r][c];
                    }
                }
            }
            out
        };
        let phi = members.iter().map(|m| block(&f3, 6 * m.len())).collect();
        let q = members.iter().map(|m| block(&q3, 6 * m.len())).collect();
        let nominal = nominal_states(scenario, &f3);
        let feed_forward = feed_forward(scenario, &f3, &nominal);
        let headings = nominal
            .iter()
            .map(|states| {
                let frames = states.iter().zip(&scenario.agents);
                frames.map(|(s, a)| heading_at(a.heading, s)).collect()
            })
            .collect();
        Plan {
            scenario,
            st,
            members,
            foreign,
            slot,
            phi,
            q,
            headings,
            first: window.0,
            last: window.1,
            truth,
            min_separation: min_separation.max(MIN_SEPARATION),
            update,
            nominal,
            feed_forward,
            pairs: pairs(n),
        }
    }

    /// The nominal distance of every pair (in [`pairs`] order) averaged over the window.
    pub fn nominal_distances(&self) -> Vec<f64> {
        let window = self.nominal.get(self.first..=self.last).unwrap_or(&[]);
        self.pairs
            .iter()
            .map(|&(a, b)| {
                let sum: f64 = window
                    .iter()
                    .map(|s| (s[b][0] - s[a][0]).hypot(s[b][3] - s[a][3]))
                    .sum();
                sum / window.len() as f64
            })
            .collect()
    }

    /// Flies the scenario once with `rng` and runs the filters.
    pub fn run(&self, rng: &mut impl Rng) -> RunOutcome {
        let scenario = self.scenario;
        let st = self.st;
        let n = scenario.n();
        let d = &scenario.dynamics;
        let f3 = transition(d.dt);
        let g = [d.dt * d.dt / 2.0, d.dt, 1.0];
        let sd_w = d.accel_noise.sqrt();
        let mut normal = Gaussian::default();

        let mut truth: Vec<[f64; 6]> = scenario.agents.iter().map(|a| a.state).collect();
        let (mut x, mut p) = self.initial_filters();
        // The estimate of every UAV its filter reported at the previous epoch (the
        // controller's input).
        let mut estimate: Vec<[f64; 6]> = scenario.agents.iter().map(|a| a.estimate).collect();
        let window = (self.last + 1).saturating_sub(self.first);
        let pair_rows = window * self.pairs.len();
        let mut out = RunOutcome {
            errors: Vec::with_capacity(window * n),
            nees: Vec::with_capacity(window * n),
            variances: Vec::with_capacity(window * n),
            position_deviation: Vec::with_capacity(window * n),
            distance_deviation: Vec::with_capacity(pair_rows),
            bearing_deviation: Vec::with_capacity(pair_rows),
        };
        for k in 1..=d.horizon_steps {
            let commands = self.commands(k, &estimate);
            // The true flight: x_k = F x_{k-1} + g (u + w) per axis, w ~ N(0, q).
            for (i, (s, u)) in truth.iter_mut().zip(&commands).enumerate() {
                let w = [sd_w * normal.sample(rng), sd_w * normal.sample(rng)];
                *s = propagate(&f3, s, g, [u[0] + w[0], u[1] + w[1]]);
                if let Some(c) = &self.feed_forward[k][i] {
                    s.iter_mut().zip(c).for_each(|(x, c)| *x += c);
                }
            }
            let true_pos: Vec<[f64; 2]> = truth.iter().map(|s| [s[0], s[3]]).collect();
            let readings = self.read_sensors(k, &true_pos, &mut normal, rng);
            self.propagate_filters(k, &mut x, &mut p, &commands, g);
            let plan: Vec<[f64; 2]> = self.nominal[k].iter().map(|s| [s[0], s[3]]).collect();
            let epoch = (&plan[..], &self.headings[k][..]);
            self.local_updates(&mut x, &mut p, &readings, epoch);
            let reported = self.interaction_updates(&x, &p, &readings, epoch);
            for (i, e) in estimate.iter_mut().enumerate() {
                let fi = st.host_filter[i];
                let xr = reported[fi].as_ref().map_or(&x[fi], |(xr, _)| xr);
                let o = 6 * self.slot[i];
                *e = std::array::from_fn(|r| xr[o + r]);
            }
            if k < self.first || k > self.last {
                continue;
            }
            self.record_deviations(&mut out, k, &true_pos);
            self.record_errors(&mut out, &truth, &x, &p, &reported);
        }
        out
    }

    /// Every filter's starting estimate (its UAVs' `estimate`) and covariance
    /// (`initial_variance * I`).
    fn initial_filters(&self) -> (Vec<DVector<f64>>, Vec<DMatrix<f64>>) {
        let scenario = self.scenario;
        let x: Vec<DVector<f64>> = self
            .members
            .iter()
            .map(|m| {
                DVector::from_iterator(
                    6 * m.len(),
                    m.iter().flat_map(|&i| scenario.agents[i].estimate),
                )
            })
            .collect();
        let p: Vec<DMatrix<f64>> = self
            .members
            .iter()
            .map(|m| {
                DMatrix::from_diagonal(&DVector::from_iterator(
                    6 * m.len(),
                    m.iter()
                        .flat_map(|&i| [scenario.agents[i].initial_variance; 6]),
                ))
            })
            .collect();
        (x, p)
    }

    /// The commands of epoch `k - 1`: u = -K (x̂ - x_nom) per axis (zero in open loop).
    fn commands(&self, k: usize, estimate: &[[f64; 6]]) -> Vec<[f64; 2]> {
        (0..self.scenario.n())
            .map(|i| match &self.truth {
                Truth::OpenLoop => [0.0; 2],
                Truth::FormationKeeping(c) => {
                    let nom = &self.nominal[k - 1][i];
                    let e = &estimate[i];
                    [0, 3].map(|o| {
                        c.command([e[o] - nom[o], e[o + 1] - nom[o + 1], e[o + 2] - nom[o + 2]])
                    })
                }
            })
            .collect()
    }

    /// One reading per physical measurement at the true positions, shared by every filter
    /// that fuses it (`None` for UAVs too close to measure).
    fn read_sensors(
        &self,
        k: usize,
        true_pos: &[[f64; 2]],
        normal: &mut Gaussian,
        rng: &mut impl Rng,
    ) -> Vec<Option<Vec<f64>>> {
        self.st
            .measurements
            .iter()
            .map(|m| {
                let sd = m.variance.sqrt();
                let noise: Vec<f64> = (0..m.rows()).map(|_| sd * normal.sample(rng)).collect();
                if too_close(m, true_pos) {
                    return None;
                }
                let z = predict(m, true_pos, &self.headings[k]);
                Some(z.iter().zip(&noise).map(|(z, v)| z + v).collect())
            })
            .collect()
    }

    /// Step 1: propagates the local estimates to epoch `k`, with the commands and the paths'
    /// feed-forward the filters know.
    fn propagate_filters(
        &self,
        k: usize,
        x: &mut [DVector<f64>],
        p: &mut [DMatrix<f64>],
        commands: &[[f64; 2]],
        g: [f64; 3],
    ) {
        for fi in 0..x.len() {
            x[fi] = &self.phi[fi] * &x[fi];
            for (s, &i) in self.members[fi].iter().enumerate() {
                for (axis, u) in commands[i].iter().enumerate() {
                    for r in 0..3 {
                        x[fi][6 * s + 3 * axis + r] += g[r] * u;
                    }
                }
                if let Some(c) = &self.feed_forward[k][i] {
                    for (r, c) in c.iter().enumerate() {
                        x[fi][6 * s + r] += c;
                    }
                }
            }
            p[fi] = &self.phi[fi] * &p[fi] * self.phi[fi].transpose() + &self.q[fi];
        }
    }

    /// Step 2: the local updates, linearised at the priors (and at the filter's own iterates
    /// when relinearised); `plan` is the nominal positions and bearing frames of this epoch.
    fn local_updates(
        &self,
        x: &mut [DVector<f64>],
        p: &mut [DMatrix<f64>],
        readings: &[Option<Vec<f64>>],
        plan: Epoch,
    ) {
        let prior_pos = self.positions(x);
        for (fi, filter) in self.st.filters.iter().enumerate() {
            let own = &self.members[fi];
            let linearise = |xi: &DVector<f64>| {
                let pos = with_own(&prior_pos, own, xi);
                self.stack(&filter.local, readings, &pos, plan, own, &[])
            };
            measurement_update(&mut x[fi], &mut p[fi], self.update, linearise);
        }
    }

    /// Step 3: the interaction updates from the other filters' local posteriors; what each
    /// filter reports (`None`: its local posterior), never propagated.
    fn interaction_updates(
        &self,
        x: &[DVector<f64>],
        p: &[DMatrix<f64>],
        readings: &[Option<Vec<f64>>],
        plan: Epoch,
    ) -> Vec<Option<(DVector<f64>, DMatrix<f64>)>> {
        let post_pos = self.positions(x);
        let mut reported: Vec<Option<(DVector<f64>, DMatrix<f64>)>> = vec![None; x.len()];
        for (fi, filter) in self.st.filters.iter().enumerate() {
            if filter.interaction.is_empty() {
                continue;
            }
            let own = &self.members[fi];
            let foreign = &self.foreign[fi];
            let p_for = self.foreign_covariance(foreign, p);
            let own_dim = 6 * own.len();
            let linearise = |xi: &DVector<f64>| {
                let pos = with_own(&post_pos, own, xi);
                let (h_all, nu, r) =
                    self.stack(&filter.interaction, readings, &pos, plan, own, foreign);
                let h_own = h_all.columns(0, own_dim).into_owned();
                let h_for = h_all.columns(own_dim, 6 * foreign.len()).into_owned();
                let noise = &h_for * &p_for * h_for.transpose() + r;
                (h_own, nu, noise)
            };
            let mut xf = x[fi].clone();
            let mut pf = p[fi].clone();
            if measurement_update(&mut xf, &mut pf, self.update, linearise) {
                reported[fi] = Some((xf, pf));
            }
        }
        reported
    }

    /// Records how far the true flight at epoch `k` is from the nominal one: every UAV's
    /// position, every pair's distance and bearing.
    fn record_deviations(&self, out: &mut RunOutcome, k: usize, true_pos: &[[f64; 2]]) {
        let nominal_pos: Vec<[f64; 2]> = self.nominal[k].iter().map(|s| [s[0], s[3]]).collect();
        for (t, nom) in true_pos.iter().zip(&nominal_pos) {
            out.position_deviation
                .push((t[0] - nom[0]).hypot(t[1] - nom[1]));
        }
        for &(a, b) in &self.pairs {
            let geometry = |p: &[[f64; 2]]| {
                let (dx, dy) = (p[b][0] - p[a][0], p[b][1] - p[a][1]);
                (dx.hypot(dy), dy.atan2(dx))
            };
            let (r_true, th_true) = geometry(true_pos);
            let (r_nom, th_nom) = geometry(&nominal_pos);
            out.distance_deviation.push(r_true - r_nom);
            out.bearing_deviation.push(wrap_angle(th_true - th_nom));
        }
    }

    /// Records every UAV's error against its reported estimate, its NEES and its reported
    /// variances.
    fn record_errors(
        &self,
        out: &mut RunOutcome,
        truth: &[[f64; 6]],
        x: &[DVector<f64>],
        p: &[DMatrix<f64>],
        reported: &[Option<(DVector<f64>, DMatrix<f64>)>],
    ) {
        for (i, t) in truth.iter().enumerate() {
            let fi = self.st.host_filter[i];
            let (xr, pr) = match &reported[fi] {
                Some((xr, pr)) => (xr, pr),
                None => (&x[fi], &p[fi]),
            };
            let o = 6 * self.slot[i];
            let e = Vector6::from_fn(|r, _| xr[o + r] - t[r]);
            let block: Matrix6<f64> = pr.fixed_view::<6, 6>(o, o).into_owned();
            out.nees.push(nees(&e, &block));
            out.variances
                .push([block[(0, 0)] + block[(3, 3)], block[(1, 1)] + block[(4, 4)]]);
            out.errors.push(e);
        }
    }

    /// The estimated position of every UAV in the filters' states `x`.
    fn positions(&self, x: &[DVector<f64>]) -> Vec<[f64; 2]> {
        (0..self.slot.len())
            .map(|i| {
                let v = &x[self.st.host_filter[i]];
                let o = 6 * self.slot[i];
                [v[o], v[o + 3]]
            })
            .collect()
    }

    /// The covariance of the foreign states: joint blocks of their filters' local posteriors,
    /// zero between different filters.
    fn foreign_covariance(&self, foreign: &[usize], p: &[DMatrix<f64>]) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(6 * foreign.len(), 6 * foreign.len());
        for (a, &u) in foreign.iter().enumerate() {
            for (b, &v) in foreign.iter().enumerate() {
                let (gu, gv) = (self.st.host_filter[u], self.st.host_filter[v]);
                if gu == gv {
                    let blk = p[gu].view((6 * self.slot[u], 6 * self.slot[v]), (6, 6));
                    out.view_mut((6 * a, 6 * b), (6, 6)).copy_from(&blk);
                }
            }
        }
        out
    }

    /// Stacks the rows of measurements `idx` that have a reading: Jacobian over the states of
    /// `own` then `foreign` at the estimated positions `pos`, innovation (bearings wrapped to
    /// (-pi, pi]) and the diagonal noise covariance. A relative measurement is left out when
    /// the estimates are closer than the `--min-separation` gate, and with the scenario's
    /// `[analysis] min_separation` both where the flight plan (the nominal positions `plan` of
    /// this epoch) brings its UAVs closer than it, as the analysis does, and where their
    /// estimates are that close: the filters never fuse what the analysis does not credit.
    /// So is one the plan puts beyond its sensor's range or outside the camera's field of
    /// view.
    #[allow(clippy::too_many_arguments)]
    fn stack(
        &self,
        idx: &[usize],
        readings: &[Option<Vec<f64>>],
        pos: &[[f64; 2]],
        plan: Epoch,
        own: &[usize],
        foreign: &[usize],
    ) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
        let (plan_pos, headings) = plan;
        let mut rows = Vec::new();
        for &k in idx {
            let m = &self.st.measurements[k];
            let Some(z) = &readings[k] else { continue };
            if self.min_separation > MIN_SEPARATION && closer_than(m, pos, self.min_separation) {
                continue;
            }
            if m.min_distance > MIN_SEPARATION && closer_than(m, plan_pos, m.min_distance) {
                continue;
            }
            if !within_limits(m, plan_pos, headings) {
                continue;
            }
            // Nor is it linearised at estimates that close (what made EKFs diverge).
            let Some(jac) = jacobian(&m.without_limits(), pos, headings) else {
                continue;
            };
            let h = predict(m, pos, headings);
            for ((entries, var), (z, h)) in jac.into_iter().zip(z.iter().zip(&h)) {
                let nu = match m.kind {
                    MeasurementKind::Bearing { .. } => wrap_angle(z - h),
                    _ => z - h,
                };
                rows.push((entries, var, nu));
            }
        }
        let dim = 6 * (own.len() + foreign.len());
        let mut h = DMatrix::zeros(rows.len(), dim);
        let mut nu = DVector::zeros(rows.len());
        let mut r = DMatrix::zeros(rows.len(), rows.len());
        for (row, (entries, var, innovation)) in rows.iter().enumerate() {
            r[(row, row)] = *var;
            nu[row] = *innovation;
            for &(uav, d, v) in entries {
                if let Some(s) = own.iter().position(|&m| m == uav) {
                    h[(row, 6 * s + d)] += v;
                } else if let Some(s) = foreign.iter().position(|&m| m == uav) {
                    h[(row, 6 * (own.len() + s) + d)] += v;
                }
            }
        }
        (h, nu, r)
    }
}

/// The nominal positions and bearing frames of one epoch.
type Epoch<'a> = (&'a [[f64; 2]], &'a [f64]);

/// One step of both axes of state `s` = [px, vx, ax, py, vy, ay]: F s + g u per axis.
pub(super) fn propagate(f: &[[f64; 3]; 3], s: &[f64; 6], g: [f64; 3], u: [f64; 2]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (axis, u) in u.iter().enumerate() {
        let o = 3 * axis;
        for r in 0..3 {
            out[o + r] = f[r][0] * s[o] + f[r][1] * s[o + 1] + f[r][2] * s[o + 2] + g[r] * u;
        }
    }
    out
}

/// The noise-free value of `m` at positions `p` (GNSS: x and y).
fn predict(m: &Measurement, p: &[[f64; 2]], headings: &[f64]) -> Vec<f64> {
    match m.kind {
        MeasurementKind::Gnss { uav } => vec![p[uav][0], p[uav][1]],
        MeasurementKind::Range { a, b } => vec![(p[a][0] - p[b][0]).hypot(p[a][1] - p[b][1])],
        MeasurementKind::Bearing { observer, target } => vec![
            (p[target][1] - p[observer][1]).atan2(p[target][0] - p[observer][0])
                - headings[observer],
        ],
    }
}

/// Whether `m` is a relative measurement between UAVs closer than [`MIN_SEPARATION`].
fn too_close(m: &Measurement, p: &[[f64; 2]]) -> bool {
    closer_than(m, p, MIN_SEPARATION)
}

/// Whether `m` is a relative measurement between UAVs closer than `distance` at `p`.
fn closer_than(m: &Measurement, p: &[[f64; 2]], distance: f64) -> bool {
    let pair = match m.kind {
        MeasurementKind::Gnss { .. } => return false,
        MeasurementKind::Range { a, b } => (a, b),
        MeasurementKind::Bearing { observer, target } => (observer, target),
    };
    let (a, b) = pair;
    (p[a][0] - p[b][0]).hypot(p[a][1] - p[b][1]) < distance
}

/// An angle wrapped to (-pi, pi].
pub(super) fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(2.0 * PI);
    if r > PI { r - 2.0 * PI } else { r }
}

/// How the simulated filters apply a measurement update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Update {
    /// The textbook EKF: one update linearised at the prior.
    Ekf,
    /// The EKF update, relinearised when it is implausible: if an innovation exceeds
    /// [`RELINEARISE_SIGMAS`] standard deviations of its predicted spread, the update is
    /// iterated (Gauss–Newton, the iterated EKF) at its own result, at most
    /// [`MAX_ITERATIONS`] times. Otherwise it is the EKF update exactly.
    Iterated,
}

/// An innovation beyond this many predicted standard deviations makes [`Update::Iterated`]
/// relinearise.
pub const RELINEARISE_SIGMAS: f64 = 3.0;
/// The most linearisations of one [`Update::Iterated`] update.
pub const MAX_ITERATIONS: usize = 20;
/// [`Update::Iterated`] stops when an iteration moves the state by less than this (2-norm).
const CONVERGED: f64 = 1e-9;

/// The positions `pos` of every UAV, with those of the members `own` of a filter taken from
/// that filter's state `x`.
fn with_own(pos: &[[f64; 2]], own: &[usize], x: &DVector<f64>) -> Vec<[f64; 2]> {
    let mut out = pos.to_vec();
    for (s, &i) in own.iter().enumerate() {
        out[i] = [x[6 * s], x[6 * s + 3]];
    }
    out
}

/// A measurement update of `(x, p)`. `linearise(xi)` gives, at the state `xi`, the
/// Jacobian H, the innovations z - h(xi) and their noise covariance N. The EKF update is
/// x = x0 + K nu and P = (I - KH) P (I - KH)^T + K N K^T with K = P H^T S^-1 and
/// S = H P H^T + N (the Joseph form, equal to P - P H^T S^-1 H P). The iterated update
/// repeats it at xi with nu + H (xi - x0) in place of nu, and H, N and K at the last
/// iterate. Returns whether anything was fused: nothing is when there are no rows or S is
/// not positive definite at the prior.
fn measurement_update(
    x: &mut DVector<f64>,
    p: &mut DMatrix<f64>,
    mode: Update,
    linearise: impl Fn(&DVector<f64>) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>),
) -> bool {
    let x0 = x.clone();
    let mut xi = x0.clone();
    let mut last = None;
    for iteration in 0..MAX_ITERATIONS {
        let (h, nu, noise) = linearise(&xi);
        if h.nrows() == 0 {
            break;
        }
        let s = &h * &*p * h.transpose() + &noise;
        let plausible = (0..nu.len())
            .all(|i| nu[i] * nu[i] <= RELINEARISE_SIGMAS * RELINEARISE_SIGMAS * s[(i, i)]);
        let Some(chol) = s.cholesky() else { break };
        let gain = &*p * h.transpose() * chol.inverse();
        let next = &x0 + &gain * (&nu + &h * (&xi - &x0));
        let step = (&next - &xi).norm();
        xi = next;
        last = Some((h, noise, gain));
        let done = match mode {
            Update::Ekf => true,
            Update::Iterated => (iteration == 0 && plausible) || step < CONVERGED,
        };
        if done {
            break;
        }
    }
    let Some((h, noise, gain)) = last else {
        return false;
    };
    *x = xi;
    let dim = p.nrows();
    let ikh = DMatrix::identity(dim, dim) - &gain * &h;
    let post = &ikh * &*p * ikh.transpose() + &gain * noise * gain.transpose();
    *p = (&post + post.transpose()) * 0.5;
    true
}

/// e^T P^-1 e, NaN when P is not positive definite.
fn nees(e: &Vector6<f64>, p: &Matrix6<f64>) -> f64 {
    match p.cholesky() {
        Some(c) => e.dot(&c.solve(e)),
        None => f64::NAN,
    }
}

/// Standard normal samples by the Box–Muller transform (both values of a pair are used).
#[derive(Default)]
struct Gaussian {
    spare: Option<f64>,
}

impl Gaussian {
    fn sample(&mut self, rng: &mut impl Rng) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2: f64 = rng.random();
        let radius = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(radius * s);
        radius * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.1 - 2.0 * PI) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-0.1) + 0.1).abs() < 1e-15);
    }

    /// A bearing from the state's position (x, y) to a fixed target, as a linearisation
    /// closure for [`measurement_update`]: Jacobian, wrapped innovation and noise.
    fn bearing_to(
        target: [f64; 2],
        z: f64,
        var: f64,
    ) -> impl Fn(&DVector<f64>) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
        move |x: &DVector<f64>| {
            let (dx, dy) = (target[0] - x[0], target[1] - x[1]);
            let r2 = dx * dx + dy * dy;
            let h = DMatrix::from_row_slice(1, 2, &[dy / r2, -dx / r2]);
            let nu = DVector::from_element(1, wrap_angle(z - dy.atan2(dx)));
            (h, nu, DMatrix::from_element(1, 1, var))
        }
    }

    #[test]
    fn an_implausible_bearing_is_relinearised_to_the_map_estimate() {
        // Prior at the origin with 0.1 m standard deviation, the truth 2 m off: the bearing's
        // innovation is about 19 predicted standard deviations.
        let (target, var) = ([5.0, 0.0], 1e-4);
        let z = (0.0f64 - 2.0).atan2(5.0);
        let p0 = DMatrix::from_diagonal(&DVector::from_vec(vec![0.01, 0.01]));
        let lin = bearing_to(target, z, var);
        let (mut x, mut p) = (DVector::zeros(2), p0.clone());
        assert!(measurement_update(&mut x, &mut p, Update::Iterated, &lin));
        // The MAP estimate is where the gradient of the negative log posterior vanishes:
        // P0^-1 (x - x0) = H(x)^T R^-1 (z - h(x)). Checked here independently of the
        // Gauss–Newton formula.
        let (h, nu, _) = lin(&x);
        let lhs = p0.clone().try_inverse().expect("diagonal") * &x;
        let rhs = h.transpose() * &nu / var;
        assert!((&lhs - &rhs).norm() < 1e-6 * lhs.norm(), "{lhs} vs {rhs}");
        // The plain EKF stops after one linearisation, away from it.
        let (mut xe, mut pe) = (DVector::zeros(2), p0.clone());
        assert!(measurement_update(&mut xe, &mut pe, Update::Ekf, &lin));
        let (h, nu, _) = lin(&xe);
        let grad = p0.try_inverse().expect("diagonal") * &xe - h.transpose() * &nu / var;
        assert!(grad.norm() > 1e-2 * lhs.norm(), "{grad}");
    }

    #[test]
    fn a_plausible_or_linear_update_is_the_ekf_update() {
        let p0 = DMatrix::from_row_slice(2, 2, &[0.5, 0.1, 0.1, 0.3]);
        // Plausible bearing: both modes give the same numbers bit for bit.
        let lin = bearing_to([5.0, 0.0], 0.05, 1e-2);
        let (mut a, mut pa) = (DVector::zeros(2), p0.clone());
        let (mut b, mut pb) = (DVector::zeros(2), p0.clone());
        measurement_update(&mut a, &mut pa, Update::Ekf, &lin);
        measurement_update(&mut b, &mut pb, Update::Iterated, &lin);
        assert_eq!((a, pa), (b, pb));
        // A linear measurement with a huge innovation: iterating changes nothing (to
        // rounding), and both equal the Kalman update x0 + P H^T (H P H^T + R)^-1 nu.
        let h = DMatrix::from_row_slice(1, 2, &[1.0, 2.0]);
        let z = 40.0;
        let linear = |x: &DVector<f64>| {
            let nu = DVector::from_element(1, z - (&h * x)[0]);
            (h.clone(), nu, DMatrix::from_element(1, 1, 0.01))
        };
        let s = (&h * &p0 * h.transpose())[(0, 0)] + 0.01;
        let kalman = &p0 * h.transpose() * (z / s);
        for mode in [Update::Ekf, Update::Iterated] {
            let (mut x, mut p) = (DVector::zeros(2), p0.clone());
            measurement_update(&mut x, &mut p, mode, linear);
            assert!(
                (&x - &kalman).norm() < 1e-12 * kalman.norm(),
                "{mode:?}: {x}"
            );
            let expected = &p0 - &p0 * h.transpose() * &h * &p0 / s;
            assert!((&p - &expected).norm() < 1e-12, "{mode:?}: {p}");
        }
    }

    #[test]
    fn nothing_to_fuse_leaves_the_state_alone() {
        let none = |_: &DVector<f64>| {
            (
                DMatrix::zeros(0, 2),
                DVector::zeros(0),
                DMatrix::zeros(0, 0),
            )
        };
        let (mut x, mut p) = (DVector::from_vec(vec![1.0, 2.0]), DMatrix::identity(2, 2));
        assert!(!measurement_update(&mut x, &mut p, Update::Iterated, none));
        assert_eq!(
            (x, p),
            (DVector::from_vec(vec![1.0, 2.0]), DMatrix::identity(2, 2))
        );
    }

    #[test]
    fn box_muller_moments() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut g = Gaussian::default();
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| g.sample(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let kurt = xs.iter().map(|x| x.powi(4)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.01, "{var}");
        assert!((kurt - 3.0).abs() < 0.05, "{kurt}");
    }
}
