"""Drive generator tests (10 MHz test clock): the phase difference against
the command, frequency, glitch-free updates, dead time and complements, and
the drive going off on disable, on every fault and on watchdog expiry."""

import math
import random

import cocotb
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from drive_measure import SWEEP_PHASES, Recorder, phase_errors, sweep
from usm_tb import (
    CONTROL, CONTROL_DRIVE_ENABLE, CONTROL_FAULT_CLEAR, CONTROL_WATCHDOG_ENABLE,
    DRIVE_FREQUENCY_HZ, ENCODER_COUNT, INDEX_COUNT, INDEX_EVENTS, INPUTS, PHASE_COMMAND, STATUS, STATUS_DRIVE_ACTIVE, STATUS_DRIVE_FAULT,
    STATUS_WATCHDOG_TRIPPED, WATCHDOG_KICK, WATCHDOG_TIMEOUT_US, Tb, phase_to_register,
    report,
)


async def start_drive(tb, frequency=51_500, phase=45.0):
    await tb.write(DRIVE_FREQUENCY_HZ, frequency)
    await tb.write(PHASE_COMMAND, phase_to_register(phase))
    await tb.falling(80)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    await tb.falling(int(3 * tb.nco_period(frequency)))
    assert not tb.outputs_off()


@cocotb.test()
async def test_phase_difference_sweep(dut):
    """Phase difference measured on the outputs, -90..+90 deg in 10 deg steps
    plus odd and out-of-range commands, at 20, 51.5 and 100 kHz: every period
    within one clock of the command (the resolution)."""
    tb = Tb(dut)
    await tb.reset()
    results = await sweep(tb, [20_000, 51_500, 100_000], SWEEP_PHASES)
    report("phase_sweep", {str(f): r for f, r in results.items()})


@cocotb.test()
async def test_frequency(dut):
    """The outputs' period is the NCO's exact period (2^32 / INC clocks,
    within 1/N clock over N periods); the frequency is limited to
    [F_MIN_HZ, F_MAX_HZ] (0 and huge values included)."""
    tb = Tb(dut)
    await tb.reset()
    recorder = Recorder(tb, ("phase_a",))
    f_min, f_max = tb.p["F_MIN_HZ"], tb.p["F_MAX_HZ"]
    cases = [(51_500, 51_500), (20_000, 20_000), (123_457, 123_457), (f_max, f_max),
             (f_min, f_min), (0, f_min), (0xFFFF_FFFF, f_max), (f_max + 1, f_max)]
    worst_hz = 0.0
    for written, effective in cases:
        await tb.write(CONTROL, 0)
        await tb.write(DRIVE_FREQUENCY_HZ, written)
        await tb.falling(80)
        assert await tb.read(DRIVE_FREQUENCY_HZ) == written, "the register holds what was written"
        await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
        period = tb.nco_period(effective)
        periods = max(3, min(40, int(20_000 / period)))
        recorder.clear()
        await tb.falling(int((periods + 2.5) * period))
        # The first rise is the start (4 clocks after enable), not an NCO wrap.
        rises = recorder.rises("phase_a")[1:periods + 2]
        measured = (rises[-1] - rises[0]) / (len(rises) - 1)
        assert abs(measured - period) < 1.0 / (len(rises) - 1) + 1e-9, (written, measured, period)
        nco_hz = tb.clk_hz / period
        worst_hz = max(worst_hz, abs(nco_hz - effective))
    recorder.stop()
    await tb.write(CONTROL, 0)
    assert worst_hz <= tb.clk_hz / 2**32, worst_hz
    report("frequency_worst_error_hz_at_test_clock", worst_hz)


