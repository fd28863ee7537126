//! `coopnav exact`: the exact Pareto front of a small scenario (docs/model.md#exact-search),
//! written as an archive with a `[certificate]` table, and `--check` of such an archive.

mod certificate;
mod check;

pub use certificate::{Certificate, merge_certificates};

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, ExactArgs, load_scenario, output};
use crate::files::Destination;
use crate::model::fingerprint::fingerprint;
use crate::model::{ArchiveFile, ArchivedSolution, RunInfo, Scenario};
use crate::optimize::exact::{ExactOptions, check as check_space, exact_front};
use crate::optimize::{hypervolume, reference_point};
use std::time::Instant;

/// Runs the command.
pub fn run(args: ExactArgs) -> CliResult {
    if let Some(path) = &args.check {
        return check::run(path, args.scenario.as_deref());
    }
    let Some(scenario_path) = &args.scenario else {
        return Err(CliError::input(
            "exact: give --scenario S --out F, or --check F",
        ));
    };
    let Some(out_path) = &args.out else {
        return Err(CliError::input(
            "exact: --out F is required with --scenario",
        ));
    };
    let scenario = load_scenario(Some(scenario_path))?;
    let (part, parts) = args.part.unwrap_or((1, 1));
    let options = ExactOptions::part(part, parts);
    check_space(&scenario, &options)
        .map_err(|e| CliError::input(format!("{}: {e}", scenario_path.display())))?;
    let mut out = Destination::claim(out_path, args.force)?;
    let interrupt = Interrupt::install()?;
    let stop = Some(interrupt.cancel_flag());
    let start = Instant::now();
    let cpu_start = cpu_seconds();
    let found = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::try_from(t).unwrap_or(1))
            .build()
            .map_err(|e| CliError::failure(format!("cannot start {t} threads: {e}")))?
            .install(|| exact_front(&scenario, &options, stop)),
        None => exact_front(&scenario, &options, stop),
    }
    .map_err(|e| CliError::input(format!("{}: {e}", scenario_path.display())))?;
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = cpu_seconds() - cpu_start;
    let print = fingerprint(&scenario);
    let certificate = Certificate {
        fingerprint: print.clone(),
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
    let file = archive(&scenario, solutions, &certificate, args.reference_point);
    out.write(&file.0.to_toml_with(&scenario, &certificate.to_toml()))?;
    output::print(&summary(
        &scenario,
        &file.0,
        &certificate,
        file.1,
        out.shown(),
    ))?;
    match interrupt.received() {
        None => Ok(()),
        Some(sig) => Err(CliError {
            message: format!(
                "interrupted by {}: {} SCs not reached; the front written is exact only for the \
                 SCs decided (the certificate says complete = false)",
                signal_name(sig),
                certificate.counts.sc_unsearched
            ),
            code: exit_code(sig),
        }),
    }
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
