//! Errors that point into a file: the file, the key and, where known, the line and column.

use std::fmt;

/// A problem found while reading a scenario, design or archive file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileError {
    /// The file as the user named it.
    pub path: String,
    /// The key or entry at fault, in dotted form (`baseline[2].mt[1][3][2]`); empty when the
    /// whole file is at fault.
    pub key: String,
    /// 1-based line and column, where the file gives them.
    pub position: Option<(usize, usize)>,
    /// What is wrong, in words.
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path)?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for FileError {}

/// Turns byte offsets of a source text into 1-based line and column numbers.
#[derive(Debug, Clone)]
pub struct SourceMap<'a> {
    text: &'a str,
}

impl<'a> SourceMap<'a> {
    /// A map over `text`.
    pub fn new(text: &'a str) -> Self {
        Self { text }
    }

    /// Line and column (1-based, columns in characters) of byte `offset`.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |p| p + 1);
        let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        (line, col)
    }
}

/// Collects the context needed to build [`FileError`]s for one file.
#[derive(Debug, Clone)]
pub struct ErrorSite<'a> {
    path: &'a str,
    map: SourceMap<'a>,
}

impl<'a> ErrorSite<'a> {
    /// Errors about `path`, whose text is `text`.
    pub fn new(path: &'a str, text: &'a str) -> Self {
        Self {
            path,
            map: SourceMap::new(text),
        }
    }

    /// An error at byte range `span` of the file, about `key`.
    pub fn at(
        &self,
        key: impl Into<String>,
        span: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> FileError {
        FileError {
            path: self.path.to_string(),
            key: key.into(),
            position: Some(self.map.position(span.start)),
            message: message.into(),
        }
    }

    /// An error about `key` with no position.
    pub fn nowhere(&self, key: impl Into<String>, message: impl Into<String>) -> FileError {
        FileError {
            path: self.path.to_string(),
            key: key.into(),
            position: None,
            message: message.into(),
        }
    }

    /// Wraps a TOML syntax or type error, keeping its position. An error on a table header
    /// names that table; `[x]` written where `[[x]]` (a list of tables) is meant says so.
    pub fn from_toml(&self, err: &toml::de::Error) -> FileError {
        let position = err.span().map(|s| self.map.position(s.start));
        let mut message = err.message().trim().to_string();
        if message.is_empty() {
            message = "invalid TOML".to_string();
        }
        let line = position.map(|(line, _)| line);
        let mut key = line.map(|l| self.key_at(l)).unwrap_or_default();
        if let Some(table) = line.and_then(|l| self.header_at(l)) {
            let single = self.declared_single(&table);
            if message == "duplicate key" {
                message = format!("duplicate key: the table `{table}` is declared twice");
            }
            if single && (message.starts_with("duplicate key") || message.contains("sequence")) {
                message.push_str(&format!(
                    "; `[{table}]` declares one table, a list of tables is written \
                     `[[{table}]]` for every entry"
                ));
            }
            key = table;
        }
        FileError {
            path: self.path.to_string(),
            key,
            position,
            message,
        }
    }

    /// The table named by a header (`[x]` or `[[x]]`) on 1-based `line`, if it is one.
    fn header_at(&self, line: usize) -> Option<String> {
        let t = self.map.text.lines().nth(line.checked_sub(1)?)?.trim();
        let inner = t.strip_prefix('[')?;
        let inner = inner.strip_prefix('[').unwrap_or(inner);
        let name = inner.split(']').next()?.trim();
        (!name.is_empty()).then(|| name.to_string())
    }

    /// Whether some line declares `table` as a single table `[table]`.
    fn declared_single(&self, table: &str) -> bool {
        self.map.text.lines().any(|l| {
            let t = l.trim();
            !t.starts_with("[[")
                && t.strip_prefix('[')
                    .and_then(|r| r.split(']').next())
                    .is_some_and(|n| n.trim() == table)
        })
    }

    /// The dotted key assigned on 1-based `line` (`dynamics.dt`, `baseline[2].weight`), read
    /// from the text: the last table header above it and the key before `=`. Empty when the
    /// line assigns nothing.
    fn key_at(&self, line: usize) -> String {
        let mut table = String::new();
        let mut counts: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
        for text in self.map.text.lines().take(line.saturating_sub(1)) {
            let t = text.trim();
            if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
                let name = name.trim().to_string();
                let k = counts.entry(name.clone()).or_insert(0);
                *k += 1;
                table = format!("{name}[{k}]");
            } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
                table = name.trim().to_string();
            }
        }
        let Some(text) = self.map.text.lines().nth(line.saturating_sub(1)) else {
            return String::new();
        };
        let Some((key, _)) = text.split_once('=') else {
            return String::new();
        };
        let key = key.trim().trim_matches('"');
        if key.is_empty() || key.contains(['[', '#', '"', '\'']) {
            return String::new();
        }
        if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_errors_name_the_key_of_their_line() {
        let text = concat!(
            "name = \"x\"\n[dynamics]\ndt = \"a\"\n",
            "[[baseline]]\nw = 1\n[[baseline]]\nw = 1\nw = 2\n"
        );
        let site = ErrorSite::new("f.toml", text);
        assert_eq!(site.key_at(3), "dynamics.dt");
        assert_eq!(site.key_at(8), "baseline[2].w");
        assert_eq!(site.key_at(4), "");
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct D {
            dt: f64,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct S {
            dynamics: D,
        }
        let err = toml::from_str::<S>("[dynamics]\ndt = \"a\"\n").unwrap_err();
        let e = ErrorSite::new("f.toml", "[dynamics]\ndt = \"a\"\n").from_toml(&err);
        assert_eq!((e.key.as_str(), e.position), ("dynamics.dt", Some((2, 6))));
    }

    #[test]
    fn a_single_table_for_a_list_is_named_with_the_fix() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct A {
            x: i64,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct S {
            agent: Vec<A>,
        }
        for text in ["[agent]\nx = 1\n[agent]\nx = 2\n", "[agent]\nx = 1\n"] {
            let err = toml::from_str::<S>(text).unwrap_err();
            let e = ErrorSite::new("f.toml", text).from_toml(&err);
            assert_eq!(e.key, "agent", "{e}");
            assert!(e.message.contains("[[agent]]"), "{e}");
        }
    }

    #[test]
    fn positions_are_one_based_lines_and_columns() {
        let m = SourceMap::new("ab\ncdé\nf");
        assert_eq!(m.position(0), (1, 1));
        assert_eq!(m.position(1), (1, 2));
        assert_eq!(m.position(3), (2, 1));
        assert_eq!(m.position(7), (2, 4));
        assert_eq!(m.position(8), (3, 1));
        assert_eq!(m.position(100), (3, 2));
    }
}
