//! Checkpoints: the resumable state of an annealing run as plain data, and its file form
//! (versioned JSON, every float exact). No I/O here: the CLI reads and writes the text.
//!
//! A checkpoint taken between two steps holds everything the next steps read: every chain
//! (current genome, energy factors, random stream, counters), the archive's genomes in member
//! order, the temperature, level and round, the energy weights and the run's counters, plus the
//! scenario's text and fingerprint and the run's options. The archive members' evaluations are
//! recomputed on resume (the evaluator is deterministic, so they are the same bits); the store
//! of every evaluated design is not kept (a headless run does not read it). A checkpoint taken
//! during start-up has no state: the start-up is a function of the seed alone and is redone.

use super::chain::{Chain, Stats};
use super::genetic::Population;
use super::runners_up::RunnerUp;
use serde::{Deserialize, Serialize};

/// The `format` value of every checkpoint file.
pub const FORMAT: &str = "coopnav-checkpoint";
/// The version of the file form written by this coopnav.
pub const VERSION: u32 = 1;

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
    /// A hypervolume reference point given on the command line.
    pub reference_point: Option<[f64; 3]>,
    /// The archive file of the run, if any, as an absolute path (as `scenario_path`).
    pub out: Option<String>,
    /// Seconds of annealing before this checkpoint (all sessions).
    pub elapsed_s: f64,
    /// `None` during start-up.
    pub state: Option<AnnealerState>,
}

fn annealing() -> String {
    "annealing".into()
}

impl Checkpoint {
    /// The file text.
    pub fn to_json(&self) -> String {
        // Serialising plain data into a string cannot fail (no maps with non-string keys).
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a checkpoint's text; the error is one line saying what is wrong.
    pub fn from_json(text: &str) -> Result<Checkpoint, String> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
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
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(VERSION) => {}
            Some(v) => {
                return Err(format!(
                    "checkpoint version {v}; this coopnav reads version {VERSION}"
                ));
            }
            None => return Err("the checkpoint has no version".into()),
        }
        serde_json::from_value(value).map_err(|e| format!("the checkpoint is damaged: {e}"))
    }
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
            reference_point: Some([0.1, 1.0 / 3.0, 1e300]),
            out: None,
            elapsed_s: 0.1 + 0.2,
            state: Some(AnnealerState {
                level: 3,
                round: 7,
                finished: false,
                temperature: 1000.0 * 0.95f64.powi(3),
                energy_weights: [1.0 / 7.0, std::f64::consts::PI, 5e-324],
                stats: Stats::default(),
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
        }
    }

    #[test]
    fn the_file_form_round_trips_every_bit() {
        let c = sample();
        let back = Checkpoint::from_json(&c.to_json()).unwrap();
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
        let newer = text.replace("\"version\":1", "\"version\":9");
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
}
