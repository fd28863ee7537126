//! The `[certificate]` table of an exact search's archive (docs/spec.md §7, "Certificate"):
//! the counts of the search with the facts that make them checkable.

use crate::optimize::exact::{Counts, PhaseCounts};
use std::fmt::Write as _;

/// A certificate: the counts, whose parts they cover, and how they were made.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    pub fingerprint: String,
    /// The program that made it (`coopnav <version> <profile>`).
    pub build: String,
    /// The parts present (1-based), ascending, and their number.
    pub parts_present: Vec<u64>,
    pub parts: u64,
    pub counts: Counts,
    pub wall_s: f64,
    pub cpu_s: f64,
}

/// The build that writes a certificate.
pub fn build() -> String {
    let profile = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    format!("coopnav {} {profile}", env!("CARGO_PKG_VERSION"))
}

impl Certificate {
    /// Every part is present and the parts' SCs add up to every physical SC.
    pub fn complete(&self) -> bool {
        self.parts_present == (1..=self.parts).collect::<Vec<u64>>()
            && self.counts.sc_owned == self.counts.sc_physical
            && self.counts.sc_unsearched == 0
    }

    /// The parts missing.
    pub fn missing(&self) -> Vec<u64> {
        (1..=self.parts)
            .filter(|p| !self.parts_present.contains(p))
            .collect()
    }

    /// The table as TOML.
    pub fn to_toml(&self) -> String {
        let c = &self.counts;
        let mut out =
            String::from("\n[certificate]  # exact search (docs/model.md#exact-search)\n");
        let _ = writeln!(
            out,
            "fingerprint = {}",
            toml::Value::from(self.fingerprint.as_str())
        );
        let _ = writeln!(out, "build = {}", toml::Value::from(self.build.as_str()));
        let missing = self.missing();
        let note = if self.complete() {
            "every part of the space is covered: the front is exact".to_string()
        } else if self.counts.sc_unsearched > 0 {
            format!(
                "stopped by a signal: {} SCs not reached; exact only for the SCs decided",
                self.counts.sc_unsearched
            )
        } else {
            format!("parts missing: {missing:?}; the front is exact only for the parts present")
        };
        let _ = writeln!(out, "complete = {}  # {note}", self.complete());
        let _ = writeln!(out, "parts = {}", self.parts);
        let _ = writeln!(out, "parts_present = {:?}", self.parts_present);
        let _ = writeln!(
            out,
            "genomes = {:e}  # the space, docs/spec.md §6",
            c.genomes
        );
        for (key, value, note) in count_rows(c) {
            let _ = write!(out, "{key} = {}", integer(value));
            let _ = if note.is_empty() {
                writeln!(out)
            } else {
                writeln!(out, "  # {note}")
            };
        }
        let _ = writeln!(
            out,
            "wall_s = {}",
            crate::model::archive_file::fmt_f64(self.wall_s)
        );
        let _ = writeln!(
            out,
            "cpu_s = {}",
            crate::model::archive_file::fmt_f64(self.cpu_s)
        );
        out
    }

    /// Reads a `[certificate]` table; the message names the key that is missing or wrong.
    pub fn from_table(t: &toml::Table) -> Result<Self, String> {
        let parts_present = match t.get("parts_present").and_then(|v| v.as_array()) {
            Some(a) => a
                .iter()
                .map(|v| v.as_integer().and_then(|i| u64::try_from(i).ok()))
                .collect::<Option<Vec<u64>>>()
                .ok_or("key `certificate.parts_present`: not a list of part numbers")?,
            None => return Err("key `certificate.parts_present`: missing".into()),
        };
        let counts = counts_from(t)?;
        Ok(Self {
            fingerprint: text(t, "fingerprint")?,
            build: text(t, "build")?,
            parts_present,
            parts: counts.parts,
            counts,
            wall_s: float(t, "wall_s")?,
            cpu_s: float(t, "cpu_s")?,
        })
    }

