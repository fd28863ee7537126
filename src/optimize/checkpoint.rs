//! Checkpoints: the resumable state of an annealing run as plain data, and its file form
//! (versioned JSON, every float exact, sealed by a checksum). No I/O here: the CLI reads and
//! writes the text.
//!
//! A checkpoint taken between two steps holds everything the next steps read: every chain
//! (current genome, energy factors, random stream, counters), the archive's genomes in member
//! order, the temperature, level and round, the energy weights and the run's counters, plus the
//! scenario's text and fingerprint and the run's options. The archive members' evaluations are
//! recomputed on resume (the evaluator is deterministic, so they are the same bits); the store
//! of every evaluated design is not kept (a headless run does not read it). A checkpoint taken
//! during start-up has no state: the start-up is a function of the seed alone and is redone.
//!
//! The file's last key, `checksum`, is `fnv1a64:` and 16 hexadecimal digits of 64-bit FNV-1a
//! over the file's text without that key (the text up to the comma before it, then the closing
//! brace). Any one byte changed is always found (each FNV-1a step is a bijection of the hash),
//! even a digit beyond a float's precision; more changes escape it with probability about
//! 2^-64. It finds damage, not forgery. Reading also
//! checks every value that does not need the scenario ([`Checkpoint::from_json`]); the
//! annealer checks the rest against the scenario on resume.

use super::chain::{Chain, Stats};
use super::genetic::Population;
use super::runners_up::RunnerUp;
use crate::model::fingerprint::fnv1a64;
use crate::model::scenario::MAX_CHAINS;
use crate::model::text::number;
use serde::{Deserialize, Serialize};

/// The `format` value of every checkpoint file.
pub const FORMAT: &str = "coopnav-checkpoint";
/// The version of the file form written by this coopnav (2: sealed by a `checksum`).
pub const VERSION: u32 = 2;
/// The version written by older coopnav builds: the same keys without a `checksum`. Read with
/// a warning, since damage to it cannot be found ([`Integrity::Unsealed`]).
pub const UNSEALED_VERSION: u32 = 1;
/// The prefix of the `checksum` value: the name of its hash.
const CHECKSUM_PREFIX: &str = "fnv1a64:";
/// Largest `elapsed_s` (seconds) a checkpoint may hold, about 31 700 years: any run's time, and
/// far enough below `Duration`'s limit that later sessions add to it without overflow.
pub const MAX_ELAPSED_S: f64 = 1e12;

/// The annealer's state after its start-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnnealerState {
    /// Temperature levels completed.
    pub level: usize,
    /// Rounds done in the current level.
    pub round: usize,
    /// The schedule has ended.
    pub finished: bool,
    pub temperature: f64,
    pub energy_weights: [f64; 3],
    pub stats: Stats,
    pub chains: Vec<Chain>,
    /// The archive members' genomes, in member order.
    pub archive: Vec<Vec<u8>>,
    /// `nsga2` runs: the population, its stream and the generation under way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<Population>,
    /// Runs with a topology polish: per SC, the best feasible designs' objectives so far
    /// (the polish's runners-up).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runners_up: Vec<RunnerUp>,
    /// Runs with a topology polish: the analyses it may do, as the start-up set them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish_budget: Option<u64>,
}

