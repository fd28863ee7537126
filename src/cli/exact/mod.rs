//! `coopnav exact`: the exact Pareto front of a small scenario (docs/model.md#exact-search),
//! written as an archive with a `[certificate]` table, and `--check` of such an archive.

mod certificate;
mod check;
mod resume;

pub use certificate::{Certificate, merge_certificates};

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, ExactArgs, load_scenario, output};
use crate::files::{Destination, WriteError, same_file};
use crate::model::fingerprint::fingerprint;
use crate::model::{ArchiveFile, ArchivedSolution, RunInfo, Scenario, read_text};
use crate::optimize::exact::{
    ExactOptions, ExactState, Session, check as check_space, exact_front,
};
use crate::optimize::{hypervolume, reference_point};
use resume::ExactCheckpoint;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs the command.
pub fn run(args: ExactArgs) -> CliResult {
    if let Some(path) = &args.check {
        return check::run(path, args.scenario.as_deref());
    }
    let plan = match &args.resume {
        Some(path) => resume_plan(path, &args)?,
        None => fresh_plan(&args)?,
    };
    let (part, parts) = plan.part;
    let options = ExactOptions::part(part, parts);
    check_space(&plan.scenario, &options)
        .map_err(|e| CliError::input(format!("{}: {e}", plan.shown)))?;
    let (mut out, mut saver) = claim(&plan, args.force)?;
    let interrupt = Interrupt::install()?;
    let clock = (Instant::now(), cpu_seconds());
    let times = || {
        let wall = plan.prior[0] + clock.0.elapsed().as_secs_f64();
        [wall, plan.prior[1] + cpu_seconds() - clock.1]
    };
    let mut failed: Option<WriteError> = None;
    let mut save = |state: &ExactState| {
        if let (Some(dest), None) = (saver.as_mut(), &failed) {
            let [wall_s, cpu_s] = times();
            if let Err(e) = dest.write(&plan.checkpoint_text(state, wall_s, cpu_s)) {
                failed = Some(e);
                interrupt.cancel_flag().set();
            }
        }
    };
    let session = Session {
        stop: Some(interrupt.cancel_flag()),
        resume: plan.state.as_ref(),
        on_batch: Some(&mut save),
    };
    let found = on_threads(args.threads, || {
        exact_front(&plan.scenario, &options, session)
    })?
    .map_err(|e| CliError::input(format!("{}: {e}", plan.shown)))?;
    let [wall_s, cpu_s] = times();
    let certificate = Certificate {
        fingerprint: fingerprint(&plan.scenario),
        build: certificate::build(),
        parts_present: vec![part],
        parts,
        counts: found.counts,
        wall_s,
        cpu_s,
    };
    let solutions: Vec<ArchivedSolution> = found
        .front
        .into_iter()
        .map(|(d, e)| ArchivedSolution::new(d, e.objectives()))
        .collect();
    let (file, rp) = archive(
        &plan.scenario,
        solutions,
        &certificate,
        plan.reference_point,
    );
    out.write(&file.to_toml_with(&plan.scenario, &certificate.to_toml()))?;
    let scenario = &plan.scenario;
    output::print(&summary(scenario, &file, &certificate, rp, out.shown()))?;
    stopped(&plan, &certificate, failed, interrupt.received())
}

/// Claims the archive and the checkpoint files before any work (the checkpoint being resumed
/// is the search's own).
fn claim(plan: &Plan, force: bool) -> Result<(Destination, Option<Destination>), CliError> {
    if let Some(c) = plan
        .checkpoint
        .as_deref()
        .filter(|c| same_file(&plan.out, c))
    {
        return Err(CliError::input(format!(
            "the checkpoint and the archive are the same file (--out {}, --checkpoint {}); \
             give them different files",
            plan.out.display(),
            c.display()
        )));
    }
    let out = Destination::claim(&plan.out, force || plan.own_out)?;
    let saver = match &plan.checkpoint {
        Some(c) => Some(Destination::claim(c, force || plan.state.is_some())?),
        None => None,
    };
    Ok((out, saver))
}