    /// The certificate of a merge of parts: the parts present, the counts summed (the whole
    /// space's sizes are the same in every part), the times added.
    pub fn merged(parts: &[Certificate]) -> Option<Certificate> {
        let first = parts.first()?;
        let mut m = first.clone();
        m.build = build();
        m.parts = parts.iter().map(|c| c.parts).max().unwrap_or(1);
        let mut present: Vec<u64> = parts.iter().flat_map(|c| c.parts_present.clone()).collect();
        present.sort_unstable();
        m.parts_present = present;
        for c in &parts[1..] {
            let (a, b) = (&mut m.counts, &c.counts);
            a.sc_owned += b.sc_owned;
            a.sc_searched += b.sc_searched;
            a.sc_no_design += b.sc_no_design;
            a.sc_bounded += b.sc_bounded;
            a.sc_unsearched += b.sc_unsearched;
            a.sc_for_bounds += b.sc_for_bounds;
            a.phases.add(&b.phases);
            a.phases_skipped += b.phases_skipped;
            a.combinations += b.combinations;
            a.combinations_kept += b.combinations_kept;
            a.offered += b.offered;
            a.front += b.front;
            m.wall_s += c.wall_s;
            m.cpu_s += c.cpu_s;
        }
        m.counts.part = 0;
        Some(m)
    }
}

/// The counts of a `[certificate]` table.
fn counts_from(t: &toml::Table) -> Result<Counts, String> {
    let phases = PhaseCounts {
        topologies: num(t, "phase_topologies")?,
        repeated: num(t, "phase_repeated")?,
        infeasible: num(t, "phase_infeasible")?,
        bound: num(t, "phase_bound")?,
        leaves: num(t, "phase_leaves")?,
        feasible: num(t, "phase_feasible")?,
        analyses: num(t, "analyses")?,
    };
    Ok(Counts {
        genomes: float(t, "genomes")?,
        sc_genomes: small(t, "sc_genomes")?,
        sc_physical: small(t, "sc_physical")?,
        sc_repeated: small(t, "sc_repeated")?,
        sc_lone_uwb: small(t, "sc_lone_uwb")?,
        part: 0,
        parts: small(t, "parts")?,
        sc_owned: small(t, "sc_owned")?,
        sc_searched: small(t, "sc_searched")?,
        sc_no_design: small(t, "sc_no_design")?,
        sc_bounded: small(t, "sc_bounded")?,
        sc_unsearched: small(t, "sc_unsearched")?,
        sc_for_bounds: small(t, "sc_for_bounds")?,
        phases,
        phases_skipped: small(t, "phases_skipped")?,
        combinations: num(t, "combinations")?,
        combinations_kept: num(t, "combinations_kept")?,
        offered: small(t, "offered")?,
        front: small(t, "front")?,
    })
}

/// A whole number >= 0: a TOML integer, or a string of digits (beyond 2^63).
fn num(t: &toml::Table, k: &str) -> Result<u128, String> {
    let bad = || format!("key `certificate.{k}`: missing or not a whole number >= 0");
    match t.get(k) {
        Some(toml::Value::Integer(i)) => u128::try_from(*i).map_err(|_| bad()),
        Some(toml::Value::String(s)) => s.parse::<u128>().map_err(|_| bad()),
        _ => Err(bad()),
    }
}

/// A whole number >= 0 below 2^64.
fn small(t: &toml::Table, k: &str) -> Result<u64, String> {
    u64::try_from(num(t, k)?).map_err(|_| format!("key `certificate.{k}`: too large"))
}

/// A number.
fn float(t: &toml::Table, k: &str) -> Result<f64, String> {
    t.get(k)
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
        .ok_or_else(|| format!("key `certificate.{k}`: missing or not a number"))
}

