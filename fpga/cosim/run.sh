#!/usr/bin/env bash
# fpga/cosim/run.sh: the closed loop through the RTL (docs/fpga-core.md,
# "Co-simulation with usmd"). Builds usmd, usmctl and usm-fpga-emu (debug)
# and usm-fpga-cosim (the Verilated core; needs verilator, which fpga/ci.sh
# installs), then:
#   1. starts usm-fpga-cosim on /dev/shm/<instance>.regs and a real
#      `usmd --backend mmap` on it, on an instance of its own (cosim-<pid>);
#   2. `usmctl enable`, `home --method here`, `move 36deg --wait`: checks
#      it on target within usmd's on-target window, then usmd's position and the
#      RTL's ENCODER_COUNT at exactly 1000;
#   3. `kill -STOP`s usmd: checks that the RTL's watchdog trips (STATUS
#      bit, from the RTL over AXI), exactly timeout + 4 clocks after the last
#      kick write, and that the four drive outputs and drive_active are low
#      and stay so; then SIGCONT: usmd reports the watchdog fault;
#   4. stops both and checks that nothing is left (processes, /dev/shm).
# Every wait is bounded. Prints a summary; logs and the co-simulation's
# report (JSON) in fpga/build/cosim/. Exits non-zero on any failure.
#   WATCHDOG_US=50000 (usmd's [mmap] watchdog_timeout_us), CARGO=cargo,
#   COSIM_OUT=fpga/build/cosim (logs and report).
set -euo pipefail

cd "$(dirname "$0")/../.."
CARGO=${CARGO:-cargo}
WATCHDOG_US=${WATCHDOG_US:-50000}
out=${COSIM_OUT:-fpga/build/cosim}
mkdir -p "$out"
log=$out/run.log
: >"$log"
instance=cosim-$$
regs=/dev/shm/$instance.regs
config=$out/$instance.toml
report=$out/report.json
rm -f "$report"
bin=${CARGO_TARGET_DIR:-target}/debug
# The workspace's target dir: the crate's dependencies (same lock, same
# profile) are then the ones `cargo test --workspace` already compiled.
cosim_target=${CARGO_TARGET_DIR:-target}
cosim_bin=$cosim_target/debug
usmd_pid=
cosim_pid=

fail() {
    echo "fpga/cosim/run.sh: FAILED: $1 (logs: $out/)" >&2
    tail -n 20 "$log" >&2 || true
    exit 1
}
note() { echo "$*" >>"$log"; }
step() { note "$(date -u +%T.%3N) $*"; }

alive() { [ -n "$1" ] && kill -0 "$1" 2>/dev/null; }

# Stops a process of ours by its pid: SIGTERM, up to 10 s, then SIGKILL.
stop_pid() {
    local pid=$1
    alive "$pid" || return 0
    kill -CONT "$pid" 2>/dev/null || true
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do
        alive "$pid" || break
        sleep 0.1
    done
    if alive "$pid"; then
        note "pid $pid did not stop on SIGTERM: SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null || true
}

