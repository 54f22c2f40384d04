//! Values crossing into Python: JSON as dicts and lists, and state samples
//! as the raw bytes of a NumPy structured array whose dtype is read off the
//! Rust layout here, so the two cannot drift apart.

use std::mem::{offset_of, size_of};

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use serde_json::Value;
use usm_shm_schema::StateSample;
use usm_shm_schema::state::THETA_CAPACITY;

/// A JSON value as the Python object `json.loads` would give.
pub fn to_py<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (key, item) in map {
                dict.set_item(key, to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// The samples' bytes, as `numpy.frombuffer(…, dtype=state_dtype())` reads them.
pub fn samples_to_bytes<'py>(py: Python<'py>, samples: &[StateSample]) -> Bound<'py, PyBytes> {
    let len = std::mem::size_of_val(samples);
    // SAFETY: StateSample is `#[repr(C)]`, `Copy`, made of integers and
    // floats only and ordered widest first, so it has no padding bytes and
    // every byte of the slice is initialised.
    let bytes = unsafe { std::slice::from_raw_parts(samples.as_ptr().cast::<u8>(), len) };
    PyBytes::new(py, bytes)
}

macro_rules! fields {
    ($($name:ident: $format:literal),* $(,)?) => {
        vec![$((stringify!($name), $format, offset_of!(StateSample, $name))),*]
    };
}

/// `(names, formats, offsets, itemsize)` of a state sample, for
/// `numpy.dtype({...})`. Little-endian, as every target usmd runs on.
#[pyfunction]
pub fn state_layout() -> (Vec<&'static str>, Vec<String>, Vec<usize>, usize) {
    let theta = format!("({THETA_CAPACITY},)<f8");
    let fields: Vec<(&'static str, &'static str, usize)> = fields! {
        seq: "<u8", tick: "<u8", timestamp_ns: "<u8",
        setpoint_counts: "<i8", position_counts: "<i8", error_counts: "<i8",
        reference_counts: "<f8", reference_velocity_counts_per_s: "<f8",
        reference_ahead_counts: "<f8", u0: "<f8", phase_deg: "<f8",
        theta: "theta", p_trace: "<f8", innovation: "<f8",
        overruns: "<u8", last_command_id: "<u8", estimator_resets: "<u8",
        samples_dropped: "<u8", dead_zone_estimate_deg: "<f8",
        position_offset_counts: "<i8", wakeup_latency_ns: "<u4",
        exec_time_ns: "<u4", period_ns: "<u4", counts_per_rev: "<u4",
        schema_version: "<u4", mode: "<u4", fault_code: "<u4",
        theta_len: "<u4", model_n: "<u4", model_m: "<u4", model_d: "<u4",
        law: "<u4", motion: "<u4", on_target: "<u4", stream_dry_count: "<u4",
        referenced: "<u4", homing: "<u4", homing_failure: "<u4",
        homing_attempts: "<u4", switches: "<u4",
    };
    let names = fields.iter().map(|f| f.0).collect();
    let formats = fields
        .iter()
        .map(|f| {
            if f.1 == "theta" {
                theta.clone()
            } else {
                f.1.to_string()
            }
        })
        .collect();
    let offsets = fields.iter().map(|f| f.2).collect();
    (names, formats, offsets, size_of::<StateSample>())
}
