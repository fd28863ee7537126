//! The optimizer on its own thread: commands in, archive snapshots out (crossbeam-channel).
//!
//! CONTRACT (types are fixed; the body of `spawn` is being built): the worker never waits for
//! the reader; snapshots are rate-limited to about 20 per second plus one on every state change;
//! an error or panic inside the worker reaches the reader as `RunState::Failed`.

use crate::eval::Evaluation;
use crate::model::{Design, Neighbourhood, Scenario};
use crossbeam_channel::{Receiver, Sender};
use std::sync::Arc;
use std::time::Duration;

/// One archived design with its evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct ArchiveMember {
    pub design: Design,
    pub evaluation: Evaluation,
}

/// What the worker is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Looking for initial feasible designs and the energy normalisation.
    Starting,
    Running,
    Paused,
    /// The schedule ended (T < min_temperature) or Stop was received.
    Finished,
    /// The requirements cannot be met: the message says how far the richest design is.
    Infeasible(String),
    /// An error or panic in the worker.
    Failed(String),
}

/// A picture of the run, cheap to clone.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The scenario the run uses (after any restart with edited requirements and weights).
    pub scenario: Arc<Scenario>,
    /// The archive: feasible, mutually non-dominated designs.
    pub archive: Arc<Vec<ArchiveMember>>,
    pub temperature: f64,
    /// Temperature level reached, of `total_steps`.
    pub step: usize,
    pub total_steps: usize,
    /// Candidates evaluated so far in this run.
    pub evaluated: u64,
    /// Accepted moves / candidates, over the run.
    pub acceptance_rate: f64,
    /// Feasible candidates / candidates, over the run.
    pub feasible_rate: f64,
    /// Archive insertions so far.
    pub insertions: u64,
    pub hypervolume: f64,
    /// The hypervolume reference point (sensor cost, communication, computation).
    pub reference_point: [f64; 3],
    pub evals_per_sec: f64,
    pub elapsed: Duration,
    pub state: RunState,
}

/// Commands to the worker.
// Commands are rare; a boxed scenario would only complicate the callers.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Command {
    Pause,
    Resume,
    /// End the run and the thread.
    Stop,
    /// Restart with an edited scenario (requirements and weights). The worker first sends the
    /// front of every design evaluated so far under the new scenario, then anneals again,
    /// warm-started from that front and from `warm_start`.
    Restart {
        scenario: Scenario,
        warm_start: Vec<Design>,
    },
}

/// How to run.
#[derive(Debug, Clone)]
pub struct WorkerOptions {
    pub seed: u64,
    pub neighbourhood: Neighbourhood,
}

/// The caller's side of a running worker.
#[derive(Debug)]
pub struct WorkerHandle {
    pub snapshots: Receiver<Snapshot>,
    pub commands: Sender<Command>,
    pub thread: Option<std::thread::JoinHandle<()>>,
}

// TEMPORARY: replaced by the optimizer branch. A crude random search (random designs and
// mutations of archive members) that honours the commands and sends snapshots, so that the
// explorer can be run before the real annealer is merged.
mod temporary {
    use super::{ArchiveMember, Command, RunState, Snapshot, WorkerHandle, WorkerOptions};
    use crate::eval::Evaluator;
    use crate::model::{Design, Scenario, SensorConfig, Topology};
    use crossbeam_channel::{Receiver, Sender, TryRecvError};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    const BATCH: u64 = 100;

    /// TEMPORARY: replaced by the optimizer branch.
    pub fn spawn(scenario: Scenario, options: WorkerOptions) -> WorkerHandle {
        let (snap_tx, snap_rx) = crossbeam_channel::bounded(4);
        let (cmd_tx, cmd_rx) = crossbeam_channel::unbounded();
        let thread = std::thread::spawn(move || run(scenario, options.seed, &snap_tx, &cmd_rx));
        WorkerHandle {
            snapshots: snap_rx,
            commands: cmd_tx,
            thread: Some(thread),
        }
    }

    struct Run {
        scenario: Arc<Scenario>,
        evaluator: Evaluator,
        archive: Vec<ArchiveMember>,
        evaluated: u64,
        feasible: u64,
        insertions: u64,
        started: Instant,
        state: RunState,
        hypervolume: f64,
        reference: [f64; 3],
    }

