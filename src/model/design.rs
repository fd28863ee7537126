//! One solution: the sensor configuration and, per baseline, the measurement and fusion
//! topologies (docs/spec.md §2), with the reading, validation and writing of design files.

use super::location::{ErrorSite, FileError};
use super::scenario::{Scenario, SensorKind};
use super::text;
use serde::Deserialize;
use std::fmt::Write as _;
use toml::Spanned;

/// The SC matrix: per UAV the GNSS, UWB and vision levels (0 = not fitted).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SensorConfig {
    pub gnss: Vec<u8>,
    /// Per UAV; all non-zero entries are equal (one common UWB level).
    pub uwb: Vec<u8>,
    pub vision: Vec<u8>,
}

impl SensorConfig {
    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.gnss.len()
    }

    /// The common UWB level (0 when no UAV has UWB).
    pub fn uwb_level(&self) -> u8 {
        self.uwb.iter().copied().find(|&l| l > 0).unwrap_or(0)
    }

    /// The first level above its UAV's `sensors` limit (docs/spec.md §1): (SC row 0..3,
    /// UAV, level, limit), or `None` when the configuration fits every airframe.
    pub fn beyond_limits(&self, scenario: &Scenario) -> Option<(usize, usize, u8, u8)> {
        let rows = [&self.gnss, &self.uwb, &self.vision];
        for (r, (row, kind)) in rows.iter().zip(SensorKind::ALL).enumerate() {
            for (i, (&level, agent)) in row.iter().zip(&scenario.agents).enumerate() {
                let limit = agent.max_level(kind);
                if level > limit {
                    return Some((r, i, level, limit));
                }
            }
        }
        None
    }

    /// Lowers every level to its UAV's `sensors` limit; a UAV whose UWB limit is below the
    /// common level has no UWB (its level would differ from the others'). No change without
    /// limits.
    pub fn clamp_to_limits(&mut self, scenario: &Scenario) {
        for (i, agent) in scenario.agents.iter().enumerate().take(self.n()) {
            self.gnss[i] = self.gnss[i].min(agent.max_level(SensorKind::Gnss));
            self.vision[i] = self.vision[i].min(agent.max_level(SensorKind::Vision));
            if self.uwb[i] > agent.max_level(SensorKind::Uwb) {
                self.uwb[i] = 0;
            }
        }
    }

    /// Sensor cost (docs/spec.md §5).
    pub fn cost(&self, scenario: &Scenario) -> f64 {
        let s = &scenario.sensors;
        (0..self.n())
            .map(|i| {
                s.gnss.cost_of(self.gnss[i])
                    + s.uwb.cost_of(self.uwb[i])
                    + s.vision.cost_of(self.vision[i])
            })
            .sum()
    }
}

/// MT layer index (0-based): GNSS and UWB.
pub const LAYER_RANGE: usize = 0;
/// MT layer index (0-based): bearings taken by the lower-index UAV of a pair.
pub const LAYER_LOWER: usize = 1;
/// MT layer index (0-based): bearings taken by the higher-index UAV of a pair.
pub const LAYER_UPPER: usize = 2;

/// One baseline's integration architecture: the MT bits and the FT hosts.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Topology {
    n: usize,
    /// 3 n n bits, index layer * n * n + i * n + j (0-based).
    mt: Vec<bool>,
    /// `host[i]` = the UAV (0-based) whose filter estimates UAV i.
    pub host: Vec<usize>,
}

impl Topology {
    /// Every MT bit off, every UAV estimated by its own filter.
    pub fn empty(n: usize) -> Self {
        Self {
            n,
            mt: vec![false; 3 * n * n],
            host: (0..n).collect(),
        }
    }

    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.n
    }

    /// MT(i, j, layer), 0-based.
    pub fn mt(&self, layer: usize, i: usize, j: usize) -> bool {
        self.mt[layer * self.n * self.n + i * self.n + j]
    }

    /// Sets MT(i, j, layer), 0-based.
    pub fn set_mt(&mut self, layer: usize, i: usize, j: usize, on: bool) {
        let n = self.n;
        self.mt[layer * n * n + i * n + j] = on;
    }

    /// FT(i, j) = 1: the state of UAV i is estimated by the filter on UAV j.
    pub fn ft(&self, i: usize, j: usize) -> bool {
        self.host[i] == j
    }
}

