#!/usr/bin/env bash
# fpga/ci.sh: everything the FPGA core needs, from a fresh Debian machine
# with python3 and gcc (as root: missing tools come from apt-get):
#   1. installs iverilog, yosys, verilator (lint) and python3-venv if missing;
#   2. makes fpga/.venv with cocotb and cocotbext-axi (tests/requirements.txt);
#   3. lints the RTL (iverilog -g2005; verilator --lint-only -Wall);
#   4. runs the cocotb suite (tests/run.py: Icarus, 10 MHz and 100 MHz builds);
#   5. synthesises with yosys for iCE40 (synth/usm_core.ys), failing on latches;
#   6. co-simulates with usmd (cosim/run.sh): the RTL under Verilator between
#      a real `usmd --backend mmap` and the simulated motor, a 36° move to
#      1000 counts, and the RTL's watchdog on a SIGSTOPped usmd (needs cargo;
#      installs g++ and make if missing). SKIP_COSIM=1 leaves it out.
# Idempotent; quiet on success but for a short summary. Logs: fpga/build/ci.log
# (and fpga/build/cosim/ for step 6).
# Exits non-zero if anything fails. PYTHON=... picks the interpreter.
set -euo pipefail

cd "$(dirname "$0")"
started=$SECONDS
PYTHON=${PYTHON:-python3}
mkdir -p build synth/out
log=build/ci.log
: >"$log"

fail() {
    echo "fpga/ci.sh: FAILED: $1 (log: fpga/$log)" >&2
    tail -n 40 "$log" >&2
    exit 1
}
quiet() { "$@" >>"$log" 2>&1; }

# ---- 1. tools ---------------------------------------------------------------
apt_install() {
    [ "$(id -u)" = 0 ] || fail "need root to apt-get install $*"
    if [ -z "${apt_updated:-}" ]; then
        quiet apt-get update -qq || fail "apt-get update"
        apt_updated=1
    fi
    DEBIAN_FRONTEND=noninteractive quiet apt-get install -y -qq "$@" || fail "apt-get install $*"
}
missing=()
command -v iverilog >/dev/null || missing+=(iverilog)
command -v yosys >/dev/null || missing+=(yosys)
command -v verilator >/dev/null || missing+=(verilator)
if [ -z "${SKIP_COSIM:-}" ]; then
    # Verilator's C++ for the co-simulation (Debian's verilator pulls in neither).
    command -v g++ >/dev/null || missing+=(g++)
    command -v make >/dev/null || missing+=(make)
    command -v cargo >/dev/null || fail "no cargo: the co-simulation builds usmd (SKIP_COSIM=1 to leave it out)"
