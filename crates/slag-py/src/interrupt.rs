//! Ctrl-C during long runs of Rust code (a trial, an experiment, a plan).
//!
//! Python runs its signal handlers on the main thread only, when that
//! thread asks (`PyErr_CheckSignals`); a function that releases the GIL and
//! computes for minutes would otherwise finish before `KeyboardInterrupt`
//! is raised. [`interruptible`] runs the work on a thread of its own while
//! the calling thread waits with the GIL released, waking every
//! [`POLL`] to check for signals; a signal's exception sets the flag the
//! work polls (its sink or progress reporter), the work stops at its next
//! check, and the exception is raised.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

use crate::errors::{PyResultOf, guarded};

/// The exception a pending signal's handler raises (Ctrl-C's
/// `KeyboardInterrupt`), if any: for work that runs on the calling (main)
/// thread with the GIL released and can ask between steps (the planner's
/// SQP iterations). Takes the GIL for the check.
fn pending_signal() -> Option<PyErr> {
    Python::attach(|py| py.check_signals().err())
}

/// Whether to stop: `slot` holds an exception already, or a pending signal
/// raises one now (kept in `slot`; checked on the calling thread, which
/// must be the main one for Python to run its handlers).
pub fn keep_signal(slot: &mut Option<PyErr>) -> bool {
    if slot.is_none() {
        *slot = pending_signal();
    }
    slot.is_some()
}

/// How often the waiting thread checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// Runs `work` on its own thread (panics caught, the GIL released while
/// it runs) and returns its result; if a signal handler raises meanwhile
/// (Ctrl-C's `KeyboardInterrupt`), sets `stop`, waits for `work` to return
/// and raises that exception instead of its result.
pub fn interruptible<T, F>(py: Python<'_>, stop: &AtomicBool, work: F) -> PyResultOf<T>
where
    F: Send + FnOnce() -> PyResultOf<T>,
    T: Send,
{
    let mut signal: Option<PyErr> = None;
    let result = std::thread::scope(|scope| {
        let (done, mut finished) = mpsc::channel();
        scope.spawn(move || {
            // (The receiver lives until the scope ends: this send cannot fail.)
            let _ = done.send(guarded(work));
        });
        loop {
            // (The receiver is not `Sync`: it moves into the detached
            // closure and back.)
            let (received, back) = py.detach(move || (finished.recv_timeout(POLL), finished));
            finished = back;
            match received {
                Ok(result) => break Some(result),
                Err(mpsc::RecvTimeoutError::Disconnected) => break None,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if signal.is_none()
                        && let Err(e) = py.check_signals()
                    {
                        signal = Some(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
        }
    });
    if let Some(e) = signal {
        return Err(e.into());
    }
    result.unwrap_or_else(|| {
        Err(crate::errors::SlagError::new_err(
            "internal error (a bug in slag, please report it): the worker thread ended without a result",
        )
        .into())
    })
}
