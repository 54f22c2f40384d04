"""The errors usm raises. Each is a `UsmError` and, where Python has one,
the matching built-in too (`Timeout` is a `TimeoutError`), so generic code
catches them. The message is the words `usmctl` prints, down to the cause."""


class UsmError(Exception):
    """Base class of the errors usm raises."""


class NoDaemon(UsmError, ConnectionError):
    """No usmd serves the instance (or the one that did has died)."""


class Refused(UsmError):
    """The daemon refused the request. The message is its reason; `reason`
    is its code by name ("DriveDisabled", "VelocityAboveLimit", ...)."""

    reason: str = "unknown"


class PermissionDenied(UsmError, PermissionError):
    """The instance belongs to another user."""


class Timeout(UsmError, TimeoutError):
    """The daemon did not answer in time, or a wait ran out before the axis arrived."""


class MotionFailed(UsmError):
    """The axis left closed-loop control during a move (a fault, a disable),
    the move was stopped or superseded short of its target, or homing failed."""


class ConnectionLost(UsmError, ConnectionError):
    """The connection to the daemon broke."""


class HostUnreachable(UsmError, ConnectionError):
    """No usm-gateway answered at the endpoint given (`connect=`): nothing
    listens there, the network is down, or the gateway refused the credentials."""


class BadRecording(UsmError, ValueError):
    """A file is not a usm recording, or is cut off or damaged."""
