//! `usm._usm.Axis`: one usmd instance, as the Python `usm.Axis` wraps it.
//! Each call takes the lock of the usm-client object it needs with the GIL
//! released; a wait opens its own subscription first, so a `stop()` from
//! another thread is never queued behind a running wait.

use std::time::Duration;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::json;
use usm_client::{
    Axis, MoveProfile, MoveTicket, Position, PositionUnit, Rate, RateKind, Settled, WaitOptions,
    format, report,
};

use crate::convert::to_py;
use crate::errors;
use crate::place::PyPlace;
use crate::shared::{Interrupted, Shared};

/// The longest duration or timeout taken, seconds (a day).
const LONGEST_S: f64 = 86_400.0;

/// `seconds` as a Duration, refused unless positive and at most a day.
pub fn duration(name: &str, seconds: f64) -> PyResult<Duration> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= LONGEST_S) {
        return Err(PyValueError::new_err(format!(
            "{name} {seconds} is not accepted: expected a positive number of seconds, at most {LONGEST_S}"
        )));
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// The unit a name gives, refused unless it is one of the accepted ones.
fn unit_of(unit: &str) -> PyResult<PositionUnit> {
    PositionUnit::from_symbol(unit).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unit '{unit}' is not accepted: use counts (or cnt), deg (or °), rad or rev"
        ))
    })
}

/// `value` in `unit` ("counts", "deg", "rad", "rev"), with the CLI's checks and words.
fn position(value: f64, unit: &str) -> PyResult<Position> {
    // Through the CLI's parser for its checks (finite, in range, whole
    // counts), with the unit's own symbol: never the caller's text.
    let symbol = unit_of(unit)?.symbol();
    Position::parse(&format!("{value}{symbol}"))
        .map_err(|error| PyValueError::new_err(errors::words(&error)))
}

/// A rate of `unit` per second (squared, cubed); None stays None.
fn rate(kind: RateKind, value: Option<f64>, unit: &str) -> PyResult<Option<Rate>> {
    let suffix = match kind {
        RateKind::Velocity => "/s",
        RateKind::Acceleration => "/s2",
        RateKind::Jerk => "/s3",
    };
    let symbol = unit_of(unit)?.symbol();
    value
        .map(|v| {
            Rate::parse(kind, &format!("{v}{symbol}{suffix}"))
                .map_err(|error| PyValueError::new_err(errors::words(&error)))
        })
        .transpose()
}

#[pyclass(module = "usm._usm", name = "Axis", frozen)]
pub struct PyAxis {
    instance: String,
    /// Commands, each answered within usm-client's response timeout (2 s),
    /// so a `stop()` waits at most that behind another command.
    commands: Shared<Axis>,
    /// `set`/`get`, which wait until the loop applied a change.
    parameters: Shared<Axis>,
    /// `state()`, stats and doctor, so reading never waits behind a command.
    reader: Shared<Axis>,
    /// Here, or the gateways' session: what each wait opens its own
    /// subscription through.
    place: Py<PyPlace>,
}

impl PyAxis {
    /// A subscription of its own for one wait, asking for Ctrl-C.
    fn follower(&self, interrupted: &Interrupted) -> PyResult<Axis> {
        let mut axis = self.place.get().open(&self.instance)?;
        axis.set_interrupt(Some(interrupted.check()));
        axis.follow_state().map_err(errors::connect)?;
        Ok(axis)
    }

    /// A move's result as the Python layer reads it: the ticket, and with
    /// a wait, how long it took and the sample that ended it.
    fn moved<'py>(
        &self,
        py: Python<'py>,
        ticket: MoveTicket,
        settled: Option<Settled>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut value = json!({
            "command_id": ticket.command_id,
            "target_counts": ticket.target_counts,
        });
        if let Some(settled) = settled {
            value["seconds"] = json!(settled.seconds);
            value["state"] = format::to_json(&self.instance, &settled.sample);
        }
        to_py(py, &value)
    }

    /// Sends a command with `send` and, with `wait`, follows it with
    /// `follow` on a subscription opened before the command went out (so
    /// its first tick is seen), all with the GIL released.
    fn send_and_follow<T: Copy + Send>(
        &self,
        py: Python<'_>,
        wait: bool,
        cancel: Option<Py<PyAny>>,
        send: impl FnOnce(&mut Axis) -> PyResult<T> + Send,
        follow: impl FnOnce(&mut Axis, T) -> Result<Settled, usm_client::WaitError> + Send,
    ) -> PyResult<(T, Option<Settled>)> {
        let interrupted = Interrupted::with_cancel(cancel);
        py.detach(|| {
            let mut follower = if wait {
                Some(self.follower(&interrupted)?)
            } else {
                None
            };
            let ticket = send(&mut *self.commands.lock()?)?;
            let settled = follower
                .as_mut()
                .map(|axis| follow(axis, ticket))
                .transpose()
                .map_err(|error| errors::wait(error, &interrupted))?;
            Ok((ticket, settled))
        })
    }

    fn command(
        &self,
        py: Python<'_>,
        send: impl FnOnce(&mut Axis) -> Result<usm_shm_schema::CommandReply, usm_client::CommandError>
        + Send,
    ) -> PyResult<()> {
        py.detach(|| -> PyResult<()> {
            send(&mut *self.commands.lock()?).map_err(errors::command)?;
            Ok(())
        })
    }
}