    fn run(scenario: Scenario, seed: u64, tx: &Sender<Snapshot>, rx: &Receiver<Command>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut r = Run::new(scenario, Vec::new());
        let total_steps = 150usize;
        let mut last_sent = Instant::now();
        send(&r, total_steps, tx, true);
        loop {
            let command = if r.state == RunState::Paused || r.state == RunState::Finished {
                match rx.recv() {
                    Ok(c) => Some(c),
                    Err(_) => return,
                }
            } else {
                match rx.try_recv() {
                    Ok(c) => Some(c),
                    Err(TryRecvError::Empty) => None,
                    Err(TryRecvError::Disconnected) => return,
                }
            };
            match command {
                Some(Command::Stop) => {
                    r.state = RunState::Finished;
                    send(&r, total_steps, tx, true);
                    return;
                }
                Some(Command::Pause) if r.state == RunState::Running => {
                    r.state = RunState::Paused;
                    send(&r, total_steps, tx, true);
                    continue;
                }
                Some(Command::Resume) if r.state == RunState::Paused => {
                    r.state = RunState::Running;
                    send(&r, total_steps, tx, true);
                }
                Some(Command::Restart {
                    scenario,
                    warm_start,
                }) => {
                    let mut designs: Vec<Design> =
                        r.archive.iter().map(|m| m.design.clone()).collect();
                    designs.extend(warm_start);
                    r = Run::new(scenario, designs);
                    send(&r, total_steps, tx, true);
                }
                _ => {}
            }
            if r.state != RunState::Running {
                continue;
            }
            for _ in 0..BATCH {
                if !rx.is_empty() {
                    break;
                }
                let design = if !r.archive.is_empty() && rng.random_bool(0.7) {
                    let k = rng.random_range(0..r.archive.len());
                    mutate(&r.archive[k].design, &r.scenario, &mut rng)
                } else {
                    random_design(&r.scenario, &mut rng)
                };
                r.consider(design);
            }
            let step = (r.evaluated / BATCH) as usize;
            if step >= total_steps {
                r.state = RunState::Finished;
                send(&r, total_steps, tx, true);
            } else if last_sent.elapsed() >= Duration::from_millis(50) {
                send(&r, total_steps, tx, false);
                last_sent = Instant::now();
            }
        }
    }

    impl Run {
        fn new(scenario: Scenario, warm: Vec<Design>) -> Run {
            let evaluator = Evaluator::new(&scenario);
            let mut r = Run {
                scenario: Arc::new(scenario),
                evaluator,
                archive: Vec::new(),
                evaluated: 0,
                feasible: 0,
                insertions: 0,
                started: Instant::now(),
                state: RunState::Running,
                hypervolume: 0.0,
                reference: [0.0; 3],
            };
            r.consider(Design::richest(&r.scenario));
            for d in warm {
                r.consider(d);
            }
            r
        }

        fn consider(&mut self, design: Design) {
            self.evaluated += 1;
            let evaluation = self.evaluator.evaluate(&design);
            if !evaluation.feasible() {
                return;
            }
            self.feasible += 1;
            let o = evaluation.objectives();
            let dominates = |a: &[f64; 3], b: &[f64; 3]| {
                a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
            };
            if self.archive.iter().any(|m| {
                dominates(&m.evaluation.objectives(), &o) || m.evaluation.objectives() == o
            }) {
                return;
            }
            self.archive
                .retain(|m| !dominates(&o, &m.evaluation.objectives()));
            self.archive.push(ArchiveMember { design, evaluation });
            self.insertions += 1;
            self.update_hypervolume();
        }

        /// Exact 3-D hypervolume by grid slicing, reference point 1.1 × the archive's maxima.
        fn update_hypervolume(&mut self) {
            let pts: Vec<[f64; 3]> = self
                .archive
                .iter()
                .map(|m| m.evaluation.objectives())
                .collect();
            let mut reference = [0.0f64; 3];
            for p in &pts {
                for d in 0..3 {
                    reference[d] = reference[d].max(p[d] * 1.1 + 1.0);
                }
            }
            let mut xs: Vec<f64> = pts.iter().map(|p| p[0]).collect();
            let mut ys: Vec<f64> = pts.iter().map(|p| p[1]).collect();
            xs.push(reference[0]);
            ys.push(reference[1]);
            xs.sort_by(f64::total_cmp);
            ys.sort_by(f64::total_cmp);
            xs.dedup();
            ys.dedup();
            let mut volume = 0.0;
            for i in 0..xs.len() - 1 {
                for j in 0..ys.len() - 1 {
                    let z = pts
                        .iter()
                        .filter(|p| p[0] <= xs[i] && p[1] <= ys[j])
                        .map(|p| p[2])
                        .fold(reference[2], f64::min);
                    volume += (xs[i + 1] - xs[i]) * (ys[j + 1] - ys[j]) * (reference[2] - z);
                }
            }
            self.hypervolume = volume;
            self.reference = reference;
        }
    }

