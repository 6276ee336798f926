//! Where a study-file error is: the file, the line and the full key path of a byte offset
//! ([`Source`]), and the error that carries them ([`StudyError`]). A leaf: every validation module
//! reports through it, and it imports none of them.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A study-file error: file, line (when known), key and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// The study file as given.
    pub file: PathBuf,
    /// The line of the problem (1-based), when known.
    pub line: Option<usize>,
    /// The key at fault, as a dotted path (e.g. `allocation.constraints[0].limit`).
    pub key: String,
    /// What is wrong, in words.
    pub message: String,
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(
                f,
                "{}:{}: {}: {}",
                self.file.display(),
                l,
                self.key,
                self.message
            ),
            None => write!(f, "{}: {}: {}", self.file.display(), self.key, self.message),
        }
    }
}

impl std::error::Error for StudyError {}

/// Where in the source text a span starts (1-based line).
pub fn line_of(source: &str, span: &Range<usize>) -> usize {
    let end = span.start.min(source.len());
    source.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The dotted key at a line: the last `[table]` header above it plus the `key =` on the line.
fn key_at_line(source: &str, line: usize) -> String {
    let lines: Vec<&str> = source.lines().collect();
    let Some(text) = lines.get(line.saturating_sub(1)) else {
        return "(end of file)".into();
    };
    let table = lines[..line.saturating_sub(1)]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    // An empty left-hand side (`= 1`) or header (`[]`) names nothing: fall back to the enclosing
    // table, the line's text, or the document.
    let table = table.filter(|t| !t.is_empty());
    let key = text
        .split_once('=')
        .map(|(k, _)| k.trim().to_string())
        .filter(|k| !k.is_empty());
    let named = match (table, key) {
        (Some(t), Some(k)) => format!("{t}.{k}"),
        (None, Some(k)) => k,
        (Some(t), None) => t,
        (None, None) => text.trim().chars().take(40).collect(),
    };
    if named.is_empty() {
        return "(document)".into();
    }
    // A hostile 100,000-level dotted key would otherwise be the whole message.
    if named.chars().count() > 120 {
        return format!("{}…", named.chars().take(120).collect::<String>());
    }
    named
}

/// The full key path (`allocation.tolerances[2].catalogue.grades[0].lower`) of the deepest key or
/// value whose span holds byte `at` of `source`; `None` if the text does not parse as TOML or
/// nothing holds it (a syntax error).
pub fn key_path_at(source: &str, at: usize) -> Option<String> {
    let doc = toml::de::DeTable::parse(source).ok()?;
    let mut path = String::new();
    descend_table(doc.get_ref(), at, &mut path);
    (!path.is_empty()).then_some(path)
}

fn holds(span: &Range<usize>, at: usize) -> bool {
    span.start <= at && at < span.end.max(span.start + 1)
}

/// Appends to `path` the key of `table` (and below) that holds `at`.
fn descend_table(table: &toml::de::DeTable, at: usize, path: &mut String) {
    for (k, v) in table.iter() {
        let (in_key, in_value) = (holds(&k.span(), at), holds(&v.span(), at));
        let in_body = contains_position(v.get_ref(), at);
        if in_key || in_value || in_body {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(k.get_ref());
            if !in_key {
                descend_value(v.get_ref(), at, path);
            }
            return;
        }
    }
}

/// Appends to `path` the index or key inside `value` that holds `at`.
fn descend_value(value: &toml::de::DeValue, at: usize, path: &mut String) {
    match value {
        toml::de::DeValue::Table(t) => descend_table(t, at, path),
        toml::de::DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                if holds(&item.span(), at) || contains_position(item.get_ref(), at) {
                    path.push_str(&format!("[{i}]"));
                    descend_value(item.get_ref(), at, path);
                    return;
                }
            }
        }
        _ => {}
    }
}

/// Whether a table's (or array's) entries hold `at`: a `[header]` table's own span does not
/// cover its body, its entries' spans do.
fn contains_position(value: &toml::de::DeValue, at: usize) -> bool {
    match value {
        toml::de::DeValue::Table(t) => t.iter().any(|(k, v)| {
            holds(&k.span(), at) || holds(&v.span(), at) || contains_position(v.get_ref(), at)
        }),
        toml::de::DeValue::Array(a) => a
            .iter()
            .any(|v| holds(&v.span(), at) || contains_position(v.get_ref(), at)),
        _ => false,
    }
}

/// Text of a study file and where it came from.
pub struct Source<'a> {
    /// The study file's path as given.
    pub path: &'a Path,
    /// The study file's text.
    pub text: &'a str,
}

impl Source<'_> {
    /// An error at a span.
    pub fn error_at(
        &self,
        span: &Range<usize>,
        key: &str,
        message: impl fmt::Display,
    ) -> StudyError {
        StudyError {
            file: self.path.to_path_buf(),
            line: Some(line_of(self.text, span)),
            key: key.to_string(),
            message: message.to_string(),
        }
    }

    /// An error without a position (a missing key).
    pub fn error(&self, key: &str, message: impl fmt::Display) -> StudyError {
        StudyError {
            file: self.path.to_path_buf(),
            line: None,
            key: key.to_string(),
            message: message.to_string(),
        }
    }
}

/// The full key path a parse error is about: the path of the key or value at the error's span
/// ([`key_path_at`]), with the field serde names for an unknown or missing field; else the key read
/// off the error's line; else the document.
pub(crate) fn error_key(
    text: &str,
    span: Option<Range<usize>>,
    message: &str,
    line: Option<usize>,
) -> String {
    let field = extract_backticked(message).filter(|k| !k.is_empty());
    // A span from the document's start is the whole document's (a missing top-level key).
    let path = span
        .filter(|s| s.start > 0)
        .and_then(|s| key_path_at(text, s.start));
    match (path, field) {
        (Some(p), Some(f)) if p == f || p.ends_with(&format!(".{f}")) => p,
        (Some(p), Some(f)) if message.starts_with("missing field") => format!("{p}.{f}"),
        (Some(p), None) => p,
        (_, Some(f)) => f,
        (None, None) => line
            .map(|l| key_at_line(text, l))
            .unwrap_or_else(|| "(document)".into()),
    }
}

/// A serde message in the user's words: no Rust type names, and a hint when a number was written
/// with its unit (`"29 um"`).
pub(crate) fn plain_serde_message(message: &str) -> String {
    let mut m = message.to_string();
    for (rust, plain) in [
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected i64", "expected a whole number"),
        ("expected a boolean", "expected true or false"),
    ] {
        m = m.replace(rust, plain);
    }
    if m.starts_with("invalid type: string") && m.contains("expected a number") {
        m.push_str(" (write the number alone, in the key's unit: e.g. 29, not \"29 um\")");
    }
    m
}

fn extract_backticked(message: &str) -> Option<String> {
    if !(message.starts_with("unknown field") || message.starts_with("missing field")) {
        return None;
    }
    let start = message.find('`')? + 1;
    let end = message[start..].find('`')? + start;
    Some(message[start..end].to_string())
}