/// A checkpoint file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`] when written.
    pub version: u32,
    /// The scenario's fingerprint ([`crate::model::fingerprint`]).
    pub fingerprint: String,
    /// The scenario file's absolute path (relative in files of an older coopnav: then taken
    /// from the checkpoint's directory).
    pub scenario_path: String,
    /// The scenario file's text.
    pub scenario_text: String,
    pub seed: u64,
    /// The neighbourhood operator's name.
    pub neighbourhood: String,
    /// Number of chains (after any `--chains`).
    pub chains: usize,
    /// The lazy constraint of multi-chain runs.
    pub lazy: bool,
    /// The search algorithm's name (after any `--algorithm`; `annealing` in files written
    /// before the key existed).
    #[serde(default = "annealing")]
    pub algorithm: String,
    /// The `nsga2` population size (after any `--population`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// The candidates per level the run's effort set, when they are not the scenario's
    /// `inner_iterations` (docs/model.md#effort).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inner_iterations: Option<usize>,
    /// The effort `--effort` asked for, when not the scenario's `optimizer.effort`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<String>,
    /// The archive's hypervolume at the end of levels so far (the convergence verdict's
    /// evidence, docs/model.md#convergence-verdict).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hypervolume_curve: Vec<(usize, f64)>,
    /// The requirement margin of `run --margin`, when the flag was given (the scenario's
    /// copy holds any `[analysis] margin`); absent otherwise, so default checkpoints keep
    /// their bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// A hypervolume reference point given on the command line.
    pub reference_point: Option<[f64; 3]>,
    /// The archive file of the run, if any, as an absolute path (as `scenario_path`).
    pub out: Option<String>,
    /// Seconds of annealing before this checkpoint (all sessions).
    pub elapsed_s: f64,
    /// `None` during start-up.
    pub state: Option<AnnealerState>,
    /// A run started from an archive (`run --from`): that archive, which a resume during
    /// start-up seeds again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<SeedArchive>,
}

/// The archive a run started from (`run --from`), as its checkpoint keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedArchive {
    /// The archive file's path, as given on the command line.
    pub path: String,
    /// The fingerprint in its `[run]` table (none in an older archive).
    pub fingerprint: Option<String>,
    /// `fnv1a64:` and 16 hexadecimal digits of 64-bit FNV-1a over its text: which file it was.
    pub checksum: String,
    /// Its text, read again on resume (the seed designs are its solutions).
    pub text: String,
}

impl SeedArchive {
    /// The archive of file `path` holding `text`, with the fingerprint of its `[run]` table.
    pub fn new(path: String, fingerprint: Option<String>, text: String) -> Self {
        Self {
            path,
            fingerprint,
            checksum: checksum(&text),
            text,
        }
    }
}

fn annealing() -> String {
    "annealing".into()
}

/// How far a checkpoint read by [`Checkpoint::from_json`] was checked for damage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrity {
    /// Its `checksum` matches its contents.
    Sealed,
    /// A file of [`UNSEALED_VERSION`] (an older coopnav): it has no checksum to check.
    Unsealed,
}

/// The message of a value no run writes: names the key.
fn damaged(key: &str, what: impl std::fmt::Display) -> String {
    format!("the checkpoint is damaged: `{key}` {what}")
}

impl Checkpoint {
    /// The file text: the contents, sealed by their checksum as the last key.
    pub fn to_json(&self) -> String {
        seal(self.content())
    }

    /// The contents: the file text without its checksum.
    fn content(&self) -> String {
        // Serialising plain data into a string cannot fail (no maps with non-string keys).
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a checkpoint's text, checks its checksum (version 2) and the values that do not
    /// need the scenario; the error is one line saying what is wrong.
    pub fn from_json(text: &str) -> Result<(Checkpoint, Integrity), String> {
        let mut value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            if e.is_eof() {
                "the checkpoint is truncated (it ends before its last value)".to_string()
            } else {
                format!("not a coopnav checkpoint ({e})")
            }
        })?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            _ => return Err("not a coopnav checkpoint (no `format` of a checkpoint)".into()),
        }
        let version = match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(VERSION) || v == u64::from(UNSEALED_VERSION) => v,
            Some(v) => {
                return Err(format!(
                    "checkpoint version {v}; this coopnav reads versions \
                     {UNSEALED_VERSION} and {VERSION}"
                ));
            }
            None => return Err("the checkpoint has no version".into()),
        };
        let integrity = if version == u64::from(VERSION) {
            unseal(text)?;
            Integrity::Sealed
        } else {
            Integrity::Unsealed
        };
        if let Some(m) = value.as_object_mut() {
            m.remove("checksum");
        }
        let ck: Checkpoint =
            serde_json::from_value(value).map_err(|e| format!("the checkpoint is damaged: {e}"))?;
        ck.check_values()?;
        Ok((ck, integrity))
    }

    /// Refuses a value no run writes, among those that do not need the scenario.
    fn check_values(&self) -> Result<(), String> {
        if !(0.0..=MAX_ELAPSED_S).contains(&self.elapsed_s) {
            return Err(damaged(
                "elapsed_s",
                format!(
                    "is {}, not a run's time (0 to {} s)",
                    number(self.elapsed_s),
                    number(MAX_ELAPSED_S)
                ),
            ));
        }
        if !(1..=MAX_CHAINS).contains(&self.chains) {
            return Err(damaged(
                "chains",
                format!("is {}, not a chain count (1 to {MAX_CHAINS})", self.chains),
            ));
        }
        if let Some(m) = self.margin
            && !(m > 0.0 && m <= 1.0)
        {
            return Err(damaged(
                "margin",
                format!("is {}, not a margin (above 0, at most 1)", number(m)),
            ));
        }
        if let Some(p) = self.reference_point
            && !p.iter().all(|x| x.is_finite())
        {
            return Err(damaged("reference_point", "is not finite"));
        }
        match &self.state {
            Some(state) => state.check_values(),
            None => Ok(()),
        }
    }
}