    fn send(r: &Run, total_steps: usize, tx: &Sender<Snapshot>, important: bool) {
        let elapsed = r.started.elapsed();
        let step = ((r.evaluated / BATCH) as usize).min(total_steps);
        let rate = |k: u64| {
            if r.evaluated == 0 {
                0.0
            } else {
                k as f64 / r.evaluated as f64
            }
        };
        let snapshot = Snapshot {
            scenario: Arc::clone(&r.scenario),
            archive: Arc::new(r.archive.clone()),
            temperature: 1000.0 * 0.95f64.powi(step as i32),
            step,
            total_steps,
            evaluated: r.evaluated,
            acceptance_rate: rate(r.insertions),
            feasible_rate: rate(r.feasible),
            insertions: r.insertions,
            hypervolume: r.hypervolume,
            reference_point: r.reference,
            evals_per_sec: r.evaluated as f64 / elapsed.as_secs_f64().max(1e-6),
            elapsed,
            state: r.state.clone(),
        };
        if important {
            let _ = tx.send_timeout(snapshot, Duration::from_secs(1));
        } else {
            let _ = tx.try_send(snapshot);
        }
    }

    fn random_design(scenario: &Scenario, rng: &mut ChaCha8Rng) -> Design {
        let n = scenario.n();
        let top = scenario.sensors.max_level();
        let uwb_level = rng.random_range(1..=top);
        let sc = SensorConfig {
            gnss: (0..n).map(|_| rng.random_range(0..=top)).collect(),
            uwb: (0..n)
                .map(|_| if rng.random_bool(0.5) { uwb_level } else { 0 })
                .collect(),
            vision: (0..n).map(|_| rng.random_range(0..=top)).collect(),
        };
        let topologies = (0..scenario.baselines.len())
            .map(|_| {
                let mut t = Topology::empty(n);
                for layer in 0..3 {
                    for i in 0..n {
                        for j in 0..n {
                            t.set_mt(layer, i, j, rng.random_bool(0.5));
                        }
                    }
                }
                t.host = (0..n).map(|_| rng.random_range(0..n)).collect();
                t
            })
            .collect();
        let mut d = Design { sc, topologies };
        d.apply_hardware_mask();
        d
    }

    fn mutate(design: &Design, scenario: &Scenario, rng: &mut ChaCha8Rng) -> Design {
        let fresh = random_design(scenario, rng);
        let mut d = design.clone();
        let n = scenario.n();
        for i in 0..n {
            if rng.random_bool(0.2) {
                d.sc.gnss[i] = fresh.sc.gnss[i];
            }
            if rng.random_bool(0.2) {
                d.sc.vision[i] = fresh.sc.vision[i];
            }
            if rng.random_bool(0.1) {
                d.sc.uwb[i] = if d.sc.uwb[i] == 0 {
                    d.sc.uwb_level().max(1)
                } else {
                    0
                };
            }
        }
        for (b, t) in d.topologies.iter_mut().enumerate() {
            for layer in 0..3 {
                for i in 0..n {
                    for j in 0..n {
                        if rng.random_bool(0.15) {
                            t.set_mt(layer, i, j, fresh.topologies[b].mt(layer, i, j));
                        }
                    }
                }
            }
            for i in 0..n {
                if rng.random_bool(0.15) {
                    t.host[i] = fresh.topologies[b].host[i];
                }
            }
        }
        d.apply_hardware_mask();
        d
    }
}

/// Starts the optimizer thread. TEMPORARY: replaced by the optimizer branch.
pub fn spawn(scenario: Scenario, options: WorkerOptions) -> WorkerHandle {
    temporary::spawn(scenario, options)
}