/// A complete design: SC plus one topology per baseline, in the scenario's order.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Design {
    pub sc: SensorConfig,
    pub topologies: Vec<Topology>,
}

/// The hardware an MT bit needs, as a description, or `None` when present (0-based indices).
pub fn missing_hardware(sc: &SensorConfig, layer: usize, i: usize, j: usize) -> Option<String> {
    match layer {
        LAYER_RANGE if i == j => {
            (sc.gnss[i] == 0).then(|| format!("GNSS on UAV {} (its level is 0)", i + 1))
        }
        LAYER_RANGE => {
            let missing: Vec<String> = [i, j]
                .iter()
                .filter(|&&u| sc.uwb[u] == 0)
                .map(|u| (u + 1).to_string())
                .collect();
            (!missing.is_empty()).then(|| format!("UWB on UAV {}", missing.join(" and ")))
        }
        _ => {
            let observer = if layer == LAYER_LOWER {
                i.min(j)
            } else {
                i.max(j)
            };
            (sc.vision[observer] == 0).then(|| format!("vision on UAV {}", observer + 1))
        }
    }
}

impl Design {
    /// Clears every MT bit whose hardware is missing (the optimizer's decoding mask).
    pub fn apply_hardware_mask(&mut self) {
        let n = self.sc.n();
        for t in &mut self.topologies {
            for layer in 0..3 {
                for i in 0..n {
                    for j in 0..n {
                        let diagonal_bearing = layer != LAYER_RANGE && i == j;
                        if t.mt(layer, i, j)
                            && (diagonal_bearing
                                || missing_hardware(&self.sc, layer, i, j).is_some())
                        {
                            t.set_mt(layer, i, j, false);
                        }
                    }
                }
            }
        }
    }

    /// The richest design: every sensor at the top level, every measurement on, fully
    /// centralized on UAV 1 in every baseline.
    pub fn richest(scenario: &Scenario) -> Design {
        let n = scenario.n();
        let top = scenario.sensors.max_level();
        let sc = SensorConfig {
            gnss: vec![top; n],
            uwb: vec![top; n],
            vision: vec![top; n],
        };
        let mut t = Topology::empty(n);
        for layer in 0..3 {
            for i in 0..n {
                for j in 0..n {
                    if layer == LAYER_RANGE || i != j {
                        t.set_mt(layer, i, j, true);
                    }
                }
            }
        }
        t.host = vec![0; n];
        let mut d = Design {
            sc,
            topologies: vec![t; scenario.baselines.len()],
        };
        // Within the airframes' limits, with the MT bits their missing hardware leaves off
        // (neither changes anything without `sensors` limits).
        if scenario.has_sensor_limits() {
            // One UWB level for all: the highest every UAV that takes UWB can carry.
            let common = (scenario.agents.iter())
                .map(|a| a.max_level(SensorKind::Uwb))
                .filter(|&l| l > 0)
                .min()
                .unwrap_or(0);
            d.sc.uwb = vec![common; n];
            d.sc.clamp_to_limits(scenario);
            d.apply_hardware_mask();
        }
        d
    }

    /// Reads and validates a design from the TOML text of a design file.
    pub fn from_toml_str(text: &str, path: &str, scenario: &Scenario) -> Result<Design, FileError> {
        let site = ErrorSite::new(path, text);
        let raw: RawDesign = toml::from_str(text).map_err(|e| site.from_toml(&e))?;
        raw.validate_file(&site, scenario)
    }

