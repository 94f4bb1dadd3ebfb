//! Long work without the GIL that Ctrl-C can stop: the work runs on a thread of its own
//! while the calling thread, detached from the interpreter, waits and checks for signals
//! every 50 ms. On Ctrl-C the call raises `KeyboardInterrupt` at once; the abandoned work
//! finishes in the background and its result is dropped (it writes nothing). A sweep is
//! told to stop instead, and waited for ([`run_stoppable`]).

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

/// How often the waiting thread looks for signals.
const POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own, the GIL released, honouring Ctrl-C.
pub fn run<T: Send + 'static>(py: Python<'_>, work: impl FnOnce() -> T + Send + 'static) -> PyResult<T> {
    run_with(py, None, work)
}

/// As [`run`], for work that stops early when `stop` is set (a sweep): on Ctrl-C `stop` is
/// set and the call waits for the work to wind down (the runs in progress finish and their
/// results are kept), then raises `KeyboardInterrupt`.
pub fn run_stoppable<T: Send + 'static>(
    py: Python<'_>,
    stop: Arc<AtomicBool>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    run_with(py, Some(stop), work)
}

fn run_with<T: Send + 'static>(
    py: Python<'_>,
    stop: Option<Arc<AtomicBool>>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = channel();
    std::thread::Builder::new()
        .name("evtms-run".into())
        .spawn(move || {
            // the receiver is gone after a Ctrl-C: the result is dropped
            let _ = tx.send(work());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a run thread: {e}")))?;
    py.detach(move || {
        loop {
            match rx.recv_timeout(POLL) {
                Ok(v) => return Ok(v),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        if let Some(stop) = &stop {
                            stop.store(true, Ordering::Relaxed);
                            let _ = rx.recv();
                        }
                        return Err(e);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err("the run stopped with an internal error (a panic)"));
                }
            }
        }
    })
}

/// Checks for signals from code that runs without the GIL (between chunks of steps).
pub fn check() -> PyResult<()> {
    Python::attach(|py| py.check_signals())
}
