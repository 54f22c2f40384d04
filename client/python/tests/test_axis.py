"""The package against a real usmd on the simulated motor: moves and
waits, refusals, no daemon, bad input, the state stream without gaps,
live parameters, Ctrl-C, asyncio."""

from __future__ import annotations

import asyncio
import collections
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import usm
from conftest import unique_instance

COUNTS_PER_DEG = 10000 / 360


def test_no_daemon_raises_with_usmctls_words():
    name = unique_instance("none")
    with pytest.raises(usm.NoDaemon) as caught:
        usm.Axis(name)
    assert str(caught.value) == (
        f"no usmd is running on instance '{name}' (start one with `usmd --instance {name}`)"
    )
    # The same words as usmctl prints.
    from conftest import usmctl_path

    printed = subprocess.run([usmctl_path(), "--instance", name, "status"],
                             capture_output=True, text=True, timeout=30)
    assert printed.returncode != 0
    assert str(caught.value) in printed.stderr


def test_instance_from_environment_and_close(daemon, monkeypatch):
    monkeypatch.setenv("USM_INSTANCE", daemon)
    with usm.Axis() as axis:
        assert axis.instance == daemon
    with pytest.raises(usm.UsmError, match="closed"):
        axis.state()


def test_errors_are_also_the_builtin_kinds():
    assert issubclass(usm.Timeout, TimeoutError) and issubclass(usm.Timeout, usm.UsmError)
    assert issubclass(usm.NoDaemon, ConnectionError)
    assert issubclass(usm.PermissionDenied, PermissionError)


def test_move_waits_until_on_target(daemon):
    axis = usm.Axis(daemon)
    arrived = axis.move(36, unit="deg", wait=True)
    assert isinstance(arrived, usm.Arrived)
    assert arrived.target_counts == 1000
    assert arrived.state.on_target
    assert abs(arrived.state.position_counts - 1000) <= 1
    assert arrived.seconds > 0
    state = axis.state()
    assert abs(state.position_counts - 1000) <= 1
    assert state.setpoint_deg == pytest.approx(36.0)
    assert state.mode == "enabled" and state.fault is None


def test_move_without_wait_returns_a_ticket_to_wait_on(daemon):
    axis = usm.Axis(daemon)
    ticket = axis.move(500, "counts", velocity=2000, relative=True)
    assert ticket == usm.Ticket(command_id=ticket.command_id, target_counts=500)
    arrived = axis.wait(ticket, timeout="10s")
    assert abs(arrived.state.position_counts - 500) <= 1


def test_setpoint_step_holds_within_tolerance(daemon):
    axis = usm.Axis(daemon)
    arrived = axis.setpoint(0.1, unit="rev", wait=True, hold="100ms")
    assert arrived.target_counts == 1000
    assert abs(arrived.state.error_counts) <= 1


def test_refusals_raise_with_the_daemons_reason(daemon):
    axis = usm.Axis(daemon)
    axis.disable()
    with pytest.raises(usm.Refused) as caught:
        axis.move(10, unit="deg")
    assert caught.value.reason == "DriveDisabled"
    assert "disabled" in str(caught.value)
    axis.enable()
    with pytest.raises(usm.Refused) as caught:
        axis.move(10, unit="deg", velocity=1e6)
    assert caught.value.reason == "VelocityAboveLimit"
    with pytest.raises(usm.Refused) as caught:
        axis.reset()
    assert caught.value.reason == "NoFault"
    with pytest.raises(usm.Refused, match="kp") as caught:
        axis.set(kp=-1)
    assert caught.value.reason == "BadParameter"


def test_a_move_right_after_a_disable_hears_disabled_never_busy(daemon):
    # The daemon answers "busy" while the loop has not yet taken the
    # disable (up to a tick, more on a loaded machine); the client sends
    # such a command again, as the words ask. Without that, about one in
    # 200 of these heard "Busy" on an idle machine.
    axis = usm.Axis(daemon)
    reasons = collections.Counter()
    for _ in range(300):
        axis.disable()
        with pytest.raises(usm.Refused) as caught:
            axis.move(10, unit="deg")
        reasons[caught.value.reason] += 1
        axis.enable()
    assert reasons == {"DriveDisabled": 300}