cleanup() {
    stop_pid "$usmd_pid"
    stop_pid "$cosim_pid"
    rm -f "$regs" "$config"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

# Fields (a.b.c) of the JSON on stdin, one line, space-separated (one python
# start each: python is slow to start on a loaded machine).
fields() {
    python3 -c '
import json, sys
top = json.load(sys.stdin)
out = []
for path in sys.argv[1:]:
    data = top
    for key in path.split("."):
        data = data[int(key)] if isinstance(data, list) else data[key]
    out.append(data if isinstance(data, str) else json.dumps(data, separators=(",", ":")))
print(" ".join(out))
' "$@"
}

# Bounded: a usmctl that waits on a stopped usmd must not hang the run.
usmctl() { timeout 30 "$bin/usmctl" --instance "$instance" "$@"; }
registers() { "$bin/usm-fpga-emu" --file "$regs" --status --json; }

# ---- build ---------------------------------------------------------------------
t0=$SECONDS
# usmd, usmctl and usm-fpga-emu as `cargo test --workspace` builds them: in
# CI, after the tests, nothing to do (`cargo build -p usmd -p usmctl` would
# unify features differently and rebuild some 6 minutes of dependencies).
"$CARGO" test -q --workspace --no-run >>"$log" 2>&1 || fail "cargo test --workspace --no-run"
# Its own workspace: built without .ci/run's clippy-driver (that lints the
# main workspace's crates, with which the command above must agree).
unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS
CARGO_TARGET_DIR=$cosim_target "$CARGO" build -q --manifest-path fpga/cosim/Cargo.toml >>"$log" 2>&1 \
    || fail "cargo build --manifest-path fpga/cosim/Cargo.toml"
# The bridge's own tests against the RTL: AXI, phase measurement, encoder, index, watchdog.
CARGO_TARGET_DIR=$cosim_target "$CARGO" test -q --manifest-path fpga/cosim/Cargo.toml >>"$log" 2>&1 \
    || fail "cargo test --manifest-path fpga/cosim/Cargo.toml"
build_s=$((SECONDS - t0))
run_t0=$SECONDS

# ---- start the co-simulation and usmd --------------------------------------------
step start
# SCHED_FIFO 70 (under usmd's 80) where allowed: an FPGA is never descheduled.
"$cosim_bin/usm-fpga-cosim" --file "$regs" --report "$report" --fifo 70 \
    2>"$out/cosim.stderr" &
cosim_pid=$!
for _ in $(seq 100); do
    registers >/dev/null 2>&1 && break
    alive "$cosim_pid" || fail "usm-fpga-cosim exited: $(cat "$out/cosim.stderr")"
    sleep 0.1
done
registers >/dev/null 2>&1 || fail "usm-fpga-cosim made no register file in 10 s"

printf '[mmap]\nwatchdog_timeout_us = %s\n' "$WATCHDOG_US" >"$config"
"$bin/usmd" --instance "$instance" --backend mmap --device "$regs" --config "$config" \
    >"$out/usmd.log" 2>&1 &
usmd_pid=$!
for _ in $(seq 200); do
    usmctl status --json >/dev/null 2>&1 && break
    alive "$usmd_pid" || fail "usmd exited: $(tail -n 3 "$out/usmd.log")"
    sleep 0.1
done
usmctl status --json >/dev/null 2>&1 || fail "usmd did not serve in 20 s"

# ---- the 36° move through the RTL ------------------------------------------------
step move
usmctl enable >>"$log" 2>&1 || fail "usmctl enable"
usmctl home --method here --wait >>"$log" 2>&1 || fail "usmctl home --method here"
step "homed"
moved=$(usmctl move 36deg --wait --timeout 10s 2>&1) || { note "$moved"; fail "usmctl move 36deg --wait"; }
note "$moved"
# On target means within [motion] on_target_window_counts (as usmd holds
# it) for the settle time. At this core clock a chunk's mean phase is up to
# 2.35° off the command (docs/fpga-core.md), about the dead-zone: the rotor
# can stall a count short as the profile ends, and the controller then
# finishes the end as a held target, so --wait may report 999 and 1000
# follows.
[[ $moved =~ on\ target\ at\ (-?[0-9]+)\ counts.*final\ error\ (-?[0-9]+)\ counts ]] \
    || fail "move: $moved"
final_error=${BASH_REMATCH[2]#-}
window=$(usmctl get --json | fields motion.on_target_window_counts) || fail "usmctl get --json"
python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) <= float(sys.argv[2]) else 1)' \
    "$final_error" "$window" || fail "move: on target outside the $window-count window: $moved"
step "moved"
# Then exactly on 1000, within 2 s, and still there 0.3 s later.
for _ in $(seq 20); do
    position=$(usmctl status --json 2>/dev/null | fields position_counts 2>/dev/null) || true
    [ "$position" = 1000 ] && break
    sleep 0.1
done
[ "$position" = 1000 ] || fail "usmd's position is $position 2 s after the move, not 1000"
sleep 0.3  # still there after a while
read -r position overruns_move < <(usmctl status --json | fields position_counts overruns)
[ "$position" = 1000 ] || fail "usmd's position is $position after the move, not 1000"
regs_json=$(registers)
read -r encoder active armed tripped < <(fields encoder_count drive_enabled watchdog_enabled \
    watchdog_tripped <<<"$regs_json")
[ "$encoder" = 1000 ] || fail "the RTL's ENCODER_COUNT is $encoder, not 1000: $regs_json"
[ "$active/$armed/$tripped" = true/true/false ] \
    || fail "after the move: drive active, watchdog armed, not tripped expected: $regs_json"

