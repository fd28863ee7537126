//! The key bindings, as data: the event handling and the help popup both read this table, so
//! the help always lists the keys actually bound.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// A direction of selection movement in the Pareto projection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Towards lower x.
    Left,
    /// Towards higher x.
    Right,
    /// Towards higher y.
    Up,
    /// Towards lower y.
    Down,
}

/// What a key does in the main view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Leave the explorer (the worker is stopped).
    Quit,
    /// Pause or resume the optimizer.
    TogglePause,
    /// Restart the optimizer on the current scenario.
    Restart,
    /// Open the help.
    Help,
    /// Open the requirements-and-weights editor.
    EditRequirements,
    /// Open the export prompt for the selected design.
    Export,
    /// Simulate the selected design (Monte Carlo validation) in the background.
    Simulate,
    /// Validate every design of the front in the background (again: cancel).
    ValidateFront,
    /// Show Pareto projection 0, 1 or 2.
    Projection(usize),
    /// Move the selection in the projection.
    Move(Direction),
    /// Next design in the table's order.
    NextRow,
    /// Previous design in the table's order.
    PrevRow,
    /// Cycle the table's sort key.
    CycleSort,
    /// Cycle the baseline shown.
    CycleBaseline,
    /// Switch the detail pane.
    CyclePane,
    /// Pin the selected design as A for comparison (again: unpin).
    Pin,
    /// Select the knee of the front.
    Knee,
    /// Filter the table by class or objective limits.
    Filter,
    /// Export the whole front as an archive file.
    ExportFront,
    /// Cycle the topology view: all measurements, UWB only, vision only, list.
    TopologyView,
    /// Cycle the filter shown in the topology: all, then one at a time.
    TopologyFilter,
    /// Move the \[Mission\] time cursor by this many epochs.
    MoveEpoch(isize),
}

/// One binding: the keys, the action and the help text.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// The key codes that trigger it.
    pub codes: &'static [KeyCode],
    /// What it does.
    pub action: Action,
    /// The help text.
    pub help: &'static str,
}

/// Every key of the main view.
pub const BINDINGS: &[Binding] = &[
    Binding {
        codes: &[KeyCode::Char('1')],
        action: Action::Projection(0),
        help: "Pareto: sensor cost × communication",
    },
    Binding {
        codes: &[KeyCode::Char('2')],
        action: Action::Projection(1),
        help: "Pareto: sensor cost × computation",
    },
    Binding {
        codes: &[KeyCode::Char('3')],
        action: Action::Projection(2),
        help: "Pareto: communication × computation",
    },
    Binding {
        codes: &[KeyCode::Left, KeyCode::Char('h')],
        action: Action::Move(Direction::Left),
        help: "select the nearest design to the left",
    },
    Binding {
        codes: &[KeyCode::Right, KeyCode::Char('l')],
        action: Action::Move(Direction::Right),
        help: "select the nearest design to the right",
    },
    Binding {
        codes: &[KeyCode::Up, KeyCode::Char('k')],
        action: Action::Move(Direction::Up),
        help: "select the nearest design above",
    },
    Binding {
        codes: &[KeyCode::Down, KeyCode::Char('j')],
        action: Action::Move(Direction::Down),
        help: "select the nearest design below",
    },
    Binding {
        codes: &[KeyCode::Char('n'), KeyCode::PageDown],
        action: Action::NextRow,
        help: "next row of the archive table",
    },
    Binding {
        codes: &[KeyCode::Char('p'), KeyCode::PageUp],
        action: Action::PrevRow,
        help: "previous row of the archive table",
    },
    Binding {
        codes: &[KeyCode::Char('K')],
        action: Action::Knee,
        help: "select the knee of the front (K on the plot)",
    },
    Binding {
        codes: &[KeyCode::Char('a')],
        action: Action::Pin,
        help: "pin selected design as A / unpin; compare",
    },
    Binding {
        codes: &[KeyCode::Char('f')],
        action: Action::Filter,
        help: "filter the table: FD, cost<=2000, …",
    },
    Binding {
        codes: &[KeyCode::Char('s')],
        action: Action::CycleSort,
        help: "cycle the table's sort key",
    },
    Binding {
        codes: &[KeyCode::Char('b')],
        action: Action::CycleBaseline,
        help: "cycle the baseline shown",
    },
    Binding {
        codes: &[KeyCode::Tab],
        action: Action::CyclePane,
        help: "switch the detail pane",
    },
    Binding {
        codes: &[KeyCode::Char('t')],
        action: Action::TopologyView,
        help: "topology: all / UWB / vision / list",
    },
    Binding {
        codes: &[KeyCode::Char('g')],
        action: Action::TopologyFilter,
        help: "topology: all filters / one at a time",
    },
    Binding {
        codes: &[KeyCode::Char('<')],
        action: Action::MoveEpoch(-1),
        help: "mission: time cursor one epoch back",
    },
    Binding {
        codes: &[KeyCode::Char('>')],
        action: Action::MoveEpoch(1),
        help: "mission: time cursor one epoch on",
    },
    Binding {
        codes: &[KeyCode::Char(' ')],
        action: Action::TogglePause,
        help: "pause / resume the optimizer",
    },
    Binding {
        codes: &[KeyCode::Char('r')],
        action: Action::Restart,
        help: "restart: cold (seed) or warm continue",
    },
    Binding {
        codes: &[KeyCode::Char('w')],
        action: Action::EditRequirements,
        help: "edit requirements and weights, restart",
    },
    Binding {
        codes: &[KeyCode::Char('e')],
        action: Action::Export,
        help: "export the selected design",
    },
    Binding {
        codes: &[KeyCode::Char('E')],
        action: Action::ExportFront,
        help: "export the whole front as an archive",
    },
    Binding {
        codes: &[KeyCode::Char('m')],
        action: Action::Simulate,
        help: "Monte Carlo: simulate selected design",
    },
    Binding {
        codes: &[KeyCode::Char('v')],
        action: Action::ValidateFront,
        help: "Monte Carlo: validate whole front (v stops)",
    },
    Binding {
        codes: &[KeyCode::Char('?')],
        action: Action::Help,
        help: "this help",
    },
    Binding {
        codes: &[KeyCode::Char('q')],
        action: Action::Quit,
        help: "quit (Ctrl+C quits from anywhere)",
    },
];

