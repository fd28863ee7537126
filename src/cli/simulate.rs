//! `coopnav simulate`: Monte Carlo validation of one design (a table or JSON), or of every
//! solution of an archive (one row per solution).

use super::evaluate::load_design;
use super::status_log::StatusLog;
use super::verdicts::{RunsArg, run_counts, verdict_cell, verdict_text};
use super::{CliError, CliResult, output};
use crate::model::archive_file::archive_from_toml_str;
use crate::model::fingerprint::fingerprint;
use crate::model::scenario::SEPARATION_RANGE;
use crate::model::text::{fixed, name, number};
use crate::model::{ArchiveFile, Scenario, read_text};
use crate::simulate::{
    BaselineValidation, Controller, DesignVerdict, FlightDeviation, Settings, Truth, Update,
    Validation, Verdict, validate, validate_front,
};
use crate::sync::lock;
use clap::{Args, ValueEnum};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Arguments of `coopnav simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Design file, or an archive file with --index (the full report of one design).
    #[arg(long, required_unless_present = "archive", conflicts_with = "archive")]
    pub design: Option<PathBuf>,
    /// Archive file: validate every solution (or the one picked by --index), one row each.
    #[arg(long)]
    pub archive: Option<PathBuf>,
    /// 1-based solution number of an archive.
    #[arg(long)]
    pub index: Option<usize>,
    /// Monte Carlo runs per baseline: `auto` flies batches of 100, 200, 400, ... runs until
    /// every verdict is decided or --max-runs is reached; a number (1 to 10000) flies exactly
    /// that many.
    #[arg(long, default_value = "auto", value_name = "auto|N")]
    pub runs: RunsArg,
    /// The cap of `--runs auto`, 100 to 100000 (default 3200).
    #[arg(long, value_name = "N")]
    pub max_runs: Option<usize>,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// How the simulated UAVs fly.
    #[arg(long, value_enum, default_value_t = TruthArg::FormationKeeping)]
    pub truth: TruthArg,
    /// Feedback gains `KP,KV,KA` of the formation-keeping law u = -K (x̂ - x_nom) on each axis
    /// (default: the LQR gains of docs/validation.md).
    #[arg(long, value_name = "KP,KV,KA")]
    pub gains: Option<String>,
    /// Opt-in filter gate, m: fuse no relative measurement (range, bearing) between UAVs whose
    /// estimates are closer than this (default 0: the filters of the covariance analysis).
    #[arg(long, default_value_t = 0.0, value_name = "M")]
    pub min_separation: f64,
    /// How the simulated filters apply an update: `iterated` relinearises an update whose
    /// innovations exceed 3 standard deviations (the iterated EKF, at most 20
    /// linearisations), `ekf` never does.
    #[arg(long, value_enum, default_value_t = FilterArg::Iterated)]
    pub filter: FilterArg,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The `--truth` values.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TruthArg {
    /// Each UAV follows its nominal trajectory under feedback on its own filter's estimate.
    FormationKeeping,
    /// No control: the UAVs drift under process noise (the earlier behaviour).
    OpenLoop,
}

/// The `--filter` values.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterArg {
    /// The EKF, relinearised when an innovation is implausible (the default).
    Iterated,
    /// The textbook EKF, linearised once at the prior.
    Ekf,
}

/// Runs the command.
pub fn run(args: SimulateArgs) -> CliResult {
    let scenario = Scenario::load(&args.scenario)?;
    let (runs, max_runs) = run_counts(args.runs, args.max_runs)?;
    // The scenario key's range (docs/spec.md §1): the gate is the same rule either way.
    if !SEPARATION_RANGE.contains(args.min_separation) {
        return Err(CliError::input(format!(
            "--min-separation must be a distance from 0 to 1e6 m, got {}",
            number(args.min_separation)
        )));
    }
    let settings = Settings {
        runs,
        max_runs,
        seed: args.seed,
        truth: truth(&args, scenario.dynamics.dt)?,
        min_separation: args.min_separation,
        update: match args.filter {
            FilterArg::Iterated => Update::Iterated,
            FilterArg::Ekf => Update::Ekf,
        },
    };
    match (&args.design, &args.archive) {
        (Some(design), _) => validate_design(&args, &scenario, &settings, design),
        (None, Some(path)) => validate_archive(&args, &scenario, &settings, path),
        (None, None) => Err(CliError::input("give --design D or --archive F")),
    }
}

/// The full report of one design (`--design`).
fn validate_design(
    args: &SimulateArgs,
    scenario: &Scenario,
    settings: &Settings,
    design: &Path,
) -> CliResult {
    let design = load_design(design, scenario, args.index)?;
    let validation = with_progress("runs", |progress| {
        validate(
            scenario,
            &design,
            settings,
            progress,
            &AtomicBool::new(false),
        )
    })
    .map_err(|e| CliError::failure(e.to_string()))?;
    if args.json {
        output::print(&format!("{}\n", to_json(&validation, settings.max_runs)?))
    } else {
        output::print(&table(scenario, &validation, settings.max_runs))
    }
}

/// One row per solution of an archive (`--archive`, or its solution `--index`).
fn validate_archive(
    args: &SimulateArgs,
    scenario: &Scenario,
    settings: &Settings,
    path: &Path,
) -> CliResult {
    let archive = load_archive(path, scenario)?;
    let picked: Vec<usize> = match args.index {
        None => (0..archive.solutions.len()).collect(),
        Some(k) if (1..=archive.solutions.len()).contains(&k) => vec![k - 1],
        Some(k) => {
            return Err(CliError::input(format!(
                "{}: --index {k} is out of range: the archive has {n} solutions (1 to {n})",
                path.display(),
                n = archive.solutions.len()
            )));
        }
    };
    let designs: Vec<_> = picked
        .iter()
        .map(|&k| archive.solutions[k].design.clone())
        .collect();
    let verdicts = with_progress("runs", |progress| {
        validate_front(
            scenario,
            &designs,
            settings,
            progress,
            &AtomicBool::new(false),
        )
    })
    .map_err(|e| CliError::failure(e.to_string()))?;
    let rows: Vec<FrontRow> = picked
        .iter()
        .zip(verdicts)
        .map(|(&k, verdict)| FrontRow {
            index: k + 1,
            objectives: archive.solutions[k].objectives(),
            verdict,
        })
        .collect();
    if args.json {
        output::print(&format!("{}\n", front_json(settings, &rows)?))
    } else {
        output::print(&front_table(scenario, settings, &rows))
    }
}

/// The truth model of `--truth` and `--gains`; gains that are malformed, not finite or
/// unstable are refused.
fn truth(args: &SimulateArgs, dt: f64) -> Result<Truth, CliError> {
    match (args.truth, &args.gains) {
        (TruthArg::OpenLoop, Some(_)) => Err(CliError::input(
            "--gains needs --truth formation-keeping (the open-loop truth has no controller)",
        )),
        (TruthArg::OpenLoop, None) => Ok(Truth::OpenLoop),
        (TruthArg::FormationKeeping, None) => Ok(Truth::formation_keeping(dt)),
        (TruthArg::FormationKeeping, Some(text)) => {
            let gains = parse_gains(text)?;
            Controller::new(dt, gains)
                .map(Truth::FormationKeeping)
                .map_err(|e| CliError::input(format!("--gains: {e}")))
        }
    }
}

/// `KP,KV,KA` as three numbers.
fn parse_gains(text: &str) -> Result<[f64; 3], CliError> {
    let bad = || {
        CliError::input(format!(
            "--gains: expected three numbers KP,KV,KA separated by commas, got `{text}`"
        ))
    };
    let values: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    <[f64; 3]>::try_from(values).map_err(|_| bad())
}

/// Reads an archive made for `scenario`; an archive of another scenario is refused, one made
/// for another version of it (another fingerprint) is read with a warning.
fn load_archive(path: &Path, scenario: &Scenario) -> Result<ArchiveFile, CliError> {
    let text = read_text(path)?;
    let table = toml::from_str::<toml::Table>(&text).ok();
    let named = table
        .as_ref()
        .and_then(|t| t.get("scenario").and_then(|v| v.as_str().map(String::from)));
    let printed = table.as_ref().and_then(|t| {
        t.get("run")
            .and_then(|r| r.get("fingerprint"))
            .and_then(|f| f.as_str().map(String::from))
    });
    if let Some(name) = named
        && name != scenario.name
    {
        return Err(CliError::input(format!(
            "{}: this archive was made for scenario `{name}`, \
             not for `{}` (the --scenario file)",
            path.display(),
            scenario.name
        )));
    }
    let archive = archive_from_toml_str(&text, &path.display().to_string(), scenario)?;
    super::files::warn_if_trusted(
        &path.display().to_string(),
        &text,
        "the objectives shown are the stored ones; the designs are analysed and flown afresh",
    );
    // Same name, other numbers (an edited scenario file): the designs still fit it, so they
    // are flown, but the user hears that they were optimized for another problem.
    let print = fingerprint(scenario);
    if let Some(f) = printed
        && f != print
    {
        eprintln!(
            "coopnav: warning: {}: the archive was made for another version of scenario `{}` \
             (fingerprint {f}; the --scenario file's is {print}); \
             its designs are analysed and flown against the --scenario file",
            path.display(),
            scenario.name,
        );
    }
    if archive.solutions.is_empty() {
        return Err(CliError::input(format!(
            "{}: the archive has no solutions",
            path.display()
        )));
    }
    Ok(archive)
}

/// Runs `work` with its progress on stderr: a bar when stderr is a terminal (about a hundred
/// redraws whatever the total, cleared afterwards), else the status lines of [`StatusLog`].
pub(super) fn with_progress<T>(
    unit: &str,
    work: impl FnOnce(&(dyn Fn(usize, usize) + Sync)) -> T,
) -> T {
    let show = std::io::stderr().is_terminal();
    let start = Instant::now();
    let log = Mutex::new(StatusLog::default());
    let progress = |done: usize, total: usize| {
        if show && (done == total || done.is_multiple_of((total / 100).max(1))) {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r{}", progress_bar(done, total, unit));
            let _ = err.flush();
        } else if !show && done < total {
            lock(&log).offer(start.elapsed(), || status_text(done, total, unit));
        }
    };
    let out = work(&progress);
    if show {
        eprint!("\r\x1b[2K");
    }
    out
}

/// The status line's text without a terminal: `simulating: 37/200 runs`.
fn status_text(done: usize, total: usize, unit: &str) -> String {
    format!("simulating: {done}/{total} {unit}")
}

/// `simulating [######------] 37/200 runs`.
fn progress_bar(done: usize, total: usize, unit: &str) -> String {
    const WIDTH: usize = 30;
    let filled = (done * WIDTH)
        .checked_div(total)
        .unwrap_or(WIDTH)
        .min(WIDTH);
    format!(
        "simulating [{}{}] {done}/{total} {unit}",
        "#".repeat(filled),
        "-".repeat(WIDTH - filled)
    )
}

/// The JSON report of one design: the [`crate::simulate::SimulationReport`] fields, `truth`
/// (with the controller's gains) and, in every baseline, its `flight` deviations.
pub fn to_json(v: &Validation, cap: Option<usize>) -> Result<serde_json::Value, CliError> {
    let mut out = json_value(&v.report)?;
    out["truth"] = json_value(&v.truth)?;
    out["min_separation"] = v.min_separation.into();
    out["max_runs"] = cap.into();
    out["filter"] = json_value(&v.update)?;
    if let Some(baselines) = out["baselines"].as_array_mut() {
        for (b, f) in baselines.iter_mut().zip(&v.flight) {
            b["flight"] = json_value(f)?;
        }
    }
    Ok(out)
}

fn json_value(x: &impl serde::Serialize) -> Result<serde_json::Value, CliError> {
    serde_json::to_value(x).map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))
}

