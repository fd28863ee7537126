//! The restart question (`r`): cold or warm, the seed of a cold restart, and the effort of the
//! run that follows (docs/model.md#effort), so that the explorer takes the same effort choices
//! as `coopnav run --effort`.

use super::popups::{Popup, TextPrompt};
use super::{App, Effect};
use crate::model::{Effort, Scenario};
use crate::worker::Command;
use crossterm::event::{KeyCode, KeyEvent};

/// The smallest and largest multiple of the default effort `+` and `-` reach.
const MULTIPLE_RANGE: (f64, f64) = (1.0 / 64.0, 1024.0);

/// The restart question's state.
#[derive(Debug, Clone, PartialEq)]
pub struct RestartPrompt {
    /// The seed typed for a cold restart.
    pub seed: TextPrompt,
    /// The effort of the run that follows, cold or warm.
    pub effort: Effort,
}

impl RestartPrompt {
    /// The question pre-filled with `seed` and the effort of the run shown.
    pub fn new(seed: u64, effort: Effort) -> Self {
        RestartPrompt {
            seed: TextPrompt::new(seed.to_string()),
            effort,
        }
    }
}

/// `e`: the next of the named efforts; a multiple goes back to the default.
pub fn next_effort(effort: Effort) -> Effort {
    match effort {
        Effort::Quick => Effort::Default,
        Effort::Default => Effort::Thorough,
        Effort::Thorough => Effort::Schedule,
        Effort::Schedule => Effort::Quick,
        Effort::Times(_) => Effort::Default,
    }
}

/// `+` (factor 2) and `-` (factor 0.5): the effort as a multiple of the default, scaled within
/// [`MULTIPLE_RANGE`]; the schedule as written counts as the default. Multiples that have a
/// name (0.25, 1 and 4) take it, so the status line and the archive read as `--effort` would.
pub fn scaled_effort(effort: Effort, factor: f64) -> Effort {
    let m = effort.multiplier().unwrap_or(1.0) * factor;
    let m = m.clamp(MULTIPLE_RANGE.0, MULTIPLE_RANGE.1);
    match m {
        0.25 => Effort::Quick,
        1.0 => Effort::Default,
        4.0 => Effort::Thorough,
        _ => Effort::Times(m),
    }
}

/// `scenario` with `effort` as its `optimizer.effort`, the way the worker reads it.
fn with_effort(scenario: &Scenario, effort: Effort) -> Scenario {
    let mut s = scenario.clone();
    s.optimizer.effort = effort;
    s
}

/// ` --effort X` when the effort is not the default, for the messages that name the command.
fn effort_flag(effort: Effort) -> String {
    match effort {
        Effort::Default => String::new(),
        e => format!(" --effort {}", e.key()),
    }
}

impl App {
    /// `r`: opens the restart question.
    pub(super) fn open_restart(&mut self) {
        let effort = self.archive.scenario.optimizer.effort;
        self.popup = Popup::Restart(RestartPrompt::new(self.seed, effort));
    }

    pub(super) fn restart_key(&mut self, mut p: RestartPrompt, key: KeyEvent) -> Vec<Effect> {
        match key.code {
            KeyCode::Esc => return Vec::new(),
            KeyCode::Char('c') => match p.seed.text.trim().parse::<u64>() {
                Ok(n) => return self.cold_restart(n, p.effort),
                Err(_) => {
                    p.seed.error = Some("the seed must be a whole number ≥ 0".to_string());
                }
            },
            KeyCode::Char('w') => return self.warm_continue(p.effort),
            KeyCode::Char('e') => p.effort = next_effort(p.effort),
            KeyCode::Char('+') => p.effort = scaled_effort(p.effort, 2.0),
            KeyCode::Char('-') => p.effort = scaled_effort(p.effort, 0.5),
            KeyCode::Backspace => p.seed.backspace(),
            KeyCode::Char(c) if c.is_ascii_digit() && p.seed.text.len() < 20 => p.seed.push(c),
            _ => {}
        }
        self.popup = Popup::Restart(p);
        Vec::new()
    }

    /// `r` then `c`: an empty store with seed `n`, the run `coopnav run --seed n` makes.
    fn cold_restart(&mut self, n: u64, effort: Effort) -> Vec<Effect> {
        self.seed = n;
        self.pause_requested = false;
        self.archive.hv_history.clear();
        let flag = effort_flag(effort);
        self.say(format!(
            "cold restart, seed {n}: the run `coopnav run --seed {n}{flag}` makes"
        ));
        vec![Effect::Send(Command::ColdRestart {
            scenario: with_effort(&self.archive.scenario, effort),
            seed: n,
        })]
    }

