#!/usr/bin/env bash
# The README's test command and what CI runs (.ci/run): installs the dependencies, then builds and tests twice:
#   1. Release with warnings as errors (build/), the configuration users and benchmarks run;
#   2. Debug with AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/), which catches the memory and UB bugs a
#      Release run hides. Benchmarks are off there: sanitized timings mean nothing and they only cost build time;
#      so are the tests labelled release_only (below).
#
# Usage: scripts/test.sh [--no-asan] [--no-setup] [--no-fuzz]
#   --no-asan   skip the sanitizer pass (quick local iteration)
#   --no-setup  skip scripts/setup.sh (no apt-get; the packages are already there or you manage them yourself)
#   --no-fuzz   skip the short libFuzzer run (scripts/fuzz.sh)
# Exits non-zero on the first failure and names the step that failed.
set -euo pipefail

usage() {
  echo "usage: scripts/test.sh [--no-asan] [--no-setup] [--no-fuzz]"
  echo "  --no-asan   skip the ASan/UBSan pass"
  echo "  --no-setup  skip scripts/setup.sh"
  echo "  --no-fuzz   skip the short libFuzzer run"
}

run_setup=1
run_asan=1
run_fuzz=1
for arg in "$@"; do
  case $arg in
    --no-asan) run_asan=0 ;;
    --no-setup) run_setup=0 ;;
    --no-fuzz) run_fuzz=0 ;;
    -h | --help)
      usage
      exit 0
      ;;
    *)
      echo "test.sh: unknown argument '$arg'" >&2
      usage >&2
      exit 2
      ;;
  esac
done

# Every path below is relative to the repository root, whatever directory the script was started from.
cd "$(dirname "$(realpath "${BASH_SOURCE[0]}")")/.."

# The ctest and ninja output is long; on failure, say plainly which step broke so nobody has to scroll for it.
step="start"
on_exit() {
  local rc=$?
  if [ "$rc" -ne 0 ]; then printf '\ntest.sh: FAILED in step: %s (exit %d)\n' "$step" "$rc" >&2; fi
}
trap on_exit EXIT

# Where the time goes: each step's wall time, printed as a table at the end (CI has a budget; see the README).
step_started=$SECONDS
step_times=""
banner() {
  if [ "$step" != "start" ]; then step_times+=$(printf '%6d s  %s' $((SECONDS - step_started)) "$step")$'\n'; fi
  step=$1
  step_started=$SECONDS
  printf '\n==================== %s ====================\n' "$1"
}

# cmake refuses to reuse a build directory made with another generator; say what to do instead of failing cryptically.
# We do not delete the directory ourselves: it may hold someone's hand-made configuration.
check_generator() {
  local dir=$1
  if [ -f "$dir/CMakeCache.txt" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$dir/CMakeCache.txt"; then
    echo "test.sh: $dir/ was configured with a generator other than Ninja; remove it (rm -rf $dir) and re-run" >&2
    exit 1
  fi
}

if [ "$run_setup" -eq 1 ]; then
  banner "setup: Debian packages"
  bash scripts/setup.sh
fi

banner "Release: configure (build/)"
check_generator build
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTB_WARNINGS_AS_ERRORS=ON

banner "Release: build"
cmake --build build -j2

banner "Release: ctest"
# --no-tests=error: a registration mistake that leaves zero tests must not look like a pass.
ctest --test-dir build --output-on-failure --no-tests=error -j2

if [ "$run_asan" -eq 1 ]; then
  # Exported for the build too: gtest_discover_tests runs the sanitized test binaries at build time.
  # detect_leaks: fail on leaks; abort_on_error / halt_on_error: the first report fails the test (no log to miss);
  # print_stacktrace: UBSan reports say where, not only what.
  # intercept_tls_get_addr=0: at exit LeakSanitizer's tracer scans every thread's dynamic TLS, as recorded by the
  # runtime's __tls_get_addr interceptor. GCC 12's runtime (compiler-rt's sanitizer_tls_get_addr.cpp before LLVM 17)
  # takes a block at 16 bytes past a 4096 boundary to carry a glibc 2.19 header and reads the block's start and size
  # from the two words before it. glibc 2.25 on has no such header: a block malloc'd there gets a garbage range and
  # the tracer dies scanning it ("Tracer caught signal 11 ... LeakSanitizer has encountered a fatal error") after a
  # run that did everything right (google/sanitizers#1322). Every rendering process allocates such blocks: the
  # OSMesa we dlopen brings libLLVM-15, whose TLS is then dynamic, and now and then one lands on that offset. Off,
  # the runtime records no dynamic TLS, so LeakSanitizer does not scan it for pointers; no test needs that.
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

  banner "ASan+UBSan: configure (build-asan/)"
  check_generator build-asan
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DTB_SANITIZE=ON -DTB_WARNINGS_AS_ERRORS=ON \
    -DTB_BUILD_BENCHMARKS=OFF

  banner "ASan+UBSan: build"
  cmake --build build-asan -j2

  banner "ASan+UBSan: ctest"
  # -LE release_only: tests that run no code of ours the other sanitized tests do not, and cost minutes here (tune,
  # report_html, layering; tests/CMakeLists.txt says why for each). The Release pass above runs them.
  ctest --test-dir build-asan --output-on-failure --no-tests=error -j2 -LE release_only
else
  banner "ASan+UBSan: skipped (--no-asan)"
fi

if [ "$run_fuzz" -eq 1 ]; then
  # A short libFuzzer run of every reader of outside input (a longer one: scripts/fuzz.sh 600).
  banner "libFuzzer: short run (build-fuzz/)"
  scripts/fuzz.sh 5
else
  banner "libFuzzer: skipped (--no-fuzz)"
fi

banner "done"
printf '\ntest.sh: step times (total %d s)\n%s' "$SECONDS" "$step_times"
passes="Release"
if [ "$run_asan" -eq 1 ]; then passes+=" + ASan/UBSan"; fi
if [ "$run_fuzz" -eq 1 ]; then passes+=" + fuzz"; fi
printf '\ntest.sh: all passed (%s)\n' "$passes"
