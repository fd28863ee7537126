//! The scenario fingerprint: a stable hash of what a design's objectives and feasibility depend
//! on, stored in every archive's `[run]` table so archives of different problems are never
//! merged, and the list of differences between two scenarios (why a checkpoint cannot resume).
//!
//! Covered: the dynamics (`dt`, `accel_noise`, `horizon_steps`, `settle_steps`), every agent's
//! true initial `state`, `initial_variance` and `heading` (number and order of agents
//! included), the sensor catalogue (costs and reference variances), and every baseline's
//! `weight`, `requirement` and `criterion` (number and order included), and the opt-in
//! `[analysis] min_separation` when it is switched on (> 0), `[analysis] margin` when it is
//! not 1, and the mission keys when given:
//! an agent's `heading = "course"`, its path (`waypoints` or `path`, as the points read) and
//! its `sensors` limits when one is below the catalogue's top level, a sensor's `max_range`
//! and `field_of_view`, a baseline's `window`. Not covered: names and
//! the description (labels only), the agents' `estimate` (Monte Carlo only) and the
//! `[optimizer]` table (how the front is searched, not what it is), `[analysis]
//! warn_separation` (a warning only), so runs of the same problem
//! with different schedules merge.
//!
//! The hash is 64-bit FNV-1a over the lines `key = value` of the covered entries, each number
//! written in Rust's shortest round-trip form: the same values give the same fingerprint on
//! every platform and in every version of coopnav that keeps this list.

use super::scenario::{
    Agent, AnalysisOptions, Baseline, Dynamics, Heading, OptimizerSettings, Scenario,
    SensorCatalogue, SensorKind,
};

/// One scenario value: its dotted key, its value as text, and whether the fingerprint covers it.
struct Entry {
    key: String,
    value: String,
    covered: bool,
}

