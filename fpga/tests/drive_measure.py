"""Measuring the drive outputs: edge recording, the phase difference
between A and B, pulse widths. Shared by test_drive and test_full_clock."""

import cocotb
from cocotb.triggers import ValueChange

from usm_tb import (
    CONTROL, CONTROL_DRIVE_ENABLE, DRIVE_FREQUENCY_HZ, PHASE_COMMAND, Tb, clamp_phase,
    phase_to_register,
)

OUTPUTS = ("phase_a", "phase_a_n", "phase_b", "phase_b_n")


class Recorder:
    """Every value change of the drive outputs, as (time in clocks, value)."""

    def __init__(self, tb: Tb, names=OUTPUTS):
        self.tb = tb
        self.changes = {name: [] for name in names}
        self.tasks = [cocotb.start_soon(self._watch(getattr(tb.dut, name), self.changes[name])) for name in names]

    async def _watch(self, signal, out):
        trigger = ValueChange(signal)
        while True:
            await trigger
            out.append((self.tb.now(), int(signal.value)))

    def clear(self):
        for changes in self.changes.values():
            changes.clear()

    def rises(self, name):
        return [t for t, v in self.changes[name] if v == 1]

    def pulses(self, name):
        """(level, width in clocks) of every complete pulse recorded."""
        changes = self.changes[name]
        return [(changes[i][1], changes[i + 1][0] - changes[i][0]) for i in range(len(changes) - 1)]

    def stop(self):
        for task in self.tasks:
            task.cancel()


def phase_errors(recorder: Recorder, period: float, phase_deg: float):
    """Per A period: the time from A's rising edge to B's nearest rising edge
    (negative: B first), against phase/360 of the exact NCO period. Returns
    the errors in clocks."""
    rises_a = recorder.rises("phase_a")
    rises_b = recorder.rises("phase_b")
    expected = phase_deg / 360.0 * period
    errors = []
    for t_a in rises_a[1:-1]:
        candidates = [t_b - t_a for t_b in rises_b if -period / 2 <= t_b - t_a < period / 2]
        assert len(candidates) == 1, f"B rising edges near A at {t_a}: {candidates}"
        errors.append(candidates[0] - expected)
    assert len(errors) >= 2, "too few periods measured"
    return errors


async def sweep(tb: Tb, frequencies, phases, periods=4, settle_periods=2.0):
    """The phase difference on the outputs against the command, for every
    frequency and command (`phases`: one list for all, or a dict per
    frequency). Returns per frequency the worst |error| in clocks
    and degrees, the mean error, and the resolution (one clock) in degrees."""
    recorder = Recorder(tb, ("phase_a", "phase_b"))
    results = {}
    await tb.write(PHASE_COMMAND, 0)
    for frequency in frequencies:
        await tb.write(CONTROL, 0)
        await tb.write(DRIVE_FREQUENCY_HZ, frequency)
        await tb.falling(80)  # the increment multiply
        await tb.write(CONTROL, CONTROL_DRIVE_ENABLE)
        period = tb.nco_period(frequency)
        worst = 0.0
        total = 0.0
        count = 0
        commands = phases[frequency] if isinstance(phases, dict) else phases
        for command in commands:
            register = command if isinstance(command, int) else phase_to_register(command)
            phase = clamp_phase(register)
            await tb.write(PHASE_COMMAND, register)
            await tb.falling(int(settle_periods * period) + 40)
            recorder.clear()
            await tb.falling(int((periods + 2) * period) + 2)
            errors = phase_errors(recorder, period, phase)
            worst_here = max(abs(e) for e in errors)
            assert worst_here < 1.0 + 1e-9, (
                f"{frequency} Hz, {phase:+.4f} deg: error {worst_here:.3f} clocks (errors {errors})"
            )
            worst = max(worst, worst_here)
            total += sum(errors)
            count += len(errors)
        results[frequency] = {
            "period_clocks": round(period, 4),
            "resolution_deg": 360.0 / period,
            "worst_error_clocks": round(worst, 4),
            "worst_error_deg": round(worst * 360.0 / period, 5),
            "mean_error_deg": round(total / count * 360.0 / period, 5),
            "commands": len(commands),
            "periods_measured": count,
        }
        tb.log.info(
            "%.1f kHz: worst phase error %.4f deg (%.3f clocks), resolution %.4f deg, mean error %+.5f deg",
            frequency / 1e3, worst * 360.0 / period, worst, 360.0 / period, total / count * 360.0 / period,
        )
    recorder.stop()
    await tb.write(CONTROL, 0)
    return results


SWEEP_PHASES = [float(p) for p in range(-90, 91, 10)] + [
    0.5, -0.25, 33.3333, -47.123, 89.999, -89.999, 1 / 65536, 45.5,
    # Out of range: the core limits them to +-90.
    120.0, -1000.0, 0x7FFF_FFFF, 0x8000_0000,
]
