"""Randomised register traffic (seeded): reads and writes of every register,
RO and reserved ones included, partial writes, while the encoder moves at
random speeds with reversals. The count is never upset, RW registers hold
what was written, and every ENCODER_COUNT read is a count the encoder had."""

import random

import cocotb
from cocotb.triggers import FallingEdge

from usm_tb import (
    CONTROL, ENCODER_COUNT, ID, ID_VALUE, INDEX_COUNT, INDEX_EVENTS, INPUTS, MASK32,
    PHASE_COMMAND, DRIVE_FREQUENCY_HZ, REGISTERS, STATUS, STATUS_ENCODER_FAULT, VERSION,
    VERSION_VALUE, WATCHDOG_KICK, WATCHDOG_TIMEOUT_US, Encoder, Tb, report,
)
from cocotbext.axi import AxiResp

RESERVED = [0x030, 0x034, 0x038, 0x03C, 0x040, 0x080, 0x100, 0x400, 0x800, 0xFF0, 0xFFC]


@cocotb.test()
async def test_random_register_traffic(dut):
    tb = Tb(dut)
    await tb.reset()
    seed = 16
    rng = random.Random(seed)
    n = tb.p["ENC_FILTER_CLKS"]
    encoder = Encoder(tb)
    model = {offset: reset for _, offset, access, reset in REGISTERS if access == "RW"}
    model[CONTROL] = 0
    moving = True

    async def walk():
        await FallingEdge(dut.aclk)
        while moving:
            steps = rng.choice([-1, 1]) * rng.randint(1, 40)
            spacing = rng.choice([max(1, -(-n // 2)), n, n + 3, 2 * n + 1, 17])
            await encoder.move(steps, spacing)
            if rng.random() < 0.1:
                await tb.falling(rng.randint(1, 60))

    walker = cocotb.start_soon(walk())
    reads = writes = count_reads = 0
    latency = n + 6
    for _ in range(1500):
        op = rng.random()
        if op < 0.45:
            offset = rng.choice([offset for _, offset, _, _ in REGISTERS] + RESERVED)
            value = rng.choice([0, MASK32, rng.getrandbits(32), rng.getrandbits(8)])
            if offset == CONTROL:
                # Keep the drive and watchdog off: their own tests cover them,
                # and a random timeout would trip the watchdog.
                value &= ~0x3
            await tb.write(offset, value)
            writes += 1
            if offset in model:
                model[offset] = value & 0x3 if offset == CONTROL else value
        elif op < 0.5:
            offset = rng.choice(list(model))
            byte = rng.randrange(4)
            assert await tb.write_raw(offset + byte, bytes([rng.getrandbits(8)])) == AxiResp.SLVERR
        else:
            offset = rng.choice([offset for _, offset, _, _ in REGISTERS] + RESERVED + [ENCODER_COUNT] * 12)
            started = tb.now()
            value = await tb.read(offset)
            reads += 1
            if offset in model:
                assert value == model[offset], f"{offset:#05x}: {value:#010x} != {model[offset]:#010x}"
            elif offset == ENCODER_COUNT:
                count_reads += 1
                # A count the encoder had between (read start - pipeline) and now.
                window = [c for t, c in encoder.history if started - latency <= t <= tb.now()]
                before = [c for t, c in encoder.history if t < started - latency]
                window += before[-1:] or [0]
                assert value in window, f"ENCODER_COUNT read {value}, the encoder had {window}"
            elif offset == ID:
                assert value == ID_VALUE
            elif offset == VERSION:
                assert value == VERSION_VALUE
            elif offset == STATUS:
                assert value & STATUS_ENCODER_FAULT == 0 and value & ~0xF == 0
            elif offset in (INDEX_COUNT, INDEX_EVENTS, INPUTS) or offset in RESERVED:
                assert value == 0, f"{offset:#05x}: {value:#x}"
        if rng.random() < 0.2:
            await tb.falling(rng.randint(1, 30))
    moving = False
    await walker
    await tb.falling(n + 6)
    final = await tb.read(ENCODER_COUNT)
    assert final == encoder.count, f"count {final}, expected {encoder.count}"
    assert await tb.read(STATUS) & STATUS_ENCODER_FAULT == 0
    tb.log.info("%d writes, %d reads (%d of ENCODER_COUNT), %d encoder edges, final count %d",
                writes, reads, count_reads, len(encoder.history), final)
    report("random_traffic", {"seed": seed, "writes": writes, "reads": reads,
                              "encoder_edges": len(encoder.history)})
