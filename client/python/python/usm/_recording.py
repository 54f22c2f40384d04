"""Reading a recording (`usmctl record`, `usmd simulate --record`) into NumPy."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _usm
from ._state import states_from_bytes


@dataclass(frozen=True)
class Recording:
    """A recording's ticks and what came with them."""

    path: str
    state: np.ndarray
    """Every recorded tick, `usm.STATE_DTYPE`."""
    log_time_ns: np.ndarray
    """When each tick was written, ns."""
    commands: list[dict[str, Any]]
    """The requests the daemon answered while recording, with their answers."""
    start: dict[str, str]
    end: dict[str, str] | None
    """None for a recording that was cut off (and recovered)."""
    config: dict[str, Any] | None
    """The daemon's configuration when recording started."""
    samples_lost: int
    snapshots: int


def read_recording(path: str | os.PathLike[str]) -> Recording:
    """Reads a usm MCAP recording. Raises FileNotFoundError, or
    `usm.BadRecording` for a file that is not one, or is cut off (recover it
    with `usmctl recover`)."""
    raw = _usm.read_recording(os.fspath(path))
    return Recording(
        path=raw["path"],
        state=states_from_bytes(raw["state"]),
        log_time_ns=np.asarray(raw["log_time_ns"], dtype=np.uint64),
        commands=raw["commands"],
        start=raw["start"],
        end=raw["end"],
        config=raw["config"],
        samples_lost=raw["samples_lost"],
        snapshots=raw["snapshots"],
    )
