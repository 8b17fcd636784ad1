//! Native work that Ctrl-C can stop, and the errors of a run that stopped.
//!
//! Python runs signal handlers only on its main thread, holding the GIL, so
//! a loop that released the GIL never sees Ctrl-C. [`interruptible`] runs the
//! work on a scoped thread (GIL released) that polls a [`Cancel`] flag once
//! per chunk of steps, while the calling thread wakes every [`POLL`] to run
//! the handlers (`PyErr_CheckSignals`, with the GIL taken for that moment
//! only). When a handler raises (`KeyboardInterrupt`, or whatever a custom
//! handler raises) the flag is set, the work returns at its next check and
//! the handler's exception is raised. The polling thread, not the worker,
//! takes the GIL, so the loop never waits for it.

use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::{PyFloatingPointError, PyRuntimeError};
use pyo3::prelude::*;
use stribeck_batch::Cancel;

/// How often the waiting thread runs Python's signal handlers.
const POLL: Duration = Duration::from_millis(5);

/// `work(&cancel)` on a worker thread with the GIL released; Ctrl-C (any
/// exception raised by a signal handler meanwhile) sets `cancel` and is
/// returned as the error once the work has returned.
pub fn interruptible<R: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> R + Send,
) -> PyResult<R> {
    let cancel = Cancel::new();
    let flag = &cancel;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel::<()>();
            // `done` moves in, so a panic drops it and ends the wait below too.
            let worker = std::thread::Builder::new()
                .name("stribeck-run".into())
                .spawn_scoped(scope, move || {
                    let result = work(flag);
                    // The receiver outlives the worker: a send cannot fail that matters.
                    let _ = done.send(());
                    result
                })?;
            let mut raised = None;
            // Until the worker is done (a message, or its sender dropped by a panic).
            while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(POLL) {
                if raised.is_none() {
                    raised = Python::attach(|py| py.check_signals().err());
                    if raised.is_some() {
                        cancel.request();
                    }
                }
            }
            Ok::<_, std::io::Error>((worker.join(), raised))
        })
    });
    match outcome {
        Err(e) => Err(PyRuntimeError::new_err(format!(
            "could not start stribeck's native worker thread: {e}"
        ))),
        Ok((_, Some(e))) => Err(e),
        Ok((Ok(r), None)) => Ok(r),
        Ok((Err(panic), None)) => Err(PyRuntimeError::new_err(format!(
            "internal error in stribeck's native loop: {}",
            panic_message(&panic)
        ))),
    }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("a panic")
}

/// The `FloatingPointError` of a run whose plant state left the finite
/// range at sample `step`; `motor` prefixes the batch's motor index.
pub fn diverged(step: usize, ts: f64, current_limit: f64, motor: Option<(usize, usize)>) -> PyErr {
    let whose = motor.map_or(String::new(), |(m, n)| format!("motor {m} of {n}: "));
    let limit = if current_limit.is_finite() {
        String::new()
    } else {
        " with no current_limit".to_string()
    };
    PyFloatingPointError::new_err(format!(
        "{whose}the simulation diverged: the plant's state left the finite range \
         (|theta|, |omega|, |current| <= 1e30) at step {step} (t = {t} s). Likely causes: an unstable loop (gains too high for this plant and \
         ts{limit}; check stribeck.analysis.margins(config)), or a parameter outside its \
         physical range",
        t = seven_digits(step as f64 * ts),
    ))
}

/// `x` to 7 significant digits, printed shortest (`0.0142`, not `0.014199999999999999`).
fn seven_digits(x: f64) -> f64 {
    format!("{x:.6e}").parse().unwrap_or(x)
}
