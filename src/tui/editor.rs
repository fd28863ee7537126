//! The requirements-and-weights editor (`w`): text fields per baseline, validation, and the
//! edited scenario.

use crate::model::Scenario;

/// One editable field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// The requirement text.
    Requirement,
    /// The weight text.
    Weight,
}

/// The editor's state: one requirement and one weight text per baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Editor {
    /// Baseline names, in the scenario's order.
    pub names: Vec<String>,
    /// Requirement texts: one number or six.
    pub requirements: Vec<String>,
    /// Weight texts.
    pub weights: Vec<String>,
    /// The focused field: baseline index and which field.
    pub focus: (usize, Field),
    /// The last validation failure.
    pub error: Option<String>,
    /// The airframes' `sensors` limits, one read-only line per limited UAV (none without
    /// limits): what the optimizer never exceeds.
    pub limits: Vec<String>,
}

/// One line per UAV with a `sensors` limit below the catalogue's top level:
/// `UAV 2 B: GNSS <= 3, UWB none, vision <= 2`.
pub fn limit_lines(scenario: &Scenario) -> Vec<String> {
    let top = scenario.sensors.max_level();
    let shown = |key: &str, l: u8| match l {
        0 => format!("{key} none"),
        l => format!("{key} <= {l}"),
    };
    let limited = scenario.agents.iter().enumerate();
    limited
        .filter(|(_, a)| a.max_levels.iter().any(|&l| l < top))
        .map(|(i, a)| {
            let [g, u, v] = a.max_levels;
            let name: String = a.name.chars().take(12).collect();
            format!(
                "UAV {} {name}: {}, {}, {}",
                i + 1,
                shown("GNSS", g),
                shown("UWB", u),
                shown("vision", v)
            )
        })
        .collect()
}

/// A number as the editor shows it: the shortest form that reads back exactly, in exponent
/// form outside [1e-4, 1e6) so that `1e-300` stays 6 characters.
pub fn show_number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl Editor {
    /// An editor pre-filled from `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let requirements = scenario
            .baselines
            .iter()
            .map(|b| {
                if b.requirement.iter().all(|&r| r == b.requirement[0]) {
                    show_number(b.requirement[0])
                } else {
                    let v: Vec<String> = b.requirement.iter().map(|&r| show_number(r)).collect();
                    v.join(" ")
                }
            })
            .collect();
        Editor {
            names: scenario.baselines.iter().map(|b| b.name.clone()).collect(),
            requirements,
            weights: scenario
                .baselines
                .iter()
                .map(|b| show_number(b.weight))
                .collect(),
            focus: (0, Field::Requirement),
            error: None,
            limits: limit_lines(scenario),
        }
    }

    /// The focused text.
    pub fn focused_mut(&mut self) -> &mut String {
        let (b, field) = self.focus;
        match field {
            Field::Requirement => &mut self.requirements[b],
            Field::Weight => &mut self.weights[b],
        }
    }

    /// Moves the focus to the next field (wrapping).
    pub fn next_field(&mut self) {
        let (b, field) = self.focus;
        self.focus = match field {
            Field::Requirement => (b, Field::Weight),
            Field::Weight => ((b + 1) % self.names.len().max(1), Field::Requirement),
        };
    }

    /// Moves the focus to the previous field (wrapping).
    pub fn prev_field(&mut self) {
        let (b, field) = self.focus;
        let n = self.names.len().max(1);
        self.focus = match field {
            Field::Weight => (b, Field::Requirement),
            Field::Requirement => ((b + n - 1) % n, Field::Weight),
        };
    }

    /// Types a character into the focused field (only characters that can be part of numbers).
    pub fn type_char(&mut self, c: char) {
        if c.is_ascii_digit() || matches!(c, '.' | ',' | ' ' | 'e' | 'E' | '-' | '+' | '[' | ']') {
            self.focused_mut().push(c);
            self.error = None;
        }
    }

    /// Deletes the last character of the focused field.
    pub fn backspace(&mut self) {
        self.focused_mut().pop();
        self.error = None;
    }

    /// Validates every field and returns `scenario` with the edited requirements and weights,
    /// or a message naming the first bad field.
    pub fn apply(&self, scenario: &Scenario) -> Result<Scenario, String> {
        let mut edited = scenario.clone();
        for (b, baseline) in edited.baselines.iter_mut().enumerate() {
            let name = &self.names[b];
            baseline.requirement = parse_requirement(&self.requirements[b])
                .map_err(|e| format!("{name}: requirement: {e}"))?;
            baseline.weight = parse_positive(self.weights[b].trim())
                .map_err(|e| format!("{name}: weight: {e}"))?;
        }
        Ok(edited)
    }
}