fn list(xs: impl IntoIterator<Item = f64>) -> String {
    let parts: Vec<String> = xs.into_iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// Every value of the scenario, in file order.
fn entries(s: &Scenario) -> Vec<Entry> {
    let mut out = Entries::default();
    out.push("name".into(), format!("{:?}", s.name), false);
    out.dynamics(&s.dynamics);
    out.agents(&s.agents, s.sensors.max_level());
    out.sensors(&s.sensors);
    out.baselines(&s.baselines);
    out.analysis(&s.analysis);
    out.optimizer(&s.optimizer);
    out.0
}

/// The entries listed so far; one method per table of the scenario file.
#[derive(Default)]
struct Entries(Vec<Entry>);

impl Entries {
    fn push(&mut self, key: String, value: String, covered: bool) {
        self.0.push(Entry {
            key,
            value,
            covered,
        })
    }

    fn dynamics(&mut self, d: &Dynamics) {
        self.push("dynamics.dt".into(), format!("{:?}", d.dt), true);
        self.push(
            "dynamics.accel_noise".into(),
            format!("{:?}", d.accel_noise),
            true,
        );
        self.push(
            "dynamics.horizon_steps".into(),
            d.horizon_steps.to_string(),
            true,
        );
        self.push(
            "dynamics.settle_steps".into(),
            d.settle_steps.to_string(),
            true,
        );
    }

    /// The number of agents, then each agent's values (`top`: the catalogue's top level).
    fn agents(&mut self, agents: &[Agent], top: u8) {
        self.push("agents".into(), agents.len().to_string(), true);
        for (k, a) in agents.iter().enumerate() {
            let at = format!("agent[{}]", k + 1);
            self.push(format!("{at}.name"), format!("{:?}", a.name), false);
            self.push(format!("{at}.state"), list(a.state), true);
            self.push(format!("{at}.estimate"), list(a.estimate), false);
            self.push(
                format!("{at}.initial_variance"),
                format!("{:?}", a.initial_variance),
                true,
            );
            let heading = match a.heading {
                Heading::Fixed(h) => format!("{h:?}"),
                Heading::Course => "\"course\"".into(),
            };
            self.push(format!("{at}.heading"), heading, true);
            // The mission keys are covered only when given, so that a scenario without them
            // keeps its fingerprint.
            let path = a.path.as_ref().map(|p| {
                let points: Vec<String> = p.iter().map(|&q| list(q)).collect();
                format!("[{}]", points.join(", "))
            });
            self.push(
                format!("{at}.path"),
                path.clone().unwrap_or_else(|| "none".into()),
                path.is_some(),
            );
            let levels = a.max_levels.map(f64::from);
            self.push(
                format!("{at}.sensors"),
                list(levels),
                a.max_levels.iter().any(|&l| l < top),
            );
        }
    }

    fn sensors(&mut self, sensors: &SensorCatalogue) {
        for kind in SensorKind::ALL {
            let t = sensors.get(kind);
            let at = format!("sensors.{}", kind.key());
            self.push(format!("{at}.cost"), list(t.cost.iter().copied()), true);
            self.push(
                format!("{at}.reference_variance"),
                format!("{:?}", t.reference_variance),
                true,
            );
            for (key, limit) in [
                ("max_range", t.max_range),
                ("field_of_view", t.field_of_view),
            ] {
                self.push(
                    format!("{at}.{key}"),
                    limit.map_or_else(|| "none".into(), |x| format!("{x:?}")),
                    limit.is_some(),
                );
            }
        }
    }

    /// The number of baselines, then each baseline's values.
    fn baselines(&mut self, baselines: &[Baseline]) {
        self.push("baselines".into(), baselines.len().to_string(), true);
        for (k, b) in baselines.iter().enumerate() {
            let at = format!("baseline[{}]", k + 1);
            self.push(format!("{at}.name"), format!("{:?}", b.name), false);
            self.push(format!("{at}.weight"), format!("{:?}", b.weight), true);
            self.push(format!("{at}.requirement"), list(b.requirement), true);
            self.push(
                format!("{at}.criterion"),
                b.criterion.key().to_string(),
                true,
            );
            self.push(
                format!("{at}.window"),
                b.window.map_or_else(|| "none".into(), list),
                b.window.is_some(),
            );
        }
    }

    fn analysis(&mut self, a: &AnalysisOptions) {
        // Covered only when switched on, so that a scenario without it keeps its fingerprint
        // and its archives still merge.
        self.push(
            "analysis.min_separation".into(),
            format!("{:?}", a.min_separation),
            a.min_separation > 0.0,
        );
        // Covered only when it differs from 1, for the same reason.
        self.push(
            "analysis.margin".into(),
            format!("{:?}", a.margin),
            a.margin != 1.0,
        );
        // A warning only: it changes no number.
        self.push(
            "analysis.warn_separation".into(),
            format!("{:?}", a.warn_separation),
            false,
        );
    }

    /// Listed for `differences`, never covered: the schedule is how the front is searched.
    fn optimizer(&mut self, o: &OptimizerSettings) {
        for (key, value) in [
            ("p_nbhd", format!("{:?}", o.p_nbhd)),
            (
                "initial_temperature",
                format!("{:?}", o.initial_temperature),
            ),
            ("min_temperature", format!("{:?}", o.min_temperature)),
            ("cooling", format!("{:?}", o.cooling)),
            ("inner_iterations", o.inner_iterations.to_string()),
            ("normalization_samples", o.normalization_samples.to_string()),
            ("seed", o.seed.to_string()),
            ("neighbourhood", o.neighbourhood.key().to_string()),
            ("effort", o.effort.key()),
        ] {
            self.push(format!("optimizer.{key}"), value, false);
        }
    }
}

/// The scenario's fingerprint: 16 hexadecimal digits (module documentation).
pub fn fingerprint(s: &Scenario) -> String {
    let text: String = entries(s)
        .iter()
        .filter(|e| e.covered)
        .map(|e| format!("{} = {}\n", e.key, e.value))
        .collect();
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// 64-bit FNV-1a (also the checkpoints' checksum).
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The values that differ between `a` and `b` (description aside), as
/// `key: A → B` lines; a different number of agents or baselines is one line.
pub fn differences(a: &Scenario, b: &Scenario) -> Vec<String> {
    let (ea, eb) = (entries(a), entries(b));
    let count = |e: &[Entry], key: &str| {
        e.iter()
            .find(|x| x.key == key)
            .map(|x| x.value.clone())
            .unwrap_or_default()
    };
    let mut out = Vec::new();
    for key in ["agents", "baselines"] {
        let (x, y) = (count(&ea, key), count(&eb, key));
        if x != y {
            out.push(format!("number of {key}: {x} → {y}"));
        }
    }
    if !out.is_empty() {
        return out;
    }
    for (x, y) in ea.iter().zip(&eb) {
        if x.value != y.value {
            out.push(format!("{}: {} → {}", x.key, x.value, y.value));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_schedule_do_not_change_the_fingerprint_but_the_problem_does() {
        let s = Scenario::paper();
        let f = fingerprint(&s);
        assert_eq!(f.len(), 16);
        let mut relabelled = s.clone();
        relabelled.name = "other".into();
        relabelled.description = "x".into();
        relabelled.agents[0].name = "Z".into();
        relabelled.optimizer.cooling = 0.9;
        relabelled.agents[1].estimate[0] += 1.0;
        assert_eq!(fingerprint(&relabelled), f);
        // The description is not compared; the other four edits are listed.
        assert_eq!(differences(&s, &relabelled).len(), 4);
        let mut edited = s.clone();
        edited.baselines[1].requirement[3] *= 1.0 + f64::EPSILON;
        assert_ne!(fingerprint(&edited), f);
        let d = differences(&s, &edited);
        assert_eq!(d.len(), 1);
        assert!(d[0].starts_with("baseline[2].requirement: "), "{d:?}");
        let mut fewer = s.clone();
        fewer.agents.pop();
        assert_ne!(fingerprint(&fewer), f);
        assert_eq!(differences(&s, &fewer), vec!["number of agents: 3 → 2"]);
    }

    #[test]
    fn the_analysis_option_changes_the_fingerprint_only_when_on() {
        let s = Scenario::paper();
        let mut off = s.clone();
        off.analysis.min_separation = 0.0;
        assert_eq!(fingerprint(&off), fingerprint(&s));
        let mut on = s.clone();
        on.analysis.min_separation = 2.0;
        assert_ne!(fingerprint(&on), fingerprint(&s));
        let mut other = s.clone();
        other.analysis.min_separation = 3.0;
        assert_ne!(fingerprint(&on), fingerprint(&other));
        assert_eq!(
            differences(&s, &on),
            vec!["analysis.min_separation: 0.0 → 2.0"]
        );
    }

    #[test]
    fn every_mission_key_changes_the_fingerprint_and_only_when_given() {
        use crate::model::scenario::Heading;
        let s = Scenario::paper();
        let f = fingerprint(&s);
        let top = s.sensors.max_level();
        type Edit = Box<dyn Fn(&mut Scenario)>;
        let mut edits: Vec<(&str, Edit)> = vec![
            (
                "agent[1].heading",
                Box::new(|x| x.agents[0].heading = Heading::Course),
            ),
            (
                "agent[2].path",
                Box::new(|x| x.agents[1].path = Some(vec![[0.0, 2.0, 0.0], [20.0, 2.0, 30.0]])),
            ),
            (
                "agent[3].sensors",
                Box::new(|x| x.agents[2].max_levels[2] = 1),
            ),
            (
                "sensors.uwb.max_range",
                Box::new(|x| x.sensors.uwb.max_range = Some(3.0)),
            ),
            (
                "sensors.vision.max_range",
                Box::new(|x| x.sensors.vision.max_range = Some(3.0)),
            ),
            (
                "sensors.vision.field_of_view",
                Box::new(|x| x.sensors.vision.field_of_view = Some(1.0)),
            ),
            (
                "baseline[2].window",
                Box::new(|x| x.baselines[1].window = Some([5.0, 9.0])),
            ),
        ];
        for (key, edit) in edits.drain(..) {
            let mut e = s.clone();
            edit(&mut e);
            assert_ne!(fingerprint(&e), f, "{key}");
            let d = differences(&s, &e);
            assert_eq!(d.len(), 1, "{d:?}");
            assert!(d[0].starts_with(&format!("{key}: ")), "{d:?}");
        }
        // Written with their default values, the keys change nothing: limits at the top
        // level, and the warning threshold (a warning only) at any value.
        let mut same = s.clone();
        same.agents[0].max_levels = [top; 3];
        same.analysis.warn_separation = 7.0;
        assert_eq!(fingerprint(&same), f);
    }

    #[test]
    fn the_fingerprint_is_stable() {
        // Pinned: a change of this value breaks the merging of existing archives, and must be
        // deliberate (and documented).
        assert_eq!(fingerprint(&Scenario::paper()), "6c10275bf2eca7c1");
        // The published FNV-1a test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
