//! The popups and the keys they take: one handler per popup. A popup is taken out of
//! [`App::popup`] while its key is handled and put back unless the key closed it.

use super::restart::RestartPrompt;
use super::{App, Effect, Status, quit};
use crate::tui::editor::Editor;
use crate::tui::export::{ExportPrompt, FileResult, PromptOutcome};
use crate::tui::front::TableFilter;
use crate::tui::keys::{is_ctrl_c, typed_char};
use crate::worker::Command;
use crossterm::event::{KeyCode, KeyEvent};

/// A one-line text prompt: the text typed and the last error.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TextPrompt {
    /// The text typed so far.
    pub text: String,
    /// Why the last Enter was refused.
    pub error: Option<String>,
}

impl TextPrompt {
    /// A prompt pre-filled with `text`.
    pub fn new(text: String) -> Self {
        TextPrompt { text, error: None }
    }

    /// Backspace: drops the last character and the error.
    pub(super) fn backspace(&mut self) {
        self.text.pop();
        self.error = None;
    }

    /// Types `c` and drops the error.
    pub(super) fn push(&mut self, c: char) {
        self.text.push(c);
        self.error = None;
    }
}

/// The open popup, if any.
#[derive(Debug, Clone, PartialEq)]
pub enum Popup {
    /// No popup.
    None,
    /// The help.
    Help,
    /// The requirements-and-weights editor.
    Editor(Editor),
    /// The export prompt.
    Export(ExportPrompt),
    /// The \[Monte Carlo\] panel: the state of [`Jobs::simulation`](super::Jobs::simulation).
    Simulation,
    /// The table filter prompt.
    Filter(TextPrompt),
    /// The restart question: the seed typed for a cold restart and the effort chosen.
    Restart(RestartPrompt),
}

impl App {
    pub(super) fn key(&mut self, key: KeyEvent) -> Vec<Effect> {
        if is_ctrl_c(&key) {
            return quit();
        }
        match std::mem::replace(&mut self.popup, Popup::None) {
            Popup::None => return self.main_key(key),
            Popup::Help => self.help_key(key),
            Popup::Editor(editor) => return self.editor_key(editor, key),
            Popup::Export(prompt) => return self.export_key(prompt, key),
            Popup::Simulation => self.simulation_key(key),
            Popup::Filter(prompt) => self.filter_key(prompt, key),
            Popup::Restart(prompt) => return self.restart_key(prompt, key),
        }
        Vec::new()
    }

    fn help_key(&mut self, key: KeyEvent) {
        self.scroll_key(&key);
        if !matches!(key.code, KeyCode::Esc | KeyCode::Char('?' | 'q')) {
            self.popup = Popup::Help;
        }
    }

    fn simulation_key(&mut self, key: KeyEvent) {
        self.scroll_key(&key);
        if !matches!(key.code, KeyCode::Esc | KeyCode::Char('q')) {
            self.popup = Popup::Simulation;
        }
    }

    /// Scrolls a popup on ↑ ↓ PgUp PgDn; true when the key was one of them.
    fn scroll_key(&mut self, key: &KeyEvent) -> bool {
        let delta: i32 = match key.code {
            KeyCode::Up | KeyCode::Char('k') => -1,
            KeyCode::Down | KeyCode::Char('j') => 1,
            KeyCode::PageUp => -10,
            KeyCode::PageDown => 10,
            _ => return false,
        };
        // The view clamps the offset to the text.
        let scroll = &mut self.options.scroll;
        *scroll = u16::try_from((i32::from(*scroll) + delta).max(0)).unwrap_or(0);
        true
    }

    fn filter_key(&mut self, mut prompt: TextPrompt, key: KeyEvent) {
        match key.code {
            KeyCode::Esc => return,
            KeyCode::Enter => match TableFilter::parse(&prompt.text, self.options.baseline) {
                Ok(filter) => {
                    self.status = Some(match &filter {
                        Some(f) => Status::info(format!("table filter: {}", f.text)),
                        None => Status::info("table filter cleared"),
                    });
                    self.archive.filter = filter;
                    self.archive.sort_order(self.options.sort);
                    return;
                }
                Err(e) => prompt.error = Some(e),
            },
            KeyCode::Backspace => prompt.backspace(),
            _ => {
                if let Some(c) = typed_char(&key) {
                    prompt.push(c);
                }
            }
        }
        self.popup = Popup::Filter(prompt);
    }

    /// The designs of the archive shown, to warm-start from.
    pub(super) fn archive_designs(&self) -> Vec<crate::model::Design> {
        self.archive
            .members
            .iter()
            .map(|m| m.design.clone())
            .collect()
    }

    fn editor_key(&mut self, mut editor: Editor, key: KeyEvent) -> Vec<Effect> {
        match key.code {
            KeyCode::Esc => return Vec::new(),
            KeyCode::Enter => match editor.apply(&self.archive.scenario) {
                Ok(edited) => {
                    let warm_start = self.archive_designs();
                    self.say("requirements applied; restarting from the current archive");
                    return vec![Effect::Send(Command::Restart {
                        scenario: edited,
                        warm_start,
                    })];
                }
                Err(e) => editor.error = Some(e),
            },
            KeyCode::Down | KeyCode::Tab => editor.next_field(),
            KeyCode::Up => editor.prev_field(),
            KeyCode::Backspace => editor.backspace(),
            _ => {
                if let Some(c) = typed_char(&key) {
                    editor.type_char(c);
                }
            }
        }
        self.popup = Popup::Editor(editor);
        Vec::new()
    }

    fn export_key(&mut self, mut prompt: ExportPrompt, key: KeyEvent) -> Vec<Effect> {
        let dir = self.export_dir.clone();
        let outcome = if prompt.confirm_overwrite {
            match key.code {
                KeyCode::Char('y') => prompt.confirm(true, &dir),
                KeyCode::Char('n') => prompt.confirm(false, &dir),
                KeyCode::Esc => PromptOutcome::Cancelled,
                _ => PromptOutcome::Open,
            }
        } else {
            match key.code {
                KeyCode::Esc => PromptOutcome::Cancelled,
                KeyCode::Enter => prompt.submit(&dir),
                KeyCode::Backspace => {
                    prompt.name.pop();
                    prompt.error = None;
                    PromptOutcome::Open
                }
                _ => {
                    if let Some(c) = typed_char(&key) {
                        prompt.name.push(c);
                        prompt.error = None;
                    }
                    PromptOutcome::Open
                }
            }
        };
        match outcome {
            PromptOutcome::Open => self.popup = Popup::Export(prompt),
            PromptOutcome::Cancelled => self.say("export cancelled"),
            PromptOutcome::Write(request) => {
                // Open until the event loop reports how the write went.
                self.popup = Popup::Export(prompt);
                return vec![Effect::File(request)];
            }
        }
        Vec::new()
    }

    /// The event loop did the export's file work.
    pub(super) fn file_done(&mut self, result: FileResult) {
        match result {
            FileResult::Opened(prompt) => self.popup = Popup::Export(*prompt),
            FileResult::Written(path) => {
                if matches!(self.popup, Popup::Export(_)) {
                    self.popup = Popup::None;
                }
                self.say(format!("wrote {}", path.display()));
            }
            FileResult::Exists | FileResult::Failed(_) => {
                if let Popup::Export(prompt) = &mut self.popup {
                    prompt.written(&result);
                }
            }
        }
    }
}
