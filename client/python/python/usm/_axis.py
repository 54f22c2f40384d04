"""`usm.Axis`: one usmd instance, commanded and read from Python.

Blocking calls release the GIL and end on Ctrl-C (KeyboardInterrupt; the
command sent stays in force). Every blocking call has a timeout. The
`*_async` forms run the same call in a worker thread for asyncio.
"""

from __future__ import annotations

import asyncio
import math
import numbers
import os
import re
import threading
import warnings
from collections import deque
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np

from . import _usm
from ._errors import MotionFailed, Timeout, UsmError
from ._state import State, states_from_bytes
from ._units import seconds

UNITS = ("counts", "deg", "rad", "rev")
"""The units a position takes (velocity: the same per second)."""

PER_REV = {"deg": 360.0, "°": 360.0, "rad": 2 * math.pi, "rev": 1.0}
"""A unit's size in revolutions ("counts" goes by counts_per_rev instead)."""


REMOTE_MOTION_FALLBACK = {"velocity_deg_per_s": 50.0, "acceleration_deg_per_s2": 500.0}
"""The `[motion]` defaults, for a remote axis whose gateway sent no configuration."""


def planned_move_s(travel: float, velocity: float, acceleration: float) -> float:
    """An upper bound of a profiled move's duration, in the units' seconds:
    the travel at the speed limit plus both ramps (a jerk limit lengthens
    them less). 0 for limits the daemon would refuse."""
    if not (velocity > 0 and math.isfinite(velocity) and math.isfinite(travel)):
        return 0.0
    ramps = 2 * velocity / acceleration if acceleration > 0 else 0.0
    return abs(travel) / velocity + ramps


def default_instance(instance: str | None = None) -> str:
    """`instance`, else $USM_INSTANCE, else "default" (as usmctl chooses)."""
    if instance is not None:
        return instance
    return os.environ.get("USM_INSTANCE") or _usm.DEFAULT_INSTANCE


@dataclass(frozen=True)
class Ticket:
    """A move the daemon accepted."""

    command_id: int
    target_counts: int
    """Where the axis goes (for a relative move, the resulting target)."""


@dataclass(frozen=True)
class Arrived:
    """A move that ended: on target (`move`) or held within the tolerance (`setpoint`)."""

    command_id: int
    target_counts: int
    seconds: float
    """From the tick that applied the command to the arrival."""
    state: State
    """The sample that completed the wait."""


@dataclass(frozen=True)
class Event:
    """A change of mode or fault, a parameter change, or a homing result."""

    tick: int
    timestamp_ns: int
    from_mode: str
    to_mode: str
    fault: str | None
    fault_code: int
    position_counts: int
    setpoint_counts: int
    last_command_id: int
    description: str
    """What happened, in one line (as `usmctl events` prints it)."""


def _unit(unit: str) -> str:
    if not isinstance(unit, str) or not unit:
        raise TypeError(f"unit {unit!r} is not accepted: use one of {', '.join(UNITS)}")
    return unit


def _number(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} {value!r} is not accepted: expected a number")
    return float(value)


def _count(name: str, value: Any) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} {value!r} is not accepted: expected a whole number of counts")
    if not 0 <= int(value) <= 1_000_000_000:
        raise ValueError(f"{name} {value!r} is not accepted: expected 0 to 1000000000 counts")
    return int(value)


def _optional_number(name: str, value: Any) -> float | None:
    return None if value is None else _number(name, value)


_KEY = re.compile(r"^[a-z][a-z0-9_]*$")


def _parameter_text(key: str, value: Any) -> str:
    if not _KEY.match(key):
        raise ValueError(f"parameter name {key!r} is not accepted: expected a name like kp or velocity")
    if isinstance(value, (bool, np.bool_)):
        text = "true" if value else "false"
    elif isinstance(value, numbers.Integral):
        text = str(int(value))
    elif isinstance(value, numbers.Real):
        if not math.isfinite(float(value)):
            raise ValueError(f"parameter {key}={value!r} is not accepted: expected a finite number")
        text = repr(float(value))
    elif isinstance(value, str):
        text = value
    else:
        raise TypeError(
            f"parameter {key}={value!r} is not accepted: expected a number, a bool or a string like '80deg/s'"
        )
    if any(c.isspace() for c in text) or "=" in text:
        raise ValueError(f"parameter {key}={value!r} is not accepted: no spaces or '=' in a value")
    return f"{key}={text}"


def _arrived(result: dict[str, Any]) -> Arrived:
    return Arrived(
        command_id=result["command_id"],
        target_counts=result["target_counts"],
        seconds=result["seconds"],
        state=State.from_json(result["state"]),
    )


def _ticket(result: dict[str, Any]) -> Ticket:
    return Ticket(command_id=result["command_id"], target_counts=result["target_counts"])