/// One solution of an archive and its verdict.
struct FrontRow {
    /// 1-based.
    index: usize,
    /// Sensor cost, communication, computation.
    objectives: [f64; 3],
    verdict: DesignVerdict,
}

fn truth_line(settings: &Settings) -> String {
    let mut line = match settings.truth {
        Truth::OpenLoop => "truth open-loop".to_string(),
        Truth::FormationKeeping(c) => format!(
            "truth formation-keeping, gains K = [{}, {}, {}]",
            fixed(c.gains[0], 4),
            fixed(c.gains[1], 4),
            fixed(c.gains[2], 4)
        ),
    };
    line.push_str(match settings.update {
        Update::Iterated => "; filters relinearise implausible updates",
        Update::Ekf => "; filters plain EKF",
    });
    if settings.min_separation > 0.0 {
        let _ = write!(
            line,
            "; filters gate relative measurements below {} m",
            number(settings.min_separation)
        );
    }
    line
}

/// `100 runs`, or for `--runs auto` `batches of 100, 200, ... runs until decided, at most 3200`.
fn runs_text(settings: &Settings) -> String {
    match settings.max_runs {
        None => format!("{} runs", settings.runs),
        Some(cap) => format!(
            "batches of {}, {}, ... runs until decided, at most {cap}",
            settings.runs,
            2 * settings.runs
        ),
    }
}