    /// `r` then `w`: anneal again from the archive and every design evaluated so far.
    fn warm_continue(&mut self, effort: Effort) -> Vec<Effect> {
        self.pause_requested = false;
        self.say(format!(
            "warm continue from the {} archived designs and every design evaluated (seed {}, \
             effort {})",
            self.archive.members.len(),
            self.seed,
            effort.key()
        ));
        vec![Effect::Send(Command::Restart {
            scenario: with_effort(&self.archive.scenario, effort),
            warm_start: self.archive_designs(),
        })]
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::tui::app::tests::{app, press};
    use crate::tui::testdata::archive;

    #[test]
    fn e_cycles_the_named_efforts_and_a_multiple_goes_back_to_the_default() {
        let mut e = Effort::Quick;
        let mut seen = Vec::new();
        for _ in 0..4 {
            e = next_effort(e);
            seen.push(e.key());
        }
        assert_eq!(seen, ["default", "thorough", "schedule", "quick"]);
        assert_eq!(next_effort(Effort::Times(3.0)), Effort::Default);
    }

    #[test]
    fn plus_and_minus_double_and_halve_the_multiple_and_name_the_named_ones() {
        assert_eq!(scaled_effort(Effort::Default, 2.0), Effort::Times(2.0));
        assert_eq!(scaled_effort(Effort::Times(2.0), 2.0), Effort::Thorough);
        assert_eq!(scaled_effort(Effort::Default, 0.5), Effort::Times(0.5));
        assert_eq!(scaled_effort(Effort::Times(0.5), 0.5), Effort::Quick);
        // The schedule as written counts as the default.
        assert_eq!(scaled_effort(Effort::Schedule, 2.0), Effort::Times(2.0));
        // Bounded: 1024 and 1/64 of the default.
        let mut e = Effort::Default;
        for _ in 0..20 {
            e = scaled_effort(e, 2.0);
        }
        assert_eq!(e, Effort::Times(1024.0));
        for _ in 0..40 {
            e = scaled_effort(e, 0.5);
        }
        assert_eq!(e, Effort::Times(1.0 / 64.0));
    }

    #[test]
    fn the_flag_names_every_effort_but_the_default() {
        assert_eq!(effort_flag(Effort::Default), "");
        assert_eq!(effort_flag(Effort::Thorough), " --effort thorough");
        assert_eq!(effort_flag(Effort::Times(2.0)), " --effort 2");
    }

    #[test]
    fn restart_asks_cold_or_warm_and_takes_a_seed() {
        let mut a = app();
        a.seed = 7;
        assert!(a.update(press(KeyCode::Char('r'))).is_empty());
        let effort = a.archive.scenario.optimizer.effort;
        assert_eq!(a.popup, Popup::Restart(RestartPrompt::new(7, effort)));
        let fx = a.update(press(KeyCode::Char('c')));
        assert!(
            matches!(
                &fx[..],
                [Effect::Send(Command::ColdRestart { seed: 7, scenario })]
                    if scenario.name == a.archive.scenario.name
            ),
            "{fx:?}"
        );
        assert_eq!(a.popup, Popup::None);
        // A new seed, typed.
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Backspace));
        for c in "42".chars() {
            a.update(press(KeyCode::Char(c)));
        }
        a.update(press(KeyCode::Char('x'))); // ignored
        let fx = a.update(press(KeyCode::Char('c')));
        assert!(matches!(
            &fx[..],
            [Effect::Send(Command::ColdRestart { seed: 42, .. })]
        ));
        assert_eq!(a.seed, 42);
        // An empty seed is refused with a message.
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Backspace));
        a.update(press(KeyCode::Backspace));
        assert!(a.update(press(KeyCode::Char('c'))).is_empty());
        assert!(matches!(
            &a.popup,
            Popup::Restart(RestartPrompt { seed: TextPrompt { text: s, error: Some(e) }, .. })
                if s.is_empty() && e.contains("whole number")
        ));
        // Warm continue: from the archive's designs.
        let fx = a.update(press(KeyCode::Char('w')));
        match &fx[..] {
            [Effect::Send(Command::Restart { warm_start, .. })] => {
                assert_eq!(warm_start.len(), archive().len())
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn restart_sends_the_effort_chosen_cold_and_warm() {
        let mut a = app();
        assert_eq!(a.archive.scenario.optimizer.effort, Effort::Default);
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Char('e'))); // default -> thorough
        let fx = a.update(press(KeyCode::Char('c')));
        match &fx[..] {
            [Effect::Send(Command::ColdRestart { scenario, .. })] => {
                assert_eq!(scenario.optimizer.effort, Effort::Thorough);
                // Only the effort differs from the scenario shown.
                let mut back = scenario.clone();
                back.optimizer.effort = Effort::Default;
                assert_eq!(back, *a.archive.scenario);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(&a.status, Some(s) if s.text.contains("--effort thorough")));
        a.update(press(KeyCode::Char('r')));
        a.update(press(KeyCode::Char('+'))); // default -> 2
        let fx = a.update(press(KeyCode::Char('w')));
        assert!(
            matches!(&fx[..], [Effect::Send(Command::Restart { scenario, .. })]
                if scenario.optimizer.effort == Effort::Times(2.0)),
            "{fx:?}"
        );
    }
}
