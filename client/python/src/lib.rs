//! `usm._usm`: the native part of the `usm` Python package, PyO3 over
//! usm-client (the same protocol, units and words as `usmctl`). The public
//! API is the Python layer in `python/usm/`, which wraps these primitives.

mod axis;
mod convert;
mod errors;
mod place;
mod recording;
mod shared;
mod stream;

use pyo3::prelude::*;

#[pymodule]
fn _usm(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<axis::PyAxis>()?;
    module.add_class::<place::PyPlace>()?;
    module.add_class::<stream::PyStateStream>()?;
    module.add_function(wrap_pyfunction!(stream::collect_states, module)?)?;
    module.add_function(wrap_pyfunction!(recording::read_recording, module)?)?;
    module.add_function(wrap_pyfunction!(convert::state_layout, module)?)?;
    module.add("SCHEMA_VERSION", usm_shm_schema::SCHEMA_VERSION)?;
    module.add(
        "DEFAULT_INSTANCE",
        usm_shm_schema::services::DEFAULT_INSTANCE,
    )?;
    Ok(())
}