/// The JSON of a front: settings and one object per solution.
fn front_json(settings: &Settings, rows: &[FrontRow]) -> Result<serde_json::Value, CliError> {
    let solutions = rows
        .iter()
        .map(|r| {
            let mut v = json_value(&r.verdict)?;
            v["index"] = r.index.into();
            v["sensor_cost"] = r.objectives[0].into();
            v["communication_cost"] = r.objectives[1].into();
            v["computation_complexity"] = r.objectives[2].into();
            Ok(v)
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    Ok(serde_json::json!({
        "runs": settings.runs,
        "max_runs": settings.max_runs,
        "seed": settings.seed,
        "truth": json_value(&settings.truth)?,
        "min_separation": settings.min_separation,
        "filter": json_value(&settings.update)?,
        "solutions": solutions,
    }))
}

/// The readable table of a front: one row per solution.
fn front_table(scenario: &Scenario, settings: &Settings, rows: &[FrontRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Monte Carlo validation of {} solutions on scenario `{}`: {} per baseline, \
         seed {}, {}",
        rows.len(),
        scenario.name,
        runs_text(settings),
        settings.seed,
        truth_line(settings)
    );
    let _ = writeln!(
        out,
        "ratio: worst over UAVs, predicted by the covariance analysis / simulated \
         ({})",
        windows_text(
            scenario,
            scenario.dynamics.settle_steps.max(1),
            scenario.dynamics.horizon_steps
        )
    );
    let mut header = format!("{:>4}  {:>7}  {:>6}  {:>9}", "#", "sensor", "comm", "comp");
    for b in &scenario.baselines {
        let _ = write!(header, "  {:>17}", format!("{} pred/sim", b.name));
    }
    let _ = write!(header, "  {:>4}  {:>10}", "met", "consistent");
    let _ = write!(header, "  {:>9}  {:>5}", "verdict", "runs");
    for b in &scenario.baselines {
        let _ = write!(header, "  {:>9}", b.name);
    }
    let _ = writeln!(out, "{header}");
    for r in rows {
        let mut line = format!(
            "{:>4}  {:>7}  {:>6}  {:>9}",
            r.index,
            fixed(r.objectives[0], 1),
            fixed(r.objectives[1], 2),
            fixed(r.objectives[2], 1)
        );
        for b in &r.verdict.baselines {
            let _ = write!(
                line,
                "  {:>17}",
                format!(
                    "{} / {}",
                    fixed(b.predicted_ratio, 3),
                    fixed(b.simulated_ratio, 3)
                )
            );
        }
        let _ = write!(
            line,
            "  {:>4}  {:>10}",
            yes(r.verdict.requirement_met),
            yes(r.verdict.consistent)
        );
        let v = &r.verdict;
        let _ = write!(line, "  {:>9}  {:>5}", verdict_cell(v.verdict), v.runs);
        for b in &v.baselines {
            let _ = write!(line, "  {:>9}", verdict_cell(b.verdict));
        }
        let _ = writeln!(out, "{line}");
    }
    let met = rows.iter().filter(|r| r.verdict.requirement_met).count();
    let _ = writeln!(
        out,
        "{met} of {} solutions meet their requirements in simulation",
        rows.len()
    );
    front_verdicts(&mut out, settings, rows);
    out
}

/// The count of each verdict, then every design not decided with how close it is.
fn front_verdicts(out: &mut String, settings: &Settings, rows: &[FrontRow]) {
    let count = |v: Verdict| rows.iter().filter(|r| r.verdict.verdict == v).count();
    let _ = writeln!(
        out,
        "verdicts (95% intervals, BCa bootstrap over runs): {} met, {} missed, \
         {} undecided",
        count(Verdict::Met),
        count(Verdict::Missed),
        count(Verdict::Undecided)
    );
    for r in rows.iter().filter(|r| r.verdict.verdict != Verdict::Met) {
        let v = &r.verdict;
        let i = &v.worst_ratio_interval;
        let _ = writeln!(
            out,
            "  #{}: {}; worst ratio bias-corrected {}",
            r.index,
            verdict_text(v.verdict, i, v.runs, settings.max_runs),
            fixed(i.bias_corrected, 3)
        );
    }
}

/// The epochs the ratios are taken over: `window epochs A..=B` (the default window, from
/// `first` to `last`), or each baseline's own when any baseline gives a `window`.
fn windows_text(scenario: &Scenario, first: usize, last: usize) -> String {
    if !scenario.has_windows() {
        return format!("window epochs {first}..={last}");
    }
    let each: Vec<String> = scenario
        .baselines
        .iter()
        .enumerate()
        .map(|(b, baseline)| {
            let (from, to) = scenario.window(b);
            format!("{} {}..={}", name(&baseline.name), from.max(1), to)
        })
        .collect();
    format!("window epochs {}", each.join(", "))
}

/// The readable report of one design; `cap` is the `--max-runs` of `--runs auto`.
pub fn table(scenario: &Scenario, v: &Validation, cap: Option<usize>) -> String {
    let r = &v.report;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Monte Carlo validation on scenario `{}`: {} runs per baseline, seed {}, {}",
        scenario.name,
        r.runs,
        r.seed,
        windows_text(scenario, r.first_epoch, r.last_epoch)
    );
    let _ = writeln!(
        out,
        "{}",
        truth_line(&Settings {
            runs: r.runs,
            max_runs: None,
            seed: r.seed,
            truth: v.truth,
            min_separation: v.min_separation,
            update: v.update,
        })
    );
    let _ = writeln!(
        out,
        "NEES: 6 states, averaged over the runs at each epoch; 95% bounds [{}, {}]",
        fixed(r.nees_lower, 3),
        fixed(r.nees_upper, 3)
    );
    for (b, bv) in r.baselines.iter().enumerate() {
        baseline_section(&mut out, b, bv);
        interval_section(&mut out, bv, cap);
        if let Some(flight) = v.flight.get(b) {
            flight_section(&mut out, flight);
        }
    }
    let worst = &r.worst_ratio_interval;
    let _ = writeln!(
        out,
        "\nDesign verdict: {}; worst ratio bias-corrected {} (95% intervals: percentile \
         bootstrap over runs)",
        verdict_text(r.verdict, worst, r.runs, cap),
        fixed(worst.bias_corrected, 4)
    );
    out
}

/// The verdict of a baseline, then per UAV the 95% intervals of its ratio and NEES.
fn interval_section(out: &mut String, bv: &BaselineValidation, cap: Option<usize>) {
    let i = &bv.ratio_interval;
    let _ = writeln!(
        out,
        "  verdict: {} (worst UAV; bias-corrected {})",
        verdict_text(bv.verdict, i, bv.runs, cap),
        fixed(i.bias_corrected, 4)
    );
    let _ = writeln!(
        out,
        "  UAV  ratio sim  95% interval      bias-corr  NEES mean  95% interval"
    );
    for (k, u) in bv.uavs.iter().enumerate() {
        let (r, n) = (&u.ratio_interval, &u.nees_interval);
        let _ = writeln!(
            out,
            "  {:>3}  {:>9}  {:>7} – {:<7}  {:>9}  {:>9}  {:>6} – {:<6}",
            k + 1,
            fixed(u.sample_ratio, 4),
            fixed(r.lower, 4),
            fixed(r.upper, 4),
            fixed(r.bias_corrected, 4),
            fixed(u.nees_mean, 3),
            fixed(n.lower, 3),
            fixed(n.upper, 3)
        );
    }
}

/// `yes`, or `NO` for a verdict that fails.
fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "NO" }
}