/// Runs `f` on `threads` worker threads (default: rayon's, every core).
fn on_threads<T: Send>(threads: Option<u64>, f: impl FnOnce() -> T + Send) -> Result<T, CliError> {
    match threads {
        Some(t) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(usize::try_from(t).unwrap_or(1))
            .build()
            .map_err(|e| CliError::failure(format!("cannot start {t} threads: {e}")))?
            .install(f)),
        None => Ok(f()),
    }
}

/// The error of a search that stopped before its end: a checkpoint that could not be written,
/// or a signal.
fn stopped(
    plan: &Plan,
    certificate: &Certificate,
    failed: Option<WriteError>,
    signal: Option<i32>,
) -> CliResult {
    let unsearched = certificate.counts.sc_unsearched;
    let resume = match &plan.checkpoint {
        Some(c) => format!("; continue with `coopnav exact --resume {}`", c.display()),
        None => String::new(),
    };
    if let Some(e) = failed {
        return Err(CliError::input(format!(
            "{e}; the search stopped with {unsearched} SCs not reached; the front so far \
             (marked incomplete) is in {}",
            plan.out.display()
        )));
    }
    match signal {
        None => Ok(()),
        Some(sig) => Err(CliError {
            message: format!(
                "interrupted by {}: {unsearched} SCs not reached; the front written is exact \
                 only for the SCs decided (the certificate says complete = false){resume}",
                signal_name(sig),
            ),
            code: exit_code(sig),
        }),
    }
}

/// What a search runs on: the scenario, the files, the part, and the state it resumes.
struct Plan {
    scenario: Scenario,
    /// The scenario file as recorded, and its text.
    scenario_path: String,
    scenario_text: String,
    /// The file named in messages about the search (the scenario, or the checkpoint resumed).
    shown: String,
    out: PathBuf,
    /// `out` is the archive the resumed checkpoint records, checked to be the search's own.
    own_out: bool,
    checkpoint: Option<PathBuf>,
    part: (u64, u64),
    reference_point: Option<[f64; 3]>,
    /// Wall and CPU seconds of the sessions before this one.
    prior: [f64; 2],
    state: Option<ExactState>,
}

impl Plan {
    /// The sealed checkpoint text of `state`.
    fn checkpoint_text(&self, state: &ExactState, wall_s: f64, cpu_s: f64) -> String {
        ExactCheckpoint {
            format: resume::FORMAT.to_string(),
            version: resume::VERSION,
            fingerprint: fingerprint(&self.scenario),
            scenario_path: self.scenario_path.clone(),
            scenario_text: self.scenario_text.clone(),
            out: resume::to_record(&self.out),
            part: self.part.0,
            parts: self.part.1,
            reference_point: self.reference_point,
            wall_s,
            cpu_s,
            state: state.clone(),
        }
        .to_json()
    }
}

/// The plan of a search from the start.
fn fresh_plan(args: &ExactArgs) -> Result<Plan, CliError> {
    let (Some(scenario_path), Some(out)) = (&args.scenario, &args.out) else {
        return Err(CliError::input(
            "exact: give --scenario S --out F, --resume C or --check F",
        ));
    };
    let scenario = load_scenario(Some(scenario_path))?;
    Ok(Plan {
        scenario_text: read_text(scenario_path)?,
        scenario,
        scenario_path: resume::to_record(scenario_path),
        shown: scenario_path.display().to_string(),
        out: out.clone(),
        own_out: false,
        checkpoint: args.checkpoint.clone(),
        part: args.part.unwrap_or((1, 1)),
        reference_point: args.reference_point,
        prior: [0.0, 0.0],
        state: None,
    })
}