def test_bad_input_is_refused_before_anything_is_sent(daemon):
    axis = usm.Axis(daemon)
    with pytest.raises(ValueError, match="use counts .or cnt., deg .or °., rad or rev"):
        axis.move(1, unit="furlong")
    for pasted in ("0deg", "e1deg", " deg", "deg/s"):
        with pytest.raises(ValueError, match="is not accepted"):
            axis.move(1, unit=pasted)  # a unit is a unit, never part of the number
    with pytest.raises(ValueError, match="at most 600 s"):
        axis.states("24h")
    with pytest.raises(ValueError, match="finite"):
        axis.set(kp=float("nan"))
    with pytest.raises(ValueError, match="parameter name"):
        axis.set(**{"kp=3 rho": 1})
    with pytest.raises(TypeError, match="whole number"):
        axis.setpoint(1, "deg", tolerance_counts=1.7)
    with pytest.raises(TypeError, match="usm.Ticket"):
        axis.wait(5)
    with pytest.raises(ValueError):
        axis.move(float("nan"), unit="deg")
    with pytest.raises(TypeError, match="expected a number"):
        axis.move("36deg", "deg")
    with pytest.raises(TypeError):
        axis.move(36)  # no bare numbers: the unit is required, as in usmctl
    with pytest.raises(ValueError, match="positive"):
        axis.move(1, unit="deg", velocity=-5)
    with pytest.raises(ValueError, match="timeout"):
        axis.move(1, unit="deg", wait=True, timeout=-1)
    with pytest.raises(ValueError, match="500ms"):
        axis.states("two seconds")
    with pytest.raises(ValueError, match="homing method"):
        axis.home("sideways")
    with pytest.raises(ValueError):
        usm.Axis("not a name!")
    # Nothing was sent.
    assert axis.state().last_command_id == 0
    assert axis.stats()["commands"]["accepted"] == 0


def test_states_returns_every_tick_without_gaps(daemon):
    axis = usm.Axis(daemon)
    states = axis.states(duration="2s")
    assert states.dtype == usm.STATE_DTYPE
    seq = states["seq"].astype(np.int64)
    tick = states["tick"].astype(np.int64)
    # Every sample the daemon published in the span, none missed...
    assert np.all(np.diff(seq) == 1)
    # ...over about 2 s of ticks (1953 of 1.024 ms). A tick the daemon
    # itself skipped (an overrun on this shared VM) publishes nothing: on a
    # quiet machine the two are the same. The bound is loose: a stall of
    # the daemon at the end of the span shortens it, and that is not ours.
    assert tick[-1] - tick[0] + 1 >= 1500
    skipped = int(np.sum(np.diff(tick) - 1))
    assert len(states) + skipped == tick[-1] - tick[0] + 1
    assert np.all(states["period_ns"] == 1_024_000)
    assert states["theta"].shape == (len(states), 8)


def test_dtype_covers_the_whole_sample():
    dtype = usm.STATE_DTYPE
    covered = sum(dtype.fields[name][0].itemsize for name in dtype.names)
    assert covered == dtype.itemsize  # no field of the sample left out


def test_stream_iterates_live_states_in_order(daemon):
    axis = usm.Axis(daemon)
    stream = axis.stream()
    seqs = []
    for state in stream:
        seqs.append(state.seq)
        if len(seqs) == 300:
            break
    assert seqs == list(range(seqs[0], seqs[0] + 300))
    assert stream.missed == 0
    batch = next(stream.arrays())
    assert batch["seq"][0] > seqs[-1]


def test_live_parameters_set_and_get(daemon):
    axis = usm.Axis(daemon)
    values = axis.set(kp=4, velocity="80deg/s")
    assert values["controller"]["kp"] == 4
    assert values["motion"]["velocity_deg_per_s"] == 80
    assert axis.get()["controller"]["kp"] == 4
    assert any("parameters changed" in e.description for e in axis.events())