@cocotb.test()
async def test_frequency_change_at_period_boundary(dut):
    """A new DRIVE_FREQUENCY_HZ is loaded at A's period boundary (the
    accumulator wrap), phase-continuously: every low half of A is exactly at
    one of the frequencies, every period is one frequency's (the first at a
    new one shortened by less than one old increment, the accumulator's
    remainder), and no pulse is a runt."""
    tb = Tb(dut)
    await tb.reset()
    await start_drive(tb, 51_500, 30.0)
    recorder = Recorder(tb)
    rng = random.Random(3)
    frequencies = [51_500]
    for _ in range(12):
        frequency = rng.choice([20_000, 37_000, 51_500, 80_000, 100_000, 150_000])
        frequencies.append(frequency)
        await tb.write(DRIVE_FREQUENCY_HZ, frequency)
        await tb.falling(rng.randint(50, 600))
    await tb.falling(1200)
    recorder.stop()
    incs = {f: tb.nco_increment(f) for f in frequencies}
    dead = tb.p["DEAD_CLKS"]
    allowed_low = set()
    steady = set()
    for inc in incs.values():
        allowed_low |= {math.floor(2**31 / inc), math.ceil(2**31 / inc)}
        steady |= {math.floor(2**32 / inc), math.ceil(2**32 / inc)}
    lows = {round(w) - dead for level, w in recorder.pulses("phase_a") if level == 0}
    assert lows <= allowed_low, sorted(lows - allowed_low)
    rises = recorder.rises("phase_a")
    periods = [round(b - a) for a, b in zip(rises, rises[1:])]
    largest = max(incs.values())
    for p in periods:
        assert any(math.floor((2**32 - largest) / inc) <= p <= math.ceil(2**32 / inc) for inc in incs.values()), p
    transitions = [p for p in periods if p not in steady]
    assert len(transitions) <= len(frequencies), transitions
    check_no_runts(tb, recorder, min(tb.nco_period(f) for f in frequencies))
    await tb.write(CONTROL, 0)


def check_no_runts(tb, recorder, shortest_period):
    """No high or low pulse on any output shorter than a quarter of the
    shortest period, less the dead time and two clocks of quantisation."""
    bound = int(shortest_period / 4) - tb.p["DEAD_CLKS"] - 2
    shortest = {}
    for name in recorder.changes:
        widths = [w for level, w in recorder.pulses(name)]
        assert widths, name
        shortest[name] = min(widths)
        assert shortest[name] >= bound, f"{name}: a {shortest[name]}-clock pulse (bound {bound})"
    return shortest


@cocotb.test()
async def test_phase_updates_are_glitch_free(dut):
    """Random PHASE_COMMAND writes at random times, full-scale jumps
    (-90 <-> +90) included: no output pulse shorter than a quarter period, A
    undisturbed, and the last command in effect within 2 periods."""
    tb = Tb(dut)
    await tb.reset()
    frequency = 51_500
    period = tb.nco_period(frequency)
    await start_drive(tb, frequency, 0.0)
    recorder = Recorder(tb)
    rng = random.Random(5)
    command = 0.0
    for i in range(80):
        command = rng.choice([-90.0, 90.0, rng.uniform(-90, 90), rng.uniform(-120, 120), -command])
        await tb.write(PHASE_COMMAND, phase_to_register(command))
        await tb.falling(rng.randint(1, int(3 * period)))
    await tb.falling(int(2 * period) + 40)
    shortest = check_no_runts(tb, recorder, period)
    rises = recorder.rises("phase_a")
    periods = {round(b - a) for a, b in zip(rises, rises[1:])}
    assert periods <= {int(period), int(period) + 1}, periods
    recorder.clear()
    await tb.falling(int(5 * period))
    recorder.stop()
    errors = phase_errors(recorder, period, max(-90.0, min(90.0, command)))
    assert max(abs(e) for e in errors) < 1.0
    report("shortest_pulse_clocks_during_random_phase_updates", {
        "shortest": min(shortest.values()), "period_clocks": round(period, 3), "dead_clks": tb.p["DEAD_CLKS"],
    })
    await tb.write(CONTROL, 0)


@cocotb.test()
async def test_complements_and_dead_time(dut):
    """X and X_n are never high together; X_n rises exactly DEAD_CLKS clocks
    after X falls and vice versa; the drive starts cleanly on enable."""
    tb = Tb(dut)
    await tb.reset()
    dead = tb.p["DEAD_CLKS"]
    recorder = Recorder(tb)
    await start_drive(tb, 100_000, 60.0)
    await tb.falling(1000)
    await tb.write(CONTROL, 0)
    await tb.falling(10)
    recorder.stop()
    for name in ("phase_a", "phase_b"):
        positive = recorder.changes[name]
        negative = recorder.changes[name + "_n"]
        # Falls before rises at the same instant.
        events = sorted([(t, v, 0) for t, v in positive] + [(t, v, 1) for t, v in negative])
        level = [0, 0]
        gaps = []
        last_fall = [None, None]
        for t, value, which in events:
            level[which] = value
            assert not (level[0] and level[1]), f"{name} and {name}_n both high at {t}"
            if value == 0:
                last_fall[which] = t
            elif last_fall[1 - which] is not None:
                gaps.append(round(t - last_fall[1 - which]))
        # The first rise after enable has no partner fall; all others do.
        assert gaps and set(gaps) == {dead}, (name, sorted(set(gaps)))
        # The first pulse after enable is a high half period, less the dead
        # time and the 4-clock start.
        first = recorder.pulses(name)[0]
        assert first[0] == 1 and first[1] >= tb.nco_period(100_000) / 2 - dead - 5, first
    report("dead_time_clocks_at_test_clock", dead)


