//! A graceful stop on SIGINT or SIGTERM: the signal handler only stores the signal number in
//! an atomic (async-signal-safe, no lock); the real-time loop reads it between steps, ends at
//! the end of the current period and lets its caller write what was measured.

use std::sync::atomic::{AtomicI32, Ordering};

static SIGNAL: AtomicI32 = AtomicI32::new(0);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    SIGNAL.store(sig, Ordering::Relaxed);
}

/// Installs the handler for SIGINT and SIGTERM (a second signal is ignored the same way; the
/// loop has already been asked to stop). Returns whether it was installed.
pub fn install() -> bool {
    #[cfg(unix)]
    {
        // SAFETY: the handler only performs an atomic store, which is async-signal-safe.
        unsafe {
            let h = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::signal(libc::SIGINT, h) != libc::SIG_ERR && libc::signal(libc::SIGTERM, h) != libc::SIG_ERR
        }
    }
    #[cfg(not(unix))]
    {
        false
    }
}

/// The signal that asked for a stop (2 SIGINT, 15 SIGTERM), if any.
#[inline]
pub fn requested() -> Option<i32> {
    match SIGNAL.load(Ordering::Relaxed) {
        0 => None,
        s => Some(s),
    }
}

/// Asks for a stop as if signal `sig` had arrived (tests, and callers with their own stop).
pub fn request(sig: i32) {
    SIGNAL.store(sig, Ordering::Relaxed);
}

/// The conventional exit status of a process ended by signal `sig` (128 + sig: 130, 143).
pub fn exit_code(sig: i32) -> u8 {
    (128 + sig.clamp(0, 127)) as u8
}
