//! Handing a client object to whichever Python thread calls it, and
//! waiting without the GIL while Ctrl-C still ends the wait.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use pyo3::prelude::*;

use crate::errors::Kind;

/// One usm-client object (an `Axis` or a stream) behind a lock.
///
/// iceoryx2's `ipc` ports share their node through `Rc`, which is why they
/// are not `Send`. Each `Shared` owns a node of its own and every port made
/// from it, none of which is reachable from outside, and every use goes
/// through the lock: no two threads touch those `Rc`s at once, so moving
/// the whole between threads is sound.
pub struct Shared<T>(Mutex<T>);

// SAFETY: see the type's documentation: every `Rc` clone of the node lives
// inside the value (an `Axis` owns its node and ports; a stream is kept with
// the `Axis` it was made from) and is only touched under the mutex. Only
// these two shapes are allowed, so nothing else can be made Send by mistake.
unsafe impl Send for Shared<usm_client::Axis> {}
// SAFETY: as above; `&Shared` only gives access through the mutex.
unsafe impl Sync for Shared<usm_client::Axis> {}
// SAFETY: as above.
unsafe impl Send for Shared<(usm_client::Axis, usm_client::StateStream)> {}
// SAFETY: as above.
unsafe impl Sync for Shared<(usm_client::Axis, usm_client::StateStream)> {}

impl<T> Shared<T> {
    pub fn new(value: T) -> Shared<T> {
        Shared(Mutex::new(value))
    }

    /// The object, for one operation. Take it with the GIL released
    /// ([`Python::detach`]): a thread holding it may need the GIL to check
    /// for Ctrl-C, and one holding the GIL must not wait for it.
    pub fn lock(&self) -> PyResult<MutexGuard<'_, T>> {
        self.0.lock().map_err(|_| {
            Kind::UsmError.new_err("an earlier call on this object panicked; open it again")
        })
    }
}

/// How often a wait looks for Ctrl-C (it takes the GIL to do so).
const SIGNAL_CHECK_INTERVAL: Duration = Duration::from_millis(50);

/// What ends a wait early: a signal (Ctrl-C raises KeyboardInterrupt in
/// the main thread), or `cancel.is_set()` becoming true (the async forms
/// set it when their task is cancelled). The exception is kept until the
/// GIL is held again.
#[derive(Clone, Default)]
pub struct Interrupted {
    raised: Arc<Mutex<Option<PyErr>>>,
    cancel: Option<Arc<Py<PyAny>>>,
}

impl Interrupted {
    /// Ends the wait also once `cancel.is_set()` (a `threading.Event`) is true.
    pub fn with_cancel(cancel: Option<Py<PyAny>>) -> Interrupted {
        Interrupted {
            raised: Arc::default(),
            cancel: cancel.map(Arc::new),
        }
    }

    /// A check for usm-client's waits: true once a signal handler raised
    /// or the wait was cancelled.
    pub fn check(&self) -> usm_client::Interrupt {
        let slot = self.raised.clone();
        let cancel = self.cancel.clone();
        let mut next_check = Instant::now() + SIGNAL_CHECK_INTERVAL;
        Box::new(move || {
            if Instant::now() < next_check {
                return false;
            }
            next_check = Instant::now() + SIGNAL_CHECK_INTERVAL;
            let verdict = Python::attach(|py| -> PyResult<()> {
                py.check_signals()?;
                if let Some(event) = &cancel
                    && event.bind(py).call_method0("is_set")?.is_truthy()?
                {
                    return Err(pyo3::exceptions::asyncio::CancelledError::new_err(
                        "the wait was cancelled (the command stays in force)",
                    ));
                }
                Ok(())
            });
            match verdict {
                Ok(()) => false,
                Err(error) => {
                    if let Ok(mut kept) = slot.lock() {
                        *kept = Some(error);
                    }
                    true
                }
            }
        })
    }

    /// The exception that ended the wait, if one did.
    pub fn take(&self) -> Option<PyErr> {
        self.raised.lock().ok().and_then(|mut kept| kept.take())
    }
}
