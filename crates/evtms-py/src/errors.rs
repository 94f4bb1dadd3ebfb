//! Rust errors as Python exceptions with the CLI's one-line messages: what the user gave
//! (a file, a name, a value) raises `ValueError`, a failed solve `RuntimeError`.

use evtms_io::InputError;
use evtms_io::error::{num, one_line};
use evtms_study::run::{ConditionError, ScenarioError};
use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

/// The error and its causes joined by `: `, each said once, on one line (as the CLI prints
/// them after `evtms: error: `).
pub fn chain_text(e: &dyn std::error::Error) -> String {
    let mut text = String::new();
    let mut cause: Option<&dyn std::error::Error> = Some(e);
    while let Some(c) = cause {
        let s = c.to_string();
        if !text.contains(&s) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&s);
        }
        cause = c.source();
    }
    one_line(&text)
}

/// Bad input: a file, a name or a value.
pub fn input(e: InputError) -> PyErr {
    PyValueError::new_err(chain_text(&e))
}

/// A bad input named by the argument it came from.
pub fn value(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(one_line(&message.into()))
}

/// A run condition out of range: `ambient_c 99: must lie in -40…60 °C` (the CLI's message,
/// with the keyword argument's spelling).
pub fn condition(e: ConditionError) -> PyErr {
    value(format!("{} {}: {}", e.key, num(e.value), e.rule))
}

/// A scenario that cannot be made.
pub fn scenario(e: ScenarioError) -> PyErr {
    match e {
        ScenarioError::Condition(c) => condition(c),
        other => value(other.to_string()),
    }
}

/// A solve (or another computation) that failed.
pub fn runtime(e: &dyn std::error::Error) -> PyErr {
    PyRuntimeError::new_err(chain_text(e))
}
