//! Every tick's state, in order: `collect_states` for a span of time (the
//! loop behind `axis.states("2s")`) and `StateStream` for live iteration.
//! Both read on a subscription of their own, without the GIL.

use std::time::{Duration, Instant};

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use usm_client::{Axis, StateSample, StateStream, format};

use crate::axis::duration;
use crate::convert::{samples_to_bytes, to_py};
use crate::errors;
use crate::place::PyPlace;
use crate::shared::{Interrupted, Shared};

/// The longest `collect_states` takes, seconds: 10 minutes of ticks are
/// 170 MiB.
const LONGEST_COLLECT_S: f64 = 600.0;

/// The longest one read waits for a sample before the GIL is taken again
/// (to look for Ctrl-C).
const SLICE: Duration = Duration::from_millis(50);

fn open(instance: &str, place: Option<&Py<PyPlace>>) -> PyResult<(Axis, StateStream)> {
    let mut axis = match place {
        Some(place) => place.get().open(instance)?,
        None => PyPlace::local().open(instance)?,
    };
    let stream = axis.stream().map_err(errors::connect)?;
    Ok((axis, stream))
}

/// Every sample for `duration_s` from the first one received: (their bytes, how many the
/// subscription missed).
#[pyfunction]
#[pyo3(signature = (instance, duration_s, cancel=None, place=None))]
pub fn collect_states<'py>(
    py: Python<'py>,
    instance: &str,
    duration_s: f64,
    cancel: Option<Py<PyAny>>,
    place: Option<Py<PyPlace>>,
) -> PyResult<(Bound<'py, PyBytes>, u64)> {
    let span = duration("duration", duration_s)?;
    if duration_s > LONGEST_COLLECT_S {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "duration {duration_s} s is not accepted: states() holds every tick in memory (296 bytes each), at most {LONGEST_COLLECT_S} s; use stream() for longer captures"
        )));
    }
    let interrupted = Interrupted::with_cancel(cancel);
    let (samples, missed) = py.detach(|| -> PyResult<(Vec<StateSample>, u64)> {
        let (_axis, mut stream) = open(instance, place.as_ref())?;
        let mut check = interrupted.check();
        // A tick is 1.024 ms; room for a tenth more.
        let mut samples = Vec::with_capacity((span.as_secs_f64() * 1100.0) as usize + 64);
        // The span runs from the first sample: a new subscription is
        // connected by the daemon's publisher only after a while.
        let mut end: Option<Instant> = None;
        let mut last_received = Instant::now();
        while end.is_none_or(|end| Instant::now() < end) {
            if stream
                .next_batch(&mut samples, SLICE)
                .map_err(errors::exchange)?
                > 0
            {
                last_received = Instant::now();
                end.get_or_insert(last_received + span);
            } else if last_received.elapsed() > usm_client::RESPONSE_TIMEOUT {
                return Err(errors::exchange(usm_client::ExchangeError::Timeout(
                    instance.to_string(),
                )));
            }
            if check() {
                return Err(interrupted
                    .take()
                    .unwrap_or_else(|| errors::Kind::UsmError.new_err("interrupted")));
            }
        }
        Ok((samples, stream.missed()))
    })?;
    Ok((samples_to_bytes(py, &samples), missed))
}

/// A live subscription to every tick (a second of buffer in the daemon).
#[pyclass(module = "usm._usm", name = "StateStream", frozen)]
pub struct PyStateStream {
    instance: String,
    inner: Shared<(Axis, StateStream)>,
}

impl PyStateStream {
    fn read(&self, py: Python<'_>, timeout_s: f64) -> PyResult<(Vec<StateSample>, u64)> {
        let timeout = duration("timeout", timeout_s)?;
        py.detach(|| -> PyResult<_> {
            let mut inner = self.inner.lock()?;
            let mut samples = Vec::new();
            inner
                .1
                .next_batch(&mut samples, timeout)
                .map_err(errors::exchange)?;
            Ok((samples, inner.1.missed()))
        })
    }
}

#[pymethods]
impl PyStateStream {
    #[new]
    #[pyo3(signature = (instance, place=None))]
    fn new(instance: &str, place: Option<Py<PyPlace>>) -> PyResult<PyStateStream> {
        Ok(PyStateStream {
            instance: instance.to_string(),
            inner: Shared::new(open(instance, place.as_ref())?),
        })
    }

    /// What arrived, as dicts (`usmctl status --json`), waiting at most
    /// `timeout_s` for the first; and the samples missed so far.
    #[pyo3(signature = (timeout_s=0.05))]
    fn next_states<'py>(
        &self,
        py: Python<'py>,
        timeout_s: f64,
    ) -> PyResult<(Vec<Bound<'py, PyAny>>, u64)> {
        let (samples, missed) = self.read(py, timeout_s)?;
        let states = samples
            .iter()
            .map(|sample| to_py(py, &format::to_json(&self.instance, sample)))
            .collect::<PyResult<_>>()?;
        Ok((states, missed))
    }

    /// What arrived, as the bytes of a structured array; and the samples
    /// missed so far.
    #[pyo3(signature = (timeout_s=0.05))]
    fn next_array<'py>(
        &self,
        py: Python<'py>,
        timeout_s: f64,
    ) -> PyResult<(Bound<'py, PyBytes>, u64)> {
        let (samples, missed) = self.read(py, timeout_s)?;
        Ok((samples_to_bytes(py, &samples), missed))
    }
}