impl AnnealerState {
    /// Refuses a value no run writes, among those that do not need the scenario.
    fn check_values(&self) -> Result<(), String> {
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(damaged(
                "state.temperature",
                format!("is {}, not a temperature (> 0)", number(self.temperature)),
            ));
        }
        if !self
            .energy_weights
            .iter()
            .all(|w| w.is_finite() && *w >= 0.0)
        {
            return Err(damaged("state.energy_weights", "are not finite and >= 0"));
        }
        if self.finished && self.round != 0 {
            return Err(damaged(
                "state.finished",
                format!("is true in a level under way (round {})", self.round),
            ));
        }
        if self.stats.evaluations == 0 {
            // The check of the richest design is the first analysis of every run.
            return Err(damaged("state.stats.evaluations", "is 0"));
        }
        check_stats("state.stats", &self.stats)?;
        for (k, c) in self.chains.iter().enumerate() {
            let key = format!("state.chains[{k}]");
            check_stats(&format!("{key}.stats"), &c.stats)?;
            if c.stats.candidates > self.stats.candidates {
                return Err(damaged(
                    &format!("{key}.stats.candidates"),
                    format!("exceeds the run's ({})", self.stats.candidates),
                ));
            }
            if !(c.energy.is_finite() && c.factors.iter().all(|f| f.is_finite())) {
                return Err(damaged(
                    &key,
                    "has an energy or a factor that is not finite",
                ));
            }
        }
        Ok(())
    }
}

/// Refuses counters that cannot come from one run: the candidates found feasible, skipped,
/// accepted or unchanged are among the candidates, and the feasible ones are among those
/// analysed (not skipped).
fn check_stats(key: &str, s: &Stats) -> Result<(), String> {
    let parts = [
        ("feasible + skipped", s.feasible.checked_add(s.skipped)),
        ("accepted", Some(s.accepted)),
        ("unchanged", Some(s.unchanged)),
    ];
    for (what, n) in parts {
        if n.is_none_or(|n| n > s.candidates) {
            return Err(damaged(
                key,
                format!("counts more {what} than candidates ({})", s.candidates),
            ));
        }
    }
    Ok(())
}

/// The text of a JSON object `content` sealed by its `checksum` as the last key.
pub fn seal(content: String) -> String {
    // The checksum goes in before the object's closing brace.
    match content.strip_suffix('}') {
        Some(open) => format!("{open},\"checksum\":\"{}\"}}", checksum(&content)),
        None => content,
    }
}

/// Checks that `text` ends with the `checksum` of the text before it (trailing white space
/// aside).
pub fn unseal(text: &str) -> Result<(), String> {
    let Some((open, sealed)) = text.trim_end().rsplit_once(",\"checksum\":\"") else {
        return Err("the checkpoint is damaged: it has no `checksum`".into());
    };
    match sealed.strip_suffix("\"}") {
        Some(sum) if sum == checksum(&format!("{open}}}")) => Ok(()),
        _ => Err("the checkpoint is damaged: its text does not match its `checksum`".into()),
    }
}

