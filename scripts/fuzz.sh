#!/usr/bin/env bash
# Builds the libFuzzer targets with clang in their own build directory and runs each for a while.
#   scripts/fuzz.sh            short run (CI): 5 s per target
#   scripts/fuzz.sh 600        longer run: 600 s per target
# The corpus grows in build-fuzz/corpus/<target>; a crash leaves its input in build-fuzz/artifacts/ and fails.
set -euo pipefail
seconds="${1:-5}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${TB_FUZZ_BUILD_DIR:-$root/build-fuzz}"
targets=(feetech_parser_fuzz mcap_reader_fuzz)

mkdir -p "$build"
CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTB_BUILD_BENCHMARKS=OFF \
  >"$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" --target "${targets[@]}"
mkdir -p "$build/artifacts"
for target in "${targets[@]}"; do
  mkdir -p "$build/corpus/$target"
  echo "fuzz: $target for ${seconds} s"
  "$build/tests/fuzz/$target" -max_total_time="$seconds" -max_len=512 -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$target-" "$build/corpus/$target"
done