fn parse_positive(text: &str) -> Result<f64, String> {
    if text.is_empty() {
        return Err("empty; type a positive number".to_string());
    }
    let x: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if !x.is_finite() || x <= 0.0 {
        return Err(format!("`{text}` must be a positive number"));
    }
    Ok(x)
}

/// Parses a requirement: one positive number (r × I6) or six (the diagonal), separated by
/// spaces or commas, optionally in brackets.
pub fn parse_requirement(text: &str) -> Result<[f64; 6], String> {
    let inner = text.trim().trim_start_matches('[').trim_end_matches(']');
    let parts: Vec<&str> = inner
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    let values: Vec<f64> = parts
        .iter()
        .map(|p| parse_positive(p))
        .collect::<Result<_, _>>()?;
    match values.len() {
        1 => Ok([values[0]; 6]),
        6 => {
            let mut r = [0.0; 6];
            r.copy_from_slice(&values);
            Ok(r)
        }
        0 => Err("empty; type one number or six".to_string()),
        k => Err(format!("{k} values; type one number or six")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefilled_from_the_scenario() {
        let e = Editor::new(&Scenario::paper());
        assert_eq!(e.names, vec!["cruise", "approach"]);
        assert_eq!(e.requirements, vec!["0.23", "0.17"]);
        assert_eq!(e.weights, vec!["0.7", "0.3"]);
    }

    #[test]
    fn one_or_six_values() {
        assert_eq!(parse_requirement("0.5"), Ok([0.5; 6]));
        assert_eq!(
            parse_requirement("[1, 2, 3 4 5,6]"),
            Ok([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
        );
        assert!(parse_requirement("1 2").unwrap_err().contains("2 values"));
        assert!(parse_requirement("").unwrap_err().contains("empty"));
        assert!(parse_requirement("-1").unwrap_err().contains("positive"));
        assert!(parse_requirement("0").unwrap_err().contains("positive"));
        assert!(
            parse_requirement("1e")
                .unwrap_err()
                .contains("not a number")
        );
    }

    #[test]
    fn apply_validates_and_names_the_field() {
        let sc = Scenario::paper();
        let mut e = Editor::new(&sc);
        e.focus = (1, Field::Weight);
        e.backspace();
        e.backspace();
        e.backspace();
        let err = e.apply(&sc).unwrap_err();
        assert!(err.starts_with("approach: weight:"), "{err}");
        e.type_char('2');
        e.type_char('x'); // ignored
        e.prev_field();
        *e.focused_mut() = "0.1 0.2 0.3 0.4 0.5 0.6".to_string();
        let edited = e.apply(&sc).unwrap();
        assert_eq!(edited.baselines[1].weight, 2.0);
        assert_eq!(
            edited.baselines[1].requirement,
            [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
        );
        assert_eq!(edited.baselines[0].requirement, [0.23; 6]);
    }

    #[test]
    fn numbers_are_shown_compactly_and_read_back() {
        for (x, shown) in [
            (1e-300, "1e-300"),
            (0.23, "0.23"),
            (2.5e7, "2.5e7"),
            (1e-5, "1e-5"),
        ] {
            assert_eq!(show_number(x), shown);
            assert_eq!(shown.parse::<f64>(), Ok(x));
        }
    }

    #[test]
    fn the_airframes_limits_are_listed_and_only_when_given() {
        let s = Scenario::paper();
        assert!(Editor::new(&s).limits.is_empty());
        let mut limited = s.clone();
        limited.agents[1].max_levels = [3, 0, 2];
        assert_eq!(
            Editor::new(&limited).limits,
            vec!["UAV 2 UAV2: GNSS <= 3, UWB none, vision <= 2"]
        );
    }

    #[test]
    fn focus_wraps() {
        let mut e = Editor::new(&Scenario::paper());
        for _ in 0..4 {
            e.next_field();
        }
        assert_eq!(e.focus, (0, Field::Requirement));
        e.prev_field();
        assert_eq!(e.focus, (1, Field::Weight));
    }
}
