"""Shared helpers for the usm_core cocotb suite: the register map, a bus
model (cocotbext-axi AxiLiteMaster), an encoder driver, clock counting and
the report file the runner summarises.

Clock numbering: the wrapper (tb_usm_core.v) starts aclk low, so rising edge
n (n = 0, 1, ...) is at (n + 1/2) clock periods. Stimulus is applied on
falling edges; "edges after a pin change" counts the rising edges from the
change, the first being the one that samples it.
"""

import json
import logging
import os
from pathlib import Path

from cocotb.triggers import ClockCycles, FallingEdge, ReadOnly, RisingEdge
from cocotb.utils import get_sim_time
from cocotbext.axi import AxiLiteBus, AxiLiteMaster, AxiResp

# ---- the register map, docs/fpga-registers.md (1.1) ----------------------
ID = 0x000
VERSION = 0x004
CONTROL = 0x008
STATUS = 0x00C
ENCODER_COUNT = 0x010
PHASE_COMMAND = 0x014
DRIVE_FREQUENCY_HZ = 0x018
WATCHDOG_TIMEOUT_US = 0x01C
WATCHDOG_KICK = 0x020
INDEX_COUNT = 0x024
INDEX_EVENTS = 0x028
INPUTS = 0x02C

ID_VALUE = int.from_bytes(b"USM1", "little")  # 0x314D5355
VERSION_VALUE = 0x0001_0001

# name, offset, access, reset
REGISTERS = [
    ("ID", ID, "RO", ID_VALUE),
    ("VERSION", VERSION, "RO", VERSION_VALUE),
    ("CONTROL", CONTROL, "RW", 0),
    ("STATUS", STATUS, "RO", 0),
    ("ENCODER_COUNT", ENCODER_COUNT, "RO", 0),
    ("PHASE_COMMAND", PHASE_COMMAND, "RW", 0),
    ("DRIVE_FREQUENCY_HZ", DRIVE_FREQUENCY_HZ, "RW", 51_500),
    ("WATCHDOG_TIMEOUT_US", WATCHDOG_TIMEOUT_US, "RW", 10_000),
    ("WATCHDOG_KICK", WATCHDOG_KICK, "RW", 0),
    ("INDEX_COUNT", INDEX_COUNT, "RO", 0),
    ("INDEX_EVENTS", INDEX_EVENTS, "RO", 0),
    ("INPUTS", INPUTS, "RO", 0),
]

CONTROL_DRIVE_ENABLE = 1 << 0
CONTROL_WATCHDOG_ENABLE = 1 << 1
CONTROL_FAULT_CLEAR = 1 << 2

STATUS_DRIVE_ACTIVE = 1 << 0
STATUS_ENCODER_FAULT = 1 << 1
STATUS_WATCHDOG_TRIPPED = 1 << 2
STATUS_DRIVE_FAULT = 1 << 3

INPUTS_LIMIT_NEGATIVE = 1 << 0
INPUTS_LIMIT_POSITIVE = 1 << 1
INPUTS_HOME = 1 << 2

MASK32 = 0xFFFF_FFFF


def phase_to_register(deg: float) -> int:
    """Degrees -> PHASE_COMMAND (Q16.16, two's complement), unclamped."""
    return round(deg * 65536) & MASK32


def register_to_phase(value: int) -> float:
    value &= MASK32
    if value & 0x8000_0000:
        value -= 1 << 32
    return value / 65536


def clamp_phase(value: int) -> float:
    """What the core drives for a PHASE_COMMAND value (limited to +-90 deg)."""
    return max(-90.0, min(90.0, register_to_phase(value)))


# ---- the report the runner prints ------------------------------------------
def report(key: str, value) -> None:
    directory = os.environ.get("USM_REPORT_DIR")
    if not directory:
        return
    path = Path(directory) / f"{os.environ.get('USM_CONFIG', 'sim')}.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data[key] = value
    path.write_text(json.dumps(data, indent=1, sort_keys=True))


def params() -> dict:
    return json.loads(os.environ["USM_PARAMS"])


