//! Errors about what a user gave us: a file, a line in it, a key, an argument.

/// A user input that was refused. Displays as one line: `origin[:line]: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", origin, line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct InputError {
    /// file path, or the argument / built-in name the problem is about
    pub origin: String,
    /// 1-based line number in the file, when known
    pub line: Option<usize>,
    /// what is wrong, in one line
    pub message: String,
}

impl InputError {
    /// An error about a whole file or argument.
    pub fn new(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Self { origin: origin.into(), line: None, message: one_line(&message.into()) }
    }
    /// An error at a line of a file.
    pub fn at(origin: impl Into<String>, line: usize, message: impl Into<String>) -> Self {
        Self { origin: origin.into(), line: Some(line), message: one_line(&message.into()) }
    }
}

/// A number as a person reads it in a message: `1e200`, not two hundred digits; `1e-8`,
/// not `0.00000001`.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-3..1e6).contains(&a) { format!("{v:e}") } else { format!("{v}") }
}

/// Folds a message onto one line.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

/// Turns a TOML parse error into a one-line error with its line number.
pub fn toml_error(origin: &str, text: &str, e: &toml::de::Error) -> InputError {
    match e.span() {
        Some(span) => InputError::at(origin, line_of(text, span.start), e.message()),
        None => InputError::new(origin, e.message()),
    }
}

/// Best-effort line of `key = …` in a TOML text, within `[section]` when given.
pub fn key_line(text: &str, section: Option<&str>, key: &str) -> Option<usize> {
    let mut in_section = section.is_none();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            let name = l.trim_matches(|c| c == '[' || c == ']').trim();
            in_section = section.is_none_or(|s| s == name);
            continue;
        }
        if in_section
            && let Some(rest) = l.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Some(i + 1);
        }
    }
    None
}

/// A CSV reader's error as an input error at its line.
pub(crate) fn csv_record_error(origin: &str, e: &csv::Error) -> InputError {
    let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
    let msg = match e.kind() {
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
            format!("row has {len} fields, the header has {expected_len}")
        }
        _ => e.to_string(),
    };
    InputError::at(origin, line, msg)
}
