//! The explorer's background jobs: the Monte Carlo simulation of one design (`m`), the
//! validation of the whole front (`v`) and the verdicts both leave, per design. The threads
//! themselves run in the event loop; here is what the explorer knows of them.

use super::SIMULATION_RUNS;
use super::events::Effect;
use crate::model::{Design, Scenario};
use crate::simulate::{DesignVerdict, SimulationReport, Verdict};
use crate::tui::validation::{FrontRun, FrontValidation, Verdicts};
use crate::worker::ArchiveMember;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The design a Monte Carlo simulation is for.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationSubject {
    /// The design simulated.
    pub design: Design,
    /// Its objectives (sensor cost, communication, computation), to label the result.
    pub objectives: [f64; 3],
    /// The scenario it is simulated on (its verdict is remembered only while it is current).
    pub scenario: Arc<Scenario>,
}

/// The Monte Carlo validation started with `m` (one at a time).
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Simulation {
    /// None started yet.
    #[default]
    None,
    /// Running in the background: runs done of the total (runs × baselines).
    Running {
        /// The design simulated.
        subject: SimulationSubject,
        /// Runs done.
        done: usize,
        /// Runs in all.
        total: usize,
    },
    /// Finished.
    Done {
        /// The design simulated.
        subject: SimulationSubject,
        /// The validation.
        report: Box<SimulationReport>,
    },
    /// The simulation panicked or its thread vanished.
    Failed {
        /// The design simulated.
        subject: SimulationSubject,
        /// What went wrong.
        message: String,
    },
}

impl Simulation {
    /// The design simulated, if any.
    pub fn subject(&self) -> Option<&SimulationSubject> {
        match self {
            Simulation::None => None,
            Simulation::Running { subject, .. }
            | Simulation::Done { subject, .. }
            | Simulation::Failed { subject, .. } => Some(subject),
        }
    }
}

/// The background jobs and what they found.
#[derive(Debug, Clone, Default)]
pub struct Jobs {
    /// The Monte Carlo validation started with `m`.
    pub simulation: Simulation,
    /// The Monte Carlo verdicts on designs, for the current scenario (from `m` and `v`).
    pub verdicts: Verdicts,
    /// The background validation of the front (`v`).
    pub front: FrontValidation,
    /// The generation of the last front validation started.
    front_generation: u64,
}

impl Jobs {
    /// A simulation is running.
    pub fn simulating(&self) -> bool {
        matches!(self.simulation, Simulation::Running { .. })
    }

    /// Starts simulating `member` on `scenario` ([`SIMULATION_RUNS`] runs per baseline from
    /// [`SIMULATION_SEED`](super::SIMULATION_SEED)), unless it is the design just simulated,
    /// whose result stands.
    pub fn start_simulation(
        &mut self,
        member: ArchiveMember,
        scenario: &Arc<Scenario>,
    ) -> Option<Effect> {
        if let Simulation::Done { subject, .. } = &self.simulation
            && subject.design == member.design
        {
            return None;
        }
        let subject = SimulationSubject {
            objectives: member.evaluation.objectives(),
            design: member.design,
            scenario: Arc::clone(scenario),
        };
        let design = subject.design.clone();
        self.simulation = Simulation::Running {
            subject,
            done: 0,
            total: SIMULATION_RUNS * scenario.baselines.len(),
        };
        Some(Effect::Simulate {
            design,
            scenario: Arc::clone(scenario),
        })
    }

    /// The running simulation has done `done` of `total` runs.
    pub fn simulation_progress(&mut self, done: usize, total: usize) {
        if let Simulation::Running {
            done: d, total: t, ..
        } = &mut self.simulation
        {
            (*d, *t) = (done, total);
        }
    }

    /// The running simulation's report: its verdict is remembered while its scenario is
    /// `current`; true when a simulation was running.
    pub fn simulation_done(
        &mut self,
        report: Box<SimulationReport>,
        current: &Arc<Scenario>,
    ) -> bool {
        if let Simulation::Running { subject, .. } = &self.simulation
            && (Arc::ptr_eq(&subject.scenario, current) || *subject.scenario == **current)
        {
            self.verdicts
                .insert(subject.design.clone(), DesignVerdict::from(&*report));
        }
        self.finish_simulation(|subject| Simulation::Done { subject, report })
    }

    /// Ends the running simulation with the state `end` makes of its subject; other states
    /// ignore late reports (false).
    pub fn finish_simulation(&mut self, end: impl FnOnce(SimulationSubject) -> Simulation) -> bool {
        let Simulation::Running { subject, .. } = &self.simulation else {
            return false;
        };
        self.simulation = end(subject.clone());
        true
    }

    /// Starts validating `designs` on `scenario` in the background.
    pub fn start_front(&mut self, designs: Vec<Design>, scenario: &Arc<Scenario>) -> Effect {
        self.front_generation += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        self.front = FrontValidation::Running(FrontRun {
            generation: self.front_generation,
            designs: designs.len(),
            validated: 0,
            done: 0,
            total: designs.len() * scenario.baselines.len() * SIMULATION_RUNS,
            cancel: Arc::clone(&cancel),
        });
        Effect::ValidateFront {
            generation: self.front_generation,
            designs,
            scenario: Arc::clone(scenario),
            cancel,
        }
    }

    /// The running front validation of `generation` has flown `done` of `total` runs.
    pub fn front_progress(&mut self, generation: u64, done: usize, total: usize) {
        if let FrontValidation::Running(r) = &mut self.front
            && r.generation == generation
        {
            (r.done, r.total) = (done, total);
        }
    }

    /// The running front validation of `generation` validated `design`.
    pub fn front_verdict(&mut self, generation: u64, design: Design, verdict: DesignVerdict) {
        if let FrontValidation::Running(r) = &mut self.front
            && r.generation == generation
        {
            r.validated += 1;
            self.verdicts.insert(design, verdict);
        }
    }

    /// The front validation of `generation` ended: whether it validated every design, or
    /// `None` when it is not the one running (events of a cancelled one are ignored).
    pub fn end_front(&mut self, generation: u64) -> Option<bool> {
        let r = self.front.running()?;
        if r.generation != generation {
            return None;
        }
        let complete = r.validated == r.designs;
        self.front = FrontValidation::Idle;
        Some(complete)
    }

    /// The scenario changed: the verdicts were for the old one. Cancels a running front
    /// validation and drops every verdict; true when there was something to drop.
    pub fn scenario_changed(&mut self) -> bool {
        let stopped = self.front.stop();
        let dropped = stopped || !self.verdicts.is_empty();
        self.verdicts.clear();
        dropped
    }

    /// The designs of `archive` without a verdict yet, in archive order.
    pub fn unvalidated(&self, archive: &[ArchiveMember]) -> Vec<Design> {
        archive
            .iter()
            .filter(|m| self.verdicts.get(&m.design).is_none())
            .map(|m| m.design.clone())
            .collect()
    }

    /// The verdicts of the validated designs of `archive`, counted (for the hint line).
    pub fn front_summary(&self, archive: &[ArchiveMember]) -> String {
        let known: Vec<&DesignVerdict> = archive
            .iter()
            .filter_map(|m| self.verdicts.get(&m.design))
            .collect();
        let count = |v: Verdict| known.iter().filter(|d| d.verdict == v).count();
        // At most 76 characters up to 3-digit counts: the hint line of an 80-column terminal.
        format!(
            "verdicts of {} validated designs: {} met, {} missed, {} undecided",
            known.len(),
            count(Verdict::Met),
            count(Verdict::Missed),
            count(Verdict::Undecided)
        )
    }
}
