//! The command line: clap subcommands, each a thin shell over the library.

mod bench;
mod evaluate;
mod files;
pub mod output;
mod plot;
mod run;
mod simulate;
mod tui;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

pub use files::load_scenario;
pub use simulate::SimulateArgs;

/// A failure of a command: the message for stderr and the exit code.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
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
    about = "Pareto-optimal sensor configuration and integration architecture for multi-UAV cooperative navigation.\n\nWith no command, opens the explorer on the embedded paper scenario."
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
}

/// Arguments of `coopnav run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Random seed (default: the scenario's optimizer.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Archive file to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Overwrite an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Neighbourhood operator: adaptive (default) or paper.
    #[arg(long)]
    pub neighbourhood: Option<String>,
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
