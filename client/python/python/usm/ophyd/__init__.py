"""`UsmMotor`: a usmd axis as an ophyd-async motor for Bluesky plans.

`from usm.ophyd import UsmMotor`; needs the `ophyd` extra (ophyd-async, bluesky).
"""

try:
    import bluesky.protocols  # noqa: F401
    import event_model  # noqa: F401
    from ophyd_async.core import MovableLogic, StandardMovable, TimeoutCalculator  # noqa: F401
except ImportError as error:  # pragma: no cover - depends on the environment
    raise ImportError(
        "usm.ophyd needs ophyd-async >= 0.21 and bluesky: pip install 'usm[ophyd]'"
    ) from error

from ._backend import POLL_PERIOD_S
from ._motor import UsmMotor

__all__ = ["UsmMotor"]
