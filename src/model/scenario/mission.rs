//! The mission keys of a scenario file (docs/spec.md §1): an agent's nominal flight (`state`,
//! `waypoints` or a `path` file), its `heading`, its `sensors` limits, a baseline's `window`
//! and the sensors' `max_range` and `field_of_view`.

use super::ranges::{HEADING_RANGE, RANGE_LIMIT_RANGE, STATE_RANGE};
use super::raw::{RawAgent, RawLimits, RawPoints};
use super::types::{Agent, Dynamics, Heading, SensorKind, window_epochs};
use super::values::{finite, finite_in, state6};
use crate::model::location::{ErrorSite, FileError};
use crate::model::text;
use std::f64::consts::PI;
use std::ops::Range;
use toml::Spanned;

/// A nominal path: points `[t, x, y]`.
type Path = Vec<[f64; 3]>;

/// Reads a file a scenario names (a `path`), relative to the scenario: its text, or why not.
pub type FileReader<'a> = &'a dyn Fn(&str) -> Result<String, String>;

/// The end of the flight, s, and the slack a path or window may fall short of it by (the
/// rounding of `horizon_steps * dt`).
fn horizon_time(d: &Dynamics) -> (f64, f64) {
    let end = d.horizon_steps as f64 * d.dt;
    (end, end * 1e-9)
}

impl RawAgent {
    /// The true initial state and the nominal path of agent `key`: from `state`, or from
    /// `waypoints` or `path` (exactly one of the three).
    pub(super) fn flight(
        &self,
        site: &ErrorSite,
        key: &str,
        dynamics: &Dynamics,
        files: FileReader,
    ) -> Result<([f64; 6], Option<Path>), FileError> {
        let given: Vec<(&str, Range<usize>)> = [
            self.state.as_ref().map(|s| ("state", s.span())),
            self.waypoints.as_ref().map(|s| ("waypoints", s.span())),
            self.path.as_ref().map(|s| ("path", s.span())),
        ]
        .into_iter()
        .flatten()
        .collect();
        if given.len() > 1 {
            let (second, span) = given[1].clone();
            return Err(site.at(
                format!("{key}.{second}"),
                span,
                format!(
                    "give one of `state`, `waypoints` and `path`, not both `{}` and `{second}`",
                    given[0].0
                ),
            ));
        }
        if let Some(s) = &self.state {
            return Ok((state6(site, &format!("{key}.state"), s)?, None));
        }
        let path = if let Some(w) = &self.waypoints {
            waypoints(site, &format!("{key}.waypoints"), w, dynamics)?
        } else if let Some(p) = &self.path {
            path_file(site, &format!("{key}.path"), p, dynamics, files)?
        } else {
            return Err(site.at(
                key,
                self.name.span(),
                "needs its flight: `state`, `waypoints` or `path`",
            ));
        };
        let s = super::flight::path_state(&path, 0.0);
        Ok((s, Some(path)))
    }

    /// The agent's `heading`: a number (rad) or "course".
    pub(super) fn heading(&self, site: &ErrorSite, key: &str) -> Result<Heading, FileError> {
        let Some(h) = &self.heading else {
            return Ok(Heading::Fixed(0.0));
        };
        let key = format!("{key}.heading");
        let number = |x: f64| {
            let spanned = Spanned::new(h.span(), x);
            finite_in(site, &key, &spanned, HEADING_RANGE).map(Heading::Fixed)
        };
        match h.get_ref() {
            toml::Value::Float(x) => number(*x),
            toml::Value::Integer(i) => number(*i as f64),
            toml::Value::String(s) if s == "course" => Ok(Heading::Course),
            other => Err(site.at(
                &key,
                h.span(),
                format!(
                    "must be a number (rad) or \"course\", got {}",
                    match other {
                        toml::Value::String(s) => format!("\"{s}\""),
                        v => v.type_str().to_string(),
                    }
                ),
            )),
        }
    }

    /// The agent's `sensors` limits: the highest level of each type, the catalogue's top
    /// level `top` where not given.
    pub(super) fn limits(
        &self,
        site: &ErrorSite,
        key: &str,
        top: u8,
    ) -> Result<[u8; 3], FileError> {
        let mut out = [top; 3];
        let Some(raw) = &self.sensors else {
            return Ok(out);
        };
        let RawLimits { gnss, uwb, vision } = raw.get_ref();
        for (kind, v) in SensorKind::ALL.into_iter().zip([gnss, uwb, vision]) {
            let Some(v) = v else { continue };
            let x = *v.get_ref();
            if !(0..=i64::from(top)).contains(&x) {
                return Err(site.at(
                    format!("{key}.sensors.{}", kind.key()),
                    v.span(),
                    format!("must be a level from 0 to {top} (the catalogue's levels), got {x}"),
                ));
            }
            out[kind.index()] = x as u8;
        }
        Ok(out)
    }
}

