//! The command line: clap subcommands, each a thin shell over the library.

mod bench;
mod evaluate;
mod exact;
mod files;
mod interrupt;
mod merge;
pub mod output;
mod plot;
mod run;
mod simulate;
mod status_log;
mod tui;
mod verdicts;

use crate::model::scenario::{MAX_CHAINS, MAX_POPULATION};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

pub use files::load_scenario;
pub use simulate::SimulateArgs;
// What the Python bindings (python/) reuse of the commands, so that both give the same numbers
// and refuse the same input.
pub use evaluate::evaluation_json;
pub use simulate::to_json as simulation_json;
pub use verdicts::{RunsArg, run_counts};

/// A failure of a command: the message for stderr and the exit code.
#[derive(Debug)]
pub struct CliError {
    /// The message, printed as `coopnav: <message>` (nothing when empty).
    pub message: String,
    /// The process exit code.
    pub code: i32,
}

impl CliError {
    /// Bad input (a file, a value, an argument): exit code 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 2,
        }
    }

    /// Anything else that went wrong: exit code 1.
    pub fn failure(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 1,
        }
    }

    /// The reader of standard output has gone away: stop quietly, exit code 0.
    pub fn reader_gone() -> Self {
        Self {
            message: String::new(),
            code: 0,
        }
    }
}