#[pymethods]
impl PyAxis {
    /// On this host, or at `place` (`usm._usm.Place`).
    #[new]
    #[pyo3(signature = (instance, place=None))]
    fn new(py: Python<'_>, instance: &str, place: Option<Py<PyPlace>>) -> PyResult<PyAxis> {
        let place = match place {
            Some(place) => place,
            None => Py::new(py, PyPlace::local())?,
        };
        // With the GIL held: an Axis is not Send. A remote one is found
        // within usm-client's discovery wait (1 s).
        let at = place.get();
        let commands = at.open(instance)?;
        let mut reader = at.open(instance)?;
        // Opening the state service is what finds out whether a daemon
        // serves the instance: fail here, not at the first call.
        reader.follow_state().map_err(errors::connect)?;
        let parameters = at.open(instance)?;
        Ok(PyAxis {
            instance: instance.to_string(),
            commands: Shared::new(commands),
            parameters: Shared::new(parameters),
            reader: Shared::new(reader),
            place,
        })
    }

    /// The configuration the daemon started with, as its gateway reports
    /// it (a dict); None for an axis on this host (`parameters()` has the
    /// live values there) or when the gateway had none.
    fn remote_config<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let info = py.detach(|| -> PyResult<_> {
            let reader = self.reader.lock()?;
            reader
                .as_remote()
                .map(|remote| remote.info().map_err(errors::remote))
                .transpose()
        })?;
        let Some(config) = info.and_then(|info| info.config_json) else {
            return Ok(None);
        };
        let value: serde_json::Value = serde_json::from_str(&config)
            .map_err(|error| errors::Kind::UsmError.new_err(error.to_string()))?;
        Ok(Some(to_py(py, &value)?))
    }

    /// Where it is reached: `usm._usm.Place`.
    #[getter]
    fn place(&self, py: Python<'_>) -> Py<PyPlace> {
        self.place.clone_ref(py)
    }

    #[getter]
    fn instance(&self) -> &str {
        &self.instance
    }

    /// The newest state sample as `usmctl status --json` prints it.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sample = py
            .detach(|| -> PyResult<_> { self.reader.lock()?.state().map_err(errors::transport) })?;
        to_py(py, &format::to_json(&self.instance, &sample))
    }

    /// A profiled move (`usmctl move`); with `wait`, until on target.
    #[pyo3(signature = (value, unit, relative=false, velocity=None, acceleration=None, jerk=None, wait=false, timeout_s=10.0, cancel=None))]
    #[allow(clippy::too_many_arguments)]
    fn move_profiled<'py>(
        &self,
        py: Python<'py>,
        value: f64,
        unit: &str,
        relative: bool,
        velocity: Option<f64>,
        acceleration: Option<f64>,
        jerk: Option<f64>,
        wait: bool,
        timeout_s: f64,
        cancel: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let target = position(value, unit)?;
        let profile = MoveProfile {
            velocity: rate(RateKind::Velocity, velocity, unit)?,
            acceleration: rate(RateKind::Acceleration, acceleration, unit)?,
            jerk: rate(RateKind::Jerk, jerk, unit)?,
        };
        let timeout = duration("timeout", timeout_s)?;
        let (ticket, settled) = self.send_and_follow(
            py,
            wait,
            cancel,
            |axis| {
                axis.profiled_move(target, relative, &profile)
                    .map_err(errors::moving)
            },
            |axis, ticket| axis.wait_on_target(ticket, timeout),
        )?;
        self.moved(py, ticket, settled)
    }

    /// The paper's step (`usmctl setpoint`); with `wait`, until the position
    /// has held within `tolerance_counts` for `hold_s`.
    #[pyo3(signature = (value, unit, relative=false, wait=false, timeout_s=10.0, tolerance_counts=1, hold_s=0.1, cancel=None))]
    #[allow(clippy::too_many_arguments)]
    fn setpoint<'py>(
        &self,
        py: Python<'py>,
        value: f64,
        unit: &str,
        relative: bool,
        wait: bool,
        timeout_s: f64,
        tolerance_counts: i64,
        hold_s: f64,
        cancel: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let target = position(value, unit)?;
        if tolerance_counts < 0 {
            return Err(PyValueError::new_err(format!(
                "tolerance {tolerance_counts} counts is not accepted: expected 0 or more counts"
            )));
        }
        let options = WaitOptions {
            tolerance_counts,
            hold: duration("hold", hold_s)?,
            timeout: duration("timeout", timeout_s)?,
        };
        let (ticket, settled) = self.send_and_follow(
            py,
            wait,
            cancel,
            |axis| {
                if relative {
                    axis.move_by(target)
                } else {
                    axis.move_to(target)
                }
                .map_err(errors::moving)
            },
            |axis, ticket| axis.wait_settled(ticket, &options),
        )?;
        self.moved(py, ticket, settled)
    }

    /// Follows an accepted move until the daemon reports it on target.
    #[pyo3(signature = (command_id, target_counts, timeout_s=10.0, cancel=None))]
    fn wait_on_target<'py>(
        &self,
        py: Python<'py>,
        command_id: u64,
        target_counts: i64,
        timeout_s: f64,
        cancel: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ticket = MoveTicket {
            command_id,
            target_counts,
        };
        let timeout = duration("timeout", timeout_s)?;
        let interrupted = Interrupted::with_cancel(cancel);
        let settled = py.detach(|| -> PyResult<Settled> {
            self.follower(&interrupted)?
                .wait_on_target(ticket, timeout)
                .map_err(|error| errors::wait(error, &interrupted))
        })?;
        self.moved(py, ticket, Some(settled))
    }

    /// Homing (`usmctl home`); with `wait`, until the axis is referenced.
    #[pyo3(signature = (method=None, velocity=None, unit="deg", wait=false, timeout_s=60.0, cancel=None))]
    #[allow(clippy::too_many_arguments)]
    fn home<'py>(
        &self,
        py: Python<'py>,
        method: Option<&str>,
        velocity: Option<f64>,
        unit: &str,
        wait: bool,
        timeout_s: f64,
        cancel: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let method = method
            .map(usm_shm_schema::cli::parse_homing_method)
            .transpose()
            .map_err(PyValueError::new_err)?;
        let velocity = rate(RateKind::Velocity, velocity, unit)?;
        let timeout = duration("timeout", timeout_s)?;
        let (_, settled) = self.send_and_follow(
            py,
            wait,
            cancel,
            |axis| axis.home(method, velocity).map_err(errors::command),
            |axis, ticket| axis.wait_homed(ticket, timeout),
        )?;
        let value = match settled {
            None => json!({}),
            Some(settled) => json!({
                "seconds": settled.seconds,
                "state": format::to_json(&self.instance, &settled.sample),
            }),
        };
        to_py(py, &value)
    }

    fn stop(&self, py: Python<'_>) -> PyResult<()> {
        self.command(py, Axis::stop)
    }

    fn enable(&self, py: Python<'_>) -> PyResult<()> {
        self.command(py, Axis::enable)
    }

    fn disable(&self, py: Python<'_>) -> PyResult<()> {
        self.command(py, Axis::disable)
    }

    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        self.command(py, Axis::reset)
    }

    /// Live parameters (`usmctl set kp=4 …`): waits until the loop applied
    /// them and returns the values in force.
    #[pyo3(signature = (assignments, timeout_s=2.0))]
    fn set_parameters<'py>(
        &self,
        py: Python<'py>,
        assignments: &str,
        timeout_s: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let timeout = duration("timeout", timeout_s)?;
        let interrupted = Interrupted::default();
        let applied = py.detach(|| -> PyResult<_> {
            let mut axis = self.parameters.lock()?;
            axis.set_interrupt(Some(interrupted.check()));
            let result = axis.set_parameters(assignments, timeout);
            axis.set_interrupt(None);
            result.map_err(|error| errors::set(error, &interrupted))
        })?;
        to_py(py, &applied.values)
    }

    /// The parameters in force (`usmctl get --json`).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let interrupted = Interrupted::default();
        let values = py.detach(|| -> PyResult<_> {
            self.parameters
                .lock()?
                .parameters()
                .map_err(|error| errors::set(error, &interrupted))
        })?;
        to_py(py, &values)
    }

    /// The supervisor's kept events and those that come within `wait_s`.
    #[pyo3(signature = (wait_s=0.2))]
    fn events<'py>(&self, py: Python<'py>, wait_s: f64) -> PyResult<Bound<'py, PyAny>> {
        let wait = duration("wait", wait_s)?;
        let events = py.detach(|| -> PyResult<_> {
            self.commands
                .lock()?
                .events(wait)
                .map_err(errors::transport)
        })?;
        let values: Vec<_> = events
            .iter()
            .map(|event| {
                let mut value = report::event_json(event);
                value["description"] = json!(event.describe());
                value
            })
            .collect();
        to_py(py, &serde_json::Value::Array(values))
    }

    /// The loop's timing since start (`usmctl stats --json`).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let stats = py
            .detach(|| -> PyResult<_> { self.reader.lock()?.stats().map_err(errors::transport) })?;
        to_py(py, &report::stats_json(&self.instance, &stats, None))
    }

    /// The self-check the daemon ran at start (`usmctl doctor --json`).
    fn doctor<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (report, pid) = py
            .detach(|| -> PyResult<_> { self.commands.lock()?.doctor().map_err(errors::doctor) })?;
        let value = json!({
            "instance": self.instance,
            "daemon_pid": pid,
            "verdict": report.verdict(),
            "checks": report.checks,
            "text": report.to_text(),
        });
        to_py(py, &value)
    }
}