/// The verdicts of baseline `b`, its table of UAVs and its filters.
fn baseline_section(out: &mut String, b: usize, bv: &BaselineValidation) {
    let _ = writeln!(
        out,
        "\nBaseline {} `{}` ({}): filters consistent: {}; requirement met in simulation: {} \
         (covariance analysis: {})",
        b + 1,
        bv.name,
        bv.architecture.name(),
        yes(bv.consistent),
        yes(bv.requirement_met),
        yes(bv.predicted_requirement_met)
    );
    let _ = writeln!(
        out,
        "  UAV  rms pos  pred pos  filt pos  rms vel  pred vel  filt vel   excess  \
         NEES mean  NEES max  inside  above  ratio sim  ratio pred"
    );
    for (i, u) in bv.uavs.iter().enumerate() {
        let _ = writeln!(
            out,
            "  {:>3}  {:>7}  {:>8}  {:>8}  {:>7}  {:>8}  {:>8}  {:>7}  \
             {:>9}  {:>8}  {:>6}  {:>5}  {:>9}  {:>10}",
            i + 1,
            fixed(u.rms_position, 4),
            fixed(u.predicted_position_std, 4),
            fixed(u.filter_position_std, 4),
            fixed(u.rms_velocity, 4),
            fixed(u.predicted_velocity_std, 4),
            fixed(u.filter_velocity_std, 4),
            fixed(u.excess, 3),
            fixed(u.nees_mean, 3),
            fixed(u.nees_max, 3),
            fixed(u.nees_inside, 2),
            fixed(u.nees_above, 2),
            fixed(u.sample_ratio, 4),
            fixed(u.predicted_ratio, 4)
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

/// How far the flight of one baseline left the nominal trajectory: per UAV, then per pair.
fn flight_section(out: &mut String, flight: &FlightDeviation) {
    let _ = writeln!(
        out,
        "  Flight vs nominal trajectory (RMS / largest over runs and window epochs):"
    );
    let positions: Vec<String> = flight
        .uavs
        .iter()
        .enumerate()
        .map(|(i, d)| format!("UAV {} {} / {} m", i + 1, fixed(d.rms, 3), fixed(d.max, 3)))
        .collect();
    let _ = writeln!(out, "    position: {}", positions.join(", "));
    let _ = writeln!(
        out,
        "    pair   nominal m   distance dev m (rms / max)   bearing dev deg (rms / max)"
    );
    for p in &flight.pairs {
        let _ = writeln!(
            out,
            "    {:>2}-{:<2}  {:>9}   {:>12} / {:>9}   {:>13} / {:>9}",
            p.a + 1,
            p.b + 1,
            fixed(p.nominal_distance, 3),
            fixed(p.distance.rms, 3),
            fixed(p.distance.max, 3),
            fixed(p.bearing.rms.to_degrees(), 2),
            fixed(p.bearing.max.to_degrees(), 2)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::{StatusLog, parse_gains, progress_bar, status_text, windows_text};
    use crate::model::Scenario;
    use std::time::Duration;

    #[test]
    fn the_report_names_each_baselines_window_when_a_baseline_has_its_own() {
        let paper = Scenario::paper();
        assert_eq!(windows_text(&paper, 100, 200), "window epochs 100..=200");
        // survey-6uav: dt = 0.5 s, survey t = 10–72 s and turn t = 20–26 s, so the epochs
        // k with k·dt inside them are 20..=144 and 40..=52.
        let survey = Scenario::shipped("survey-6uav").unwrap();
        assert_eq!(
            windows_text(&survey, 20, 144),
            "window epochs survey 20..=144, turn 40..=52"
        );
    }

    #[test]
    fn without_a_terminal_the_runs_are_logged_as_run_logs_its_levels() {
        let mut log = StatusLog::default();
        let at = |log: &mut StatusLog, s: u64, done: usize| {
            log.line(Duration::from_secs(s), || status_text(done, 200, "runs"))
        };
        assert_eq!(at(&mut log, 9, 30), None);
        assert_eq!(
            at(&mut log, 10, 37).as_deref(),
            Some("coopnav: 10 s: simulating: 37/200 runs")
        );
        assert_eq!(at(&mut log, 69, 150), None);
        assert!(at(&mut log, 70, 160).is_some());
    }

    #[test]
    fn progress_bar_fills() {
        assert_eq!(
            progress_bar(0, 10, "runs"),
            format!("simulating [{}] 0/10 runs", "-".repeat(30))
        );
        assert_eq!(
            progress_bar(5, 10, "runs"),
            format!(
                "simulating [{}{}] 5/10 runs",
                "#".repeat(15),
                "-".repeat(15)
            )
        );
        assert_eq!(
            progress_bar(10, 10, "runs"),
            format!("simulating [{}] 10/10 runs", "#".repeat(30))
        );
    }

    #[test]
    fn gains_parse() {
        assert_eq!(parse_gains("1, 2.5,-3").ok(), Some([1.0, 2.5, -3.0]));
        assert!(parse_gains("1,2").is_err());
        assert!(parse_gains("1,2,3,4").is_err());
        assert!(parse_gains("1,x,3").is_err());
    }
}