/// The `checksum` value of `content`.
fn checksum(content: &str) -> String {
    format!("{CHECKSUM_PREFIX}{:016x}", fnv1a64(content.as_bytes()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::optimize::chain::stream;

    fn sample() -> Checkpoint {
        Checkpoint {
            format: FORMAT.into(),
            version: VERSION,
            fingerprint: "0123456789abcdef".into(),
            scenario_path: "s.toml".into(),
            scenario_text: "name = \"x\"\n".into(),
            seed: u64::MAX,
            neighbourhood: "adaptive".into(),
            chains: 2,
            lazy: true,
            algorithm: "annealing".into(),
            population: None,
            inner_iterations: Some(7),
            effort: Some("thorough".into()),
            hypervolume_curve: vec![(3, 0.1 + 0.2)],
            margin: None,
            reference_point: Some([0.1, 1.0 / 3.0, 1e300]),
            out: None,
            elapsed_s: 0.1 + 0.2,
            state: Some(AnnealerState {
                level: 3,
                round: 7,
                finished: false,
                temperature: 1000.0 * 0.95f64.powi(3),
                energy_weights: [1.0 / 7.0, std::f64::consts::PI, 5e-324],
                stats: Stats {
                    evaluations: 40,
                    candidates: 20,
                    feasible: 9,
                    accepted: 7,
                    insertions: 2,
                    unchanged: 1,
                    skipped: 3,
                },
                chains: vec![Chain {
                    index: 0,
                    factors: [0.1, 0.7, 2.2],
                    genome: vec![0, 3, 255],
                    canonical: vec![0, 3, 1],
                    energy: -0.0,
                    rng: {
                        let mut r = stream(9, 4);
                        let _: u64 = rand::Rng::random(&mut r);
                        r
                    },
                    stats: Stats::default(),
                }],
                archive: vec![vec![1, 2], vec![3]],
                population: None,
                runners_up: vec![RunnerUp {
                    sc: vec![3, 0, 2],
                    objectives: [1900.0, 0.1 + 0.2, 1.0 / 3.0],
                }],
                polish_budget: Some(1241),
            }),
            from: None,
        }
    }

    #[test]
    fn the_file_form_round_trips_every_bit() {
        let c = sample();
        let (back, integrity) = Checkpoint::from_json(&c.to_json()).unwrap();
        assert_eq!(integrity, Integrity::Sealed);
        assert_eq!(back, c);
        let (a, b) = (c.state.unwrap(), back.state.unwrap());
        assert_eq!(
            a.energy_weights.map(f64::to_bits),
            b.energy_weights.map(f64::to_bits)
        );
        assert_eq!(a.temperature.to_bits(), b.temperature.to_bits());
        assert_eq!(a.chains[0].energy.to_bits(), b.chains[0].energy.to_bits());
    }

    #[test]
    fn truncated_and_foreign_texts_are_refused_in_one_line() {
        let text = sample().to_json();
        for cut in [1, text.len() / 2, text.len() - 1] {
            let e = Checkpoint::from_json(&text[..cut]).unwrap_err();
            assert!(e.contains("truncated"), "{cut}: {e}");
        }
        for foreign in ["{}", "[1, 2]", "name = \"x\"", "{\"format\": \"other\"}"] {
            let e = Checkpoint::from_json(foreign).unwrap_err();
            assert!(e.starts_with("not a coopnav checkpoint"), "{foreign}: {e}");
        }
        let newer = text.replace("\"version\":2", "\"version\":9");
        assert!(
            Checkpoint::from_json(&newer)
                .unwrap_err()
                .contains("version 9")
        );
        let damaged = text.replace("\"level\":3", "\"level\":\"x\"");
        assert!(
            Checkpoint::from_json(&damaged)
                .unwrap_err()
                .contains("damaged")
        );
        assert_eq!(
            Checkpoint::from_json(&text[..10])
                .unwrap_err()
                .lines()
                .count(),
            1
        );
    }

    #[test]
    fn any_one_digit_changed_is_refused() {
        let text = sample().to_json();
        let mut changed = 0;
        for (at, b) in text.bytes().enumerate() {
            if !b.is_ascii_digit() {
                continue;
            }
            for d in [b'0', b'5', b'9'].into_iter().filter(|&d| d != b) {
                let mut bytes = text.clone().into_bytes();
                bytes[at] = d;
                let damaged = String::from_utf8(bytes).unwrap();
                assert!(
                    Checkpoint::from_json(&damaged).is_err(),
                    "digit {at} set to {}: accepted",
                    d as char
                );
                changed += 1;
            }
        }
        // The sample's numbers: word positions, genes, floats, counters, the checksum's own.
        assert!(changed > 300, "{changed}");
    }

    #[test]
    fn the_checksum_is_fnv1a_of_the_text_without_it() {
        let text = sample().to_json();
        let (content, sum) = text.rsplit_once(",\"checksum\":\"").unwrap();
        let sum = sum.strip_suffix("\"}").unwrap();
        // 64-bit FNV-1a by hand: offset basis, then xor and multiply by the prime per byte.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in format!("{content}}}").bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        assert_eq!(sum, format!("fnv1a64:{h:016x}"));
    }

    #[test]
    fn an_older_file_without_checksum_is_read_unsealed_and_a_newer_one_is_refused() {
        let mut c = sample();
        c.version = UNSEALED_VERSION;
        let old = serde_json::to_string(&c).unwrap();
        let (back, integrity) = Checkpoint::from_json(&old).unwrap();
        assert_eq!((back, integrity), (c, Integrity::Unsealed));
        let unsealed = serde_json::to_string(&sample()).unwrap();
        let e = Checkpoint::from_json(&unsealed).unwrap_err();
        assert!(e.contains("damaged: it has no `checksum`"), "{e}");
    }

    /// The error of reading `c` sealed: its values are checked after its checksum.
    fn refusal(c: &Checkpoint) -> String {
        Checkpoint::from_json(&c.to_json()).unwrap_err()
    }

    #[test]
    fn values_no_run_writes_are_refused_naming_the_key() {
        let with_state = |edit: fn(&mut AnnealerState)| {
            let mut c = sample();
            edit(c.state.as_mut().unwrap());
            refusal(&c)
        };
        let cases = [
            (
                with_state(|s| s.temperature = 0.0),
                "`state.temperature` is 0",
            ),
            (
                with_state(|s| s.temperature = -1.0),
                "`state.temperature` is -1",
            ),
            (
                with_state(|s| s.finished = true),
                "`state.finished` is true",
            ),
            (
                with_state(|s| s.stats.evaluations = 0),
                "`state.stats.evaluations` is 0",
            ),
            (
                with_state(|s| s.stats.accepted = 21),
                "`state.stats` counts more accepted",
            ),
            (
                with_state(|s| s.stats.skipped = 12),
                "more feasible + skipped",
            ),
            (
                with_state(|s| s.chains[0].stats.candidates = 21),
                "`state.chains[0].stats.candidates` exceeds",
            ),
            (
                with_state(|s| s.energy_weights[1] = -1.0),
                "`state.energy_weights`",
            ),
        ];
        for (e, expected) in cases {
            assert!(e.starts_with("the checkpoint is damaged: "), "{e}");
            assert!(e.contains(expected), "{expected}: {e}");
        }
        let mut c = sample();
        c.elapsed_s = 1e308;
        assert!(refusal(&c).contains("`elapsed_s` is 1e308"));
        c.elapsed_s = -1.0;
        assert!(refusal(&c).contains("`elapsed_s` is -1"));
        let mut c = sample();
        c.chains = 0;
        assert!(refusal(&c).contains("`chains` is 0"));
    }
}
