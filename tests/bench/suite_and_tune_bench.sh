#!/usr/bin/env bash
# Process-level figures that Google Benchmark cannot take, measured in one run on this machine (quote the ratios):
#   0. how much two processes at once gain over one on this machine (the ceiling for 2 workers),
#   1. tuning evaluations per second with 1 and 2 workers (teleopbench tune; target ratio >= 1.8 on 2 cores),
#   2. the wall time of the repository's scenario suite with --jobs 2 (target under 60 s),
#   3. the peak RSS of the default run (teleopbench run: the bundled recording, video and plots; target <= 150 MB).
#
#   bash tests/bench/suite_and_tune_bench.sh [teleopbench binary] [repetitions]
set -euo pipefail

src=$(dirname "$(dirname "$(dirname "$(realpath "${BASH_SOURCE[0]}")")")")
bin=$(realpath "${1:-$src/build/sim/teleopbench}")
repetitions=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

seconds() { python3 -c 'import sys, time; print(f"{time.time():.3f}")'; }

# 0. The machine's own ceiling for two processes at once: 4 runs one after another against 2 + 2 side by side (the
#    same runs an evaluation makes). A tune with 2 workers cannot scale better than this.
run_once() { "$bin" run "$src/tests/tune/latency_80ms.yaml" --duration 30 --quiet --video=false --plots=false --out "$1" \
  >/dev/null 2>&1; }
for ((r = 1; r <= repetitions; ++r)); do
  start=$(seconds)
  for i in 1 2 3 4; do run_once seq$i; done
  middle=$(seconds)
  (run_once a1; run_once a2) & (run_once b1; run_once b2) & wait
  end=$(seconds)
  python3 -c "print(f'two processes at once: {($middle - $start) / ($end - $middle):.2f}x the throughput of one')"
done

# 1. Evaluations per second, alternating 1 and 2 workers so that both see the same machine.
budget=24
for ((r = 1; r <= repetitions; ++r)); do
  for workers in 1 2; do
    "$bin" tune "$src/tests/tune/latency_80ms.yaml" --param lead.lead_s=0:0.2 --method crs2 --budget $budget \
      --workers $workers --out "tune$workers" >/dev/null 2>&1
    # The search alone (tune.json's search_wall_s), not the before/ and after/ runs around it.
    python3 -c "import json; t = json.load(open('tune$workers/tune.json')); \
print(f'tune workers=$workers: {t[\"evaluations\"]} evaluations in {t[\"search_wall_s\"]:.2f} s: \
{t[\"evaluations_per_s\"]:.2f} evaluations/s')"
  done
  # The search ends with its slower worker: each worker's evaluations and their summed wall time.
  python3 - tune2/history.csv <<'PY'
import csv, sys
split = {}
for row in csv.DictReader(open(sys.argv[1])):
    count, wall = split.get(row["worker"], (0, 0.0))
    split[row["worker"]] = (count + 1, wall + float(row["wall_s"]))
parts = [f"worker {w}: {n} evaluations in {t:.2f} s" for w, (n, t) in sorted(split.items())]
print("tune workers=2 split: " + ", ".join(parts))
PY
done

# 2. The scenario suite.
for ((r = 1; r <= repetitions; ++r)); do
  start=$(seconds)
  "$bin" test "$src/tests/scenarios" --jobs 2 --out suite >/dev/null 2>&1
  end=$(seconds)
  python3 -c "print(f'scenario suite (--jobs 2): {$end - $start:.1f} s wall')"
done

# 3. The default run's peak resident memory (GNU time's maximum resident set size, kB).
for ((r = 1; r <= repetitions; ++r)); do
  /usr/bin/time -f '%M' -o rss.txt "$bin" run --out default >/dev/null 2>&1
  echo "default run (video, plots): peak RSS $(($(cat rss.txt) / 1024)) MB"
done