impl From<crate::model::FileError> for CliError {
    fn from(e: crate::model::FileError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<crate::files::WriteError> for CliError {
    fn from(e: crate::files::WriteError) -> Self {
        if e.is_input() {
            CliError::input(e.to_string())
        } else {
            CliError::failure(e.to_string())
        }
    }
}

/// The result of a command.
pub type CliResult = Result<(), CliError>;

#[derive(Parser, Debug)]
#[command(
    name = "coopnav",
    version,
    about = concat!(
        "Pareto-optimal sensor configuration and integration architecture for multi-UAV ",
        "cooperative navigation.\n\nWith no command, opens the explorer on the embedded ",
        "paper scenario."
    )
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the terminal explorer (the default).
    Tui(TuiArgs),
    /// Run the optimizer headless and write the archive.
    Run(RunArgs),
    /// Evaluate one design (or one archive solution) against a scenario.
    ///
    /// Prints the objectives and, per baseline, the architecture class, the filters with their
    /// local and interaction measurements and each UAV's worst ratio (<= 1 meets the
    /// requirement). With --json, one JSON object (docs/spec.md §7). The model, the file formats
    /// and the JSON are specified in docs/spec.md.
    Evaluate(EvaluateArgs),
    /// Measure evaluations per second on given designs (one thread).
    Bench(BenchArgs),
    /// Draw the archive's 2-D Pareto projections as SVG files.
    Plot(PlotArgs),
    /// Monte Carlo validation: fly the scenario and run the design's real filters
    ///
    /// Columns of the table, per UAV, over the window epochs settle_steps..=horizon_steps:
    ///   rms pos, rms vel    2-D RMS error of the filters' estimates in the runs
    ///   pred pos, pred vel  the same predicted by the covariance analysis
    ///   filt pos, filt vel  the same from the filters' own reported covariances
    ///   excess              lambda_max(W (C - P) W), W = Req^(-1/2), C the simulated errors'
    ///                       second moment, P the predicted covariance: how far the error
    ///                       exceeds the prediction in its worst direction, in units of the
    ///                       requirement (<= 0 up to sampling noise when the prediction holds)
    ///   NEES mean, max      the 6-state NEES averaged over the runs at each epoch: its mean
    ///                       and largest value over the window (6 for a consistent filter)
    ///   inside              fraction of window epochs whose run-averaged NEES lies inside the
    ///                       95% chi-square bounds (about 0.95 for a consistent filter)
    ///   above               fraction of window epochs above the upper bound (overconfidence)
    ///   ratio sim, pred     the requirement's ratio of C and of P (<= 1 meets it)
    /// Then, per baseline, how far the flight left the nominal trajectory: per UAV the RMS and
    /// largest position deviation, per pair the distance and bearing deviations.
    /// The UAVs keep formation by feedback on their own estimates (--truth open-loop: they
    /// drift). --archive F: one row per solution (predicted / simulated worst ratio per
    /// baseline, met, consistent).
    /// Method and interpretation: docs/validation.md.
    #[command(verbatim_doc_comment)]
    Simulate(SimulateArgs),
    /// Merge archives of one scenario into their non-dominated union (re-evaluated).
    Merge(MergeArgs),
    /// The exact Pareto front of a small scenario (2 to 4 UAVs), with a certificate.
    ///
    /// Writes an archive (as `run`) with a [certificate] table: the size of the space, the
    /// candidates each proven rule removed, the analyses, wall and CPU time (docs/model.md,
    /// "Exact search"). --check F re-verifies such an archive.
    Exact(ExactArgs),
}

/// Arguments of `coopnav tui`.
#[derive(Args, Debug, Default)]
pub struct TuiArgs {
    /// Scenario file (default: the embedded paper scenario).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Random seed (default: the scenario's optimizer.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where exported designs are written.
    #[arg(long, default_value = "designs")]
    pub export_dir: PathBuf,
    /// Neighbourhood operator: adaptive (default) or paper.
    #[arg(long)]
    pub neighbourhood: Option<String>,
    /// Draw points with plain characters instead of Braille dots.
    #[arg(long)]
    pub dot_marker: bool,
    /// Open a finished or merged archive file for exploration (paused; space or r continues
    /// optimizing warm from it).
    #[arg(long)]
    pub archive: Option<PathBuf>,
    /// How much search (as `coopnav run --effort`): quick, default, thorough, schedule or a
    /// multiple of the default (default: the scenario's optimizer.effort).
    #[arg(long, value_parser = crate::model::Effort::parse)]
    pub effort: Option<crate::model::Effort>,
}

/// Arguments of `coopnav run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (with --resume: optional, checked against the checkpoint's copy).
    #[arg(long, required_unless_present = "resume")]
    pub scenario: Option<PathBuf>,
    /// Write the whole optimizer state to FILE (atomically) at the start, every
    /// --checkpoint-every seconds, on SIGINT/SIGTERM/SIGHUP and at the end, so the run can be
    /// resumed with --resume.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Seconds between two checkpoints (default 300; needs --checkpoint or --resume).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub checkpoint_every: Option<f64>,
    /// Continue the run saved in checkpoint FILE (and keep checkpointing to it, unless
    /// --checkpoint names another file); --out defaults to the run's own, which is replaced
    /// only when it holds the run's own archive (or with --force).
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Start warm from archive FILE (a merge of earlier runs of the scenario): its designs
    /// are re-evaluated and seed the run's archive and chains. Refused with --resume (a
    /// checkpoint of such a run keeps that archive).
    #[arg(long, value_name = "ARCHIVE", conflicts_with = "resume")]
    pub from: Option<PathBuf>,
    /// Random seed (default: the scenario's optimizer.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Archive file to write (claimed before the run starts; a symlink is followed).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Overwrite an existing --out or --checkpoint file (never a directory or a device; an
    /// empty file that no process holds is replaced without it).
    #[arg(long)]
    pub force: bool,
    /// Neighbourhood operator: adaptive (default) or paper.
    #[arg(long)]
    pub neighbourhood: Option<String>,
    /// Annealing chains (default: the scenario's optimizer.chains; 1 is the paper's
    /// single-chain Algorithm 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_CHAINS as u64))]
    pub chains: Option<u64>,
    /// Worker threads (default: every core; more than 4 per core are capped, with a warning).
    /// The archive does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Search algorithm: annealing or nsga2 (default: the scenario's optimizer.algorithm).
    #[arg(long)]
    pub algorithm: Option<String>,
    /// Population size of nsga2 (default: the scenario's optimizer.population; refused for
    /// an annealing run).
    #[arg(long, value_parser = clap::value_parser!(u64).range(4..=MAX_POPULATION as u64))]
    pub population: Option<u64>,
    /// Hypervolume reference point `cost,comm,comp` (default: coopnav's own, from the scenario).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    pub reference_point: Option<[f64; 3]>,
    /// How much search: quick, default (follows the genome's length), thorough, schedule (the
    /// scenario's `[optimizer]` schedule as written) or a multiple of the default (default: the
    /// scenario's optimizer.effort).
    #[arg(long, value_parser = crate::model::Effort::parse)]
    pub effort: Option<crate::model::Effort>,
    /// End the annealing at the first level end after N covariance analyses (deterministic).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_evaluations: Option<u64>,
    /// End the annealing after SECONDS of this session (the archive then depends on the
    /// machine: not deterministic).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub time_limit: Option<f64>,
    /// Optimize against M times every requirement, 0 < M <= 1 (default: the scenario's
    /// analysis.margin, 1), so that the designs keep room to spare in flight.
    // A negative value after a space (`--margin -0.5`) is the value, so that it gets the
    // range's message rather than clap's "unexpected argument".
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub margin: Option<f64>,
    /// After the run, fly every front design in the Monte Carlo (`simulate --runs auto`) and
    /// record its verdict in the archive's `[flight_check]` table; `drop` leaves out the
    /// designs whose verdict is `missed`.
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "mark",
          value_name = "mark|drop")]
    pub flight_check: Option<run::flight_check::FlightCheck>,
}

