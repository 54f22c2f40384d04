#!/usr/bin/env bash
# Soak: usmd on the simulated motor for DURATION seconds (default 3600)
# with a random setpoint every 0.5–3 s while stress-ng loads every CPU.
# Every 60 s it samples the daemon's RSS, mode, fault, law (a fixed-gain
# fallback would show), estimator resets, ticks and overruns;
# a fault found there is written down, reset and the drive enabled again,
# so one fault does not hide the rest of the hour. At the end it prints
# the faults seen, the RSS trend, the loop's statistics (overruns, wake-up
# and execution percentiles) and the command counters.
# Needs root, `cargo build --release --workspace`, `apt-get install stress-ng`.
set -euo pipefail
DURATION=${1:-3600}
BIN=${BIN:-$(dirname "$0")/../target/release}
OUT=${OUT:-$(mktemp -d)}
INSTANCE=bench-soak-$$
"$BIN/usmd" --instance "$INSTANCE" 2> "$OUT/usmd.log" &
DAEMON=$!
trap 'kill -INT $DAEMON 2>/dev/null || true; kill $STRESS $EVENTS 2>/dev/null || true' EXIT
sleep 2
# Every change of mode over the whole hour, not only the daemon's last 16.
"$BIN/usmctl" --instance "$INSTANCE" events --json --follow > "$OUT/events.json" 2>> "$OUT/usmctl.err" &
EVENTS=$!
stress-ng --cpu "$(nproc)" --io 1 --vm 1 --vm-bytes 256M --timeout "$((DURATION + 30))s" > /dev/null 2>&1 &
STRESS=$!
echo "elapsed_s rss_kb mode fault law estimator_resets ticks overruns" > "$OUT/samples.txt"
start=$(date +%s)
next_sample=$start
moves=0
while [ $(( $(date +%s) - start )) -lt "$DURATION" ]; do
  target=$(( RANDOM % 20001 - 10000 ))
  "$BIN/usmctl" --instance "$INSTANCE" setpoint "${target}counts" > /dev/null 2>> "$OUT/usmctl.err" || true
  moves=$((moves + 1))
  sleep "$(python3 -c 'import random; print(round(random.uniform(0.5, 3.0), 2))')"
  now=$(date +%s)
  if [ "$now" -ge "$next_sample" ]; then
    rss=$(awk '/VmRSS/ {print $2}' "/proc/$DAEMON/status")
    state=$("$BIN/usmctl" --instance "$INSTANCE" status --json | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["mode"], d["fault_code"], d["law"].replace(" ", "-"), d["estimator_resets"])')
    counts=$("$BIN/usmctl" --instance "$INSTANCE" stats --json | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["ticks"], d["overruns"])')
    echo "$((now - start)) $rss $state $counts" >> "$OUT/samples.txt"
    if [ "${state%% *}" = fault ]; then
      "$BIN/usmctl" --instance "$INSTANCE" reset >> "$OUT/resets.txt" 2>&1 || true
      "$BIN/usmctl" --instance "$INSTANCE" enable >> "$OUT/resets.txt" 2>&1 || true
    fi
    next_sample=$((next_sample + 60))
  fi
done
"$BIN/usmctl" --instance "$INSTANCE" stats --json > "$OUT/stats.json"
kill "$STRESS" "$EVENTS" 2> /dev/null || true
kill -INT "$DAEMON"
wait "$DAEMON" || true
trap - EXIT
python3 - "$OUT" "$moves" << 'PY'
import json, sys
out, moves = sys.argv[1], int(sys.argv[2])
rows = [line.split() for line in open(f"{out}/samples.txt").read().splitlines()[1:]]
stats = json.load(open(f"{out}/stats.json"))
events = [json.loads(l) for l in open(f"{out}/events.json") if l.strip()]
faults = [e for e in events if e["to"] == "fault"]
rss = [int(r[1]) for r in rows]
print(f"{moves} setpoints over {rows[-1][0] if rows else 0} s; samples every 60 s: {len(rows)}")
print(f"RSS first/last/max: {rss[0] if rss else 0} / {rss[-1] if rss else 0} / {max(rss) if rss else 0} KiB")
print(f"faults: {len(faults)} {[f['fault'] for f in faults]}")
if rows:
    print(f"laws seen: {sorted(set(r[4] for r in rows))}; estimator resets at the end: {rows[-1][5]}")
    print(f"ticks/overruns at each sample: {[(int(r[6]), int(r[7])) for r in rows]}")
w, e = stats["wakeup_latency_us"], stats["exec_time_us"]
print(f"ticks {stats['ticks']}, overruns {stats['overruns']}, samples dropped {stats['samples_dropped']}")
print(f"wake-up p50/p99/p99.9/max {w['p50']}/{w['p99']}/{w['p999']}/{w['max']} µs; exec {e['p50']}/{e['p99']}/{e['p999']}/{e['max']} µs")
print(f"commands {stats['commands']}")
print(f"files in {out}")
PY