async def enable_latency(tb) -> int:
    """Edges from the CONTROL write that sets DRIVE_ENABLE (its BVALID edge)
    to the first output going high."""
    dut = tb.dut
    await tb.write(CONTROL, 0)
    await tb.write(DRIVE_FREQUENCY_HZ, 51_500)
    await tb.write(PHASE_COMMAND, phase_to_register(45.0))
    await tb.falling(80)
    seen = []

    async def watch():
        while True:
            await RisingEdge(dut.aclk)
            await ReadOnly()
            seen.append((tb.bit(dut.s_axi_bvalid), not tb.outputs_off()))

    watcher = cocotb.start_soon(watch())
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    await tb.falling(tb.p["DEAD_CLKS"] + 10)
    watcher.cancel()
    write_edge = next(i for i, (bvalid, _) in enumerate(seen) if bvalid)
    on_edge = next(i for i, (_, on) in enumerate(seen) if on)
    await tb.write(CONTROL, 0)
    return on_edge - write_edge


@cocotb.test()
async def test_enable_latency(dut):
    """The outputs start 4 clocks after DRIVE_ENABLE is written (DEAD_CLKS + 2
    when that is more), from a clean restart each time."""
    tb = Tb(dut)
    await tb.reset()
    latencies = {await enable_latency(tb) for _ in range(3)}
    expected = max(4, tb.p["DEAD_CLKS"] + 2)
    assert latencies == {expected}, latencies
    report("enable_to_first_output_edges", expected)


async def watch_off(tb, trigger, limit=400):
    """Edges from `trigger()` (which changes a pin at a falling edge) to all
    four outputs low; they must stay low while the fault is latched."""
    await FallingEdge(tb.dut.aclk)
    await trigger()
    edges = await tb.edges_until(tb.outputs_off, limit)
    for _ in range(50):
        await RisingEdge(tb.dut.aclk)
        await ReadOnly()
        assert tb.outputs_off() and tb.bit(tb.dut.drive_active) == 0
    await FallingEdge(tb.dut.aclk)
    return edges


@cocotb.test()
async def test_drive_off_on_disable(dut):
    """Clearing DRIVE_ENABLE: outputs low one clock after the write takes
    effect (the edge that raises BVALID)."""
    tb = Tb(dut)
    await tb.reset()
    latencies = set()
    for phase, wait in ((45.0, 31), (-30.0, 77), (90.0, 123)):
        await start_drive(tb, 51_500, phase)
        seen = []

        async def watch():
            while True:
                await RisingEdge(dut.aclk)
                await ReadOnly()
                seen.append((tb.bit(dut.s_axi_bvalid), tb.outputs_off()))

        watcher = cocotb.start_soon(watch())
        await tb.falling(wait)
        await tb.write(CONTROL, 0)
        await tb.falling(5)
        watcher.cancel()
        write_edge = next(i for i, (bvalid, _) in enumerate(seen) if bvalid)
        off_edge = next(i for i, (_, off) in enumerate(seen) if off)
        latencies.add(off_edge - write_edge)
        assert all(off for _, off in seen[off_edge:])
        assert await tb.read(STATUS) == 0
    assert latencies == {1}, latencies
    report("disable_to_outputs_off_edges", 1)