def test_events_stats_doctor(daemon):
    axis = usm.Axis(daemon)
    stats = axis.stats()
    assert stats["ticks"] > 0 and stats["period_us"] == 1024.0
    assert stats["wakeup_latency_us"]["p50"] is not None
    doctor = axis.doctor()
    assert doctor["verdict"] in ("OK", "WARN", "FAIL")
    assert doctor["checks"] and doctor["text"]
    axis.disable()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        events = axis.events(wait=0.2)
        if any(e.to_mode == "disabled" and e.from_mode == "enabled" for e in events):
            break
    else:
        pytest.fail(f"no enabled -> disabled event: {events}")


def test_a_wait_releases_the_gil(daemon):
    axis = usm.Axis(daemon)
    done = threading.Event()
    outcome = {}
    spins = 0

    def move():
        try:
            outcome["arrived"] = axis.move(36, unit="deg", velocity=30, wait=True, timeout=30)
        except BaseException as error:
            outcome["error"] = error
        done.set()

    worker = threading.Thread(target=move)
    worker.start()
    deadline = time.monotonic() + 60
    while not done.is_set() and time.monotonic() < deadline:
        spins += 1
        if spins % 1000 == 0:
            done.wait(0.0001)
    worker.join(30)
    assert "arrived" in outcome, outcome
    # Python ran while the other thread waited a second or more.
    assert spins > 1000


def test_stop_ends_a_waiting_move_with_motion_failed(daemon):
    axis = usm.Axis(daemon)
    outcome = {}

    def move():
        try:
            axis.move(36, unit="deg", velocity=10, wait=True, timeout=30)
        except usm.UsmError as error:
            outcome["error"] = error

    worker = threading.Thread(target=move)
    worker.start()
    deadline = time.monotonic() + 10
    while axis.state().position_counts < 50 and time.monotonic() < deadline:
        time.sleep(0.01)
    axis.stop()
    worker.join(30)
    assert isinstance(outcome.get("error"), usm.MotionFailed), outcome
    assert "stopped" in str(outcome["error"])
    assert axis.state().position_counts < 900


def test_ctrl_c_interrupts_a_wait(daemon):
    # A shell's background job starts with SIGINT ignored, and Python then
    # keeps it ignored: CI started that way never raised KeyboardInterrupt.
    script = (
        "import signal, usm, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        f"axis = usm.Axis({daemon!r})\n"
        "print('waiting', flush=True)\n"
        "try:\n"
        "    axis.move(36, unit='deg', velocity=2, wait=True, timeout=60)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "waiting"
    # Interrupt only once the move is out and the child is waiting on it.
    observer = usm.Axis(daemon)
    deadline = time.monotonic() + 20
    while observer.state().setpoint_counts != 1000 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)
    child.send_signal(signal.SIGINT)
    try:
        assert child.wait(20) == 3
    finally:
        child.kill()
    assert child.stdout.read().strip() == "interrupted"
    # The move itself goes on (Ctrl-C ended only the wait).
    assert usm.Axis(daemon).state().setpoint_counts == 1000


def test_async_move_and_cancel(daemon):
    axis = usm.Axis(daemon)

    async def run():
        arrived = await axis.move_async(18, "deg")
        assert abs(arrived.state.position_counts - 500) <= 1
        sent = axis.state().last_command_id
        task = asyncio.ensure_future(axis.move_async(0, "deg", velocity=2, timeout=60))
        for _ in range(1000):  # until the move is out (bounded: 10 s)
            if (await axis.state_async()).last_command_id > sent:
                break
            await asyncio.sleep(0.01)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        return await axis.state_async()

    state = asyncio.run(asyncio.wait_for(run(), 60))
    assert state.setpoint_counts == 0  # the cancelled wait left the move in force


def test_read_recording(tmp_path):
    path = tmp_path / "run.mcap"
    from conftest import usmd_path

    subprocess.run([usmd_path(), "simulate", "--to", "36deg", "--record", str(path)],
                   check=True, capture_output=True, timeout=120)
    recording = usm.read_recording(path)
    state = recording.state
    assert len(state) > 1000
    assert np.all(np.diff(state["seq"].astype(np.int64)) == 1)
    assert abs(int(state["position_counts"][-1]) - 1000) <= 1
    assert state["setpoint_counts"][-1] == 1000
    assert len(recording.log_time_ns) == len(state)
    assert recording.end is not None and recording.samples_lost == 0
    assert recording.config["controller"]["kp"] > 0

    with pytest.raises(FileNotFoundError, match="missing.mcap"):
        usm.read_recording(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a recording")
    with pytest.raises(usm.BadRecording, match="junk.mcap"):
        usm.read_recording(junk)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:5000])
    with pytest.raises(usm.BadRecording):
        usm.read_recording(cut)


