#!/usr/bin/env bash
# usmd against cyclictest, side by side in one run: both SCHED_FIFO at the
# same priority, 1.024 ms period, over the same DURATION-second window, first
# on an idle machine, then while stress-ng loads every CPU. Prints both
# wake-up latency distributions, their p99 ratio, and usmd's per-tick
# execution time beside the machine's noise floor (examples/noise_floor.rs:
# the same loop doing a fixed ~0.7 µs of work per tick, in the same window); writes
# the figures as JSON to $OUT/rt-latency.json.
#
# Needs root (SCHED_FIFO, mlockall),
# `cargo build --release --workspace --examples`, and
# `apt-get install rt-tests stress-ng`.
# Usage: bench/rt-latency.sh [DURATION_S] (default 60). PRIORITY=80 and
# REPEAT=1 by default; with REPEAT=3 each phase runs three times, interleaved,
# and the medians of the per-run figures are reported too (p99 on a shared VM
# moves by tens of percent from one minute to the next).
set -euo pipefail
DURATION=${1:-60}
PRIORITY=${PRIORITY:-80}
REPEAT=${REPEAT:-1}
BIN=${BIN:-$(dirname "$0")/../target/release}
OUT=${OUT:-$(mktemp -d)}
for tool in cyclictest stress-ng python3; do
  command -v "$tool" > /dev/null || { echo "bench: $tool is missing (apt-get install rt-tests stress-ng)" >&2; exit 2; }
done
[ -x "$BIN/usmd" ] && [ -x "$BIN/usmctl" ] && [ -x "$BIN/examples/noise_floor" ] \
  || { echo "bench: build first: cargo build --release --workspace --examples" >&2; exit 2; }

run_phase() { # name, load command or ""
  local phase=$1 load=$2 instance=bench-rt-$$-$1 stress=""
  "$BIN/usmd" --instance "$instance" --priority "$PRIORITY" 2> "$OUT/usmd-$phase.log" &
  local daemon=$!
  sleep 2 # past start-up: the window holds steady-state ticks only
  if [ -n "$load" ]; then
    $load > /dev/null 2>&1 &
    stress=$!
    sleep 2
  fi
  # The same window for both: cyclictest runs DURATION s, usmctl measures DURATION s.
  cyclictest -m -q -p "$PRIORITY" -i 1024 -t 1 -D "$DURATION" -h 20000 > "$OUT/cyclictest-$phase.txt" &
  local cyclic=$!
  "$BIN/examples/noise_floor" "$DURATION" 700 > "$OUT/noise-$phase.json" &
  local noise=$!
  "$BIN/usmctl" --instance "$instance" stats --json --window "${DURATION}s" > "$OUT/usmd-$phase.json"
  wait "$cyclic"
  wait "$noise"
  [ -n "$stress" ] && { kill "$stress" 2> /dev/null || true; wait "$stress" 2> /dev/null || true; }
  kill -INT "$daemon"
  wait "$daemon" || true
}

for run in $(seq 1 "$REPEAT"); do
  run_phase "idle-$run" ""
  run_phase "load-$run" "stress-ng --cpu $(nproc) --io 1 --vm 1 --vm-bytes 256M --timeout $((DURATION + 30))s"
done

python3 - "$OUT" "$DURATION" "$PRIORITY" "$REPEAT" << 'EOF'
import json, math, platform, sys
out, duration, priority, repeat = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])

def cyclictest_percentiles(path):
    """cyclictest -h: one line per 1-µs bucket, 'latency count'; overflows separately."""
    counts, overflow, maximum = {}, 0, None
    for line in open(path):
        if line.startswith("# Histogram Overflows"):
            overflow = int(line.split(":")[1].split()[0])
        elif line.startswith("# Max Latencies"):
            maximum = int(line.split(":")[1].split()[0])
        elif line[:1].isdigit():
            us, count = line.split()[:2]
            counts[int(us)] = int(count)
    total = sum(counts.values()) + overflow
    def quantile(q):
        rank, seen = max(1, math.ceil(q * total)), 0
        for us in sorted(counts):
            seen += counts[us]
            if seen >= rank:
                return float(us + 1)  # upper edge of the bucket, as usmd reports
        return float(maximum)
    return {"samples": total, "p50": quantile(0.5), "p99": quantile(0.99),
            "p999": quantile(0.999), "max": float(maximum)}

