//! The effort of a run (`optimizer.effort`, `--effort`): how many candidates its schedule's
//! levels try (docs/model.md#effort; computed in `crate::optimize::effort`).

/// A run's effort.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Effort {
    /// The `[optimizer]` schedule exactly as written (the paper's budget).
    Schedule,
    /// A quarter of the default.
    Quick,
    /// The problem's budget (docs/model.md#effort).
    #[default]
    Default,
    /// Four times the default.
    Thorough,
    /// This multiple of the default (above 0).
    Times(f64),
}

impl Effort {
    /// Reads `quick`, `default`, `thorough`, `schedule` or a multiplier such as `2` or `0.5`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.trim() {
            "quick" => Ok(Self::Quick),
            "default" => Ok(Self::Default),
            "thorough" => Ok(Self::Thorough),
            "schedule" => Ok(Self::Schedule),
            t => match t.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 && x <= 1e6 => Ok(Self::Times(x)),
                _ => Err(format!(
                    "expected quick, default, thorough, schedule or a multiplier above 0 and \
                     at most 1e6, got `{}`",
                    crate::model::text::name(s)
                )),
            },
        }
    }

    /// The name a user types for it.
    pub fn key(&self) -> String {
        match self {
            Self::Schedule => "schedule".into(),
            Self::Quick => "quick".into(),
            Self::Default => "default".into(),
            Self::Thorough => "thorough".into(),
            Self::Times(x) => format!("{x}"),
        }
    }

    /// The multiple of the problem's budget (`None`: the schedule as written).
    pub fn multiplier(&self) -> Option<f64> {
        match self {
            Self::Schedule => None,
            Self::Quick => Some(0.25),
            Self::Default => Some(1.0),
            Self::Thorough => Some(4.0),
            Self::Times(x) => Some(*x),
        }
    }
}
