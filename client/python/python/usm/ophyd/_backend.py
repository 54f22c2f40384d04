"""The signal backend of `UsmMotor`: each signal read from the daemon at
every get (never a stale copy), polled while subscribed, written through
`usm.Axis`; and the readers that pick a signal's value out of the axis."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from bluesky.protocols import Location, Reading
from event_model import DataKey
from ophyd_async.core import Callback, SignalBackend, SignalMetadata, make_datakey

from .._state import State
from ._link import _Link

_log = logging.getLogger(__package__)  # "usm.ophyd"

T = TypeVar("T")

POLL_PERIOD_S = 0.03
"""How often a subscribed state signal (the readback during a move) is read."""

_PARAMETER_POLL_PERIOD_S = 0.5

_DEFAULTS: dict[type, Any] = {float: 0.0, bool: False, str: ""}


class _AxisBackend(SignalBackend[T]):
    """A signal read from the daemon at every get (never a stale copy) and,
    while subscribed, polled every `poll_period` s, reporting changes."""

    def __init__(
        self,
        datatype: type[T],
        link: _Link,
        field_name: str,
        read: Callable[[_Link], Awaitable[tuple[T, float]]],
        write: Callable[[T], Awaitable[None]] | None = None,
        metadata: Callable[[], SignalMetadata] = dict,
        poll_period: float = POLL_PERIOD_S,
    ) -> None:
        super().__init__(datatype)
        self._link = link
        self._field = field_name
        self._read = read
        self._write = write
        self._metadata = metadata
        self._poll_period = poll_period
        self._value: T = _DEFAULTS[datatype]
        self._poll: asyncio.Task | None = None  # follows the daemon while a callback is set

    def source(self, name: str, read: bool) -> str:
        return f"usm://{self._link.instance}/{self._field}"

    async def connect(self, timeout: float) -> None:
        self._link.require()
        await asyncio.wait_for(self.get_reading(), timeout)

    async def put(self, value: T | None) -> None:
        if self._write is None:
            raise TypeError(f"{self.source('', False)} is read-only")
        if value is None:
            raise ValueError(f"{self.source('', False)} needs a value")
        await self._write(value)

    async def get_datakey(self, source: str) -> DataKey:
        assert self.datatype is not None
        return make_datakey(self.datatype, self._value, source, self._metadata())

    async def get_reading(self) -> Reading[T]:
        value, timestamp = await self._read(self._link)
        self._value = value
        return Reading(value=value, timestamp=timestamp, alarm_severity=0)

    async def get_value(self) -> T:
        return (await self.get_reading())["value"]

    async def get_setpoint(self) -> T:  # ophyd-async 0.21
        return await self.get_value()

    async def get_location(self) -> Location[T]:  # ophyd-async 0.22
        value = await self.get_value()
        return Location(setpoint=value, readback=value)

    def set_callback(self, callback: Callback[Reading[T]] | None) -> None:
        if callback is not None and self._poll is not None:
            raise RuntimeError("Cannot set a callback when one is already set")
        if self._poll is not None:
            self._poll.cancel()
            self._poll = None
        if callback is not None:
            self._poll = asyncio.create_task(self._follow(callback))

    async def _follow(self, callback: Callback[Reading[T]]) -> None:
        last: Any = object()
        failing = False
        while True:
            try:
                reading = await self.get_reading()
            except Exception as error:  # the daemon went away: keep trying
                if not failing:
                    _log.warning("%s: %s", self.source("", True), error)
                failing = True
            else:
                failing = False
                if reading["value"] != last:
                    last = reading["value"]
                    callback(reading)
            await asyncio.sleep(self._poll_period)


def _from_state(pick: Callable[[_Link, State], T]) -> Callable[[_Link], Awaitable[tuple[T, float]]]:
    """A reader of one value of the newest tick, stamped with the tick's time."""

    async def read(link: _Link) -> tuple[T, float]:
        state, timestamp = await link.state()
        return pick(link, state), timestamp

    return read


def _controller(key: str) -> Callable[[_Link], Awaitable[tuple[float, float]]]:
    """A reader of one of the daemon's live `[controller]` parameters."""

    async def read(link: _Link) -> tuple[float, float]:
        parameters = await link.parameters()
        return float(parameters["controller"][key]), time.time()

    return read
