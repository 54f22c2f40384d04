#!/usr/bin/env python3
"""Builds usm_core with Icarus Verilog (cocotb's Python runner) in two
configurations and runs the cocotb suite on each:

  fast  CLK_HZ = 10 MHz and short filters: the same logic with small
        constants, so the long tests (phase sweeps, random traffic) run in
        seconds; most tests run here.
  full  the default parameters (CLK_HZ = 100 MHz): reset values, the phase
        sweep, watchdog and latencies as synthesised.

Writes build/results-<config>.xml and build/report.json (what the tests
measured), prints a summary, exits non-zero if a test failed.

  python tests/run.py [--config fast|full] [--test NAME] [--seed N] [--waves]
"""

import argparse
import json
import sys
import time
from pathlib import Path

from cocotb_tools.check_results import get_results
from cocotb_tools.runner import get_runner

FPGA = Path(__file__).resolve().parent.parent
RTL = FPGA / "rtl"
TESTS = FPGA / "tests"
BUILD = FPGA / "build"

# The runner hands its sys.path to the simulator's Python: the test modules
# and usm_tb are found there.
sys.path.insert(0, str(TESTS))

SOURCES = [
    RTL / "usm_sync.v",
    RTL / "usm_filter.v",
    RTL / "usm_quad.v",
    RTL / "usm_mul_const.v",
    RTL / "usm_watchdog.v",
    RTL / "usm_drive.v",
    RTL / "usm_regs.v",
    RTL / "usm_core.v",
    TESTS / "tb_usm_core.v",
]

DEFAULTS = {
    "CLK_HZ": 100_000_000,
    "ENC_FILTER_CLKS": 8,
    "SWITCH_DEBOUNCE_CLKS": 1,
    "FAULT_FILTER_CLKS": 4,
    "DEAD_CLKS": 0,
    "F_MIN_HZ": 1000,
    "F_MAX_HZ": 200_000,
}

CONFIGS = {
    "fast": {
        "parameters": {
            **DEFAULTS,
            "CLK_HZ": 10_000_000,
            "ENC_FILTER_CLKS": 4,
            "SWITCH_DEBOUNCE_CLKS": 8,
            "FAULT_FILTER_CLKS": 3,
            "DEAD_CLKS": 2,
            "F_MAX_HZ": 200_000,
        },
        "modules": ["test_registers", "test_encoder", "test_drive", "test_traffic"],
    },
    "full": {
        "parameters": dict(DEFAULTS),
        "modules": ["test_full_clock"],
    },
}


def run(config: str, test: str | None, seed: int, waves: bool) -> tuple[int, int]:
    settings = CONFIGS[config]
    build_dir = BUILD / f"sim_build_{config}"
    runner = get_runner("icarus")
    runner.build(
        sources=SOURCES,
        hdl_toplevel="tb_usm_core",
        parameters=settings["parameters"],
        build_dir=build_dir,
        timescale=("1ns", "1ps"),
        waves=waves,
        always=True,
        log_file=build_dir / "build.log",
    )
    results = BUILD / f"results-{config}.xml"
    env = {
        "USM_PARAMS": json.dumps(settings["parameters"]),
        "USM_CONFIG": config,
        "USM_REPORT_DIR": str(BUILD / "report"),
    }
    runner.test(
        test_module=settings["modules"],
        hdl_toplevel="tb_usm_core",
        build_dir=build_dir,
        test_dir=build_dir,
        results_xml=str(results),
        extra_env=env,
        seed=seed,
        testcase=test,
        waves=waves,
        log_file=build_dir / "sim.log",
    )
    return get_results(results)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", choices=sorted(CONFIGS), action="append")
    parser.add_argument("--test", help="run only this test (a name or part of one)")
    parser.add_argument("--seed", type=int, default=16)
    parser.add_argument("--waves", action="store_true")
    args = parser.parse_args()

    BUILD.mkdir(exist_ok=True)
    report_dir = BUILD / "report"
    report_dir.mkdir(exist_ok=True)
    for stale in report_dir.glob("*.json"):
        stale.unlink()

    total = failed = 0
    started = time.monotonic()
    for config in args.config or ["fast", "full"]:
        tests, fails = run(config, args.test, args.seed, args.waves)
        total += tests
        failed += fails
    elapsed = time.monotonic() - started

    merged = {"tests": total, "failed": failed, "seconds": round(elapsed, 1)}
    for path in sorted(report_dir.glob("*.json")):
        merged[path.stem] = json.loads(path.read_text())
    (BUILD / "report.json").write_text(json.dumps(merged, indent=1, sort_keys=True))
    print(f"cocotb: {total - failed} passed, {failed} failed ({elapsed:.0f} s)")
    return 1 if failed or total == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