    /// The design as a docs/spec.md §2 design file; `extra` lines (already TOML) go after
    /// `scenario`.
    pub fn to_toml(&self, scenario: &Scenario, extra: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "scenario = {}", toml_string(&scenario.name));
        out.push_str(extra);
        self.write_body(&mut out, scenario, "baseline", "");
        out
    }

    /// Writes `sc` and the baseline tables under `table` (e.g. `solution.baseline`).
    pub(crate) fn write_body(
        &self,
        out: &mut String,
        scenario: &Scenario,
        table: &str,
        extra_per_baseline: &str,
    ) {
        let rows = [&self.sc.gnss, &self.sc.uwb, &self.sc.vision];
        let names = ["GNSS", "UWB", "vision"];
        for (r, row) in rows.iter().enumerate() {
            let lead = if r == 0 { "sc = [" } else { "      " };
            let tail = if r == 2 { "]" } else { "," };
            let _ = writeln!(
                out,
                "{lead}{}{tail}  # {} level of UAV 1..N",
                int_list(row.iter().map(|&x| u64::from(x))),
                names[r]
            );
        }
        for (b, t) in self.topologies.iter().enumerate() {
            let _ = writeln!(out, "\n[[{table}]]");
            let _ = writeln!(out, "name = {}", toml_string(&scenario.baselines[b].name));
            out.push_str(extra_per_baseline);
            let n = t.n();
            for layer in 0..3 {
                let lead = if layer == 0 { "mt = [" } else { "      " };
                let tail = if layer == 2 { "]" } else { "," };
                let m: Vec<String> = (0..n)
                    .map(|i| int_list((0..n).map(|j| u64::from(t.mt(layer, i, j)))))
                    .collect();
                let _ = writeln!(
                    out,
                    "{lead}[{}]{tail}  # MT(:,:,{})",
                    m.join(","),
                    layer + 1
                );
            }
            let f: Vec<String> = (0..n)
                .map(|i| int_list((0..n).map(|j| u64::from(t.ft(i, j)))))
                .collect();
            let _ = writeln!(out, "ft = [{}]", f.join(","));
        }
    }
}

fn int_list(items: impl Iterator<Item = u64>) -> String {
    let v: Vec<String> = items.map(|x| x.to_string()).collect();
    format!("[{}]", v.join(", "))
}

/// A TOML basic string literal.
pub fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

// ---------------------------------------------------------------------------------------------
// File form

#[derive(Deserialize)]
pub(crate) struct RawDesign {
    #[serde(default)]
    pub(crate) scenario: Option<Spanned<toml::Value>>,
    pub(crate) sc: SpannedMatrix,
    #[serde(default)]
    pub(crate) baseline: Vec<Spanned<RawTopology>>,
}

/// A list of lists of integers, each with its place in the file.
pub(crate) type SpannedMatrix = Spanned<Vec<Spanned<Vec<Spanned<i64>>>>>;

#[derive(Deserialize)]
pub(crate) struct RawTopology {
    name: Spanned<String>,
    mt: Spanned<Vec<SpannedMatrix>>,
    ft: SpannedMatrix,
}

/// Checks that `v` is a list of `len` entries.
fn check_len<T>(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<Vec<T>>,
    len: usize,
    what: &str,
) -> Result<(), FileError> {
    let got = v.get_ref().len();
    if got != len {
        return Err(site.at(key, v.span(), format!("must have {len} {what}, got {got}")));
    }
    Ok(())
}

/// Checks the file's `scenario` key: absent or a string.
pub(crate) fn check_scenario_key(
    site: &ErrorSite,
    key: Option<&Spanned<toml::Value>>,
) -> Result<(), FileError> {
    match key {
        Some(s) if !matches!(s.get_ref(), toml::Value::String(_)) => Err(site.at(
            "scenario",
            s.span(),
            "must be a string (the scenario's name)",
        )),
        _ => Ok(()),
    }
}

/// When the file names another scenario than `scenario`, turns `err` (a problem found
/// against `scenario`) into an error that says so first: the likely cause is the wrong
/// `--scenario`, not a broken file.
pub(crate) fn name_other_scenario(
    site: &ErrorSite,
    key: Option<&Spanned<toml::Value>>,
    scenario: &Scenario,
    err: FileError,
) -> FileError {
    let Some((span, toml::Value::String(named))) = key.map(|k| (k.span(), k.get_ref())) else {
        return err;
    };
    if named.trim() == scenario.name {
        return err;
    }
    let mut first = String::new();
    if let Some((line, _)) = err.position {
        first.push_str(&format!("line {line}: "));
    }
    if !err.key.is_empty() {
        first.push_str(&format!("key `{}`: ", err.key));
    }
    first.push_str(&err.message);
    site.at(
        "scenario",
        span,
        format!(
            "this file was made for scenario \"{}\", but the scenario given is \"{}\"; pass the \
             file of \"{}\" with --scenario (against \"{}\": {first})",
            text::name(named),
            text::name(&scenario.name),
            text::name(named),
            text::name(&scenario.name),
        ),
    )
}