class Axis:
    """One usmd instance (one axis).

    `Axis()` opens `$USM_INSTANCE`, or "default"; `Axis("x")` opens the
    daemon started as `usmd --instance x`. A missing daemon raises
    `usm.NoDaemon` with the words `usmctl` prints.

    `Axis("x", connect="tcp/HOST:7447")` reaches instance x on another
    host through its usm-gateway (docs/remote.md), without this host's
    shared memory: the same calls, waits and errors, plus
    `usm.HostUnreachable` and `usm.ConnectionLost`. `zenoh_config=` names a
    zenoh configuration file (users and passwords), `host=` the host when
    several serve an instance of that name. `home`, `track`, `set` and
    `get` work on the axis's own host only.
    """

    def __init__(
        self,
        instance: str | None = None,
        *,
        connect: str | None = None,
        zenoh_config: str | os.PathLike[str] | None = None,
        host: str | None = None,
    ) -> None:
        instance = default_instance(instance)
        self._instance = instance
        self._connect = connect
        place = None
        if connect is not None or zenoh_config is not None or host is not None:
            config = None if zenoh_config is None else os.fspath(zenoh_config)
            place = _usm.Place(connect=connect, zenoh_config=config, host=host)
        self._place = place
        self._handle = _usm.Axis(instance, place)

    def __repr__(self) -> str:
        if self._place is not None:
            return f"usm.Axis({self._instance!r}, connect={self._place.via!r})"
        return f"usm.Axis({self._instance!r})"

    def __enter__(self) -> "Axis":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Closes the connection (a `with usm.Axis(...)` block does it at its
        end; otherwise it closes when the object is collected). Calls after
        it raise `usm.UsmError`."""
        self._handle = None

    @property
    def _native(self) -> Any:
        if self._handle is None:
            raise UsmError(f"usm.Axis({self._instance!r}) is closed")
        return self._handle

    @property
    def instance(self) -> str:
        return self._instance

    # Reading.

    def state(self) -> State:
        """The newest tick's state."""
        return State.from_json(self._native.state())

    def states(
        self, duration: float | str = "1s", _cancel: threading.Event | None = None
    ) -> np.ndarray:
        """Every tick for `duration` from now (2.0, "2s", "500ms"), as a
        NumPy structured array (`usm.STATE_DTYPE`) with consecutive `seq`.

        Samples the subscription missed (a reader too slow for a second
        of buffer) show as gaps in `seq` and a RuntimeWarning. At most 600 s
        (every tick is held in memory); `stream()` is for longer captures.
        """
        raw, missed = _usm.collect_states(
            self.instance, seconds(duration), cancel=_cancel, place=self._place
        )
        states = states_from_bytes(raw)
        if missed:
            warnings.warn(
                f"{missed} samples of instance '{self.instance}' were missed (gaps in seq)",
                RuntimeWarning,
                stacklevel=2,
            )
        return states

    def stream(self, timeout: float | str = 2.0) -> "StateStream":
        """Every tick from now on, as `State`s, for `for state in axis.stream(): ...`."""
        return StateStream(self.instance, seconds(timeout, "timeout"), self._place)

    def events(self, wait: float | str = 0.2) -> list[Event]:
        """The changes of mode the daemon kept (the last 16), and those within `wait`."""
        return [
            Event(
                tick=e["tick"],
                timestamp_ns=e["timestamp_ns"],
                from_mode=e["from"],
                to_mode=e["to"],
                fault=e["fault"],
                fault_code=e["fault_code"],
                position_counts=e["position_counts"],
                setpoint_counts=e["setpoint_counts"],
                last_command_id=e["last_command_id"],
                description=e["description"],
            )
            for e in self._native.events(seconds(wait, "wait"))
        ]

    def stats(self) -> dict[str, Any]:
        """The loop's timing since start, as `usmctl stats --json` prints it."""
        return self._native.stats()

    def doctor(self) -> dict[str, Any]:
        """The real-time self-check the daemon ran at start (`usmctl doctor --json`, and `text`)."""
        return self._native.doctor()

    def get(self) -> dict[str, Any]:
        """The live parameters in force (`usmctl get --json`)."""
        return self._native.parameters()

    # Commanding.

    def move(
        self,
        position: float,
        unit: str,
        *,
        relative: bool = False,
        velocity: float | None = None,
        acceleration: float | None = None,
        jerk: float | None = None,
        wait: bool = False,
        timeout: float | str | None = None,
        _cancel: threading.Event | None = None,
    ) -> Ticket | Arrived:
        """A profiled move (`usmctl move`) to `position` in `unit` ("counts",
        "deg", "rad", "rev"; there is no default, as usmctl takes no bare
        number), or by it with `relative`. `velocity`,
        `acceleration`, `jerk` are in `unit` per second (squared, cubed);
        None takes the daemon's `[motion]` default.

        Returns a `Ticket` at once; with `wait`, an `Arrived` once the daemon
        reports the axis on target. Raises `usm.Refused` with the daemon's
        reason, `usm.Timeout` after `timeout` (None: the planned duration of
        the move plus 10 s), `usm.MotionFailed` if the axis left closed loop
        or was stopped short of the target.
        """
        if timeout is None:
            # Planned only when waited for: without a wait it bounds nothing.
            planned = self._planned_s(position, unit, relative, velocity, acceleration) if wait else 0.0
            timeout = planned + 10.0
        result = self._native.move_profiled(
            _number("position", position),
            _unit(unit),
            relative=bool(relative),
            velocity=_optional_number("velocity", velocity),
            acceleration=_optional_number("acceleration", acceleration),
            jerk=_optional_number("jerk", jerk),
            wait=bool(wait),
            timeout_s=seconds(timeout, "timeout"),
            cancel=_cancel,
        )
        return self._finished(result) if wait else _ticket(result)

    def setpoint(
        self,
        position: float,
        unit: str,
        *,
        relative: bool = False,
        wait: bool = False,
        timeout: float | str = 10.0,
        tolerance_counts: int = 1,
        hold: float | str = 0.1,
        _cancel: threading.Event | None = None,
    ) -> Ticket | Arrived:
        """The paper's step (`usmctl setpoint`): the target jumps to
        `position`. With `wait`, returns once the position has held within
        `tolerance_counts` of it for `hold`."""
        result = self._native.setpoint(
            _number("position", position),
            _unit(unit),
            relative=bool(relative),
            wait=bool(wait),
            timeout_s=seconds(timeout, "timeout"),
            tolerance_counts=_count("tolerance_counts", tolerance_counts),
            hold_s=seconds(hold, "hold"),
            cancel=_cancel,
        )
        return _arrived(result) if wait else _ticket(result)

    def wait(
        self,
        ticket: Ticket,
        timeout: float | str = 10.0,
        _cancel: threading.Event | None = None,
    ) -> Arrived:
        """Waits until the move of `ticket` is on target."""
        if not isinstance(ticket, Ticket):
            raise TypeError(f"{ticket!r} is not a usm.Ticket: pass what move() returned")
        result = self._native.wait_on_target(
            ticket.command_id, ticket.target_counts, seconds(timeout, "timeout"), cancel=_cancel
        )
        return self._finished(result)

    def _planned_s(
        self,
        position: Any,
        unit: str,
        relative: bool,
        velocity: float | None,
        acceleration: float | None,
    ) -> float:
        """An upper bound of a profiled move's duration: the travel at the
        speed limit plus both ramps (a jerk limit lengthens them less)."""
        state = self.state()
        counts_per_unit = state.counts_per_rev / PER_REV.get(unit.lower(), state.counts_per_rev)
        target = _number("position", position) * counts_per_unit
        travel_counts = abs(target) if relative else abs(target - state.reference_counts)
        if self._place is None:
            motion = self.get()["motion"]
        else:
            # `get` works on the axis's own host only: the limits the
            # daemon started with, as its gateway reports them.
            motion = (self._native.remote_config() or {}).get("motion") or {}
            motion = {**REMOTE_MOTION_FALLBACK, **motion}
        counts_per_deg = state.counts_per_rev / 360.0
        v = (_number("velocity", velocity) * counts_per_unit if velocity is not None
             else motion["velocity_deg_per_s"] * counts_per_deg)
        a = (_number("acceleration", acceleration) * counts_per_unit if acceleration is not None
             else motion["acceleration_deg_per_s2"] * counts_per_deg)
        return planned_move_s(travel_counts, v, a)

    def _finished(self, result: dict[str, Any]) -> Arrived:
        arrived = _arrived(result)
        if arrived.state.setpoint_counts != arrived.target_counts:
            raise MotionFailed(
                f"the move to {arrived.target_counts} counts on instance '{self.instance}' "
                f"was stopped or superseded: on target at {arrived.state.position_counts} counts, "
                f"setpoint {arrived.state.setpoint_counts} counts"
            )
        return arrived

    def stop(self) -> None:
        """Slows to rest within the `[motion]` limits and holds there (`usmctl stop`)."""
        self._native.stop()

    def enable(self) -> None:
        """Drive on, holding the present position."""
        self._native.enable()

    def disable(self) -> None:
        """Drive off, phase 0."""
        self._native.disable()

    def reset(self) -> None:
        """Leaves a latched fault for disabled (the drive stays off)."""
        self._native.reset()

    def home(
        self,
        method: str | None = None,
        *,
        velocity: float | None = None,
        unit: str = "deg",
        wait: bool = False,
        timeout: float | str = 60.0,
        _cancel: threading.Event | None = None,
    ) -> State | None:
        """Homing (`usmctl home`) by `method` (None: `[homing] method`) at
        `velocity` `unit`/s; with `wait`, returns the state once the axis is
        referenced, raises `usm.MotionFailed` with the reason otherwise."""
        result = self._native.home(
            method,
            _optional_number("velocity", velocity),
            _unit(unit),
            wait=bool(wait),
            timeout_s=seconds(timeout, "timeout"),
            cancel=_cancel,
        )
        return State.from_json(result["state"]) if wait else None

    def set(self, timeout: float | str = 2.0, **parameters: Any) -> dict[str, Any]:
        """Changes live parameters (`usmctl set`): `axis.set(kp=4)`,
        `axis.set(velocity="80deg/s")`. Waits until the loop applied them;
        returns the values in force. A refusal raises `usm.Refused` with the
        daemon's words."""
        if not parameters:
            raise ValueError("set() needs at least one parameter, e.g. set(kp=4)")
        text = " ".join(_parameter_text(key, value) for key, value in parameters.items())
        return self._native.set_parameters(text, seconds(timeout, "timeout"))

    # asyncio.

    async def _in_thread(self, call, *args, **kwargs):
        # A thread of its own for each call, not asyncio's shared pool: a
        # wait holds its thread for the whole move, and a stop or a read
        # must never queue behind waits.
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        cancel = threading.Event()

        def settle(outcome: Any, failed: bool) -> None:
            if future.done():
                return
            if failed:
                future.set_exception(outcome)
            else:
                future.set_result(outcome)

        def run() -> None:
            try:
                outcome, failed = call(*args, _cancel=cancel, **kwargs), False
            except BaseException as error:  # handed to the awaiting task
                outcome, failed = error, True
            if not loop.is_closed():
                loop.call_soon_threadsafe(settle, outcome, failed)

        threading.Thread(target=run, name="usm-wait", daemon=True).start()
        try:
            return await future
        except asyncio.CancelledError:
            # The worker's wait ends within 50 ms; the command stays in force.
            cancel.set()
            raise

    async def move_async(self, position: float, unit: str, **options: Any) -> Arrived:
        """`move(..., wait=True)` for asyncio; cancelling the task ends the wait."""
        options["wait"] = True
        return await self._in_thread(self.move, position, unit, **options)

    async def setpoint_async(self, position: float, unit: str, **options: Any) -> Arrived:
        """`setpoint(..., wait=True)` for asyncio."""
        options["wait"] = True
        return await self._in_thread(self.setpoint, position, unit, **options)

    async def wait_async(self, ticket: Ticket, timeout: float | str = 10.0) -> Arrived:
        """`wait(ticket)` for asyncio."""
        return await self._in_thread(self.wait, ticket, timeout)

    async def home_async(self, method: str | None = None, **options: Any) -> State | None:
        """`home(..., wait=True)` for asyncio."""
        options["wait"] = True
        return await self._in_thread(self.home, method, **options)

    async def state_async(self) -> State:
        """`state()` for asyncio (it waits at most 2 s for a sample)."""
        return await self._in_thread(lambda _cancel: self.state())

    async def states_async(self, duration: float | str = "1s") -> np.ndarray:
        """`states(duration)` for asyncio; cancelling the task ends the capture."""
        return await self._in_thread(self.states, duration)


