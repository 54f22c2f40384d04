"""usm.ophyd.UsmMotor under Bluesky against a real usmd on the simulated
motor: a scan read at every point, a refused set, stop, watchers, live
reads and configuration, no daemon, and mock mode."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable, Iterator
from typing import Any, TypeVar

import pytest

pytest.importorskip("ophyd_async")
pytest.importorskip("bluesky")

import bluesky.plans as bp  # noqa: E402
from bluesky.run_engine import RunEngine, call_in_bluesky_event_loop  # noqa: E402
from bluesky.utils import TransitionError  # noqa: E402
from ophyd_async.core import (  # noqa: E402
    AsyncStatus,
    NotConnectedError,
    StandardReadable,
    init_devices,
    soft_signal_r_and_setter,
)
from ophyd_async.core import StandardReadableFormat as Format  # noqa: E402

import usm  # noqa: E402
from conftest import Daemon, unique_instance  # noqa: E402
from usm.ophyd import UsmMotor  # noqa: E402
from usm.ophyd._link import _wall_time  # noqa: E402

T = TypeVar("T")

COUNT_DEG = 360 / 10000  # one encoder count, in degrees



@pytest.fixture
def daemon(tmp_path):
    """conftest's daemon without its leftover check: ophyd-async and the
    RunEngine keep a connected device (and so its client ports) alive past
    the test, so the files those ports own may outlive the daemon."""
    started = Daemon("bs", tmp_path=tmp_path)
    yield started.instance
    started.stop()


@pytest.fixture
def RE() -> Iterator[RunEngine]:
    """A RunEngine on its own event loop (the bluesky event loop for the test)."""
    loop = asyncio.new_event_loop()
    engine = RunEngine({}, call_returns_result=True, loop=loop)
    yield engine
    if engine.state not in ("idle", "panicked"):
        try:
            engine.halt()
        except TransitionError:
            pass
    loop.call_soon_threadsafe(loop.stop)
    engine._th.join(10)
    loop.close()


class SoftDetector(StandardReadable):
    """A point detector of soft signals: each trigger counts one more.

    (ophyd_async.sim's detectors need h5py; this needs nothing.)"""

    def __init__(self, name: str = "") -> None:
        with self.add_children_as_readables(Format.HINTED_SIGNAL):
            self.counts, self._set_counts = soft_signal_r_and_setter(int, 0)
        self._triggers = 0
        super().__init__(name=name)

    @AsyncStatus.wrap
    async def trigger(self) -> None:
        await asyncio.sleep(0.01)
        self._triggers += 1
        self._set_counts(self._triggers)


def run(awaitable: Awaitable[T] | Callable[[], Awaitable[T]], timeout: float = 30.0) -> T:
    """Runs `awaitable` in the bluesky event loop, for at most `timeout` s;
    a callable (`lambda: motor.set(9)`) is called there (a Status needs the loop)."""

    async def bounded() -> T:
        inner = awaitable() if callable(awaitable) else awaitable
        return await asyncio.wait_for(asyncio.ensure_future(inner), timeout)

    return call_in_bluesky_event_loop(bounded(), timeout=timeout + 5)


async def at_rest(axis: usm.Axis, timeout: float = 10.0) -> usm.State:
    """The axis's state once its reference is idle and it is on target."""
    deadline = time.monotonic() + timeout
    while True:
        state = await axis.state_async()
        if state.motion == "idle" and state.on_target:
            return state
        assert time.monotonic() < deadline, f"not at rest after {timeout} s: {state}"
        await asyncio.sleep(0.02)


def test_scan_reads_the_motor_at_every_point(daemon, RE):
    with init_devices():
        motor = UsmMotor(daemon)
        det = SoftDetector()
    documents: list[tuple[str, dict[str, Any]]] = []

    result = RE(bp.scan([det], motor, 0, 36, 5), lambda name, doc: documents.append((name, doc)))

    assert result.exit_status == "success"
    names = [name for name, _ in documents]
    assert names.count("start") == 1 and names.count("stop") == 1
    (descriptor,) = [doc for name, doc in documents if name == "descriptor"]
    assert descriptor["data_keys"]["motor"]["source"] == f"usm://{daemon}/position"
    assert descriptor["data_keys"]["motor"]["units"] == "deg"
    assert descriptor["hints"]["motor"] == {"fields": ["motor"]}
    configuration = descriptor["configuration"]["motor"]["data"]
    controller = usm.Axis(daemon).get()["controller"]
    assert configuration["motor-kp"] == controller["kp"]
    assert configuration["motor-lambda"] == controller["lambda"]
    assert configuration["motor-rho"] == controller["rho"]
    assert configuration["motor-velocity"] == usm.Axis(daemon).get()["motion"]["velocity_deg_per_s"]
    assert configuration["motor-motor_egu"] == "deg"

    events = [doc for name, doc in documents if name == "event"]
    assert len(events) == 5
    readbacks = [event["data"]["motor"] for event in events]
    for readback, expected in zip(readbacks, [0, 9, 18, 27, 36]):
        assert readback == pytest.approx(expected, abs=COUNT_DEG), readbacks
    assert all(event["data"]["motor-on_target"] for event in events)
    assert [event["data"]["motor-user_setpoint"] for event in events] == pytest.approx(
        [0, 9, 18, 27, 36], abs=1e-9
    )
    assert [event["data"]["det-counts"] for event in events] == [1, 2, 3, 4, 5]
    state = usm.Axis(daemon).state()
    assert abs(state.position_counts - 1000) <= 1
    # The RunEngine's stop at the end of the plan found the axis at rest
    # and left the target alone.
    assert state.setpoint_counts == 1000


def test_refused_set_fails_with_the_daemons_reason(daemon, RE):
    axis = usm.Axis(daemon)
    with init_devices():
        motor = UsmMotor(daemon)
    axis.disable()

    async def refused():
        status = motor.set(10)
        with pytest.raises(usm.Refused) as caught:
            await status
        return status, caught.value

    status, error = run(refused())
    assert status.done and not status.success
    assert status.exception() is error
    assert error.reason == "DriveDisabled"
    assert "disabled" in str(error), str(error)
    assert axis.state().position_counts == 0

    axis.enable()
    run(lambda: motor.set(9))
    assert abs(axis.state().position_counts - 250) <= 1


def test_stop_fails_the_set_and_leaves_the_axis_short(daemon, RE):
    axis = usm.Axis(daemon)
    with init_devices():
        motor = UsmMotor(daemon)

    async def stopped():
        await motor.velocity.set(5)
        status = motor.set(36)
        await asyncio.sleep(0.2)
        deadline = time.monotonic() + 5
        while await motor.user_readback.get_value() < 0.1:  # the move is under way
            assert time.monotonic() < deadline
            await asyncio.sleep(0.02)
        assert not status.done
        await motor.stop()
        # ophyd-async 0.22: the stop returns once the motion has ended.
        assert (await axis.state_async()).motion == "idle"
        with pytest.raises((RuntimeError, usm.MotionFailed)) as caught:
            await asyncio.wait_for(asyncio.ensure_future(status), 5)
        state = await at_rest(axis)
        return status, caught.value, state, await motor.locate()

    status, error, state, location = run(stopped())
    assert not status.success
    assert "stopped" in str(error), str(error)
    assert 0.1 < state.position_deg < 30, state
    assert state.setpoint_counts != 1000
    assert location["readback"] == pytest.approx(location["setpoint"], abs=2 * COUNT_DEG)


def test_watchers_see_the_move_progress(daemon, RE):
    with init_devices():
        motor = UsmMotor(daemon)
    updates: list[dict[str, Any]] = []

    async def watched():
        status = motor.set(36)
        status.watch(lambda **update: updates.append(update))
        await status

    run(watched())
    assert len(updates) >= 3, updates
    for update in updates:
        assert update["name"] == "motor"
        assert update["unit"] == "deg"
        assert update["precision"] == 3
        assert update["target"] == 36
        assert update["initial"] == pytest.approx(0, abs=COUNT_DEG)
    moving = [u["current"] for u in updates if 0 < u["current"] < 35.5]
    assert len(set(moving)) >= 3, updates
    assert moving == sorted(moving), moving
    assert abs(usm.Axis(daemon).state().position_counts - 1000) <= 1


def test_reads_follow_the_axis_and_configuration_is_live(daemon, RE):
    axis = usm.Axis(daemon)
    with init_devices():
        motor = UsmMotor(daemon)
        counts = UsmMotor(daemon, units="counts")

    axis.move(18, unit="deg", wait=True)  # not through the motor
    location = run(lambda: motor.locate())
    assert location["setpoint"] == pytest.approx(18)
    assert location["readback"] == pytest.approx(18, abs=COUNT_DEG)
    reading = run(lambda: motor.read())
    assert reading["motor"]["value"] == pytest.approx(18, abs=COUNT_DEG)
    assert reading["motor-on_target"]["value"] is True
    assert abs(time.time() - reading["motor"]["timestamp"]) < 5
    # The conversion itself (a live tick is too fresh to tell it from the
    # fallback to "now"): a tick 2 s old reads 2 s ago on the wall clock.
    assert _wall_time(time.monotonic_ns() - 2_000_000_000) == pytest.approx(time.time() - 2, abs=0.1)

    run(lambda: counts.set(250))
    assert abs(axis.state().position_counts - 250) <= 1
    assert run(lambda: counts.user_readback.get_value()) == pytest.approx(250, abs=1)
    assert run(lambda: counts.velocity.get_value()) == pytest.approx(50 * 10000 / 360)

    run(lambda: motor.kp.set(4))
    assert axis.get()["controller"]["kp"] == 4.0
    assert run(lambda: motor.read_configuration())["motor-kp"]["value"] == 4.0
    with pytest.raises(usm.Refused) as caught:
        run(lambda: motor.rho.set(-1))
    assert "rho" in str(caught.value)


def test_connect_without_a_daemon_fails_with_no_daemons_words(RE):
    instance = unique_instance("none")
    words = f"no usmd is running on instance '{instance}'"
    with pytest.raises(NotConnectedError) as caught:
        with init_devices():
            motor = UsmMotor(instance)  # noqa: F841
    assert words in str(caught.value)

    alone = UsmMotor(instance, name="alone")
    with pytest.raises(NotConnectedError) as caught:
        run(lambda: alone.connect())
    assert words in str(caught.value)
    assert isinstance(caught.value.__cause__, usm.NoDaemon)


def test_mock_motor_needs_no_daemon(RE):
    with init_devices(mock=True):
        motor = UsmMotor(unique_instance("mock"))
    run(lambda: motor.set(5))
    assert run(lambda: motor.locate()) == {"setpoint": 5, "readback": 5}
    run(lambda: motor.stop())
