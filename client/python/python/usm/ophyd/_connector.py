"""How a `UsmMotor` connects: it opens the axis (a missing daemon is a
NotConnectedError with usm's words), learns its counts per revolution and
`[motion]` defaults, seeds the velocity once, then connects the signals."""

from __future__ import annotations

import asyncio
import math

from ophyd_async.core import Device, DeviceConnector, DeviceMock, NotConnectedError, SignalRW

from .._axis import Axis
from .._errors import UsmError
from ._link import _Link


class _UsmConnector(DeviceConnector):
    """Opens the axis, then connects the signals."""

    def __init__(self, link: _Link, velocity: SignalRW[float]) -> None:
        self._link = link
        self._velocity = velocity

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
        if math.isnan(await self._velocity.get_value()):
            await self._velocity.set(link.from_deg(link.motion["velocity_deg_per_s"]))
        await super().connect_real(device, timeout, force_reconnect)
