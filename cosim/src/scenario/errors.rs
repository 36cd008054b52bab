//! Error messages that name the scenario file, the line and the field.

use std::fmt;

use crate::error::{did_you_mean, input};

use super::*;

impl Scenario {
    /// An error about the field at `path` (e.g. `[Key("experiment"), Key("step")]`).
    pub fn field_error(&self, path: &[Seg<'_>], msg: impl fmt::Display) -> anyhow::Error {
        let field = path_string(path);
        let line = self
            .origin
            .text
            .as_deref()
            .and_then(|t| line_of(t, path))
            .map(|l| format!(", line {l}"))
            .unwrap_or_default();
        input(format!(
            "scenario {}{line}, field `{field}`: {msg}",
            self.origin.name
        ))
    }

    /// An error about a setting: in the words of the command-line flag that set it, else
    /// of the scenario file's field.
    pub(super) fn setting_error(&self, key: [&str; 2], msg: impl fmt::Display) -> anyhow::Error {
        let field = format!("{}.{}", key[0], key[1]);
        match self.overrides.get(field.as_str()) {
            Some(flag) => input(format!("{flag}: {msg}")),
            None => self.field_error(&[Seg::Key(key[0]), Seg::Key(key[1])], msg),
        }
    }
}

fn path_string(path: &[Seg<'_>]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                let bare = !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if bare {
                    s.push_str(k);
                } else {
                    s.push_str(&format!("{k:?}"));
                }
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// 1-based line of the field at `path` in the TOML `text`, as far as it can be followed.
pub(super) fn line_of(text: &str, path: &[Seg<'_>]) -> Option<usize> {
    use toml_edit::{Item, Table, Value as TV};
    enum Node<'a> {
        Item(&'a Item),
        Table(&'a Table),
        Value(&'a TV),
    }
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let mut node = Node::Table(doc.as_table());
    let mut best: Option<std::ops::Range<usize>> = None;
    for seg in path {
        let next = match (seg, &node) {
            (Seg::Key(k), Node::Table(t)) => t.get_key_value(k).map(|(key, it)| {
                best = key.span().or_else(|| it.span()).or(best.clone());
                Node::Item(it)
            }),
            (Seg::Key(k), Node::Item(it)) => it.as_table_like().and_then(|t| {
                t.get_key_value(k).map(|(key, it)| {
                    best = key.span().or_else(|| it.span()).or(best.clone());
                    Node::Item(it)
                })
            }),
            (Seg::Key(k), Node::Value(TV::InlineTable(t))) => t.get_key_value(k).map(|(key, it)| {
                best = key.span().or_else(|| it.span()).or(best.clone());
                Node::Item(it)
            }),
            (Seg::Index(i), Node::Item(Item::ArrayOfTables(a))) => a.get(*i).map(|t| {
                best = t.span().or(best.clone());
                Node::Table(t)
            }),
            (Seg::Index(i), Node::Item(Item::Value(TV::Array(a))))
            | (Seg::Index(i), Node::Value(TV::Array(a))) => a.get(*i).map(|v| {
                best = v.span().or(best.clone());
                Node::Value(v)
            }),
            _ => None,
        };
        match next {
            Some(n) => node = n,
            None => break,
        }
    }
    let span = best?;
    Some(
        text.as_bytes()[..span.start.min(text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1,
    )
}

/// Formats a TOML parse/deserialize error: file, line, column, the message, the table it is
/// in, a suggestion for a misspelt key and the offending line.
pub fn toml_error(origin: &Origin, text: &str, e: &toml::de::Error) -> anyhow::Error {
    format_toml_error(origin, text, e.message(), e.span())
}

pub(super) fn format_toml_error(
    origin: &Origin,
    text: &str,
    msg: &str,
    span: Option<std::ops::Range<usize>>,
) -> anyhow::Error {
    let msg = msg.trim().to_owned();
    let has_span = span.is_some();
    let mut out = format!("scenario {}", origin.name);
    let mut src_line = None;
    if let Some(span) = span {
        let start = span.start.min(text.len());
        let before = String::from_utf8_lossy(&text.as_bytes()[..start]);
        let line = before.matches('\n').count() + 1;
        let col = before
            .rsplit('\n')
            .next()
            .map(|s| s.chars().count() + 1)
            .unwrap_or(1);
        out.push_str(&format!(", line {line}, column {col}"));
        let table = before
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.split('#').next().unwrap_or(l).trim().to_owned());
        if let Some(t) = table {
            out.push_str(&format!(" (in {t})"));
        }
        src_line = text.lines().nth(line - 1).map(|l| (line, l.to_owned()));
    }
    out.push_str(": ");
    out.push_str(&msg);
    if msg.starts_with("unknown field") || msg.starts_with("unknown variant") {
        let ticks: Vec<&str> = msg.split('`').skip(1).step_by(2).collect();
        if let Some((bad, cands)) = ticks.split_first() {
            let hint = did_you_mean(bad, cands.iter().copied());
            if !hint.is_empty() {
                out.push_str(&hint);
            } else if msg.starts_with("unknown field") {
                out.push_str("; remove it or fix its spelling");
            }
        }
    }
    if has_span && !msg.starts_with("unknown ") && !msg.starts_with("missing ") {
        // a syntax error (or a value of the wrong type): say what to do
        out.push_str("; fix the TOML at that line (https://toml.io)");
    }
    if let Some((n, l)) = src_line {
        out.push_str(&format!("\n  {n} | {l}"));
    }
    input(out)
}
