"""usm: Python for usmd, the real-time ultrasonic-motor daemon.

    import usm
    axis = usm.Axis("x")                      # usmd --instance x
    axis.move(36, unit="deg", wait=True)      # a profiled move, until on target
    print(axis.state().position_counts)       # 1000
    ticks = axis.states("2s")                 # every tick, a NumPy structured array

The protocol, the units and the error words are usm-client's, the library
`usmctl` is built on. `usm.ophyd.UsmMotor` is an ophyd-async motor for
Bluesky (install with the `ophyd` extra).
"""

from ._errors import (
    BadRecording,
    ConnectionLost,
    HostUnreachable,
    MotionFailed,
    NoDaemon,
    PermissionDenied,
    Refused,
    Timeout,
    UsmError,
)
from ._usm import DEFAULT_INSTANCE, SCHEMA_VERSION
from ._axis import UNITS, Arrived, Axis, Event, StateStream, Ticket
from ._recording import Recording, read_recording
from ._state import STATE_DTYPE, State, state_dtype

__all__ = [
    "Arrived",
    "Axis",
    "BadRecording",
    "ConnectionLost",
    "DEFAULT_INSTANCE",
    "Event",
    "HostUnreachable",
    "MotionFailed",
    "NoDaemon",
    "PermissionDenied",
    "Recording",
    "Refused",
    "SCHEMA_VERSION",
    "STATE_DTYPE",
    "State",
    "StateStream",
    "Ticket",
    "Timeout",
    "UNITS",
    "UsmError",
    "read_recording",
    "state_dtype",
]