/// The plan of the resume of checkpoint `path`: its scenario, part and archive file.
fn resume_plan(path: &Path, args: &ExactArgs) -> Result<Plan, CliError> {
    let r = resume::read(path, args.scenario.as_deref(), args.part)?;
    let ck = r.checkpoint;
    let recorded = PathBuf::from(&ck.out);
    let out = args.out.clone().unwrap_or_else(|| recorded.clone());
    let own_out = same_file(&out, &recorded);
    if own_out && !args.force {
        resume::check_own_archive(&out, &ck)?;
    }
    eprintln!(
        "coopnav: resuming {}; the archive goes to {}",
        path.display(),
        out.display()
    );
    Ok(Plan {
        scenario: r.scenario,
        scenario_path: ck.scenario_path,
        scenario_text: ck.scenario_text,
        shown: path.display().to_string(),
        out,
        own_out,
        checkpoint: Some(path.to_path_buf()),
        part: (ck.part, ck.parts),
        reference_point: args.reference_point.or(ck.reference_point),
        prior: [ck.wall_s, ck.cpu_s],
        state: Some(ck.state),
    })
}

/// The archive file of a front with its `[run]` table; and the reference point used.
fn archive(
    scenario: &Scenario,
    solutions: Vec<ArchivedSolution>,
    c: &Certificate,
    reference: Option<[f64; 3]>,
) -> (ArchiveFile, [f64; 3]) {
    let rp = reference.unwrap_or_else(|| reference_point(scenario));
    let points: Vec<[f64; 3]> = solutions.iter().map(ArchivedSolution::objectives).collect();
    let run = RunInfo {
        fingerprint: c.fingerprint.clone(),
        complete: c.counts.sc_unsearched == 0,
        seed: None,
        evaluations: u64::try_from(c.counts.phases.analyses).unwrap_or(u64::MAX),
        elapsed_s: c.wall_s,
        hypervolume: hypervolume(&points, rp),
        reference_point: rp,
        neighbourhood: String::new(),
        algorithm: "exact".to_string(),
        merged_from: Vec::new(),
        trusted: false,
        convergence: None,
        effort: None,
        stopped_by: None,
        margin: scenario.analysis.margin_note(),
        from: None,
    };
    (ArchiveFile::from_front(scenario, solutions, Some(run)), rp)
}

/// What the command prints.
fn summary(s: &Scenario, f: &ArchiveFile, c: &Certificate, rp: [f64; 3], out: &str) -> String {
    let n = &c.counts;
    let hv = f.run.as_ref().map_or(0.0, |r| r.hypervolume);
    let what = if c.complete() {
        "exact front".to_string()
    } else if n.sc_unsearched > 0 {
        format!("partial front ({} SCs not reached)", n.sc_unsearched)
    } else {
        format!("exact front of part {}/{}", c.parts_present[0], c.parts)
    };
    format!(
        "{what} of `{}`: {} designs, hypervolume {hv:.6e} (reference point {}, {}, {})\n\
         space {:.3e} genomes; SCs {} searched, {} without a design, {} bounded (of {} owned)\n\
         blocks: {} analyses, {} evaluated sets; {:.1} s wall, {:.1} s CPU\nwrote {out}\n",
        s.name,
        f.solutions.len(),
        rp[0],
        rp[1],
        rp[2],
        n.genomes,
        n.sc_searched,
        n.sc_no_design,
        n.sc_bounded,
        n.sc_owned,
        n.phases.analyses,
        n.phases.leaves,
        c.wall_s,
        c.cpu_s,
    )
}

/// CPU seconds of this process so far (user and system, every thread); 0 where unknown.
fn cpu_seconds() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: getrusage writes the struct it is given; RUSAGE_SELF is always valid.
        let ok = unsafe { libc::getrusage(libc::RUSAGE_SELF, u.as_mut_ptr()) } == 0;
        if ok {
            // SAFETY: initialised by the successful call above.
            let u = unsafe { u.assume_init() };
            let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
            return t(u.ru_utime) + t(u.ru_stime);
        }
    }
    0.0
}
