#!/usr/bin/env bash
# Optional, not part of ci.sh: place and route the yosys netlist with
# nextpnr-ice40 (Debian package nextpnr-ice40) on an iCE40 HX8K CT256 (the
# core's AXI4-Lite port is brought out to pins here only so that every path
# is timed: 127 I/O) and report the maximum clock. Run after ci.sh (it needs
# synth/out/usm_core_ice40.json):  fpga/synth/pnr_ice40.sh [SEED...]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v nextpnr-ice40 >/dev/null || { echo "needs nextpnr-ice40 (apt-get install nextpnr-ice40)" >&2; exit 1; }
[ -f synth/out/usm_core_ice40.json ] || { echo "run fpga/ci.sh first (synth/out/usm_core_ice40.json)" >&2; exit 1; }
for seed in "${@:-1 2 3}"; do
    log=synth/out/pnr_seed$seed.log
    nextpnr-ice40 --hx8k --package ct256 --seed "$seed" --freq 100 \
        --json synth/out/usm_core_ice40.json --asc synth/out/usm_core_hx8k.asc \
        --quiet --log "$log" >/dev/null 2>&1 || true
    fmax=$(grep -o "Max frequency for clock[^:]*: [0-9.]* MHz" "$log" | tail -n 1 | grep -o "[0-9.]* MHz$")
    cells=$(grep -o "ICESTORM_LC: *[0-9]*/ *[0-9]*" "$log" | tail -n 1)
    echo "seed $seed: Fmax ${fmax:-?} (target 100 MHz), $cells"
done
