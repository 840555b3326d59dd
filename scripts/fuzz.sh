#!/usr/bin/env bash
# Builds the libFuzzer targets with clang in their own build directory and runs each for a while.
#   scripts/fuzz.sh            short run (CI): 5 s per target
#   scripts/fuzz.sh 600        longer run: 600 s per target
# The corpus grows in build-fuzz/corpus/<target>, seeded from the repository's files (tests/fuzz/seed_corpus.sh);
# a crash, a hang over 10 s or more than 2 GB of memory leaves its input in build-fuzz/artifacts/ and fails the
# run, after every target has run. Each target's output is also in build-fuzz/logs/<target>.log.
# Build parallelism: CMAKE_BUILD_PARALLEL_LEVEL (default 2, as scripts/test.sh).
set -euo pipefail
seconds="${1:-5}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${TB_FUZZ_BUILD_DIR:-$root/build-fuzz}"
# target:max_len. The binary formats stay small; the text formats (JSON lines, YAML, CSV, JSON) need a few KB.
targets=(feetech_parser_fuzz:512 mcap_reader_fuzz:512 xr_record_fuzz:2048
         frames_reader_fuzz:4096 pipeline_file_fuzz:4096 csv_trace_fuzz:4096 calibration_fuzz:4096
         calibration_text_fuzz:4096)

mkdir -p "$build"
CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTB_BUILD_BENCHMARKS=OFF \
  >"$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j "${CMAKE_BUILD_PARALLEL_LEVEL:-2}" --target "${targets[@]%%:*}"
bash "$root/tests/fuzz/seed_corpus.sh" "$root" "$build/corpus"
mkdir -p "$build/artifacts" "$build/logs"
failed=()
summary=()
for entry in "${targets[@]}"; do
  target="${entry%%:*}"
  max_len="${entry##*:}"
  log="$build/logs/$target.log"
  mkdir -p "$build/corpus/$target"
  echo "fuzz: $target for ${seconds} s (max_len $max_len)"
  rc=0
  "$build/tests/fuzz/$target" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/$target-" "$build/corpus/$target" 2>&1 | tee "$log" ||
    rc=$?
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)"
  summary+=("$(printf '%-22s %10s runs  %s' "$target" "${runs:-?}" "$([ "$rc" -eq 0 ] && echo ok || echo "FAILED ($rc)")")")
  if [ "$rc" -ne 0 ]; then failed+=("$target"); fi
done
printf '\nfuzz summary (%s s per target):\n' "$seconds"
printf '  %s\n' "${summary[@]}"
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: FAILED: ${failed[*]} (inputs in $build/artifacts/, logs in $build/logs/)" >&2
  exit 1
fi
