//! usm-client's typed errors as Python exceptions: the class says what
//! kind of failure it is (no daemon, refused, timeout, …), the message is
//! the same words `usmctl` prints, down to the root cause.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use usm_client::remote::{RemoteConnectError, RemoteOpenError};
use usm_client::{
    CommandError, ConnectError, DoctorError, ExchangeError, MoveError, OpenError, RejectReason,
    RemoteError, SetError, TransportError, WaitError,
};

use crate::shared::Interrupted;

/// The exception classes are Python's (`usm/_errors.py`), so that
/// `Timeout` can also be a `TimeoutError`; these name them.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    UsmError,
    NoDaemon,
    Refused,
    PermissionDenied,
    Timeout,
    MotionFailed,
    ConnectionLost,
    HostUnreachable,
    BadRecording,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::UsmError => "UsmError",
            Kind::NoDaemon => "NoDaemon",
            Kind::Refused => "Refused",
            Kind::PermissionDenied => "PermissionDenied",
            Kind::Timeout => "Timeout",
            Kind::MotionFailed => "MotionFailed",
            Kind::ConnectionLost => "ConnectionLost",
            Kind::HostUnreachable => "HostUnreachable",
            Kind::BadRecording => "BadRecording",
        }
    }

    /// The exception, with `message`; made with the GIL (taken if need be).
    pub fn new_err(self, message: impl Into<String>) -> PyErr {
        let message = message.into();
        Python::attach(|py| {
            let class = py
                .import("usm._errors")
                .and_then(|module| module.getattr(self.class_name()))
                .and_then(|class| Ok(class.cast_into::<PyType>()?));
            match class {
                Ok(class) => PyErr::from_type(class, message),
                Err(error) => error,
            }
        })
    }
}

/// The error's words down to its root cause, as every usm binary prints them.
pub use usm_shm_schema::cli::error_line as words;

/// `Refused`, with the daemon's reason code by name (`"DriveDisabled"`).
fn refused(message: String, reason: Option<RejectReason>) -> PyErr {
    refused_as(
        message,
        &reason.map_or_else(|| "unknown".to_string(), |r| format!("{r:?}")),
    )
}

fn refused_as(message: String, reason: &str) -> PyErr {
    let error = Kind::Refused.new_err(message);
    Python::attach(|py| {
        let _ = error.value(py).setattr("reason", reason);
    });
    error
}

pub fn connect(error: ConnectError) -> PyErr {
    let message = words(&error);
    match error {
        ConnectError::NoDaemon(_) | ConnectError::DaemonDied { .. } => {
            Kind::NoDaemon.new_err(message)
        }
        ConnectError::PermissionDenied(_)
        | ConnectError::Directory(usm_shm_schema::instance_dir::InstanceDirError::OwnedByOther {
            ..
        }) => Kind::PermissionDenied.new_err(message),
        ConnectError::Remote(error) => remote(error),
        _ => Kind::UsmError.new_err(message),
    }
}

pub fn exchange(error: ExchangeError) -> PyErr {
    let message = words(&error);
    match error {
        ExchangeError::Timeout(_) => Kind::Timeout.new_err(message),
        ExchangeError::Lost { .. } => Kind::ConnectionLost.new_err(message),
        ExchangeError::CommandsNotOpen(_) => Kind::UsmError.new_err(message),
        ExchangeError::Remote(error) => remote(error),
    }
}

/// A remote axis's failure: the link, the daemon behind the gateway, or
/// the gateway's access control.
pub fn remote(error: RemoteError) -> PyErr {
    let message = words(&error);
    match error {
        RemoteError::Lost { .. } => Kind::ConnectionLost.new_err(message),
        RemoteError::NoAnswer { .. } | RemoteError::Silent { .. } => Kind::Timeout.new_err(message),
        RemoteError::DaemonGone { .. } => Kind::NoDaemon.new_err(message),
        RemoteError::NotPermitted { .. } => Kind::PermissionDenied.new_err(message),
        _ => Kind::UsmError.new_err(message),
    }
}

/// Connecting to the gateways failed: unreachable, or a bad endpoint or file.
pub fn remote_connect(error: RemoteConnectError) -> PyErr {
    let message = words(&error);
    match error {
        RemoteConnectError::Unreachable { .. } => Kind::HostUnreachable.new_err(message),
        RemoteConnectError::ReadConfig { .. } => Kind::UsmError.new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// Finding the axis behind the gateways failed.
pub fn remote_open(error: RemoteOpenError) -> PyErr {
    let message = words(&error);
    match error {
        RemoteOpenError::NotFound { .. } => Kind::NoDaemon.new_err(message),
        RemoteOpenError::Ambiguous { .. } => PyValueError::new_err(message),
        RemoteOpenError::Schema { .. } => Kind::UsmError.new_err(message),
        RemoteOpenError::Remote(error) => remote(error),
    }
}

pub fn open(error: OpenError) -> PyErr {
    match error {
        OpenError::Name(name) => PyValueError::new_err(words(&name)),
        OpenError::Connect(connect_error) => connect(connect_error),
    }
}

pub fn transport(error: TransportError) -> PyErr {
    match error {
        TransportError::Connect(e) => connect(e),
        TransportError::Exchange(e) => exchange(e),
    }
}

pub fn command(error: CommandError) -> PyErr {
    let message = words(&error);
    match error {
        CommandError::Transport(e) => transport(e),
        CommandError::Rejected { reason, .. } => refused(message, reason),
        CommandError::Refused { reason, .. } => refused(message, reason),
    }
}

pub fn moving(error: MoveError) -> PyErr {
    let message = words(&error);
    match error {
        MoveError::Transport(e) => transport(e),
        MoveError::Rejected { reason, .. } => refused(message, reason),
        MoveError::Refused { reason, .. } => refused(message, reason),
    }
}

pub fn wait(error: WaitError, interrupted: &Interrupted) -> PyErr {
    let message = words(&error);
    match error {
        WaitError::Connect(e) => connect(e),
        WaitError::Exchange(e) => exchange(e),
        WaitError::LeftClosedLoop { .. }
        | WaitError::HomingFailed { .. }
        | WaitError::StoppedShort { .. } => Kind::MotionFailed.new_err(message),
        WaitError::NotSettled { .. } => Kind::Timeout.new_err(message),
        WaitError::Interrupted => interrupted
            .take()
            .unwrap_or_else(|| Kind::UsmError.new_err(message)),
    }
}

pub fn set(error: SetError, interrupted: &Interrupted) -> PyErr {
    let message = words(&error);
    match error {
        SetError::Transport(usm_client::ParametersError::Connect(e)) | SetError::State(e) => {
            connect(e)
        }
        SetError::Transport(usm_client::ParametersError::Exchange(e)) | SetError::Exchange(e) => {
            exchange(e)
        }
        SetError::TooLong { .. } => PyValueError::new_err(message),
        SetError::Refused { .. } => refused_as(message, "BadParameter"),
        SetError::NotApplied { .. } => Kind::Timeout.new_err(message),
        SetError::Interrupted => interrupted
            .take()
            .unwrap_or_else(|| Kind::UsmError.new_err(message)),
        _ => Kind::UsmError.new_err(message),
    }
}

pub fn doctor(error: DoctorError) -> PyErr {
    match error {
        DoctorError::Transport(e) => transport(e),
        other => Kind::UsmError.new_err(words(&other)),
    }
}