def test_home_here_references_the_axis(daemon):
    axis = usm.Axis(daemon)
    axis.move(9, "deg", wait=True)
    assert not axis.state().referenced
    state = axis.home("here", wait=True, timeout=30)
    assert state.referenced
    assert any("homed" in e.description for e in axis.events())


def test_async_waits_do_not_starve_stop_and_reads(daemon):
    axis = usm.Axis(daemon)

    async def run():
        # As many waits as asyncio's default pool has threads on 2 cores
        # (6), which used to starve every other call of threads.
        waits = [asyncio.ensure_future(axis.wait_async(axis.move(36, "deg", velocity=5),
                                                       timeout=60)) for _ in range(6)]
        await asyncio.sleep(0.3)
        state = await asyncio.wait_for(axis.state_async(), 10)
        axis.stop()
        outcomes = await asyncio.wait_for(asyncio.gather(*waits, return_exceptions=True), 30)
        return state, outcomes

    state, outcomes = asyncio.run(run())
    assert state.motion != "idle"  # read while the move ran
    assert all(isinstance(o, usm.MotionFailed) for o in outcomes), [str(o) for o in outcomes]


def test_a_long_move_waits_as_long_as_it_takes(daemon):
    axis = usm.Axis(daemon)
    arrived = axis.move(40, "deg", velocity=20, wait=True)
    assert abs(arrived.state.position_counts - round(40 * COUNTS_PER_DEG)) <= 1
    # Back to 0 at 2.5 deg/s takes 16 s: past a fixed 10 s, so the default
    # timeout is the planned duration (plus 10 s).
    planned = axis._planned_s(0, "deg", False, 2.5, None)
    assert 16 <= planned <= 17


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("setpriv"),
                    reason="needs root and setpriv to run as another user")
def test_another_users_instance_raises_permission_denied(daemon):
    script = (
        "import usm, sys\n"
        "try:\n"
        f"    usm.Axis({daemon!r})\n"
        "except usm.PermissionDenied as error:\n"
        "    print(error)\n"
        "    sys.exit(3)\n"
    )
    # Python's site-packages and this checkout must be readable by nobody.
    child = subprocess.run(
        ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups",
         sys.executable, "-c", script],
        capture_output=True, text=True, timeout=60, cwd="/",
    )
    if "ModuleNotFoundError" in child.stderr or "PermissionError" in child.stderr:
        pytest.skip(f"the package is not readable by another user here: {child.stderr[-200:]}")
    assert child.returncode == 3, child.stderr
    assert f"permission denied for instance '{daemon}' (owned by user 'root')" in child.stdout


def test_a_setting_given_up_on_is_not_applied_later(start_daemon):
    # The loop's stall fault off, so that a SIGSTOP leaves the axis enabled.
    stopped = start_daemon(config="[supervisor]\nmax_missed_periods = 0\n")
    axis = usm.Axis(stopped.instance)
    before = axis.get()
    assert before["controller"]["kp"] != 7
    os.kill(stopped.process.pid, signal.SIGSTOP)
    try:
        with pytest.raises(usm.UsmError, match="not responding"):
            axis.set(kp=7)
    finally:
        os.kill(stopped.process.pid, signal.SIGCONT)
    # Running again, the daemon finds the request this still-open client
    # gave up on, and says it did not carry it out.
    deadline = time.monotonic() + 5
    while "were not carried out (the last: set kp=7)" not in stopped.log.read_text():
        assert time.monotonic() < deadline, stopped.log.read_text()
        time.sleep(0.02)
    assert axis.get() == before
    assert axis.set(kp=7)["controller"]["kp"] == 7