impl RawDesign {
    /// Validates a design file against `scenario`, naming a scenario mismatch first.
    pub(crate) fn validate_file(
        &self,
        site: &ErrorSite,
        scenario: &Scenario,
    ) -> Result<Design, FileError> {
        check_scenario_key(site, self.scenario.as_ref())?;
        self.validate(site, scenario, "")
            .map_err(|e| name_other_scenario(site, self.scenario.as_ref(), scenario, e))
    }

    /// Validates against `scenario`; `prefix` (e.g. `solution[3].`) is put before every key.
    pub(crate) fn validate(
        &self,
        site: &ErrorSite,
        scenario: &Scenario,
        prefix: &str,
    ) -> Result<Design, FileError> {
        let sc = self.read_sc(site, scenario, prefix)?;
        let nb = scenario.baselines.len();
        if self.baseline.len() != nb {
            let msg = format!(
                "the scenario `{}` has {nb} baselines, the design has {} \
                 [[{prefix}baseline]] tables",
                text::name(&scenario.name),
                self.baseline.len()
            );
            return Err(match self.baseline.get(nb) {
                Some(extra) => site.at(format!("{prefix}baseline"), extra.span(), msg),
                None => site.nowhere(format!("{prefix}baseline"), msg),
            });
        }
        let mut topologies = Vec::with_capacity(nb);
        for (b, raw) in self.baseline.iter().enumerate() {
            let bk = format!("{prefix}baseline[{}]", b + 1);
            topologies.push(raw.get_ref().validate(site, scenario, &sc, b, &bk)?);
        }
        Ok(Design { sc, topologies })
    }

    /// Reads the SC: three rows of levels from 0 to the top, one common UWB level.
    fn read_sc(
        &self,
        site: &ErrorSite,
        scenario: &Scenario,
        prefix: &str,
    ) -> Result<SensorConfig, FileError> {
        let n = scenario.n();
        let key = format!("{prefix}sc");
        check_len(site, &key, &self.sc, 3, "rows (GNSS, UWB, vision levels)")?;
        let top = scenario.sensors.max_level();
        let mut rows: Vec<Vec<u8>> = Vec::with_capacity(3);
        for (r, row) in self.sc.get_ref().iter().enumerate() {
            let rk = format!("{key}[{}]", r + 1);
            check_len(site, &rk, row, n, "entries (one per UAV)")?;
            let mut levels = Vec::with_capacity(n);
            for (i, v) in row.get_ref().iter().enumerate() {
                let x = *v.get_ref();
                if x < 0 || x > i64::from(top) {
                    return Err(site.at(
                        format!("{rk}[{}]", i + 1),
                        v.span(),
                        format!("a sensor level must be a whole number from 0 to {top}, got {x}"),
                    ));
                }
                levels.push(x as u8);
            }
            rows.push(levels);
        }
        let sc = SensorConfig {
            vision: rows.pop().unwrap_or_default(),
            uwb: rows.pop().unwrap_or_default(),
            gnss: rows.pop().unwrap_or_default(),
        };
        if let Some((r, i, level, limit)) = sc.beyond_limits(scenario) {
            let kind = SensorKind::ALL[r];
            return Err(site.at(
                format!("{key}[{}][{}]", r + 1, i + 1),
                self.sc.get_ref()[r].get_ref()[i].span(),
                format!(
                    "UAV {} can carry {} up to level {limit} (agent[{}].sensors), got {level}",
                    i + 1,
                    kind.key(),
                    i + 1
                ),
            ));
        }
        let uwb_row = &self.sc.get_ref()[1];
        let common = sc.uwb_level();
        if let Some(i) = sc.uwb.iter().position(|&l| l != 0 && l != common) {
            return Err(site.at(
                format!("{key}[2][{}]", i + 1),
                uwb_row.get_ref()[i].span(),
                format!(
                    "every fitted UWB must have the same level: UAV {} has {}, an earlier UAV \
                     has {common}",
                    i + 1,
                    sc.uwb[i]
                ),
            ));
        }
        Ok(sc)
    }
}

impl RawTopology {
    /// The topology of baseline `b` (0-based), whose tables sit under `key`.
    fn validate(
        &self,
        site: &ErrorSite,
        scenario: &Scenario,
        sc: &SensorConfig,
        b: usize,
        key: &str,
    ) -> Result<Topology, FileError> {
        let n = scenario.n();
        self.check_name(site, scenario, b, key)?;
        let mut t = Topology::empty(n);
        self.read_mt(site, sc, key, &mut t)?;
        self.read_ft(site, key, &mut t)?;
        Ok(t)
    }

