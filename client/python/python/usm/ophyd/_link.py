"""What a `UsmMotor` and its signals share: the axis once connected, one
fetch of its state for all the signals of a read, and the conversion of
counts and degrees into the device's units."""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from ophyd_async.core import NotConnectedError

from .._axis import PER_REV, Axis
from .._state import State

T = TypeVar("T")

_JOIN_TURNS = 3


class _Shared(Generic[T]):
    """Callers that ask at the same time share one fetch, but only one that
    has not begun yet: every caller gets a value fetched after it asked
    (the signals of one `read()` then come from the same tick)."""

    def __init__(self, fetch: Callable[[], Awaitable[T]]) -> None:
        self._fetch = fetch
        self._pending: asyncio.Future[T] | None = None

    async def __call__(self) -> T:
        pending = self._pending
        if pending is None or pending.get_loop() is not asyncio.get_running_loop():
            self._pending = asyncio.ensure_future(self._run())
            # Retrieved here in case every caller was cancelled meanwhile.
            self._pending.add_done_callback(lambda f: f.cancelled() or f.exception())
        return await asyncio.shield(self._pending)

    async def _run(self) -> T:
        # A few loop turns for the rest of a gather (one read() of several
        # signals) to join, then whoever asks gets a newer fetch.
        for _ in range(_JOIN_TURNS):
            await asyncio.sleep(0)
        self._pending = None
        return await self._fetch()


@dataclass
class _Link:
    """What the device and its signals share: the axis once connected."""

    instance: str
    units: str
    axis: Axis | None = None
    mock: bool = False
    counts_per_rev: int = 10000
    motion: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.state = _Shared(self._state)
        self.parameters = _Shared(self._parameters)

    def require(self) -> Axis:
        if self.axis is None:
            raise NotConnectedError(
                f"the UsmMotor of instance '{self.instance}' is not connected: "
                "connect it first (init_devices() or await motor.connect())"
            )
        return self.axis

    async def _state(self) -> tuple[State, float]:
        state = await self.require().state_async()
        return state, _wall_time(state.timestamp_ns)

    async def _parameters(self) -> dict[str, Any]:
        return await asyncio.to_thread(self.require().get)

    @property
    def _per_rev(self) -> float:
        """The device's unit per revolution."""
        return float(self.counts_per_rev) if self.units == "counts" else PER_REV[self.units]

    def to_units(self, counts: float) -> float:
        """`counts` in the device's units."""
        return counts * self._per_rev / self.counts_per_rev

    def from_deg(self, degrees: float) -> float:
        """`degrees` in the device's units."""
        return degrees * self._per_rev / 360.0

    @property
    def precision(self) -> int:
        """Decimals that show one count."""
        step = self.to_units(1)
        return 0 if step >= 1 else math.ceil(-math.log10(step)) + 1


def _wall_time(timestamp_ns: int) -> float:
    """The tick's CLOCK_MONOTONIC time as a time.time() timestamp."""
    now = time.time()
    age = time.monotonic() - timestamp_ns * 1e-9
    return now - age if -1.0 < age < 5.0 else now
