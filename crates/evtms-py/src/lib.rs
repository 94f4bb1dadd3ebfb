//! `evtms._native`: the Rust side of the `evtms` Python package (the Python layer in
//! `python/evtms/` wraps it: DataFrames, keyword arguments, docstrings).
//!
//! Every function calls the same library functions as the CLI (`evtms-study`, `evtms-io`,
//! `evtms-model`); results cross as the CLI's JSON text and as little-endian `f64` column
//! buffers (`bytes`, read by NumPy without a copy). Bad input raises `ValueError`, a failed
//! solve `RuntimeError`, both with the CLI's one-line message; long runs release the GIL
//! and honour Ctrl-C.

mod builtins;
mod columns;
mod conditions;
mod errors;
mod interrupt;
mod model;
mod overrides;
mod study;
mod sweep;

use pyo3::prelude::*;

/// The compiled part of the evtms Python package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(study::run, m)?)?;
    m.add_function(wrap_pyfunction!(study::compare, m)?)?;
    m.add_function(wrap_pyfunction!(study::hydraulics, m)?)?;
    m.add_function(wrap_pyfunction!(study::drive, m)?)?;
    m.add_function(wrap_pyfunction!(study::cycles, m)?)?;
    m.add_function(wrap_pyfunction!(study::layouts, m)?)?;
    m.add_function(wrap_pyfunction!(study::check_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(overrides::layout_info, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_class::<model::Model>()?;
    Ok(())
}