    /// Refuses a table whose name is not that of baseline `b` of the scenario.
    fn check_name(
        &self,
        site: &ErrorSite,
        scenario: &Scenario,
        b: usize,
        key: &str,
    ) -> Result<(), FileError> {
        let expected = &scenario.baselines[b].name;
        if self.name.get_ref() != expected {
            return Err(site.at(
                format!("{key}.name"),
                self.name.span(),
                format!(
                    "baselines are matched by position: baseline {} of the scenario is \"{}\", \
                     got \"{}\"",
                    b + 1,
                    text::name(expected),
                    text::name(self.name.get_ref())
                ),
            ));
        }
        Ok(())
    }

    /// Reads the three MT layers into `t`: 0/1 entries, a zero diagonal in the bearing
    /// layers, and no measurement whose hardware `sc` lacks.
    fn read_mt(
        &self,
        site: &ErrorSite,
        sc: &SensorConfig,
        key: &str,
        t: &mut Topology,
    ) -> Result<(), FileError> {
        let n = t.n();
        let mk = format!("{key}.mt");
        check_len(
            site,
            &mk,
            &self.mt,
            3,
            "layers (MT(:,:,1), MT(:,:,2), MT(:,:,3))",
        )?;
        for (layer, rows) in self.mt.get_ref().iter().enumerate() {
            let lk = format!("{mk}[{}]", layer + 1);
            check_len(site, &lk, rows, n, "rows (one per UAV)")?;
            for (i, row) in rows.get_ref().iter().enumerate() {
                let rk = format!("{lk}[{}]", i + 1);
                check_len(site, &rk, row, n, "entries (one per UAV)")?;
                for (j, v) in row.get_ref().iter().enumerate() {
                    let ek = format!("{rk}[{}]", j + 1);
                    let on = match *v.get_ref() {
                        0 => false,
                        1 => true,
                        x => {
                            return Err(site.at(
                                ek,
                                v.span(),
                                format!("an MT entry must be 0 or 1, got {x}"),
                            ));
                        }
                    };
                    if !on {
                        continue;
                    }
                    if layer != LAYER_RANGE && i == j {
                        return Err(site.at(
                            ek,
                            v.span(),
                            format!("the diagonal of MT(:,:,{}) must be 0", layer + 1),
                        ));
                    }
                    if let Some(missing) = missing_hardware(sc, layer, i, j) {
                        return Err(site.at(
                            ek,
                            v.span(),
                            format!("MT({},{},{}) = 1 needs {missing}", i + 1, j + 1, layer + 1),
                        ));
                    }
                    t.set_mt(layer, i, j, true);
                }
            }
        }
        Ok(())
    }

    /// Reads FT into the hosts of `t`: every row has exactly one 1.
    fn read_ft(&self, site: &ErrorSite, key: &str, t: &mut Topology) -> Result<(), FileError> {
        let n = t.n();
        let fk = format!("{key}.ft");
        check_len(site, &fk, &self.ft, n, "rows (one per UAV)")?;
        for (i, row) in self.ft.get_ref().iter().enumerate() {
            let rk = format!("{fk}[{}]", i + 1);
            check_len(site, &rk, row, n, "entries (one per UAV)")?;
            let mut host = None;
            for (j, v) in row.get_ref().iter().enumerate() {
                match *v.get_ref() {
                    0 => {}
                    1 if host.is_none() => host = Some(j),
                    1 => {
                        return Err(site.at(
                            format!("{rk}[{}]", j + 1),
                            v.span(),
                            format!(
                                "each row of FT must have exactly one 1: UAV {} is estimated by \
                                 one filter only",
                                i + 1
                            ),
                        ));
                    }
                    x => {
                        return Err(site.at(
                            format!("{rk}[{}]", j + 1),
                            v.span(),
                            format!("an FT entry must be 0 or 1, got {x}"),
                        ));
                    }
                }
            }
            t.host[i] = host.ok_or_else(|| {
                site.at(
                    &rk,
                    row.span(),
                    format!(
                        "each row of FT must have exactly one 1: no filter estimates UAV {}",
                        i + 1
                    ),
                )
            })?;
        }
        Ok(())
    }
}
