//! `usm._usm.Place`: where an axis is reached. On this host, over shared
//! memory; or on another host, through the usm-gateways of a zenoh
//! session (docs/remote.md), shared by an `Axis` and its streams.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use usm_client::Axis;
use usm_client::remote::{Remote, RemoteTarget, keys};

use crate::errors;

#[pyclass(module = "usm._usm", name = "Place", frozen)]
pub struct PyPlace {
    remote: Option<Remote>,
    /// `host=`: which host's instance, when several serve one of that name.
    host: Option<String>,
}

impl PyPlace {
    /// This host's shared memory.
    pub fn local() -> PyPlace {
        PyPlace {
            remote: None,
            host: None,
        }
    }

    /// Opens `instance` here or through the gateways.
    pub fn open(&self, instance: &str) -> PyResult<Axis> {
        match &self.remote {
            None => Axis::open(instance).map_err(errors::open),
            Some(remote) => {
                let name = usm_client::InstanceName::new(instance)
                    .map_err(|error| PyValueError::new_err(errors::words(&error)))?;
                Axis::open_remote(remote, self.host.as_deref(), &name).map_err(errors::remote_open)
            }
        }
    }
}

#[pymethods]
impl PyPlace {
    /// With `connect` (`tcp/HOST:PORT`) or `zenoh_config` (a json5 file),
    /// through the gateways; otherwise this host. Connects now: a gateway
    /// that does not answer fails here.
    #[new]
    #[pyo3(signature = (connect=None, zenoh_config=None, host=None))]
    fn new(
        py: Python<'_>,
        connect: Option<String>,
        zenoh_config: Option<PathBuf>,
        host: Option<String>,
    ) -> PyResult<PyPlace> {
        let host = host
            .map(|host| keys::parse_host(&host).map_err(PyValueError::new_err))
            .transpose()?;
        if connect.is_none() && zenoh_config.is_none() {
            if host.is_some() {
                return Err(PyValueError::new_err(
                    "host names the host of a remote instance: use it with connect=\"tcp/HOST:PORT\"",
                ));
            }
            return Ok(PyPlace::local());
        }
        let target = RemoteTarget {
            endpoint: connect,
            config_file: zenoh_config,
        };
        let remote = py
            .detach(|| Remote::connect(&target))
            .map_err(errors::remote_connect)?;
        Ok(PyPlace {
            remote: Some(remote),
            host,
        })
    }

    /// The endpoints of a remote place; None on this host.
    #[getter]
    fn via(&self) -> Option<String> {
        self.remote.as_ref().map(|remote| remote.via().to_string())
    }
}
