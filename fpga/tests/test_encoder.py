"""Quadrature decoder tests: x4 counting at the filter's maximum rate both
ways, reversals, glitches, the 32-bit wrap, illegal transitions, the index
latch, and the latencies."""

import random

import cocotb
from cocotb.triggers import FallingEdge, ReadOnly, RisingEdge

from usm_tb import (
    CONTROL, CONTROL_DRIVE_ENABLE, CONTROL_FAULT_CLEAR, ENCODER_COUNT, INDEX_COUNT,
    INDEX_EVENTS, MASK32, PHASE_COMMAND, STATUS, STATUS_DRIVE_ACTIVE, STATUS_ENCODER_FAULT,
    Encoder, Tb, phase_to_register, report,
)


def max_rate_spacing(tb) -> int:
    """Clocks between x4 edges at the fastest rate the filter passes: each
    line then holds a level for 2 * spacing >= ENC_FILTER_CLKS clocks."""
    return max(1, -(-tb.p["ENC_FILTER_CLKS"] // 2))


async def settle(tb):
    await tb.falling(tb.p["ENC_FILTER_CLKS"] + 6)


@cocotb.test()
async def test_counts_at_max_rate_both_ways(dut):
    """x4 counting at the maximum edge rate, up, down and with reversals."""
    tb = Tb(dut)
    await tb.reset()
    encoder = Encoder(tb)
    spacing = max_rate_spacing(tb)
    await FallingEdge(dut.aclk)
    await encoder.move(1000, spacing)
    await settle(tb)
    assert await tb.read(ENCODER_COUNT) == 1000
    await encoder.move(-1500, spacing)
    await settle(tb)
    assert await tb.read(ENCODER_COUNT) == (-500) & MASK32
    # Random walk with reversals at every possible point, at full rate.
    rng = random.Random(7)
    for _ in range(300):
        await encoder.move(rng.choice([-1, 1]) * rng.randint(1, 6), spacing)
    await settle(tb)
    assert await tb.read(ENCODER_COUNT) == encoder.count
    assert await tb.read(STATUS) == 0, "no encoder fault at the maximum rate"
    edges_per_s = tb.clk_hz / spacing
    report("quadrature_max_rate_edges_per_s_at_test_clock", edges_per_s)
    tb.log.info("max rate: one edge per %d clocks = %.3g edges/s", spacing, edges_per_s)


@cocotb.test()
async def test_glitches(dut):
    """A pulse shorter than ENC_FILTER_CLKS on A or B is ignored; one of
    ENC_FILTER_CLKS clocks or more counts (one edge, then one back)."""
    tb = Tb(dut)
    await tb.reset()
    n = tb.p["ENC_FILTER_CLKS"]
    encoder = Encoder(tb)
    await encoder.move(3, n + 2)
    await settle(tb)
    base = tb.count()
    assert base == 3
    seen = []

    async def watch():
        while True:
            await RisingEdge(dut.aclk)
            await ReadOnly()
            seen.append(tb.count())

    watcher = cocotb.start_soon(watch())
    for line in (dut.enc_a, dut.enc_b):
        for width in range(1, n):
            seen.clear()
            line.value = 1 - tb.bit(line)
            await tb.falling(width)
            line.value = 1 - tb.bit(line)
            await tb.falling(n + 6)
            assert set(seen) == {base}, f"a {width}-clock glitch moved the count: {set(seen)}"
        # The filter length and longer: a real edge and back.
        for width in (n, n + 3):
            seen.clear()
            line.value = 1 - tb.bit(line)
            await tb.falling(width)
            line.value = 1 - tb.bit(line)
            await tb.falling(n + 6)
            assert len(set(seen)) == 2 and seen[-1] == base, f"a {width}-clock pulse: {sorted(set(seen))}"
    watcher.cancel()
    assert await tb.read(STATUS) == 0
    assert await tb.read(ENCODER_COUNT) == base
    report("encoder_filter_clks", n)


@cocotb.test()
async def test_wrap_at_2_32(dut):
    """The count wraps modulo 2^32 both ways. (2^32 edges are too many to
    simulate: the count register is preset near the wrap, a simulator
    deposit, then moved across it by the decoder.)"""
    tb = Tb(dut)
    await tb.reset()
    spacing = max_rate_spacing(tb)
    await FallingEdge(dut.aclk)
    tb.core.u_quad.count.value = MASK32 - 5
    await tb.falling(2)
    encoder = Encoder(tb, MASK32 - 5)
    await encoder.move(12, spacing)
    await settle(tb)
    assert await tb.read(ENCODER_COUNT) == 6
    await encoder.move(-20, spacing)
    await settle(tb)
    assert await tb.read(ENCODER_COUNT) == MASK32 - 13
    assert await tb.read(STATUS) == 0


@cocotb.test()
async def test_illegal_transition_latches_encoder_fault(dut):
    """Both lines changing at once: ENCODER_FAULT latches, the count does not
    move, the drive goes off; FAULT_CLEAR clears it."""
    tb = Tb(dut)
    await tb.reset()
    n = tb.p["ENC_FILTER_CLKS"]
    encoder = Encoder(tb)
    await encoder.move(5, n + 1)
    await tb.write(PHASE_COMMAND, phase_to_register(45))
    await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
    await tb.falling(300)
    assert not tb.outputs_off()
    latencies = set()
    for start in range(4):
        # From each state, jump to the opposite one (both lines change).
        await FallingEdge(dut.aclk)
        encoder.state = (encoder.state + 2) % 4
        encoder._apply()
        latency = await tb.edges_until(tb.outputs_off, 100)
        assert tb.bit(tb.core.encoder_fault) == 1
        latencies.add(latency)
        await settle(tb)
        assert await tb.read(STATUS) == STATUS_ENCODER_FAULT
        assert await tb.read(ENCODER_COUNT) == 5, "an illegal transition does not count"
        await tb.falling(50)
        assert tb.outputs_off()
        await tb.write(CONTROL, CONTROL_DRIVE_ENABLE | CONTROL_FAULT_CLEAR)
        assert await tb.read(STATUS) == STATUS_DRIVE_ACTIVE
        await encoder.move(1, n + 1)
        await encoder.move(-1, n + 1)
        await tb.falling(10)
    expected = n + 3
    assert latencies == {expected}, latencies
    report("encoder_fault_to_outputs_off_edges", expected)
    await tb.write(CONTROL, 0)


@cocotb.test()
async def test_count_latency(dut):
    """Edges from an encoder pin change to ENCODER_COUNT moving."""
    tb = Tb(dut)
    await tb.reset()
    encoder = Encoder(tb)
    await FallingEdge(dut.aclk)
    latencies = set()
    for direction in [1, 1, -1, -1, -1, 1]:
        target = (tb.count() + direction) & MASK32
        encoder.state = (encoder.state + direction) % 4
        encoder._apply()
        latencies.add(await tb.edges_until(lambda: tb.count() == target, 100))
        await tb.falling(5)
    expected = tb.p["ENC_FILTER_CLKS"] + 4
    assert latencies == {expected}, latencies
    report("encoder_pin_to_count_edges", expected)


@cocotb.test()
async def test_index_latch(dut):
    """At an index pulse INDEX_COUNT latches ENCODER_COUNT, then (one clock
    later) INDEX_EVENTS increments; short pulses are ignored; both
    directions; a quadrature edge in the same clock is included; INDEX_EVENTS
    wraps."""
    tb = Tb(dut)
    await tb.reset()
    n = tb.p["ENC_FILTER_CLKS"]
    quad = tb.core.u_quad
    encoder = Encoder(tb)
    spacing = max_rate_spacing(tb)
    changes = []

    async def watch():
        last = (0, 0)
        while True:
            await RisingEdge(dut.aclk)
            await ReadOnly()
            now = (tb.word(quad.index_count), tb.word(quad.index_events))
            if now != last:
                changes.append((tb.edge_index(), now))
                last = now

    watcher = cocotb.start_soon(watch())

    async def pulse(width):
        dut.enc_z.value = 1
        await tb.falling(width)
        dut.enc_z.value = 0
        await tb.falling(n + 6)

    await FallingEdge(dut.aclk)
    await encoder.move(137, spacing)
    await settle(tb)
    # A pulse one clock shorter than the filter: nothing.
    await pulse(n - 1)
    assert await tb.read(INDEX_EVENTS) == 0 and changes == []
    # A real one: latency, then order (COUNT first, EVENTS the next clock).
    dut.enc_z.value = 1
    latency = await tb.edges_until(lambda: tb.word(quad.index_count) != 0, 100)
    dut.enc_z.value = 0
    await tb.falling(n + 6)
    assert latency == n + 4, latency
    assert await tb.read(INDEX_COUNT) == 137
    assert await tb.read(INDEX_EVENTS) == 1
    assert [c[1] for c in changes] == [(137, 0), (137, 1)], changes
    assert changes[1][0] == changes[0][0] + 1, "INDEX_EVENTS one clock after INDEX_COUNT"
    report("index_pin_to_index_count_edges", n + 4)
    # Moving down, an index pulse at 100, with the encoder moving during the pulse.
    await encoder.move(-37, spacing)
    dut.enc_z.value = 1
    await tb.falling(1)
    await encoder.move(-3, spacing)
    dut.enc_z.value = 0
    await encoder.move(-50, spacing)
    await settle(tb)
    assert await tb.read(INDEX_COUNT) == 100
    assert await tb.read(INDEX_EVENTS) == 2
    assert await tb.read(ENCODER_COUNT) == 47
    # Z rising in the same clock as a quadrature edge: the edge is included.
    await FallingEdge(dut.aclk)
    dut.enc_z.value = 1
    await encoder.step(1, n + 4)
    dut.enc_z.value = 0
    await settle(tb)
    assert await tb.read(INDEX_COUNT) == 48
    # INDEX_EVENTS wraps at 2^32 (preset by a simulator deposit).
    await FallingEdge(dut.aclk)
    quad.index_events.value = MASK32
    await tb.falling(2)
    await pulse(n)
    assert await tb.read(INDEX_EVENTS) == 0
    assert await tb.read(INDEX_COUNT) == 48
    watcher.cancel()
    assert await tb.read(STATUS) == 0
