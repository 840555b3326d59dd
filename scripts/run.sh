#!/usr/bin/env bash
# The README's main-job command: installs the dependencies, builds the Release teleopbench CLI (build/), and runs the
# default scenario (scenarios/so101_joint_mirror.yaml): the real SO-101 "startled" leader recording drives the
# MuJoCo follower, scored, plotted and filmed into teleopbench-out/so101_joint_mirror/.
#
# Usage:
#   scripts/run.sh                 the default job below
#   scripts/run.sh ARGS...         runs `teleopbench ARGS...` instead, e.g.
#                                  scripts/run.sh retarget --pipeline P --frames F --out O
# With ARGS, relative paths in them are taken from the directory you ran the script in (as with any command);
# the default job writes into the repository's teleopbench-out/.
set -euo pipefail

caller_dir=$PWD
repo=$(dirname "$(dirname "$(realpath "${BASH_SOURCE[0]}")")")
cd "$repo"

banner() {
  printf '\n==================== %s ====================\n' "$1"
}

banner "setup: Debian packages"
bash scripts/setup.sh

banner "Release: configure + build teleopbench (build/)"
# Only the CMAKE_BUILD_TYPE is given: cmake keeps the rest of an existing cache (e.g. test.sh's
# TB_WARNINGS_AS_ERRORS=ON), so running this after scripts/test.sh does not flip options and rebuild everything.
# A build/ that a plain `cmake -S . -B build` made (Unix Makefiles) is reused with its own generator: cmake refuses
# to switch generators in an existing build directory.
generator=(-G Ninja)
if [ -f build/CMakeCache.txt ]; then generator=(); fi
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
# The CLI target alone: the main job does not need the tests or benchmarks built.
cmake --build build -j2 --target teleopbench
teleopbench=$repo/build/sim/teleopbench

default_job=0
if [ $# -eq 0 ]; then
  # The default job: `teleopbench run` with no scenario runs the default one, so101_joint_mirror. A real, hand-made
  # SO-101 leader recording drives the MuJoCo follower through the joint-mirror pipeline; the run is scored into
  # teleopbench-out/so101_joint_mirror/{report.json,timeseries.csv}, plotted, and filmed offscreen (OSMesa) with the
  # ghost leader and the HUD into video.mp4 beside them.
  default_job=1
  out=""
  set -- run
else
  cd "$caller_dir"
  # Find --out in the caller's arguments so we can show the result too; without it, the CLI's stdout is the result.
  out=""
  prev=""
  for arg in "$@"; do
    case $arg in
      --out=*) out=${arg#--out=} ;;
      *) if [ "$prev" = "--out" ]; then out=$arg; fi ;;
    esac
    prev=$arg
  done
  # "-" conventionally means stdout, which is already on the terminal.
  if [ "$out" = "-" ]; then out=""; fi
fi

# The CLI writes the file but may not create its folder.
if [ -n "$out" ]; then mkdir -p "$(dirname "$out")"; fi

banner "teleopbench"
echo "+ build/sim/teleopbench $*"
"$teleopbench" "$@"

if [ "$default_job" -eq 1 ]; then
  banner "result"
  result=teleopbench-out/so101_joint_mirror
  echo "report: $(realpath $result/report.json)"
  echo "series: $(realpath $result/timeseries.csv) ($(($(wc -l <$result/timeseries.csv) - 1)) ticks)"
  echo "video:  $(realpath $result/video.mp4) ($(stat -c %s $result/video.mp4) bytes)"
  echo "page:   $(realpath $result/report.html)"
elif [ -n "$out" ]; then
  banner "result"
  echo "actions written to: $(realpath "$out") ($(wc -l <"$out") lines)"
  echo "first 2 lines:"
  head -n 2 "$out"
fi