results = {"machine": platform.node(), "kernel": platform.release(), "cpus": __import__("os").cpu_count(),
           "duration_s": duration, "priority": priority, "phases": {}}
for phase in [f"{kind}-{run}" for run in range(1, repeat + 1) for kind in ("idle", "load")]:
    usmd = json.load(open(f"{out}/usmd-{phase}.json"))
    cyclic = cyclictest_percentiles(f"{out}/cyclictest-{phase}.txt")
    wake = usmd["wakeup_latency_us"]
    noise = json.load(open(f"{out}/noise-{phase}.json"))
    results["phases"][phase] = {
        "cyclictest_us": cyclic,
        "usmd_wakeup_us": {k: wake[k] for k in ("p50", "p99", "p999", "max")},
        "usmd_exec_us": {k: usmd["exec_time_us"][k] for k in ("p50", "p99", "p999", "max")},
        "noise_floor_fixed_work_us": noise["work_us"],
        "usmd_ticks": usmd["ticks"], "usmd_overruns": usmd["overruns"],
        "p99_ratio": wake["p99"] / cyclic["p99"],
        "p50_ratio": wake["p50"] / cyclic["p50"],
    }
json.dump(results, open(f"{out}/rt-latency.json", "w"), indent=2)

print(f"{results['machine']}, {results['cpus']} CPUs, kernel {results['kernel']}, "
      f"SCHED_FIFO {priority}, 1.024 ms, {duration} s per phase\n")
print("| phase | wake-up latency (µs) | p50 | p99 | p99.9 | max | usmd/cyclictest p99 |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for phase, r in results["phases"].items():
    c, u = r["cyclictest_us"], r["usmd_wakeup_us"]
    print(f"| {phase} | cyclictest | {c['p50']:.0f} | {c['p99']:.0f} | {c['p999']:.0f} | {c['max']:.0f} | |")
    print(f"| {phase} | usmd | {u['p50']:.1f} | {u['p99']:.1f} | {u['p999']:.1f} | {u['max']:.1f} | {r['p99_ratio']:.2f} |")
print("\n| phase | per-tick execution (µs) | p50 | p99 | p99.9 | max | ticks | overruns |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for phase, r in results["phases"].items():
    e, n = r["usmd_exec_us"], r["noise_floor_fixed_work_us"]
    print(f"| {phase} | usmd tick | {e['p50']:.2f} | {e['p99']:.2f} | {e['p999']:.2f} | {e['max']:.1f} | {r['usmd_ticks']} | {r['usmd_overruns']} |")
    print(f"| {phase} | noise floor: fixed work | {n['p50']:.2f} | {n['p99']:.2f} | {n['p999']:.2f} | {n['max']:.1f} | | |")
if repeat > 1:
    import statistics
    print("\n| phase | median over runs | usmd/cyclictest p99 | usmd wake-up p99 (µs) | cyclictest p99 (µs) | usmd exec p99 (µs) | fixed-work floor p99 (µs) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for kind in ("idle", "load"):
        runs = [r for name, r in results["phases"].items() if name.startswith(kind)]
        med = lambda f: statistics.median(f(r) for r in runs)
        results[f"median_{kind}"] = {
            "p99_ratio": med(lambda r: r["p99_ratio"]),
            "usmd_exec_p99_us": med(lambda r: r["usmd_exec_us"]["p99"]),
            "floor_p99_us": med(lambda r: r["noise_floor_fixed_work_us"]["p99"]),
        }
        print(f"| {kind} | {len(runs)} runs | {med(lambda r: r['p99_ratio']):.2f} | "
              f"{med(lambda r: r['usmd_wakeup_us']['p99']):.1f} | {med(lambda r: r['cyclictest_us']['p99']):.0f} | "
              f"{med(lambda r: r['usmd_exec_us']['p99']):.2f} | {med(lambda r: r['noise_floor_fixed_work_us']['p99']):.2f} |")
    json.dump(results, open(f"{out}/rt-latency.json", "w"), indent=2)
print(f"\nraw files and rt-latency.json in {out}")
EOF