/// Parses a positive, finite number of seconds.
fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a positive number of seconds, got `{s}`")),
    }
}

/// The largest coordinate of a hypervolume reference point. Every objective is >= 0, so
/// each span of the dominated region is at most this and the hypervolume at most its cube,
/// 1e300, which float64 holds (up to 1.8e308): the printed and archived hypervolume is
/// always finite (docs/spec.md#output-conventions).
pub const MAX_REFERENCE: f64 = 1e100;

/// Parses `x,y,z`: three finite numbers above 0 and at most [`MAX_REFERENCE`].
fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || {
        format!(
            "expected three numbers `x,y,z` (sensor cost, communication, computation), got `{}`",
            crate::model::text::name(s)
        )
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut p = [0.0; 3];
    for (k, t) in parts.iter().enumerate() {
        p[k] = t.parse::<f64>().map_err(|_| bad())?;
    }
    check_reference_point(p)?;
    Ok(p)
}

/// Refuses a reference point with a coordinate that is not finite, not above 0 or above
/// [`MAX_REFERENCE`] (the message names the first such coordinate).
pub fn check_reference_point(p: [f64; 3]) -> Result<(), String> {
    const AXES: [&str; 3] = ["sensor cost", "communication", "computation"];
    for (k, x) in p.iter().enumerate() {
        if !(x.is_finite() && *x > 0.0 && *x <= MAX_REFERENCE) {
            return Err(format!(
                "the reference point's {} is {}; each coordinate must be above 0 and at most \
                 1e100",
                AXES[k],
                crate::model::text::number(*x)
            ));
        }
    }
    Ok(())
}

/// A scenario and one design of it (a design file, or a solution of an archive).
#[derive(Args, Debug)]
pub struct DesignArgs {
    /// Scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Design file, or an archive file with --index.
    #[arg(long)]
    pub design: PathBuf,
    /// 1-based solution number when --design is an archive.
    #[arg(long)]
    pub index: Option<usize>,
}

impl DesignArgs {
    /// Loads the scenario and the design.
    pub fn load(&self) -> Result<(crate::model::Scenario, crate::model::Design), CliError> {
        let scenario = load_scenario(Some(&self.scenario))?;
        let design = evaluate::load_design(&self.design, &scenario, self.index)?;
        Ok((scenario, design))
    }
}

/// Arguments of `coopnav evaluate`.
#[derive(Args, Debug)]
pub struct EvaluateArgs {
    #[command(flatten)]
    pub target: DesignArgs,
    /// Print the JSON object of docs/spec.md §7.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `coopnav bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Design or archive files (every solution of an archive is used).
    #[arg(long, num_args = 1.., required = true)]
    pub designs: Vec<PathBuf>,
    /// Seconds to run.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// Keep the evaluator's caches between evaluations (by default every evaluation starts
    /// cold, so the figure is the cost of a design never seen before).
    #[arg(long)]
    pub warm: bool,
    /// Evaluate a random walk of small moves (the optimizer's adaptive operator, seed 1) from
    /// each design, 100 steps from each in turn, with the caches kept: the cost of the
    /// candidates a run evaluates.
    #[arg(long)]
    pub walk: bool,
    /// Time the early-exit feasibility check instead of the full evaluation.
    #[arg(long)]
    pub feasibility: bool,
    /// Keep the analyses on the portable code, without the AVX2 instructions used when the
    /// CPU has them (the same numbers; to measure what the vector instructions give).
    #[arg(long)]
    pub portable: bool,
}

