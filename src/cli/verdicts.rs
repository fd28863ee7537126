//! The Monte Carlo run count of `simulate` and `run --flight-check` (`--runs auto|N`,
//! `--max-runs`) and the text of the verdicts it leads to.

use super::CliError;
use crate::model::text::fixed;
use crate::simulate::{Interval, Verdict};
use std::str::FromStr;

/// The largest fixed `--runs`.
pub const MAX_RUNS: usize = 10_000;
/// The first batch of `--runs auto`: the smallest `--max-runs`.
pub const FIRST_BATCH: usize = 100;
/// The default `--max-runs`.
pub const DEFAULT_MAX_RUNS: usize = 3200;
/// The largest `--max-runs`.
pub const MAX_MAX_RUNS: usize = 100_000;

/// `--runs`: `auto` (batches until decided) or a fixed count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunsArg {
    /// Fly batches until every verdict is decided, up to `--max-runs`.
    Auto,
    /// Exactly this many runs per baseline.
    Fixed(usize),
}

impl FromStr for RunsArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "auto" {
            return Ok(RunsArg::Auto);
        }
        match s.parse::<usize>() {
            Ok(n) if (1..=MAX_RUNS).contains(&n) => Ok(RunsArg::Fixed(n)),
            _ => Err(format!(
                "expected `auto` or a number of runs from 1 to {MAX_RUNS}, got `{s}`"
            )),
        }
    }
}

/// The first batch and the cap of `--runs` and `--max-runs` (`None`: a fixed count); a cap
/// below the first batch or above `MAX_MAX_RUNS` (100000), or a cap with a fixed count, is refused.
pub fn run_counts(
    runs: RunsArg,
    max_runs: Option<usize>,
) -> Result<(usize, Option<usize>), CliError> {
    match (runs, max_runs) {
        (RunsArg::Fixed(_), Some(_)) => Err(CliError::input(
            "--max-runs needs --runs auto (a fixed --runs N flies exactly N runs)",
        )),
        (RunsArg::Fixed(n), None) => Ok((n, None)),
        (RunsArg::Auto, cap) => {
            let cap = cap.unwrap_or(DEFAULT_MAX_RUNS);
            if (FIRST_BATCH..=MAX_MAX_RUNS).contains(&cap) {
                Ok((FIRST_BATCH, Some(cap)))
            } else {
                Err(CliError::input(format!(
                    "--max-runs must be from {FIRST_BATCH} (the first batch of --runs auto) \
                     to {MAX_MAX_RUNS}, got {cap}"
                )))
            }
        }
    }
}

/// `0.97–1.02`, 3 decimals.
pub fn range_text(i: &Interval) -> String {
    format!("{}–{}", fixed(i.lower, 3), fixed(i.upper, 3))
}

/// A verdict with its interval: `met (0.912–0.951)`, `missed (1.05–1.21)`, or for an
/// undecided one how close it is: `undecided: 0.970–1.020 after 3200 runs: at its
/// constraint` when the cap `cap` was reached, `... after 100 runs` otherwise.
pub fn verdict_text(v: Verdict, i: &Interval, runs: usize, cap: Option<usize>) -> String {
    match v {
        Verdict::Met | Verdict::Missed => format!("{} ({})", v.name(), range_text(i)),
        Verdict::Undecided => {
            let at_cap = cap.is_some_and(|c| runs >= c);
            format!(
                "undecided: {} after {runs} runs{}",
                range_text(i),
                if at_cap { ": at its constraint" } else { "" }
            )
        }
    }
}

/// A verdict's name for a table cell: `met`, `MISSED` (it stands out as `NO` does) or `undecided`.
pub fn verdict_cell(v: Verdict) -> &'static str {
    match v {
        Verdict::Met => "met",
        Verdict::Missed => "MISSED",
        Verdict::Undecided => "undecided",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_parse() {
        assert_eq!("auto".parse(), Ok(RunsArg::Auto));
        assert_eq!("100".parse(), Ok(RunsArg::Fixed(100)));
        assert!("0".parse::<RunsArg>().is_err());
        assert!("10001".parse::<RunsArg>().is_err());
        assert!("many".parse::<RunsArg>().is_err());
    }

    #[test]
    fn the_cap_lies_between_the_first_batch_and_100000() {
        assert_eq!(
            run_counts(RunsArg::Auto, None).ok(),
            Some((100, Some(3200)))
        );
        assert_eq!(
            run_counts(RunsArg::Auto, Some(100)).ok(),
            Some((100, Some(100)))
        );
        assert_eq!(run_counts(RunsArg::Fixed(7), None).ok(), Some((7, None)));
        for bad in [99, 100_001] {
            let e = run_counts(RunsArg::Auto, Some(bad)).unwrap_err();
            assert!(
                e.message.contains("--max-runs must be from 100"),
                "{}",
                e.message
            );
        }
        assert!(run_counts(RunsArg::Fixed(7), Some(200)).is_err());
    }

    #[test]
    fn an_undecided_verdict_at_the_cap_says_so() {
        let i = Interval {
            lower: 0.97,
            upper: 1.02,
            bias_corrected: 0.99,
            std_error: 0.01,
        };
        assert_eq!(
            verdict_text(Verdict::Undecided, &i, 3200, Some(3200)),
            "undecided: 0.970–1.020 after 3200 runs: at its constraint"
        );
        assert_eq!(
            verdict_text(Verdict::Undecided, &i, 100, None),
            "undecided: 0.970–1.020 after 100 runs"
        );
        assert_eq!(
            verdict_text(Verdict::Met, &i, 100, None),
            "met (0.970–1.020)"
        );
    }
}
