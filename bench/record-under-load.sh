#!/usr/bin/env bash
# Records usmd for DURATION seconds (default 600) while stress-ng loads every
# CPU and a move is commanded every 2 s; prints the recorder's own CPU use,
# what it recorded and lost, and the daemon's summary.
# Needs: cargo build --release --workspace; apt-get install stress-ng.
set -euo pipefail
DURATION=${1:-600}
BIN=${BIN:-$(dirname "$0")/../target/release}
OUT=${OUT:-$(mktemp -d)}
INSTANCE=bench-record-$$
"$BIN/usmd" --instance "$INSTANCE" 2> "$OUT/usmd.log" &
DAEMON=$!
sleep 1
stress-ng --cpu "$(nproc)" --timeout "$((DURATION + 10))s" > /dev/null 2>&1 &
STRESS=$!
/usr/bin/time -f "recorder: user %U s, system %S s, elapsed %e s, peak RSS %M KB" \
  "$BIN/usmctl" --instance "$INSTANCE" record "$OUT/run.mcap" --duration "${DURATION}s" 2> "$OUT/record.log" &
RECORDER=$!
sleep 1
i=0
while kill -0 "$RECORDER" 2> /dev/null; do
  if [ $((i % 2)) -eq 0 ]; then target=36deg; else target=0.72deg; fi
  "$BIN/usmctl" --instance "$INSTANCE" setpoint "$target" > /dev/null 2>&1 || true
  i=$((i + 1))
  sleep 2
done
wait "$RECORDER" || true
kill "$STRESS" 2> /dev/null || true
kill -INT "$DAEMON"
wait "$DAEMON" || true
cat "$OUT/record.log"
tail -n 1 "$OUT/usmd.log"
ls -l "$OUT/run.mcap"
"$BIN/usmctl" replay --verify "$OUT/run.mcap"
