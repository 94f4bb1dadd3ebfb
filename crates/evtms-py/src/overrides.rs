//! Dotted-key overrides from Python (`evtms.Scenario`, `evtms.run(overrides=...)`): the
//! values converted to the model's [`Value`] and set by `evtms_model::overrides`, the same
//! code a sweep plan's keys go through; and `evtms.Layout.load`'s view of a layout.

use crate::errors;
use evtms_model::overrides::Value;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};
use serde::Serialize;
use std::path::PathBuf;

/// Overrides as the Python layer passes them: `(dotted key, value)` in the caller's order.
pub type Overrides = Vec<(String, Py<PyAny>)>;

/// One value: `bool` a flag, `int` / `float` a number (in the key's unit), `str` a name or a
/// file; anything else is refused naming the key.
fn to_value(py: Python<'_>, key: &str, v: &Py<PyAny>) -> PyResult<Value> {
    let v = v.bind(py);
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::Text(v.extract::<String>()?));
    }
    match v.extract::<f64>() {
        Ok(x) => Ok(Value::Number(x)),
        Err(_) => {
            let ty = v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
            Err(errors::value(format!("`{key}`: must be a number, true/false or a name, not a {ty}")))
        }
    }
}

/// Every override converted, in order.
pub fn values(py: Python<'_>, overrides: &Overrides) -> PyResult<Vec<(String, Value)>> {
    overrides.iter().map(|(k, v)| Ok((k.clone(), to_value(py, k, v)?))).collect()
}

#[derive(Serialize)]
struct ElementRow {
    name: String,
    kind: String,
    entry: Option<String>,
    branch: String,
}

#[derive(Serialize)]
struct LayoutInfo {
    name: String,
    description: String,
    origin: String,
    nodes: Vec<String>,
    branches: Vec<String>,
    elements: Vec<ElementRow>,
}

/// `evtms.Layout.load`: a layout (built-in name or TOML file) as JSON text: name,
/// description, origin, node and branch names, and every element (name, kind, library
/// entry, branch) in branch order.
#[pyfunction]
#[pyo3(signature = (layout, components=None))]
pub fn layout_info(layout: String, components: Option<PathBuf>) -> PyResult<String> {
    let loaded = evtms_io::layouts::load_layout(&layout, components.as_deref()).map_err(errors::input)?;
    let l = &loaded.layout;
    let info = LayoutInfo {
        name: l.name.clone(),
        description: l.description.clone(),
        origin: loaded.origin.clone(),
        nodes: l.nodes.iter().map(|n| n.name.clone()).collect(),
        branches: l.branches.iter().map(|b| b.name.clone()).collect(),
        elements: l
            .branches
            .iter()
            .flat_map(|b| {
                b.elements.iter().map(|e| ElementRow {
                    name: e.name.clone(),
                    kind: e.kind.clone(),
                    entry: e.entry.clone(),
                    branch: b.name.clone(),
                })
            })
            .collect(),
    };
    serde_json::to_string(&info).map_err(|e| errors::runtime(&e))
}