/// The rules every path obeys, on its points `[t, x, y]`: the index of the first point at
/// fault and what is wrong.
fn path_rules(points: &[[f64; 3]], d: &Dynamics) -> Result<(), (usize, String)> {
    if points.len() < 2 {
        return Err((
            0,
            format!("needs at least two points, got {}", points.len()),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            return Err((i, "every t, x and y must be a finite number".into()));
        }
        if !(STATE_RANGE.contains(p[1]) && STATE_RANGE.contains(p[2])) {
            return Err((i, "x and y must be from -1e7 to 1e7 m".to_string()));
        }
    }
    if points[0][0] != 0.0 {
        let t = text::number(points[0][0]);
        return Err((0, format!("the first point must be at t = 0, got t = {t}")));
    }
    for i in 1..points.len() {
        if points[i][0] <= points[i - 1][0] {
            return Err((
                i,
                format!(
                    "t must increase strictly: t = {} follows t = {}",
                    text::number(points[i][0]),
                    text::number(points[i - 1][0])
                ),
            ));
        }
    }
    let (end, slack) = horizon_time(d);
    let last = points[points.len() - 1][0];
    if last < end - slack {
        return Err((
            points.len() - 1,
            format!(
                "the path ends at t = {} s, before the end of the flight (horizon_steps * dt \
                 = {} s)",
                text::number(last),
                text::number(end)
            ),
        ));
    }
    Ok(())
}

/// `waypoints = [[t, x, y], ...]`.
fn waypoints(
    site: &ErrorSite,
    key: &str,
    w: &RawPoints,
    d: &Dynamics,
) -> Result<Vec<[f64; 3]>, FileError> {
    let mut points = Vec::with_capacity(w.get_ref().len());
    for (i, p) in w.get_ref().iter().enumerate() {
        let at = format!("{key}[{}]", i + 1);
        if p.get_ref().len() != 3 {
            return Err(site.at(
                at,
                p.span(),
                format!("must be [t, x, y], got {} numbers", p.get_ref().len()),
            ));
        }
        let mut point = [0.0; 3];
        for (c, x) in p.get_ref().iter().enumerate() {
            point[c] = finite(site, &format!("{at}[{}]", c + 1), x)?;
        }
        points.push(point);
    }
    path_rules(&points, d).map_err(|(i, msg)| match w.get_ref().get(i) {
        Some(p) => site.at(format!("{key}[{}]", i + 1), p.span(), msg),
        None => site.at(key, w.span(), msg),
    })?;
    Ok(points)
}

/// The CSV columns of a path file.
const CSV_COLUMNS: [&str; 3] = ["t", "x", "y"];

/// `path = "file.csv"`: columns t,x,y after a header line, read with `files`.
fn path_file(
    site: &ErrorSite,
    key: &str,
    p: &Spanned<String>,
    d: &Dynamics,
    files: FileReader,
) -> Result<Vec<[f64; 3]>, FileError> {
    let name = p.get_ref();
    let bad = |msg: String| site.at(key, p.span(), format!("{name}: {msg}"));
    let text = files(name).map_err(|e| bad(format!("cannot read the path file: {e}")))?;
    let mut rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header = rows.next().map(|(_, l)| l);
    let columns: Option<Vec<&str>> = header.map(|h| h.split(',').map(str::trim).collect());
    if columns.as_deref() != Some(&CSV_COLUMNS[..]) {
        return Err(bad(format!(
            "row 1: the header must be `t,x,y`, got `{}`",
            header.unwrap_or("").trim()
        )));
    }
    let mut points = Vec::new();
    let mut lines = Vec::new();
    for (line, row) in rows {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != 3 {
            return Err(bad(format!(
                "row {}: must have 3 columns (t,x,y), got {}",
                line + 1,
                cells.len()
            )));
        }
        let mut point = [0.0; 3];
        for (c, cell) in cells.iter().enumerate() {
            point[c] = cell.parse::<f64>().map_err(|_| {
                bad(format!(
                    "row {}, column {} (`{}`): `{cell}` is not a number",
                    line + 1,
                    c + 1,
                    CSV_COLUMNS[c]
                ))
            })?;
        }
        points.push(point);
        lines.push(line + 1);
    }
    path_rules(&points, d).map_err(|(i, msg)| match lines.get(i) {
        Some(row) => bad(format!("row {row}: {msg}")),
        None => bad(msg),
    })?;
    Ok(points)
}

/// A sensor's `max_range` (UWB and vision only), m.
pub(super) fn max_range(
    site: &ErrorSite,
    key: &str,
    v: &Option<Spanned<f64>>,
) -> Result<Option<f64>, FileError> {
    let Some(v) = v else { return Ok(None) };
    let key = format!("{key}.max_range");
    if key.starts_with("sensors.gnss") {
        return Err(site.at(
            key,
            v.span(),
            "a GNSS fix has no range: max_range applies to sensors.uwb and sensors.vision",
        ));
    }
    let x = finite(site, &key, v)?;
    if !(x > 0.0 && RANGE_LIMIT_RANGE.contains(x)) {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must be a distance > 0 and at most {} m, got {}",
                text::number(RANGE_LIMIT_RANGE.max),
                text::number(x)
            ),
        ));
    }
    Ok(Some(x))
}