class Tb:
    """The DUT with its bus model, pins at rest, and clock helpers."""

    def __init__(self, dut):
        self.dut = dut
        self.p = params()
        self.clk_hz = self.p["CLK_HZ"]
        self.period_ns = 1e9 / self.clk_hz
        self.log = logging.getLogger("usm")
        self.log.setLevel(logging.INFO)
        self.core = dut.u_core
        dut.aresetn.value = 0
        dut.enc_a.value = 0
        dut.enc_b.value = 0
        dut.enc_z.value = 0
        dut.limit_neg.value = 0
        dut.limit_pos.value = 0
        dut.home_sw.value = 0
        dut.drive_fault_n.value = 1
        dut.estop_n.value = 1
        self.axi = AxiLiteMaster(
            AxiLiteBus.from_prefix(dut, "s_axi"), dut.aclk, dut.aresetn, reset_active_level=False
        )
        for channel in (self.axi.write_if, self.axi.read_if):
            channel.log.setLevel(logging.WARNING)

    # -- time -----------------------------------------------------------------
    def now(self) -> float:
        """Current time in clock periods (rising edge n is at n + 0.5)."""
        return get_sim_time("ns") / self.period_ns

    def edge_index(self) -> int:
        """Index of the rising edge at (or last before) the current time."""
        return int(self.now() - 0.5 + 1e-6)

    async def rising(self, n: int = 1):
        await ClockCycles(self.dut.aclk, n, rising=True)

    async def falling(self, n: int = 1):
        await ClockCycles(self.dut.aclk, n, rising=False)

    async def edges_until(self, condition, limit: int) -> int:
        """Rising edges until `condition()` holds just after one (1 = the next
        edge); fails after `limit`."""
        for n in range(1, limit + 1):
            await RisingEdge(self.dut.aclk)
            await ReadOnly()
            if condition():
                await FallingEdge(self.dut.aclk)
                return n
        raise AssertionError(f"condition not met within {limit} clock edges")

    # -- reset and the bus ---------------------------------------------------------
    async def reset(self):
        self.dut.aresetn.value = 0
        await self.falling(4)
        self.dut.aresetn.value = 1
        await self.falling(4)

    async def read(self, address: int) -> int:
        response = await self.axi.read(address, 4)
        assert response.resp == AxiResp.OKAY, f"read {address:#05x}: {response.resp}"
        return int.from_bytes(response.data, "little")

    async def write(self, address: int, value: int, expect=AxiResp.OKAY):
        response = await self.axi.write(address, (value & MASK32).to_bytes(4, "little"))
        assert response.resp == expect, f"write {address:#05x}: {response.resp}, expected {expect}"
        return response.resp

    async def write_raw(self, address: int, data: bytes):
        return (await self.axi.write(address, data)).resp

    # -- signals -------------------------------------------------------------------
    @staticmethod
    def bit(signal) -> int:
        return int(signal.value)

    @staticmethod
    def word(signal) -> int:
        return signal.value.to_unsigned()

    def outputs(self) -> tuple:
        d = self.dut
        return (int(d.phase_a.value), int(d.phase_a_n.value), int(d.phase_b.value), int(d.phase_b_n.value))

    def outputs_off(self) -> bool:
        return self.outputs() == (0, 0, 0, 0)

    def count(self) -> int:
        return self.word(self.core.u_quad.count)

    # -- NCO arithmetic, exactly as the RTL does it ----------------------------------
    def nco_increment(self, frequency_hz: int) -> int:
        f = min(max(frequency_hz, self.p["F_MIN_HZ"]), self.p["F_MAX_HZ"])
        k = ((1 << 56) + self.clk_hz // 2) // self.clk_hz
        return (f * k + (1 << 23)) >> 24

    def nco_period(self, frequency_hz: int) -> float:
        """Exact period of the NCO for a frequency, in clocks."""
        return (1 << 32) / self.nco_increment(frequency_hz)


# Quadrature states in counting-up order: A leads B.
QUAD_STATES = [(0, 0), (1, 0), (1, 1), (0, 1)]


class Encoder:
    """Drives enc_a / enc_b (and enc_z) and keeps the expected count."""

    def __init__(self, tb: Tb, count: int = 0):
        self.tb = tb
        self.state = 0
        self.count = count & MASK32
        self.history = []  # (time in clocks, expected count after the change)

    def _apply(self):
        a, b = QUAD_STATES[self.state]
        self.tb.dut.enc_a.value = a
        self.tb.dut.enc_b.value = b

    def sync_to(self, count: int):
        """Forget the history: the core's count is now `count`, state unchanged."""
        self.count = count & MASK32

    async def step(self, direction: int, spacing: int):
        """One x4 edge (direction +1/-1), then wait `spacing` clocks."""
        self.state = (self.state + direction) % 4
        self.count = (self.count + direction) & MASK32
        self._apply()
        self.history.append((self.tb.now(), self.count))
        await self.tb.falling(spacing)

    async def align(self):
        """To the next falling edge, unless at one (stimulus changes there, so
        that the first edge of a move keeps its full spacing)."""
        now = self.tb.now()
        if abs(now - round(now)) > 1e-6:
            await FallingEdge(self.tb.dut.aclk)

    async def move(self, steps: int, spacing: int):
        direction = 1 if steps > 0 else -1
        await self.align()
        for _ in range(abs(steps)):
            await self.step(direction, spacing)