/// A string.
fn text(t: &toml::Table, k: &str) -> Result<String, String> {
    t.get(k)
        .and_then(|v| v.as_str())
        .map(str::to_string)
        .ok_or_else(|| format!("key `certificate.{k}`: missing or not a string"))
}

/// The counts of the table in its order: key, value, the rule or identity it records.
fn count_rows(c: &Counts) -> [(&'static str, u128, &'static str); 22] {
    let p = &c.phases;
    [
        (
            "sc_genomes",
            c.sc_genomes.into(),
            "SC genomes = physical + repeated + lone_uwb",
        ),
        ("sc_physical", c.sc_physical.into(), ""),
        (
            "sc_repeated",
            c.sc_repeated.into(),
            "rule: redundant SC genes",
        ),
        ("sc_lone_uwb", c.sc_lone_uwb.into(), "rule: UWB on one UAV"),
        (
            "sc_owned",
            c.sc_owned.into(),
            "= searched + no_design + bounded + unsearched",
        ),
        ("sc_searched", c.sc_searched.into(), ""),
        (
            "sc_no_design",
            c.sc_no_design.into(),
            "rule: raised SC has no design",
        ),
        (
            "sc_bounded",
            c.sc_bounded.into(),
            "rule: raised SC's relaxation beaten",
        ),
        (
            "sc_unsearched",
            c.sc_unsearched.into(),
            "not reached: stopped by a signal",
        ),
        (
            "sc_for_bounds",
            c.sc_for_bounds.into(),
            "raised SCs of other parts",
        ),
        (
            "phase_topologies",
            p.topologies,
            "= repeated + infeasible + bound + leaves",
        ),
        ("phase_repeated", p.repeated, "rule: redundant MT genes"),
        (
            "phase_infeasible",
            p.infeasible,
            "rule: under a proven infeasible top",
        ),
        (
            "phase_bound",
            p.bound,
            "rule: costs matched by the phase front",
        ),
        ("phase_leaves", p.leaves, "fusion sets evaluated"),
        ("phase_feasible", p.feasible, ""),
        ("analyses", p.analyses, "baseline analyses run"),
        (
            "phases_skipped",
            c.phases_skipped.into(),
            "rule: an earlier phase has none",
        ),
        ("combinations", c.combinations, "of the SCs' phase fronts"),
        (
            "combinations_kept",
            c.combinations_kept,
            "after the Minkowski sum",
        ),
        ("offered", c.offered.into(), "designs offered to the front"),
        (
            "front",
            c.front.into(),
            "the part's front (merged: the sum)",
        ),
    ]
}

/// A count as TOML: an integer when it fits, else its decimal digits as a string.
fn integer(x: u128) -> String {
    match i64::try_from(x) {
        Ok(i) => i.to_string(),
        Err(_) => format!("\"{x}\""),
    }
}

/// The certificate of a merge: `inputs` are (file, certificate) of the inputs that carry one.
/// Parts of different splits, or one part twice, are refused, naming the files; a missing
/// part makes the certificate incomplete. `None` without certified inputs.
pub fn merge_certificates(inputs: &[(String, Certificate)]) -> Result<Option<Certificate>, String> {
    let Some((first_file, first)) = inputs.first() else {
        return Ok(None);
    };
    for (file, c) in inputs {
        if c.parts != first.parts {
            return Err(format!(
                "{file} is a part of {} parts, {first_file} of {}: parts of different splits",
                c.parts, first.parts
            ));
        }
    }
    for (k, (file, c)) in inputs.iter().enumerate() {
        for (other, d) in &inputs[..k] {
            if let Some(p) = c.parts_present.iter().find(|p| d.parts_present.contains(p)) {
                return Err(format!(
                    "{file} and {other} both hold part {p} of {}",
                    c.parts
                ));
            }
        }
    }
    let parts: Vec<Certificate> = inputs.iter().map(|(_, c)| c.clone()).collect();
    Ok(Certificate::merged(&parts))
}