# ---- SIGSTOP: the RTL's watchdog ----------------------------------------------------
step sigstop
# Both builtins, no fork between the time and the signal.
stop_at=$EPOCHREALTIME
kill -STOP "$usmd_pid"
for _ in $(seq 100); do
    grep -q '"clocks_after_kick"' "$report" 2>/dev/null && break
    sleep 0.05
done
sleep 0.3  # the outputs must stay off; the report is rewritten every 100 ms
regs_json=$(registers)
read -r tripped active < <(fields watchdog_tripped drive_enabled <<<"$regs_json")
[ "$tripped" = true ] || fail "the RTL's watchdog did not trip in 5 s of SIGSTOP: $regs_json"
[ "$active" = false ] || fail "STATUS.DRIVE_ACTIVE still set after the trip: $regs_json"
read -r outputs since clocks expected < <(fields outputs watchdog_trips.0.output_edges_since \
    watchdog_trips.0.clocks_after_kick watchdog_trips.0.expected_clocks_after_kick <"$report")
[ "$outputs" = "[false,false,false,false,false]" ] || fail "drive outputs not off after the trip: $outputs"
[ "$since" = 0 ] || fail "the drive outputs moved $since times after the trip"
[ "$clocks" = "$expected" ] || fail "tripped $clocks clocks after the last kick, expected $expected"
read -r trip_clock epoch clk_hz < <(fields watchdog_trips.0.clock watchdog_trips.0.core_epoch_unix_s \
    clk_hz <"$report")
# The core clock due at the SIGSTOP, on the co-simulation's schedule (core
# clock c is due at epoch + c / CLK_HZ), to the trip edge.
read -r stop_to_trip_ms stop_to_trip_clocks < <(python3 -c "
stop_clock = ($stop_at - $epoch) * $clk_hz
print(f'{($trip_clock - stop_clock) * 1e3 / $clk_hz:.1f} {$trip_clock - stop_clock:.0f}')")

step "tripped"
kill -CONT "$usmd_pid"
fault=
for _ in $(seq 100); do
    state=$(usmctl status --json 2>/dev/null) || true
    case $state in
        *'"mode":"fault"'*)
            fault=$(fields fault <<<"$state")
            break
            ;;
    esac
    sleep 0.05
done
case $fault in
    *"watchdog tripped"*) ;;
    *) fail "usmd did not report the watchdog after SIGCONT (fault: '$fault')" ;;
esac

# ---- stop, and nothing left ---------------------------------------------------------
step stop
stop_pid "$usmd_pid"
usmd_pid=
stop_pid "$cosim_pid"
cosim_pid=
rm -f "$regs"
left=$(ls -d /dev/shm/*"$instance"* "/run/usm/$instance" "/tmp/usm-$(id -u)/$instance" 2>/dev/null || true)
left="$left$(find /tmp/iceoryx2 -name "usm_${instance}_*" 2>/dev/null || true)"
[ -z "$left" ] || fail "left behind: $left"
alive "$(pgrep -f "[u]smd --instance $instance" || true)" && fail "a usmd of $instance still runs"

# ---- summary -------------------------------------------------------------------------------
step summary
python3 - "$report" "$moved" "$overruns_move" "$stop_to_trip_ms" "$stop_to_trip_clocks" "$build_s" \
    "$((SECONDS - run_t0))" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
moved, overruns, stop_ms, stop_clocks, build_s, run_s = sys.argv[2:8]
t = r["watchdog_trips"][0]
print(f"cosim: usmctl move 36deg --wait through the RTL: {moved}")
print(f"cosim: core at {r['clk_hz'] / 1e6:g} MHz (phase resolution {r['phase_resolution_deg']:.2f} deg "
      f"at {r['drive_frequency_hz']} Hz), {r['speed_vs_real_time']:.2f}x real time while simulating, "
      f"{100 * r['load']:.0f} % of a core{', SCHED_FIFO' if r['fifo'] else ''}; "
      f"max lag {r['max_lag_ms']:.1f} ms, {r['slips']} slips; usmd overruns {overruns}")
print(f"cosim: SIGSTOP -> watchdog trip: {t['clocks_after_kick']} clocks ({t['ms_after_kick']:.3f} ms) "
      f"after the last kick write (= timeout {t['timeout_us']} us + 4 clocks); about {stop_clocks} "
      f"clocks ({stop_ms} ms) after the SIGSTOP; outputs off")
print(f"fpga/cosim/run.sh: ok in {int(build_s) + int(run_s)} s ({build_s} s building, {run_s} s running)")
PY
