//! `coopnav simulate`: Monte Carlo validation of one design, as a table or JSON.

use super::{CliError, CliResult, SimulateArgs, output};
use crate::model::Scenario;
use crate::simulate::{SimulationReport, simulate};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};

/// Runs the command.
pub fn run(args: SimulateArgs) -> CliResult {
    let (scenario, design) = args.target.load()?;
    if args.runs == 0 {
        return Err(CliError::input("--runs must be at least 1"));
    }
    let show_progress = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize| {
        // About a hundred redraws whatever the number of runs.
        if show_progress && (done == total || done.is_multiple_of((total / 100).max(1))) {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r{}", progress_bar(done, total));
            let _ = err.flush();
        }
    };
    let report = simulate(&scenario, &design, args.runs, args.seed, &progress);
    if show_progress {
        eprint!("\r\x1b[2K");
    }
    if args.json {
        let text = serde_json::to_string(&report)
            .map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))?;
        output::print(&format!("{text}\n"))
    } else {
        output::print(&table(&scenario, &report))
    }
}

/// `simulating [######------] 37/200 runs`.
fn progress_bar(done: usize, total: usize) -> String {
    const WIDTH: usize = 30;
    let filled = (done * WIDTH)
        .checked_div(total)
        .unwrap_or(WIDTH)
        .min(WIDTH);
    format!(
        "simulating [{}{}] {done}/{total} runs",
        "#".repeat(filled),
        "-".repeat(WIDTH - filled)
    )
}

/// The readable report.
pub fn table(scenario: &Scenario, r: &SimulationReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Monte Carlo validation on scenario `{}`: {} runs per baseline, seed {}, window epochs {}..={}",
        scenario.name, r.runs, r.seed, r.first_epoch, r.last_epoch
    );
    let _ = writeln!(
        out,
        "NEES: 6 states, averaged over the runs at each epoch; 95% bounds [{:.3}, {:.3}]",
        r.nees_lower, r.nees_upper
    );
    let yes = |b: bool| if b { "yes" } else { "NO" };
    for (b, bv) in r.baselines.iter().enumerate() {
        let _ = writeln!(
            out,
            "\nBaseline {} `{}` ({}): filters consistent: {}; requirement met in simulation: {} (covariance analysis: {})",
            b + 1,
            bv.name,
            bv.architecture.name(),
            yes(bv.consistent),
            yes(bv.requirement_met),
            yes(bv.predicted_requirement_met)
        );
        let _ = writeln!(
            out,
            "  UAV  rms pos  pred pos  filt pos  rms vel  pred vel  filt vel   excess  NEES mean  NEES max  inside  above  ratio sim  ratio pred"
        );
        for (i, u) in bv.uavs.iter().enumerate() {
            let _ = writeln!(
                out,
                "  {:>3}  {:>7.4}  {:>8.4}  {:>8.4}  {:>7.4}  {:>8.4}  {:>8.4}  {:>7.3}  {:>9.3}  {:>8.3}  {:>6.2}  {:>5.2}  {:>9.4}  {:>10.4}",
                i + 1,
                u.rms_position,
                u.predicted_position_std,
                u.filter_position_std,
                u.rms_velocity,
                u.predicted_velocity_std,
                u.filter_velocity_std,
                u.excess,
                u.nees_mean,
                u.nees_max,
                u.nees_inside,
                u.nees_above,
                u.sample_ratio,
                u.predicted_ratio
            );
        }
        for f in &bv.filters {
            let uavs: Vec<String> = f.members.iter().map(|i| (i + 1).to_string()).collect();
            let _ = writeln!(
                out,
                "  filter on UAV {} (UAV {}{}): {}",
                f.host + 1,
                uavs.join(", "),
                if f.interaction {
                    ", with interaction"
                } else {
                    ""
                },
                if f.consistent {
                    "consistent"
                } else {
                    "INCONSISTENT"
                }
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::progress_bar;

    #[test]
    fn progress_bar_fills() {
        assert_eq!(
            progress_bar(0, 10),
            format!("simulating [{}] 0/10 runs", "-".repeat(30))
        );
        assert_eq!(
            progress_bar(5, 10),
            format!(
                "simulating [{}{}] 5/10 runs",
                "#".repeat(15),
                "-".repeat(15)
            )
        );
        assert_eq!(
            progress_bar(10, 10),
            format!("simulating [{}] 10/10 runs", "#".repeat(30))
        );
    }
}
