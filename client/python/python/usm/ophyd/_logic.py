"""How a `UsmMotor` moves: a profiled move at the device's velocity, a
timeout from the distance, the velocity and the ramps, a wait until the
daemon reports the axis on target, and a stop only when there is motion."""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import dataclass

from ophyd_async.core import DEFAULT_TIMEOUT, MovableLogic, SignalRW, TimeoutCalculator

from .._axis import Axis, Ticket, planned_move_s
from .._errors import Timeout
from ._link import _Link

_WAIT_CHUNK_S = 3600.0  # a move with timeout=None waits in chunks this long
_STOP_POLL_S = 0.01  # how often a stop looks whether the axis has come to rest


@dataclass
class _UsmMoveLogic(MovableLogic[float]):
    """Moves as `axis.move(value, unit, velocity=...)` and waits on target."""

    link: _Link
    velocity: SignalRW[float]
    moves: int = 0
    """Moves of this device in progress (sent, not yet ended)."""

    async def ensure_stopped(self) -> None:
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
        # ophyd-async 0.22 asks ensure_stopped to return once the motion has
        # stopped: the stop's ramp is within the [motion] limits, so this
        # waits a bounded time and gives up quietly (the state says the rest).
        deadline = time.monotonic() + DEFAULT_TIMEOUT
        while time.monotonic() < deadline:
            state, _ = await self.link.state()
            if state.mode != "enabled" or state.motion == "idle":
                return
            await asyncio.sleep(_STOP_POLL_S)

    async def calculate_timeout(self, old_position: float, new_position: float) -> float:
        velocity = await self.velocity.get_value()
        if self.link.mock or not (math.isfinite(velocity) and velocity > 0):
            return DEFAULT_TIMEOUT
        acceleration = self.link.from_deg(self.link.motion.get("acceleration_deg_per_s2", 0.0))
        travel = new_position - old_position
        return planned_move_s(travel, velocity, acceleration) + DEFAULT_TIMEOUT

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


# ophyd-async 0.21 calls the logic's `stop`; 0.22 calls `ensure_stopped` and
# warns about a class that defines `stop` (set here after the class is made,
# so 0.22's check does not see it).
if not hasattr(MovableLogic, "ensure_stopped"):
    _UsmMoveLogic.stop = _UsmMoveLogic.ensure_stopped  # type: ignore[attr-defined]
