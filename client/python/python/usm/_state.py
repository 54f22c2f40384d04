"""The state of an axis at one tick, as `usmctl status --json` names it,
and the NumPy dtype of a tick for `Axis.states()` and `read_recording()`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from . import _usm


@dataclass(frozen=True)
class State:
    """One tick of the loop (published every 1.024 ms).

    Positions come in encoder counts and in degrees; `mode` and `motion`
    are names, `fault` is the fault in words (None when there is none).
    """

    instance: str
    seq: int
    """Grows by one per published sample; a gap means samples were missed."""
    tick: int
    timestamp_ns: int
    """CLOCK_MONOTONIC time of this tick's deadline."""
    mode: str
    """"disabled", "enabled" (closed loop), "fault", ..."""
    fault: str | None
    fault_code: int
    position_counts: int
    position_deg: float
    setpoint_counts: int
    """The target: where a step or a move ends."""
    setpoint_deg: float
    error_counts: int
    """setpoint - position."""
    reference_counts: float
    """The reference the controller tracks this tick (fractional during a move)."""
    reference_deg: float
    reference_velocity_counts_per_s: float
    reference_velocity_deg_per_s: float
    motion: str
    """"idle", "profile", "wave", "stream", "homing", ..."""
    on_target: bool
    """The reference is at rest and the position has stayed within the on-target window."""
    referenced: bool
    homing: str
    homing_failure: str | None
    homing_attempts: int
    position_offset_counts: int
    switches: str
    limit_negative: bool
    limit_positive: bool
    home_switch: bool
    u0: float
    phase_deg: float
    """Phase difference written to the drive."""
    model: dict[str, int]
    law: str
    theta: tuple[float, ...]
    """Identified parameters [-a1 ... -an, b0 ... bm]."""
    p_trace: float
    innovation: float
    estimator_resets: int
    dead_zone_estimate_deg: float
    samples_dropped: int
    stream_dry_count: int
    wakeup_latency_us: float
    exec_time_us: float
    period_us: float
    overruns: int
    counts_per_rev: int
    last_command_id: int
    schema_version: int

    @classmethod
    def from_json(cls, values: Mapping[str, Any]) -> "State":
        """From the dict the native layer returns (`usmctl status --json`)."""
        fields = {}
        for field in dataclasses.fields(cls):
            value = values[field.name]  # a field the native layer lacks is a bug: say so
            if field.name == "theta":
                value = tuple(value or ())
            elif field.name == "fault" and value == "none":
                value = None
            fields[field.name] = value
        return cls(**fields)


def state_dtype() -> np.dtype:
    """The dtype of one tick, laid out exactly as the daemon publishes it."""
    names, formats, offsets, itemsize = _usm.state_layout()
    return np.dtype(
        {"names": names, "formats": formats, "offsets": offsets, "itemsize": itemsize}
    )


STATE_DTYPE = state_dtype()


def states_from_bytes(raw: bytes) -> np.ndarray:
    """Ticks from the native layer's bytes (a copy that owns its memory)."""
    return np.frombuffer(raw, dtype=STATE_DTYPE).copy()
