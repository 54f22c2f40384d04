"""`UsmMotor`, the device: its signals (readback, setpoint, on-target, and
velocity and the controller's kp, lambda and rho as configuration), named
and wired to the axis, the move logic and the connector."""

from __future__ import annotations

import asyncio
import math
import time
from functools import cached_property

from ophyd_async.core import (
    SignalMetadata,
    SignalR,
    SignalRW,
    StandardMovable,
    StandardReadable,
    soft_signal_r_and_setter,
    soft_signal_rw,
)
from ophyd_async.core import StandardReadableFormat as Format

from .._axis import UNITS, Axis, default_instance
from ._backend import _PARAMETER_POLL_PERIOD_S, _AxisBackend, _controller, _from_state
from ._connector import _UsmConnector
from ._link import _Link
from ._logic import _UsmMoveLogic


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
        self._link = link = _Link(instance=default_instance(instance), units=units)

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
        super().__init__(name=name, connector=_UsmConnector(link, self.velocity))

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
        logic = self.logic
        timeout = await logic.calculate_timeout(await self.user_readback.get_value(), value)
        deadline = time.monotonic() + timeout
        await logic.move(value, lambda: max(0.0, deadline - time.monotonic()))

    @cached_property
    def logic(self) -> _UsmMoveLogic:
        return _UsmMoveLogic(
            setpoint=self.user_setpoint,
            readback=self.user_readback,
            link=self._link,
            velocity=self.velocity,
        )

    @property
    def movable_logic(self) -> _UsmMoveLogic:
        """The same logic, by the name ophyd-async 0.21 asks for (0.22: `logic`)."""
        return self.logic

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