fi
command -v "$PYTHON" >/dev/null || fail "no $PYTHON"
"$PYTHON" -c 'import venv, ensurepip' 2>/dev/null || missing+=(python3-venv)
if [ ${#missing[@]} -gt 0 ]; then
    apt_install "${missing[@]}"
fi

# ---- 2. the Python environment ---------------------------------------------------
venv=.venv
if ! cmp -s tests/requirements.txt "$venv/requirements.installed" 2>/dev/null \
    || ! "$venv/bin/python" -c 'import cocotb, cocotbext.axi' 2>/dev/null; then
    rm -rf "$venv"
    quiet "$PYTHON" -m venv "$venv" || fail "python3 -m venv"
    quiet "$venv/bin/pip" install -q --disable-pip-version-check -r tests/requirements.txt \
        || fail "pip install -r tests/requirements.txt"
    cp tests/requirements.txt "$venv/requirements.installed"
fi
# cocotb embeds Python in the simulator: it needs the shared libpython.
if ! "$venv/bin/python" -c 'import find_libpython, sys; sys.exit(0 if find_libpython.find_libpython() else 1)' 2>/dev/null; then
    apt_install "libpython$("$venv/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
fi

# ---- 3. lint ----------------------------------------------------------------------
rtl=(rtl/usm_sync.v rtl/usm_filter.v rtl/usm_quad.v rtl/usm_mul_const.v
     rtl/usm_watchdog.v rtl/usm_drive.v rtl/usm_regs.v rtl/usm_core.v)
iverilog -g2005 -Wall -o build/lint.vvp -s usm_core "${rtl[@]}" >build/lint.txt 2>&1 \
    || { cat build/lint.txt >>"$log"; fail "iverilog -g2005"; }
[ ! -s build/lint.txt ] || { cat build/lint.txt >>"$log"; fail "iverilog -g2005 warnings"; }
fast=(-GCLK_HZ=10000000 -GENC_FILTER_CLKS=4 -GSWITCH_DEBOUNCE_CLKS=8 -GFAULT_FILTER_CLKS=3 -GDEAD_CLKS=2)
for params in "" "${fast[*]}"; do
    # shellcheck disable=SC2086
    quiet verilator --lint-only -Wall --top-module usm_core $params "${rtl[@]}" \
        || fail "verilator --lint-only -Wall $params"
done

# ---- 4. the cocotb suite ------------------------------------------------------------
"$venv/bin/python" tests/run.py >build/tests.txt 2>&1 || {
    cat build/tests.txt >>"$log"
    grep -h -B2 -A12 "FAIL\|Error" build/sim_build_*/sim.log >>"$log" 2>/dev/null || true
    fail "cocotb suite ($(tail -n 1 build/tests.txt))"
}

# ---- 5. synthesis ---------------------------------------------------------------------
quiet yosys -q -l build/yosys.log -s synth/usm_core.ys || fail "yosys synthesis (synth/usm_core.ys)"

# ---- 6. co-simulation with usmd ---------------------------------------------------------
: >build/cosim.txt
if [ -z "${SKIP_COSIM:-}" ]; then
    cosim/run.sh >build/cosim.txt 2>&1 || {
        cat build/cosim.txt >>"$log"
        fail "co-simulation with usmd (cosim/run.sh: $(grep -m1 FAILED build/cosim.txt || tail -n 1 build/cosim.txt))"
    }
fi

# ---- summary ----------------------------------------------------------------------------
"$venv/bin/python" - "$((SECONDS - started))" <<'PY'
import json, sys
report = json.load(open("build/report.json"))
cells = json.load(open("synth/out/stat.json"))["modules"]["\\usm_core"]["num_cells_by_type"]
luts = cells.get("SB_LUT4", 0)
ffs = sum(n for cell, n in cells.items() if cell.startswith("SB_DFF"))
carries = cells.get("SB_CARRY", 0)

def worst(config):
    sweep = report[config]["phase_sweep"]
    f = max(sweep, key=lambda k: sweep[k]["worst_error_deg"])
    return sweep[f]["worst_error_deg"], f, sweep["51500"]["resolution_deg"]

full, fast = worst("full"), worst("fast")
print(f"fpga: lint ok (iverilog -g2005 -Wall, verilator --lint-only -Wall)")
print(f"fpga: cocotb {report['tests'] - report['failed']} passed, {report['failed']} failed "
      f"({report['seconds']:.0f} s of simulation)")
print(f"fpga: worst phase error {full[0]:.4f} deg at 100 MHz (at {int(full[1])/1e3:g} kHz; "
      f"resolution 1 clock = {full[2]:.4f} deg at 51.5 kHz), "
      f"{fast[0]:.4f} deg at the 10 MHz test clock ({fast[2]:.4f} deg)")
print(f"fpga: yosys synth_ice40: {luts} LUT4, {ffs} flip-flops, {carries} carry cells, no latches")
for line in open("build/cosim.txt"):
    if line.startswith(("cosim:", "fpga/cosim/run.sh:")):
        print("fpga: " + line.rstrip())
print(f"fpga/ci.sh: ok in {sys.argv[1]} s")
PY