class StateStream:
    """Every tick from when it was opened, in order; `missed` counts gaps.

    Raises `usm.Timeout` when no sample came for `timeout` seconds.
    """

    def __init__(self, instance: str, timeout_s: float, place: Any = None) -> None:
        self._native = _usm.StateStream(instance, place)
        self._instance = instance
        self._timeout_s = timeout_s
        self._buffer: deque[dict[str, Any]] = deque()
        self.missed = 0

    def __iter__(self) -> "StateStream":
        return self

    def __next__(self) -> State:
        waited = 0.0
        while not self._buffer:
            states, self.missed = self._native.next_states(0.05)
            self._buffer.extend(states)
            if not states:
                waited += 0.05
                if waited >= self._timeout_s:
                    raise Timeout(
                        f"usmd on instance '{self._instance}' is not responding "
                        f"(nothing received for {self._timeout_s:g} s)"
                    )
        return State.from_json(self._buffer.popleft())

    def arrays(self) -> Iterator[np.ndarray]:
        """The same ticks as structured arrays, one per batch that arrived."""
        while True:
            raw, self.missed = self._native.next_array(self._timeout_s)
            if not raw:
                raise Timeout(
                    f"usmd on instance '{self._instance}' is not responding "
                    f"(nothing received for {self._timeout_s:g} s)"
                )
            yield states_from_bytes(raw)
