#!/usr/bin/env bash
# The remote path's benchmarks (docs/remote.md, docs/benchmarks.md), on
# loopback, side by side in one run:
#   1. delivery: a remote subscriber and a remote `usmctl --connect record`
#      for SECONDS at the full rate; the fraction delivered, the recording's gaps;
#   2. round trip: COUNT `enable` commands alternately over shared memory and
#      through the gateway, p50 and p99 of each;
#   3. the loop's wake-up p99 (`usmctl stats --window`) in ROUNDS pairs of
#      WINDOW-second windows: no gateway, then a gateway with a remote
#      `watch` and a remote `record`;
#   4. scale: 1, 2, 4, 8, 16 daemons behind one gateway, one remote
#      subscriber of them all for WINDOW s: the gateway's CPU and the
#      fraction each axis delivered.
# Needs the binaries and the remote_bench example built in one profile
# (BIN), e.g.
#   cargo build --profile deb-ci -p usmd -p usmctl -p usm-gateway --bins
#   cargo build --profile deb-ci -p usm-gateway --example remote_bench
#   BIN=target/deb-ci bench/remote.sh
set -euo pipefail
SECONDS_FULL=${SECONDS_FULL:-60}
COUNT=${COUNT:-2000}
ROUNDS=${ROUNDS:-4}
WINDOW=${WINDOW:-15}
AXES=${AXES:-"1 2 4 8 16"}
HERE=$(cd "$(dirname "$0")" && pwd)
BIN=${BIN:-$HERE/../target/release}
PROBE=${PROBE:-$BIN/examples/remote_bench}
OUT=$(mktemp -d)
PORT=$((17000 + $$ % 2000))
ENDPOINT=tcp/127.0.0.1:$PORT
TAG=bench-rmt-$$
PIDS=()
GATEWAY=
cleanup() {
  [ -n "$GATEWAY" ] && kill -INT "$GATEWAY" 2> /dev/null || true
  for pid in "${PIDS[@]}"; do kill -INT "$pid" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$OUT"
}
trap cleanup EXIT

daemon() { # instance
  "$BIN/usmd" --instance "$1" 2> "$OUT/usmd-$1.log" &
  PIDS+=($!)
}
gateway() { # instance...
  local args=()
  for instance in "$@"; do args+=(--instance "$instance"); done
  "$BIN/usm-gateway" --listen "$ENDPOINT" --host bench "${args[@]}" 2> "$OUT/gateway.log" &
  GATEWAY=$!
  for _ in $(seq 200); do
    [ "$(grep -c "serving instance" "$OUT/gateway.log" 2> /dev/null || true)" -ge $# ] && return
    sleep 0.1
  done
  echo "the gateway did not serve $*:" >&2
  cat "$OUT/gateway.log" >&2
  exit 1
}
stop_gateway() {
  kill -INT "$GATEWAY"
  wait "$GATEWAY" || true
  GATEWAY=
}
cpu_ticks() { # pid: utime + stime, in clock ticks
  awk '{print $14 + $15}' "/proc/$1/stat"
}
window() { # label instance
  "$BIN/usmctl" --instance "$2" stats --window "${WINDOW}s" --json | LABEL="$1" python3 -c '
import json, os, sys
s = json.load(sys.stdin)
w = s["wakeup_latency_us"]
print("%s wake-up p50 %.1f p99 %.1f max %.1f us; overruns %d"
      % (os.environ["LABEL"], w["p50"], w["p99"], w["max"], s["overruns"]))'
}

ONE=$TAG-1
daemon "$ONE"
sleep 2

echo "== 1. delivery over ${SECONDS_FULL} s at the full rate"
gateway "$ONE"
"$BIN/usmctl" --connect "$ENDPOINT" --instance "$ONE" record "$OUT/remote.mcap" \
  --duration "${SECONDS_FULL}s" 2> "$OUT/record.log" &
RECORDER=$!
"$PROBE" subscribe "$ENDPOINT" "$SECONDS_FULL"
wait "$RECORDER"
tail -1 "$OUT/record.log"
"$BIN/usmctl" --instance "$ONE" replay --verify "$OUT/remote.mcap" | head -1

echo "== 2. command round trip, $COUNT of each, alternating"
"$PROBE" round-trip "$ENDPOINT" "$ONE" "$COUNT"
stop_gateway

echo "== 3. the loop's wake-up, no gateway / a gateway with a remote watch and record"
for round in $(seq "$ROUNDS"); do
  window "round $round, no gateway:      " "$ONE"
  gateway "$ONE"
  "$BIN/usmctl" --connect "$ENDPOINT" --instance "$ONE" watch --interval 100ms > /dev/null 2>&1 &
  WATCH=$!
  "$BIN/usmctl" --connect "$ENDPOINT" --instance "$ONE" record "$OUT/round.mcap" 2> /dev/null &
  REC=$!
  sleep 1.5
  window "round $round, remote watch+record:" "$ONE"
  kill -INT "$WATCH" "$REC"
  wait "$WATCH" "$REC" || true
  stop_gateway
done

echo "== 4. scale: one gateway, N axes, one remote subscriber of them all for ${WINDOW} s"
INSTANCES=("$ONE")
for n in $AXES; do
  while [ ${#INSTANCES[@]} -lt "$n" ]; do
    INSTANCES+=("$TAG-$((${#INSTANCES[@]} + 1))")
    daemon "${INSTANCES[-1]}"
  done
  sleep 2
  gateway "${INSTANCES[@]}"
  sleep 1
  before=$(cpu_ticks "$GATEWAY")
  "$PROBE" subscribe "$ENDPOINT" "$WINDOW" > "$OUT/scale.json"
  after=$(cpu_ticks "$GATEWAY")
  OUT="$OUT" N=$n WINDOW=$WINDOW TICKS=$(getconf CLK_TCK) CPU=$((after - before)) python3 -c '
import json, os, statistics
axes = [json.loads(line) for line in open(os.environ["OUT"] + "/scale.json")]
fractions = sorted(a["delivered_fraction"] for a in axes)
cpu = int(os.environ["CPU"]) / int(os.environ["TICKS"]) / float(os.environ["WINDOW"])
print("%2s axes: gateway CPU %.0f %% of one core; %d axes heard; delivered min %.4f median %.4f; missing %d"
      % (os.environ["N"], 100 * cpu, len(axes), fractions[0], statistics.median(fractions),
         sum(a["missing"] for a in axes)))'
  stop_gateway
done
