//! `run --flight-check`: after the run, every front design is flown in the Monte Carlo of
//! `coopnav simulate` (`--runs auto`, formation keeping, seed 1) and gets its verdict; the
//! archive records them in a `[flight_check]` table (docs/spec.md#flight-check), and with
//! `--flight-check drop` leaves out the designs whose verdict is `missed`.

use super::super::simulate::with_progress;
use super::super::verdicts::{DEFAULT_MAX_RUNS, FIRST_BATCH};
use crate::model::text::fixed;
use crate::model::{ArchiveFile, Scenario};
use crate::simulate::{DesignVerdict, Settings, Verdict, validate_front};
use clap::ValueEnum;
use std::fmt::Write as _;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The seed of the flight check's runs (`simulate`'s default, so that `simulate --archive`
/// repeats them).
pub(super) const SEED: u64 = 1;

/// What `--flight-check` does with a `missed` design.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlightCheck {
    /// Keep it, marked `missed` in the `[flight_check]` table.
    Mark,
    /// Leave it out of the archive (the table counts it).
    Drop,
}

/// The outcome of a flight check: one verdict per solution kept, and how many were dropped.
pub(super) struct Checked {
    verdicts: Vec<DesignVerdict>,
    dropped: usize,
    mode: FlightCheck,
}

/// Flies every solution of `file` (see the module documentation), drops the missed ones with
/// [`FlightCheck::Drop`], and says what it found on stderr. `None` (and `file` untouched)
/// when `cancel` was set (a signal) before it finished.
pub(super) fn check(
    scenario: &Scenario,
    file: &mut ArchiveFile,
    mode: FlightCheck,
    cancel: &AtomicBool,
) -> Option<Checked> {
    let start = Instant::now();
    let designs: Vec<_> = file.solutions.iter().map(|s| s.design.clone()).collect();
    let settings = Settings {
        max_runs: Some(DEFAULT_MAX_RUNS),
        ..Settings::new(scenario, FIRST_BATCH, SEED)
    };
    let verdicts = with_progress("runs", |progress| {
        validate_front(scenario, &designs, &settings, progress, cancel)
    })
    .ok()?;
    let count = |v: Verdict| verdicts.iter().filter(|d| d.verdict == v).count();
    let (met, missed, undecided) = (
        count(Verdict::Met),
        count(Verdict::Missed),
        count(Verdict::Undecided),
    );
    eprintln!(
        "coopnav: flight check: {met} met, {missed} missed{}, {undecided} undecided \
         ({} designs, {} s)",
        if mode == FlightCheck::Drop && missed > 0 {
            " (dropped)"
        } else {
            ""
        },
        verdicts.len(),
        fixed(start.elapsed().as_secs_f64(), 1)
    );
    let mut kept = Vec::with_capacity(verdicts.len());
    let mut solutions = Vec::with_capacity(verdicts.len());
    for (s, v) in std::mem::take(&mut file.solutions)
        .into_iter()
        .zip(verdicts)
    {
        if mode == FlightCheck::Drop && v.verdict == Verdict::Missed {
            continue;
        }
        solutions.push(s);
        kept.push(v);
    }
    file.solutions = solutions;
    Some(Checked {
        dropped: missed * usize::from(mode == FlightCheck::Drop),
        verdicts: kept,
        mode,
    })
}

impl Checked {
    /// The `[flight_check]` table (TOML, after the `[run]` table).
    pub fn table(&self) -> String {
        let names: Vec<String> = self
            .verdicts
            .iter()
            .map(|v| format!("\"{}\"", v.verdict.name()))
            .collect();
        let numbered = |want: Verdict| -> Vec<String> {
            let each = self.verdicts.iter().enumerate();
            each.filter(|(_, v)| v.verdict == want)
                .map(|(k, _)| (k + 1).to_string())
                .collect()
        };
        let runs: Vec<String> = self.verdicts.iter().map(|v| v.runs.to_string()).collect();
        let mut out =
            String::from("\n[flight_check]  # Monte Carlo verdicts (docs/spec.md#flight-check)\n");
        let _ = writeln!(
            out,
            "mode = \"{}\"",
            match self.mode {
                FlightCheck::Mark => "mark",
                FlightCheck::Drop => "drop",
            }
        );
        let _ = writeln!(out, "seed = {SEED}");
        let _ = writeln!(out, "first_batch = {FIRST_BATCH}");
        let _ = writeln!(out, "max_runs = {DEFAULT_MAX_RUNS}");
        let _ = writeln!(
            out,
            "verdicts = [{}]  # one per [[solution]], in order",
            names.join(", ")
        );
        let _ = writeln!(
            out,
            "runs = [{}]  # the most runs a baseline flew",
            runs.join(", ")
        );
        let _ = writeln!(
            out,
            "missed = [{}]  # solution numbers",
            numbered(Verdict::Missed).join(", ")
        );
        let _ = writeln!(
            out,
            "undecided = [{}]  # solution numbers",
            numbered(Verdict::Undecided).join(", ")
        );
        let _ = writeln!(
            out,
            "dropped = {}  # missed solutions left out",
            self.dropped
        );
        out
    }
}
