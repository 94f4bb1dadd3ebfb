//! `evtms.sweep`: a sweep plan run by `evtms_study::sweep` exactly as `evtms sweep PLAN --out
//! DIR` runs it (the same folder: journal, `results.csv`, `results.parquet`, `sweep.json`),
//! the GIL released, Ctrl-C honoured; the Python layer reads the table the sweep wrote.

use crate::errors;
use crate::interrupt;
use evtms_study::sweep::{Plan, Shard, SweepError, SweepOptions, run_sweep};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

fn sweep_error(e: SweepError) -> PyErr {
    match e {
        SweepError::Input(i) => errors::input(i),
        SweepError::Io(io) => pyo3::exceptions::PyOSError::new_err(errors::chain_text(&io)),
    }
}

/// Runs the plan into `out` (`dry_run`: checks it and runs nothing). Returns the plan's run
/// count and, for a sweep, its report as JSON text (`shard_runs`, `resumed`, `ran`,
/// `failed`, `wall_s`, `runs_per_s`).
#[pyfunction]
#[pyo3(signature = (plan, out=None, jobs=0, dry_run=false))]
pub fn sweep(
    py: Python<'_>,
    plan: PathBuf,
    out: Option<PathBuf>,
    jobs: usize,
    dry_run: bool,
) -> PyResult<(u64, Option<String>)> {
    if jobs > 4096 {
        return Err(errors::value(format!("jobs {jobs}: must lie in 0…4096 (0: all cores)")));
    }
    let p = Plan::load(&plan).map_err(errors::input)?;
    let base = p.load_base().map_err(errors::input)?;
    py.detach(|| p.check(&base)).map_err(errors::input)?;
    let runs = p.runs();
    if dry_run {
        return Ok((runs, None));
    }
    let Some(out) = out else {
        return Err(errors::value("out: give the results folder (out=DIR), or dry_run=True"));
    };
    let jobs = if jobs == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { jobs };
    let stop = Arc::new(AtomicBool::new(false));
    let opts =
        SweepOptions { jobs, shard: Shard::ALL, keep_timeseries: false, progress: false, stop: Some(stop.clone()) };
    let report = interrupt::run_stoppable(py, stop, move || run_sweep(&p, &base, &out, &opts))?.map_err(sweep_error)?;
    let json = serde_json::to_string(&report).map_err(|e| errors::runtime(&e))?;
    Ok((runs, Some(json)))
}
