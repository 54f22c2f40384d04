"""Register map tests: reset values, read/write, RO and reserved space,
access rules, CONTROL / STATUS semantics, the INPUTS switches."""

import random

import cocotb
from cocotbext.axi import AxiResp

from usm_tb import (
    CONTROL, CONTROL_DRIVE_ENABLE, CONTROL_FAULT_CLEAR, CONTROL_WATCHDOG_ENABLE,
    DRIVE_FREQUENCY_HZ, INPUTS, INPUTS_HOME, INPUTS_LIMIT_NEGATIVE, INPUTS_LIMIT_POSITIVE,
    MASK32, PHASE_COMMAND, REGISTERS, STATUS, STATUS_DRIVE_ACTIVE, STATUS_DRIVE_FAULT,
    WATCHDOG_KICK, WATCHDOG_TIMEOUT_US, Tb, report,
)

RW = [(name, offset) for name, offset, access, _ in REGISTERS if access == "RW" and name != "CONTROL"]
RESERVED_SAMPLE = [0x030, 0x034, 0x03C, 0x040, 0x100, 0x7FC, 0x800, 0xFF8, 0xFFC]


async def snapshot(tb):
    return {name: await tb.read(offset) for name, offset, _, _ in REGISTERS}


@cocotb.test()
async def test_reset_values(dut):
    """Every register reads its documented reset value; reserved space reads 0."""
    tb = Tb(dut)
    await tb.reset()
    for name, offset, _, reset in REGISTERS:
        value = await tb.read(offset)
        assert value == reset, f"{name} @ {offset:#05x}: {value:#010x}, expected {reset:#010x}"
    for offset in RESERVED_SAMPLE:
        assert await tb.read(offset) == 0, f"reserved {offset:#05x}"
    # Writes do not survive a reset either.
    for name, offset in RW:
        await tb.write(offset, 0x1234_5678)
    await tb.write(CONTROL, CONTROL_WATCHDOG_ENABLE)
    await tb.reset()
    assert await snapshot(tb) == {name: reset for name, _, _, reset in REGISTERS}


@cocotb.test()
async def test_rw_registers_read_back(dut):
    """PHASE_COMMAND, DRIVE_FREQUENCY_HZ, WATCHDOG_TIMEOUT_US, WATCHDOG_KICK
    hold any 32-bit value; CONTROL holds bits 0-1 only."""
    tb = Tb(dut)
    await tb.reset()
    rng = random.Random(1)
    patterns = [0, MASK32, 0xA5A5_A5A5, 0x5A5A_5A5A, 0x8000_0000, 1] + [rng.getrandbits(32) for _ in range(4)]
    for name, offset in RW:
        for value in patterns:
            await tb.write(offset, value)
            got = await tb.read(offset)
            assert got == value, f"{name}: wrote {value:#010x}, read {got:#010x}"
    # Each register is its own: the last pattern everywhere, then distinct values.
    for index, (name, offset) in enumerate(RW):
        await tb.write(offset, 0x1111_1111 * (index + 1))
    for index, (name, offset) in enumerate(RW):
        assert await tb.read(offset) == 0x1111_1111 * (index + 1), name
    # CONTROL: DRIVE_ENABLE and WATCHDOG_ENABLE are stored, FAULT_CLEAR and the
    # undefined bits read 0.
    for value, expected in [(0, 0), (1, 1), (2, 2), (3, 3), (4, 0), (7, 3), (MASK32, 3), (0xFFFF_FFF8, 0)]:
        await tb.write(CONTROL, value)
        assert await tb.read(CONTROL) == expected, f"CONTROL {value:#x}"
    await tb.write(CONTROL, 0)


@cocotb.test()
async def test_ro_and_reserved_ignore_writes(dut):
    """Writes to ID, VERSION, STATUS, ENCODER_COUNT, INDEX_*, INPUTS and the
    reserved space change nothing (and are answered OKAY)."""
    tb = Tb(dut)
    await tb.reset()
    before = await snapshot(tb)
    for name, offset, access, _ in REGISTERS:
        if access == "RO":
            for value in (MASK32, 0, 0x5555_AAAA):
                await tb.write(offset, value)
    for offset in RESERVED_SAMPLE:
        await tb.write(offset, MASK32)
    assert await snapshot(tb) == before
    for offset in RESERVED_SAMPLE:
        assert await tb.read(offset) == 0