/// The camera's `field_of_view` (vision only), rad, in (0, 2 pi].
pub(super) fn field_of_view(
    site: &ErrorSite,
    key: &str,
    v: &Option<Spanned<f64>>,
) -> Result<Option<f64>, FileError> {
    let Some(v) = v else { return Ok(None) };
    let key = format!("{key}.field_of_view");
    if !key.starts_with("sensors.vision") {
        return Err(site.at(
            key,
            v.span(),
            "only a camera has a field of view: field_of_view applies to sensors.vision",
        ));
    }
    let x = finite(site, &key, v)?;
    if !(x > 0.0 && x <= 2.0 * PI) {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must be in (0, 2 pi] rad (the full width), got {}",
                text::number(x)
            ),
        ));
    }
    Ok(Some(x))
}

/// A baseline's `window = [t_from, t_to]`, s: inside the flight, in order, holding an epoch.
pub(super) fn window(
    site: &ErrorSite,
    key: &str,
    v: &Option<Spanned<Vec<Spanned<f64>>>>,
    d: &Dynamics,
) -> Result<Option<[f64; 2]>, FileError> {
    let Some(v) = v else { return Ok(None) };
    let key = format!("{key}.window");
    let bad = |msg: String| site.at(&key, v.span(), msg);
    let items = v.get_ref();
    if items.len() != 2 {
        return Err(bad(format!(
            "must be [t_from, t_to] (s), got {} numbers",
            items.len()
        )));
    }
    let from = finite(site, &format!("{key}[1]"), &items[0])?;
    let to = finite(site, &format!("{key}[2]"), &items[1])?;
    let (end, slack) = horizon_time(d);
    if from < 0.0 || to > end + slack {
        return Err(bad(format!(
            "must lie inside the flight, 0 to {} s (horizon_steps * dt), got [{}, {}]",
            text::number(end),
            text::number(from),
            text::number(to)
        )));
    }
    if to < from {
        return Err(bad(format!(
            "t_to must not be before t_from, got [{}, {}]",
            text::number(from),
            text::number(to)
        )));
    }
    let (first, last) = window_epochs(from, to, d.dt, d.horizon_steps);
    if first > last {
        return Err(bad(format!(
            "holds no epoch (epochs are at k dt, k = 1..horizon_steps, dt = {} s)",
            text::number(d.dt)
        )));
    }
    Ok(Some([from, to]))
}

/// The time of epoch `k`, rounded to the nanosecond for people (`2.9`, not
/// `2.9000000000000004`).
fn epoch_time(k: usize, dt: f64) -> String {
    text::number((k as f64 * dt * 1e9).round() / 1e9)
}

/// A nominal speed below this (m/s) leaves a course heading undefined.
const STANDSTILL_SPEED: f64 = 1e-9;

/// The checks of the whole nominal flight: a `heading = "course"` needs its UAV moving at
/// every epoch (an error otherwise); two UAVs closer than `warn` m at some epoch are named in
/// a warning with the time and distance of their closest approach.
pub(super) fn check_flight(
    site: &ErrorSite,
    raw: &[Spanned<RawAgent>],
    agents: &[Agent],
    d: &Dynamics,
    warn: f64,
    warnings: &mut Vec<FileError>,
) -> Result<(), FileError> {
    let n = agents.len();
    let mut closest = vec![(f64::INFINITY, 0usize); n * n];
    for (k, states) in super::flight::NominalEpochs::of(agents, d.dt, d.horizon_steps) {
        for (i, (a, s)) in agents.iter().zip(&states).enumerate() {
            if a.heading == Heading::Course && s[1].hypot(s[4]) < STANDSTILL_SPEED {
                let span = raw[i].get_ref().heading.as_ref().map_or(0..0, |h| h.span());
                return Err(site.at(
                    format!("agent[{}].heading", i + 1),
                    span,
                    format!(
                        "\"course\" needs the UAV to move, but its nominal velocity is 0 at \
                         t = {} s",
                        epoch_time(k, d.dt)
                    ),
                ));
            }
        }
        for a in 0..n {
            for b in a + 1..n {
                let r = (states[a][0] - states[b][0]).hypot(states[a][3] - states[b][3]);
                if r < closest[a * n + b].0 {
                    closest[a * n + b] = (r, k);
                }
            }
        }
    }
    for a in 0..n {
        for b in a + 1..n {
            let (r, k) = closest[a * n + b];
            if r < warn {
                warnings.push(site.at(
                    format!("agent[{}]", b + 1),
                    raw[b].get_ref().name.span(),
                    format!(
                        "UAV {} \"{}\" and UAV {} \"{}\" pass {r:.3} m apart at t = {} s \
                         (epoch {k}), closer than analysis.warn_separation ({} m): their \
                         nominal paths collide",
                        a + 1,
                        agents[a].name,
                        b + 1,
                        agents[b].name,
                        epoch_time(k, d.dt),
                        text::number(warn)
                    ),
                ));
            }
        }
    }
    Ok(())
}
