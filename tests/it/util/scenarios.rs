//! The scenarios the tests start from: the small optimizer scenario, as a file and as a builder
//! of edited copies, the short paper scenario and the paper's designs.

use coopnav::model::{Design, Scenario};
use std::path::{Path, PathBuf};

/// The optimizer tests' small scenario (`tests/data/opt-2uav.toml`): two UAVs, two baselines
/// and a short schedule (11 temperature levels of 20 candidates).
pub const SMALL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/opt-2uav.toml");

/// The small optimizer scenario, loaded from [`SMALL`].
pub fn small_scenario() -> Scenario {
    match Scenario::load(Path::new(SMALL)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// The text of [`SMALL`] with edits, for the tests that need a variant of the small scenario.
pub struct SmallScenario {
    text: String,
}

impl SmallScenario {
    /// The file as it is.
    pub fn new() -> Self {
        Self {
            text: std::fs::read_to_string(SMALL).unwrap(),
        }
    }

    /// Every `from` replaced by `to`. `from` must occur: an edit that changes nothing would
    /// let a test pass without testing the variant it names.
    pub fn replace(mut self, from: &str, to: &str) -> Self {
        assert!(self.text.contains(from), "{from:?} is not in {SMALL}");
        self.text = self.text.replace(from, to);
        self
    }

    /// `inner` candidates per temperature level (11 levels).
    pub fn inner_iterations(self, inner: usize) -> Self {
        self.replace(
            "inner_iterations = 20",
            &format!("inner_iterations = {inner}"),
        )
    }

    /// `lines` (TOML `key = value` lines) at the top of the `[optimizer]` table.
    pub fn optimizer(self, lines: &str) -> Self {
        self.replace("[optimizer]\n", &format!("[optimizer]\n{lines}\n"))
    }

    /// Four UAVs and a million epochs: the check of its richest design, the first thing a run
    /// does, takes seconds (6 to 12 s in a release build on a 2-core machine).
    pub fn slow_start(self) -> Self {
        self.replace("horizon_steps = 60", "horizon_steps = 1000000")
            .replace("settle_steps = 30", "settle_steps = 999990")
            .replace(
                "[sensors.gnss]",
                "[[agent]]\nname = \"C\"\nstate = [0.0, 5.0, 1.0, 0.0, -1.0, 0.0]\n\
                 initial_variance = 5.0\n\n[[agent]]\nname = \"D\"\n\
                 state = [6.0, 5.0, -1.0, 0.0, 0.0, 0.5]\ninitial_variance = 5.0\n\n\
                 [sensors.gnss]",
            )
    }

    /// The edited text.
    pub fn text(self) -> String {
        self.text
    }

    /// The edited text written to the file `name` in `dir`; returns its path.
    pub fn write(self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, self.text).unwrap();
        path
    }
}

/// The paper scenario with a short horizon (60 epochs, window from 30), for Monte Carlo tests.
pub fn short_paper() -> Scenario {
    let mut s = Scenario::paper();
    s.dynamics.horizon_steps = 60;
    s.dynamics.settle_steps = 30;
    s
}

/// A design of `docs/designs/` read against `s`.
pub fn paper_design(s: &Scenario, name: &str) -> Design {
    let path = format!("{}/docs/designs/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("design file");
    Design::from_toml_str(&text, &path, s).expect("design")
}

/// `s` with every noise (process, initial, sensor) scaled by `scale` and every estimate on the
/// true state: with a small scale a flight stays on the nominal trajectory, so the filters'
/// own covariances must match the covariance analysis.
pub fn with_noise_scaled(mut s: Scenario, scale: f64) -> Scenario {
    s.dynamics.accel_noise *= scale;
    for a in &mut s.agents {
        a.initial_variance *= scale;
        a.estimate = a.state;
    }
    s.sensors.gnss.reference_variance *= scale;
    s.sensors.uwb.reference_variance *= scale;
    s.sensors.vision.reference_variance *= scale;
    s
}