@cocotb.test()
async def test_partial_writes_are_refused(dut):
    """Only aligned 32-bit stores: a byte or half-word write is ignored and
    answered SLVERR (docs/fpga-core.md)."""
    tb = Tb(dut)
    await tb.reset()
    await tb.write(PHASE_COMMAND, 0x0102_0304)
    for address, data in [(PHASE_COMMAND, b"\xff"), (PHASE_COMMAND + 1, b"\xff"),
                          (PHASE_COMMAND + 2, b"\xff\xff"), (CONTROL, b"\x01")]:
        assert await tb.write_raw(address, data) == AxiResp.SLVERR
    assert await tb.read(PHASE_COMMAND) == 0x0102_0304
    assert await tb.read(CONTROL) == 0
    assert await tb.read(STATUS) == 0


@cocotb.test()
async def test_control_and_status(dut):
    """DRIVE_ACTIVE = DRIVE_ENABLE and no latched fault; FAULT_CLEAR clears
    the latches (a fault still present latches again at once)."""
    tb = Tb(dut)
    await tb.reset()
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    assert tb.bit(dut.drive_active) == 1
    await tb.write(CONTROL, 0)
    assert await tb.read(STATUS) == 0
    assert tb.bit(dut.drive_active) == 0
    # A drive fault: latched, drive not active although enabled.
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    dut.drive_fault_n.value = 0
    await tb.falling(20)
    dut.drive_fault_n.value = 1
    await tb.falling(20)
    assert await tb.read(STATUS) == STATUS_DRIVE_FAULT
    assert await tb.read(CONTROL) == CONTROL_DRIVE_ENABLE
    # Clearing with the pin still asserted latches again.
    dut.estop_n.value = 0
    await tb.falling(20)
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_FAULT_CLEAR)
    assert await tb.read(STATUS) == STATUS_DRIVE_FAULT
    dut.estop_n.value = 1
    await tb.falling(20)
    assert await tb.read(STATUS) == STATUS_DRIVE_FAULT, "latched until FAULT_CLEAR"
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_FAULT_CLEAR)
    assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
    assert await tb.read(CONTROL) == CONTROL_DRIVE_ENABLE, "FAULT_CLEAR reads 0"
    await tb.write(CONTROL, 0)


@cocotb.test()
async def test_inputs_switches(dut):
    """INPUTS shows the limit and home switches (1 = pressed) after the
    synchroniser and the SWITCH_DEBOUNCE_CLKS debounce; shorter bounces are
    not seen."""
    tb = Tb(dut)
    await tb.reset()
    debounce = tb.p["SWITCH_DEBOUNCE_CLKS"]
    pins = [(dut.limit_neg, INPUTS_LIMIT_NEGATIVE), (dut.limit_pos, INPUTS_LIMIT_POSITIVE), (dut.home_sw, INPUTS_HOME)]
    switches = tb.core.u_regs.inputs
    latencies = set()
    expected = 0
    for pin, bit in pins + pins:
        expected ^= bit
        # A bounce one clock shorter than the debounce: not seen.
        if debounce > 1:
            pin.value = 1 - tb.bit(pin)
            await tb.falling(debounce - 1)
            pin.value = 1 - tb.bit(pin)
            await tb.falling(debounce + 4)
            assert tb.word(switches) == expected ^ bit
        pin.value = 1 - tb.bit(pin)
        latencies.add(await tb.edges_until(lambda: tb.word(switches) == expected, 100))
        assert await tb.read(INPUTS) == expected
    assert await tb.read(INPUTS) == 0
    assert latencies == {debounce + 2}, latencies
    report("inputs_latency_edges", debounce + 2)
    # All three at once, and nothing else in the register.
    for pin, _ in pins:
        pin.value = 1
    await tb.falling(debounce + 4)
    assert await tb.read(INPUTS) == 0b111
    for pin, _ in pins:
        pin.value = 0
    await tb.falling(debounce + 4)
    assert await tb.read(INPUTS) == 0
