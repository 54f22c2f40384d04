"""`UsmMotor`: a usmd axis as an ophyd-async motor for Bluesky plans.

Movable, Stoppable, Locatable; readback, setpoint and on-target are read live
from the daemon, the controller's kp, lambda and rho are configuration.
"""

from __future__ import annotations

import asyncio
import logging
import math
import os
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Generic, TypeVar

try:
    from bluesky.protocols import Reading
    from event_model import DataKey
    from ophyd_async.core import (
        DEFAULT_TIMEOUT,
        Callback,
        Device,
        DeviceConnector,
        DeviceMock,
        MovableLogic,
        NotConnectedError,
        SignalBackend,
        SignalMetadata,
        SignalR,
        SignalRW,
        StandardMovable,
        StandardReadable,
        TimeoutCalculator,
        make_datakey,
        soft_signal_r_and_setter,
        soft_signal_rw,
    )
    from ophyd_async.core import StandardReadableFormat as Format
except ImportError as error:  # pragma: no cover - depends on the environment
    raise ImportError(
        "usm.ophyd needs ophyd-async >= 0.21 and bluesky: pip install 'usm[ophyd]'"
    ) from error

from ._errors import Timeout, UsmError
from ._usm import DEFAULT_INSTANCE
from ._axis import UNITS, Axis, Ticket
from ._state import State

__all__ = ["UsmMotor"]

_log = logging.getLogger(__name__)

T = TypeVar("T")

# A unit's size in revolutions ("counts" goes by counts_per_rev instead).
_PER_REV = {"deg": 360.0, "rad": 2 * math.pi, "rev": 1.0}

POLL_PERIOD_S = 0.03
"""How often a subscribed state signal (the readback during a move) is read."""

_PARAMETER_POLL_PERIOD_S = 0.5
_JOIN_TURNS = 3
_WAIT_CHUNK_S = 3600.0  # a move with timeout=None waits in chunks this long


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

    def to_units(self, counts: float) -> float:
        """`counts` in the device's units."""
        if self.units == "counts":
            return float(counts)
        return counts * _PER_REV[self.units] / self.counts_per_rev

    def from_deg(self, degrees: float) -> float:
        """`degrees` in the device's units."""
        if self.units == "counts":
            return degrees * self.counts_per_rev / 360.0
        return degrees * _PER_REV[self.units] / 360.0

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
        self._callback: Callback[Reading[T]] | None = None
        self._poll: asyncio.Task | None = None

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

    async def get_setpoint(self) -> T:
        return await self.get_value()

    def set_callback(self, callback: Callback[Reading[T]] | None) -> None:
        if callback is not None and self._callback is not None:
            raise RuntimeError("Cannot set a callback when one is already set")
        if self._poll is not None:
            self._poll.cancel()
            self._poll = None
        self._callback = callback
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
    async def read(link: _Link) -> tuple[T, float]:
        state, timestamp = await link.state()
        return pick(link, state), timestamp

    return read


def _controller(key: str) -> Callable[[_Link], Awaitable[tuple[float, float]]]:
    async def read(link: _Link) -> tuple[float, float]:
        parameters = await link.parameters()
        return float(parameters["controller"][key]), time.time()

    return read


@dataclass
class _UsmMoveLogic(MovableLogic[float]):
    """Moves as `axis.move(value, unit, velocity=...)` and waits on target."""

    link: _Link
    velocity: SignalRW[float]
    moves: int = 0
    """Moves of this device in progress (sent, not yet ended)."""

    async def stop(self) -> None:
        """`axis.stop()` when there is something to stop: a move of ours in
        progress, or the daemon reporting motion. At rest it does nothing, so
        the RunEngine's stop at the end of every plan leaves the setpoint be."""
        if self.link.mock:
            return
        axis = self.link.require()
        state, _ = await self.link.state()
        if state.mode != "enabled" or (not self.moves and state.motion == "idle"):
            return
        await asyncio.to_thread(axis.stop)

    async def calculate_timeout(self, old_position: float, new_position: float) -> float:
        velocity = await self.velocity.get_value()
        if self.link.mock or not (math.isfinite(velocity) and velocity > 0):
            return DEFAULT_TIMEOUT
        acceleration = self.link.from_deg(self.link.motion.get("acceleration_deg_per_s2", 0.0))
        ramps = 2 * velocity / acceleration if acceleration > 0 else 0.0
        return abs(new_position - old_position) / velocity + ramps + DEFAULT_TIMEOUT

    async def move(self, new_position: float, timeout: TimeoutCalculator) -> None:
        if self.link.mock:
            await super().move(new_position, timeout)
            return
        axis = self.link.require()
        velocity = await self.velocity.get_value()
        self.moves += 1
        try:
            ticket = await asyncio.to_thread(
                axis.move,
                new_position,
                self.link.units,
                velocity=velocity if math.isfinite(velocity) else None,
            )
            await self._wait(axis, ticket, timeout)
        finally:
            self.moves -= 1

    @staticmethod
    async def _wait(axis: Axis, ticket: Ticket, timeout: TimeoutCalculator) -> None:
        while True:
            remaining = timeout()
            try:
                await axis.wait_async(
                    ticket, _WAIT_CHUNK_S if remaining is None else max(remaining, 1e-3)
                )
                return
            except Timeout:
                if remaining is not None:
                    raise