/// Keys of the popups, for the help.
pub const POPUP_KEYS: &[(&str, &str)] = &[
    ("Esc", "close / cancel"),
    ("Enter", "apply / write file"),
    ("↑ ↓ Tab", "editor: next field"),
    ("↑ ↓ PgUp PgDn", "help, Monte Carlo: scroll"),
    ("y / n", "overwrite: yes / no"),
    ("c / w", "restart: cold / warm"),
    ("e  + -", "restart: effort (named / ×2 / ÷2)"),
    ("Ctrl+C", "quit"),
];

/// Ctrl+C: quits from anywhere, popups included.
pub fn is_ctrl_c(key: &KeyEvent) -> bool {
    key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c')
}

/// A key typed as text (no Ctrl or Alt).
pub fn typed_char(key: &KeyEvent) -> Option<char> {
    match key.code {
        KeyCode::Char(c)
            if !c.is_control()
                && !key
                    .modifiers
                    .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT) =>
        {
            Some(c)
        }
        _ => None,
    }
}

/// The action bound to a key press in the main view (Ctrl+C also quits).
pub fn action_for(key: &KeyEvent) -> Option<Action> {
    if key.modifiers.contains(KeyModifiers::CONTROL) {
        return (key.code == KeyCode::Char('c')).then_some(Action::Quit);
    }
    if key.modifiers.intersects(KeyModifiers::ALT) {
        return None;
    }
    BINDINGS
        .iter()
        .find(|b| b.codes.contains(&key.code))
        .map(|b| b.action)
}

/// The name of a key, as shown in the help.
pub fn key_name(code: KeyCode) -> String {
    match code {
        KeyCode::Char(' ') => "space".to_string(),
        KeyCode::Char(c) => c.to_string(),
        KeyCode::Left => "←".to_string(),
        KeyCode::Right => "→".to_string(),
        KeyCode::Up => "↑".to_string(),
        KeyCode::Down => "↓".to_string(),
        KeyCode::PageUp => "PgUp".to_string(),
        KeyCode::PageDown => "PgDn".to_string(),
        KeyCode::Tab => "Tab".to_string(),
        KeyCode::Enter => "Enter".to_string(),
        KeyCode::Esc => "Esc".to_string(),
        other => format!("{other:?}"),
    }
}

/// The keys of a binding joined for the help, e.g. `← h`.
pub fn binding_keys(binding: &Binding) -> String {
    let names: Vec<String> = binding.codes.iter().map(|&c| key_name(c)).collect();
    names.join(" ")
}