/// Arguments of `coopnav plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Archive file written by `coopnav run`.
    #[arg(long)]
    pub archive: PathBuf,
    /// Scenario file the archive was found for (default: the shipped scenario the archive
    /// names in its `scenario` key; refused when it names another).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Directory for the SVG files (created when missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Hypervolume reference point `cost,comm,comp` for the printed hypervolume (default:
    /// coopnav's own, from the scenario).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    pub reference_point: Option<[f64; 3]>,
}

/// Arguments of `coopnav merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Archive files written by `coopnav run` (or by an earlier merge).
    #[arg(required = true, num_args = 1..)]
    pub archives: Vec<PathBuf>,
    /// The merged archive to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Scenario file of the archives (default: the embedded paper scenario).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Take the stored objective values as they are instead of re-evaluating every solution.
    #[arg(long)]
    pub trust: bool,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `coopnav exact`.
#[derive(Args, Debug)]
pub struct ExactArgs {
    /// Scenario file (with --check: optional, default the shipped scenario the archive names;
    /// with --resume: optional, checked against the checkpoint's copy).
    #[arg(long, required_unless_present_any = ["check", "resume"])]
    pub scenario: Option<PathBuf>,
    /// Archive file to write (with --resume: default the checkpoint's).
    #[arg(long, required_unless_present_any = ["check", "resume"])]
    pub out: Option<PathBuf>,
    /// Write the search's state to FILE (atomically) after every batch of SCs, so that a
    /// search stopped by a signal or a time limit continues with --resume FILE.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Continue the search whose checkpoint is FILE (and keep checkpointing to it).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["check", "checkpoint"])]
    pub resume: Option<PathBuf>,
    /// Search part K of M (1-based): disjoint parts whose merge (`coopnav merge`) is the front.
    #[arg(long, value_name = "K/M", value_parser = parse_part)]
    pub part: Option<(u64, u64)>,
    /// Worker threads (default: every core). The front and the counts do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Hypervolume reference point `cost,comm,comp` (default: coopnav's own, from the scenario).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point)]
    pub reference_point: Option<[f64; 3]>,
    /// Re-verify the archive F written by `exact` (or merged from its parts).
    #[arg(
        long,
        value_name = "F",
        conflicts_with_all = ["out", "part", "threads", "force", "checkpoint"]
    )]
    pub check: Option<PathBuf>,
}

/// Parses `K/M` with 1 <= K <= M <= 1,000,000.
fn parse_part(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("expected K/M with 1 <= K <= M <= 1000000, got `{s}`");
    let (k, m) = s.split_once('/').ok_or_else(bad)?;
    let k: u64 = k.trim().parse().map_err(|_| bad())?;
    let m: u64 = m.trim().parse().map_err(|_| bad())?;
    if k == 0 || k > m || m > 1_000_000 {
        return Err(bad());
    }
    Ok((k, m))
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        None => tui::run(TuiArgs {
            export_dir: PathBuf::from("designs"),
            ..TuiArgs::default()
        }),
        Some(Command::Tui(a)) => tui::run(a),
        Some(Command::Run(a)) => run::run(a),
        Some(Command::Evaluate(a)) => evaluate::run(a),
        Some(Command::Bench(a)) => bench::run(a),
        Some(Command::Plot(a)) => plot::run(a),
        Some(Command::Simulate(a)) => simulate::run(a),
        Some(Command::Merge(a)) => merge::run(a),
        Some(Command::Exact(a)) => exact::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            if !e.message.is_empty() {
                eprintln!("coopnav: {}", e.message);
            }
            e.code
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{parse_part, parse_point};

    #[test]
    fn parts_parse() {
        assert_eq!(parse_part("2/5"), Ok((2, 5)));
        for bad in ["", "0/3", "4/3", "1/0", "1/2000000", "a/b", "3"] {
            assert!(parse_part(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn reference_points_parse() {
        assert_eq!(parse_point("2800,40,4000"), Ok([2800.0, 40.0, 4000.0]));
        assert_eq!(parse_point(" 1.5, 2 ,3e3"), Ok([1.5, 2.0, 3000.0]));
        assert_eq!(parse_point("1e100,1e-300,1"), Ok([1e100, 1e-300, 1.0]));
        for bad in [
            "",
            "1,2",
            "1,2,3,4",
            "1,x,3",
            "1,inf,3",
            "1,,3",
            "0,1,1",
            "1,-2,3",
            "1,1,1.1e100",
            "1e308,1e308,1e308",
        ] {
            assert!(parse_point(bad).is_err(), "{bad}");
        }
    }
}
