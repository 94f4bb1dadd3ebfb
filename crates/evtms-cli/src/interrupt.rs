//! SIGINT and SIGTERM while outputs are written: nothing partial is left behind.
//!
//! [`install`] blocks both signals in the main thread before any other thread exists (every
//! thread started later, rayon's included, inherits the mask) and starts one thread that
//! waits for them with `sigwait`. On a signal that thread removes every registered temporary
//! (output folders being filled, lock files, files under temporary names) and exits with
//! 128 + the signal number (130 for SIGINT, 143 for SIGTERM). A commit (the renames that put
//! an output set in place) holds the registry's lock, so a signal waits for it to end: the
//! result is the old set or the new one, never a mix. Nothing runs in a signal handler.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The registry of temporaries; holding it keeps a signal from acting until it is released.
pub fn hold() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner())
}

/// Registers a temporary file or folder, removed if a signal ends the process.
pub fn register(p: &Path) {
    hold().push(p.to_path_buf());
}

/// Unregisters a temporary (once it is renamed into place or removed).
pub fn unregister(p: &Path) {
    hold().retain(|q| q != p);
}

/// Removes a file or a folder with everything in it; a missing one is fine.
pub fn remove(p: &Path) {
    if std::fs::remove_dir_all(p).is_err() {
        let _ = std::fs::remove_file(p);
    }
}

fn signal_set() -> libc::sigset_t {
    // SAFETY: sigemptyset/sigaddset initialise and fill the set we own.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGINT);
        libc::sigaddset(&mut set, libc::SIGTERM);
        set
    }
}

/// Blocks SIGINT and SIGTERM and starts the thread that handles them. Call first in `main`,
/// before any other thread exists.
pub fn install() {
    let set = signal_set();
    // SAFETY: changes the signal mask of the calling (main) thread only.
    let blocked = unsafe { libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) } == 0;
    if !blocked {
        return;
    }
    let started = std::thread::Builder::new().name("evtms-signals".into()).spawn(move || {
        loop {
            let mut sig: libc::c_int = 0;
            // SAFETY: waits for a signal of `set`, which is blocked in every thread.
            if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
                continue;
            }
            let temporaries = hold();
            for p in temporaries.iter() {
                remove(p);
            }
            let name = if sig == libc::SIGINT { "SIGINT" } else { "SIGTERM" };
            if temporaries.is_empty() {
                eprintln!("evtms: interrupted ({name})");
            } else {
                eprintln!("evtms: interrupted ({name}): the outputs being written were removed");
            }
            std::process::exit(128 + sig);
        }
    });
    if started.is_err() {
        // no handler thread: let the signals act as before
        // SAFETY: unblocks what was blocked above, in this thread.
        unsafe { libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut()) };
    }
}