@cocotb.test()
async def test_drive_off_on_fault_pins(dut):
    """drive_fault_n and estop_n (active low): a pulse shorter than
    FAULT_FILTER_CLKS is ignored; a longer one latches DRIVE_FAULT and the
    outputs are low FAULT_FILTER_CLKS + 3 edges after the pin changes."""
    tb = Tb(dut)
    await tb.reset()
    n = tb.p["FAULT_FILTER_CLKS"]
    latencies = set()
    for pin in (dut.drive_fault_n, dut.estop_n):
        await start_drive(tb)
        if n > 1:
            pin.value = 0
            await tb.falling(n - 1)
            pin.value = 1
            await tb.falling(20)
            assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE, "a short pulse is filtered"

        async def assert_pin():
            pin.value = 0

        latencies.add(await watch_off(tb, assert_pin))
        pin.value = 1
        assert await tb.read(STATUS) == STATUS_DRIVE_FAULT
        await tb.falling(20)
        assert await tb.read(STATUS) == STATUS_DRIVE_FAULT, "latched"
        await tb.write(CONTROL, CONTROL_FAULT_CLEAR)
        assert await tb.read(STATUS) == 0
    assert latencies == {n + 3}, latencies
    report("fault_pin_to_outputs_off_edges", n + 3)
    await tb.write(CONTROL, 0)


class EdgeLog:
    """Per rising edge: the kick pulse, the watchdog tripped latch, outputs off."""

    def __init__(self, tb):
        self.tb = tb
        self.rows = []
        self.task = cocotb.start_soon(self._run())

    async def _run(self):
        core = self.tb.core
        while True:
            await RisingEdge(self.tb.dut.aclk)
            await ReadOnly()
            self.rows.append((self.tb.edge_index(), self.tb.bit(core.u_regs.kick),
                              self.tb.bit(core.u_regs.watchdog_enable),
                              self.tb.bit(core.watchdog_tripped), self.tb.outputs_off()))

    def stop(self):
        self.task.cancel()

    def last(self, column, value=1):
        return max(row[0] for row in self.rows if row[column] == value)

    def first(self, column, value=1, after=-1):
        return min(row[0] for row in self.rows if row[column] == value and row[0] > after)


@cocotb.test()
async def test_watchdog(dut):
    """While WATCHDOG_ENABLE is set, the core trips (WATCHDOG_TRIPPED, drive
    off) exactly WATCHDOG_TIMEOUT_US after the last kick that changed
    WATCHDOG_KICK, or after arming; a kick of the same value does not count;
    disarmed it never trips; FAULT_CLEAR without a kick trips again at once
    (the emulator's rule)."""
    tb = Tb(dut)
    await tb.reset()
    per_us = tb.clk_hz // 1_000_000
    timeout_us = 20
    await tb.write(WATCHDOG_TIMEOUT_US, timeout_us)
    await start_drive(tb)

    # Disarmed: no trip however long.
    await tb.falling(3 * timeout_us * per_us)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE

    # Armed and kicked in time (every 15 us): runs.
    log = EdgeLog(tb)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE)
    arm_edge = log.first(2)
    for kick in range(1, 8):
        await tb.falling(15 * per_us - 10)
        await tb.write(WATCHDOG_KICK, kick)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    assert arm_edge < log.first(1), "kicks after arming"

    # The same value again: not a kick; trips timeout after the last real kick.
    for _ in range(4):
        await tb.falling(6 * per_us)
        await tb.write(WATCHDOG_KICK, 7)
    await tb.falling(timeout_us * per_us)
    kick_edge = log.last(1)  # the edge that performs the write (BVALID rises)
    trip_edge = log.first(3)
    off_edge = log.first(4, True, after=kick_edge)
    assert trip_edge - kick_edge == timeout_us * per_us + 4, (kick_edge, trip_edge)
    assert off_edge == trip_edge, "outputs low on the edge that latches the trip"
    assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
    report("watchdog_kick_write_to_trip_edges", "WATCHDOG_TIMEOUT_US * CLK_HZ/1e6 + 4 (from the write's BVALID edge)")

    # FAULT_CLEAR without a kick: still expired, latches again at once.
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE | CONTROL_FAULT_CLEAR)
    assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
    # A kick and a clear: running again; then trips timeout after that kick.
    await tb.write(WATCHDOG_KICK, 8)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE | CONTROL_FAULT_CLEAR)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    await tb.falling(timeout_us * per_us + 20)
    assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
    log.stop()

    # Arming starts a fresh period: trips timeout after the CONTROL write.
    await tb.write(CONTROL, CONTROL_FAULT_CLEAR)
    log = EdgeLog(tb)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE)
    await tb.falling(timeout_us * per_us + 20)
    arm_edge = log.first(2)
    trip_edge = log.first(3)
    assert trip_edge - arm_edge == timeout_us * per_us + 3, (arm_edge, trip_edge)
    assert log.first(4, True, after=arm_edge + 5) == trip_edge
    log.stop()

    # Disarming before expiry: no trip; the timer is held.
    await tb.write(CONTROL, CONTROL_FAULT_CLEAR)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE)
    await tb.falling(timeout_us * per_us // 2)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    await tb.falling(3 * timeout_us * per_us)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    # A longer timeout written while armed takes effect at once.
    await tb.write(WATCHDOG_TIMEOUT_US, 10 * timeout_us)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE)
    await tb.falling(3 * timeout_us * per_us)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    await tb.write(WATCHDOG_TIMEOUT_US, timeout_us)
    await tb.falling(5)
    assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
    await tb.write(CONTROL, CONTROL_FAULT_CLEAR)
    await tb.write(WATCHDOG_TIMEOUT_US, 10_000)


