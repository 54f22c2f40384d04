"""Tests of the core with its default parameters (CLK_HZ = 100 MHz, the
filters and watchdog as synthesised): reset values, the phase sweep at
100 MHz, the watchdog to the clock, the latencies."""

import cocotb
from cocotb.triggers import FallingEdge

from drive_measure import sweep
from test_drive import EdgeLog, enable_latency, start_drive, watch_off
from usm_tb import (
    CONTROL, CONTROL_DRIVE_ENABLE, CONTROL_FAULT_CLEAR, CONTROL_WATCHDOG_ENABLE,
    ENCODER_COUNT, INPUTS, INPUTS_HOME, REGISTERS, STATUS, STATUS_DRIVE_FAULT,
    STATUS_WATCHDOG_TRIPPED, WATCHDOG_KICK, WATCHDOG_TIMEOUT_US, Encoder, Tb, report,
)


@cocotb.test()
async def test_reset_values_default_build(dut):
    tb = Tb(dut)
    await tb.reset()
    for name, offset, _, reset in REGISTERS:
        assert await tb.read(offset) == reset, name
    assert await tb.read(0x030) == 0


@cocotb.test()
async def test_phase_difference_sweep_100mhz(dut):
    """As the fast build's sweep, at the real clock: at 51.5 kHz -90..+90 deg
    in 15 deg steps and odd commands, at 20 and 100 kHz in 30 deg steps."""
    tb = Tb(dut)
    await tb.reset()
    coarse = [float(p) for p in range(-90, 91, 30)] + [0.5, -33.3333]
    phases = {
        51_500: [float(p) for p in range(-90, 91, 15)] + [0.5, -33.3333, 89.999, 1 / 65536],
        20_000: coarse,
        100_000: coarse,
    }
    results = await sweep(tb, [51_500, 20_000, 100_000], phases, periods=3, settle_periods=2.0)
    report("phase_sweep", {str(f): r for f, r in results.items()})


@cocotb.test()
async def test_watchdog_100mhz(dut):
    """Trip exactly WATCHDOG_TIMEOUT_US * 100 + 4 clocks after the last kick write."""
    tb = Tb(dut)
    await tb.reset()
    timeout_us = 20
    await tb.write(WATCHDOG_TIMEOUT_US, timeout_us)
    await start_drive(tb)
    log = EdgeLog(tb)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_WATCHDOG_ENABLE)
    for kick in range(1, 5):
        await tb.falling(1500)
        await tb.write(WATCHDOG_KICK, kick)
    assert await tb.read(STATUS) & STATUS_WATCHDOG_TRIPPED == 0
    await tb.falling(timeout_us * 100 + 50)
    kick_edge = log.last(1)
    trip_edge = log.first(3)
    log.stop()
    assert trip_edge - kick_edge == timeout_us * 100 + 4, (kick_edge, trip_edge)
    assert await tb.read(STATUS) == STATUS_WATCHDOG_TRIPPED
    report("watchdog_trip_after_kick_write_edges", {"timeout_us": timeout_us, "edges": trip_edge - kick_edge})
    await tb.write(CONTROL, CONTROL_FAULT_CLEAR)


@cocotb.test()
async def test_latencies_default_build(dut):
    """Pin to effect, in clock edges, with the default filters."""
    tb = Tb(dut)
    await tb.reset()
    p = tb.p
    encoder = Encoder(tb)
    await FallingEdge(dut.aclk)
    encoder.state = 1
    encoder._apply()
    count_edges = await tb.edges_until(lambda: tb.count() == 1, 100)
    assert count_edges == p["ENC_FILTER_CLKS"] + 4
    # Max rate: one edge per ceil(ENC_FILTER_CLKS / 2) clocks.
    spacing = -(-p["ENC_FILTER_CLKS"] // 2)
    encoder.sync_to(1)
    await encoder.move(999, spacing)
    await encoder.move(-400, spacing)
    await tb.falling(20)
    assert await tb.read(ENCODER_COUNT) == 600
    assert await tb.read(STATUS) == 0
    dut.home_sw.value = 1
    inputs_edges = await tb.edges_until(lambda: tb.word(tb.core.u_regs.inputs) == INPUTS_HOME, 100)
    assert inputs_edges == p["SWITCH_DEBOUNCE_CLKS"] + 2
    assert await tb.read(INPUTS) == INPUTS_HOME
    enable_edges = await enable_latency(tb)
    assert enable_edges == max(4, p["DEAD_CLKS"] + 2)
    await start_drive(tb)

    async def fault():
        dut.drive_fault_n.value = 0

    fault_edges = await watch_off(tb, fault)
    assert fault_edges == p["FAULT_FILTER_CLKS"] + 3
    assert await tb.read(STATUS) == STATUS_DRIVE_FAULT
    report("latencies_edges", {
        "encoder_pin_to_count": count_edges,
        "switch_pin_to_inputs": inputs_edges,
        "fault_pin_to_outputs_off": fault_edges,
        "enable_to_first_output": enable_edges,
        "max_rate_edges_per_s": tb.clk_hz / spacing,
    })
