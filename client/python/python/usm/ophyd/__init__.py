"""`UsmMotor`: a usmd axis as an ophyd-async motor for Bluesky plans.

`from usm.ophyd import UsmMotor`; needs the `ophyd` extra (ophyd-async, bluesky).
"""

try:
    from ._motor import UsmMotor
except ImportError as error:  # pragma: no cover - depends on the environment
    raise ImportError(
        "usm.ophyd needs ophyd-async >= 0.21 and bluesky: pip install 'usm[ophyd]'"
    ) from error

__all__ = ["UsmMotor"]