class Backend:
    """The register accesses of usmd's MmapBackend (daemon/src/backend/fpga/
    mod.rs): open, a tick (read; write), drop."""

    def __init__(self, tb, timeout_us, frequency=51_500):
        self.tb = tb
        self.timeout_us = timeout_us
        self.frequency = frequency
        self.kick = 0
        self.control = 0

    async def open(self):
        tb = self.tb
        await tb.write(PHASE_COMMAND, 0)
        await tb.write(DRIVE_FREQUENCY_HZ, self.frequency)
        await tb.write(WATCHDOG_TIMEOUT_US, self.timeout_us)
        await tb.write(CONTROL, CONTROL_FAULT_CLEAR)
        await tb.read(INDEX_EVENTS)

    async def tick(self, enabled, phase):
        tb = self.tb
        status = await tb.read(STATUS)
        for offset in (ENCODER_COUNT, INDEX_EVENTS, INDEX_COUNT, INPUTS):
            await tb.read(offset)
        await tb.write(PHASE_COMMAND, phase_to_register(phase if enabled else 0.0))
        self.kick = (self.kick + 1) & 0xFFFF_FFFF
        await tb.write(WATCHDOG_KICK, self.kick)
        control = CONTROL_WATCHDOG_ENABLE | (CONTROL_DRIVE_ENABLE if enabled else 0)
        if control != self.control:
            await tb.write(CONTROL, control)
            self.control = control
        return status

    async def drop(self):
        await self.tb.write(PHASE_COMMAND, 0)
        await self.tb.write(CONTROL, 0)


@cocotb.test()
async def test_usmd_backend_sequence(dut):
    """usmd's own sequence: open (CONTROL = FAULT_CLEAR clears a trip a
    crashed run left), ticks arm and kick the watchdog, a stalled loop trips
    it within the timeout, a restarted usmd (kick counter from 1 again)
    clears it and drives, drop leaves the drive off and the watchdog
    disarmed."""
    tb = Tb(dut)
    await tb.reset()
    per_us = tb.clk_hz // 1_000_000
    timeout_us = 60
    tick_clocks = 20 * per_us
    for run in range(2):
        backend = Backend(tb, timeout_us)
        await backend.open()
        assert await tb.read(STATUS) == 0, f"run {run}: open clears stale faults"
        assert await tb.read(CONTROL) == 0
        for i in range(12):
            status = await backend.tick(i >= 2, 30.0)
            assert status & ~STATUS_DRIVE_ACTIVE == 0, f"run {run}, tick {i}: {status:#x}"
            await tb.falling(tick_clocks)
        assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
        assert not tb.outputs_off()
        # The loop stalls (SIGSTOP, a crash): no more ticks.
        await tb.falling((timeout_us + 5) * per_us)
        assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
        assert tb.outputs_off()
    # The last run stops properly.
    backend = Backend(tb, timeout_us)
    await backend.open()
    for i in range(4):
        await backend.tick(True, -45.0)
        await tb.falling(tick_clocks)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    await backend.drop()
    await tb.falling(3 * timeout_us * per_us)
    assert await tb.read(STATUS) == 0, "dropped: drive off, watchdog disarmed, nothing tripped"
    assert await tb.read(CONTROL) == 0
    assert tb.outputs_off()