class _UsmConnector(DeviceConnector):
    """Opens the axis, then connects the signals."""

    def __init__(self, link: _Link) -> None:
        self._link = link

    async def connect_mock(self, device: Device, mock: DeviceMock) -> None:
        self._link.mock = True
        await super().connect_mock(device, mock)

    async def connect_real(self, device: Device, timeout: float, force_reconnect: bool) -> None:
        link = self._link
        link.mock = False
        if link.axis is None or force_reconnect:
            link.axis = None
            try:
                axis = await asyncio.wait_for(asyncio.to_thread(Axis, link.instance), timeout)
                state, parameters = await asyncio.wait_for(
                    asyncio.gather(axis.state_async(), asyncio.to_thread(axis.get)), timeout
                )
            except UsmError as error:  # NoDaemon, PermissionDenied, ...
                raise NotConnectedError(str(error)) from error
            link.counts_per_rev = state.counts_per_rev
            link.motion = parameters["motion"]
            link.axis = axis
        assert isinstance(device, UsmMotor)
        if math.isnan(await device.velocity.get_value()):
            await device.velocity.set(link.from_deg(link.motion["velocity_deg_per_s"]))
        await super().connect_real(device, timeout, force_reconnect)


class UsmMotor(StandardReadable, StandardMovable[float]):
    """The axis of `usmd --instance <instance>` as an ophyd-async motor.

    `instance` None opens `$USM_INSTANCE`, or "default", as `usm.Axis` does.
    Positions are in `units` ("deg", "counts", "rad" or "rev"), velocity in
    `units`/s. The axis is opened at connect (`init_devices()` or
    `await motor.connect()`): a missing daemon fails there with a
    NotConnectedError carrying usm.NoDaemon's words (the NoDaemon is its
    `__cause__`). `connect(mock=True)` needs no daemon: moves are instant.

    `set(value)` sends a profiled move at `velocity` and completes once the
    daemon reports the axis on target; a refusal fails it with `usm.Refused`,
    the axis leaving closed loop or another client's stop with
    `usm.MotionFailed`, `stop()` with a RuntimeError (`stop(success=True)`:
    it completes). Watchers get the readback every ~30 ms while it moves.

    Signals: `user_readback` (read as the device's name, hinted),
    `user_setpoint` (the daemon's target; writing it moves and waits) and
    `on_target`, all read from the newest tick at each read; configuration:
    `velocity` (seeded from the daemon's `[motion]` velocity at the first
    connect, then this device's own: writing it changes only its moves),
    `kp`, `lambda_` (read as `<name>-lambda`) and `rho` (the daemon's live
    `[controller]` parameters, written with `axis.set`), and `motor_egu`.
    """

    def __init__(self, instance: str | None = None, name: str = "", units: str = "deg") -> None:
        if units not in UNITS:
            raise ValueError(f"units {units!r} are not accepted: use one of {', '.join(UNITS)}")
        if instance is None:
            instance = os.environ.get("USM_INSTANCE") or DEFAULT_INSTANCE
        self._link = link = _Link(instance=instance, units=units)

        def position() -> SignalMetadata:
            return SignalMetadata(units=units, precision=link.precision)

        with self.add_children_as_readables(Format.HINTED_UNCACHED_SIGNAL):
            self.user_readback = SignalR(
                _AxisBackend(
                    float, link, "position",
                    _from_state(lambda link, s: link.to_units(s.position_counts)),
                    metadata=position,
                )
            )
        with self.add_children_as_readables(Format.UNCACHED_SIGNAL):
            self.user_setpoint = SignalRW(
                _AxisBackend(
                    float, link, "setpoint",
                    _from_state(lambda link, s: link.to_units(s.setpoint_counts)),
                    write=self._move_setpoint,
                    metadata=position,
                ),
                timeout=None,  # the move's own calculated timeout applies
            )
            self.on_target = SignalR(
                _AxisBackend(bool, link, "on_target", _from_state(lambda link, s: s.on_target))
            )
        with self.add_children_as_readables(Format.CONFIG_SIGNAL):
            self.velocity = soft_signal_rw(float, math.nan, units=f"{units}/s")
            self.kp = self._controller_signal("kp")
            self.lambda_ = self._controller_signal("lambda")
            self.rho = self._controller_signal("rho")
            self.motor_egu, _ = soft_signal_r_and_setter(str, units)
        super().__init__(name=name, connector=_UsmConnector(link))

    def _controller_signal(self, key: str) -> SignalRW[float]:
        link = self._link

        async def write(value: float) -> None:
            axis = link.require()
            await asyncio.to_thread(axis.set, **{key: value})

        return SignalRW(
            _AxisBackend(
                float, link, f"controller/{key}", _controller(key), write=write,
                poll_period=_PARAMETER_POLL_PERIOD_S,
            )
        )

    async def _move_setpoint(self, value: float) -> None:
        logic = self.movable_logic
        timeout = await logic.calculate_timeout(await self.user_readback.get_value(), value)
        deadline = time.monotonic() + timeout
        await logic.move(value, lambda: max(0.0, deadline - time.monotonic()))

    @cached_property
    def movable_logic(self) -> _UsmMoveLogic:
        return _UsmMoveLogic(
            setpoint=self.user_setpoint,
            readback=self.user_readback,
            link=self._link,
            velocity=self.velocity,
        )

    @property
    def axis(self) -> Axis:
        """The `usm.Axis` (once connected), for what the signals do not cover."""
        return self._link.require()

    @property
    def instance(self) -> str:
        """The usmd instance this motor drives."""
        return self._link.instance

    def set_name(self, name: str, *, child_name_separator: str | None = None) -> None:
        """Names the device and its signals; the readback takes `name` itself."""
        super().set_name(name, child_name_separator=child_name_separator)
        lambda_ = self.__dict__.get("lambda_")
        if name and lambda_ is not None:
            lambda_.set_name(f"{name}{self._child_name_separator}lambda")
