#!/usr/bin/env bash
# Capture speed against MuJoCo's own recorder, in the same run: `mujoco-record` (Debian libmujoco-samples; it
# renders through a GLFW window, so it runs under Xvfb) and `teleopbench run --video` record the same scene for the
# same sim time, at the same size, fps and quality: the scene's 1280x720 offscreen size, 30 fps, MuJoCo's default
# quality (4x MSAA, shadows, reflections: teleopbench's --quality nice), the free camera. mujoco-record writes raw
# RGB and only steps the physics; teleopbench also runs the leader, the retargeting graph, the actuators and the
# recorder, and encodes H.264. Both render with Mesa's llvmpipe. Runs are interleaved, REPEATS times each, and the
# ratio of the medians is printed (target >= 1.0: mujoco-record's wall time / teleopbench's).
#
#   tests/bench/capture_vs_mujoco_record.sh [teleopbench binary] [seconds of sim time] [repeats]
# Needs: xvfb (apt-get install xvfb) and libmujoco-samples (scripts/setup.sh installs it).
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$root/build/sim/teleopbench}
seconds=${2:-10}
repeats=${3:-3}
scene=$root/scenes/so101_follower.xml
command -v xvfb-run >/dev/null || { echo "capture_vs_mujoco_record: needs xvfb-run (apt-get install xvfb)" >&2; exit 2; }
command -v mujoco-record >/dev/null || { echo "capture_vs_mujoco_record: needs mujoco-record (libmujoco-samples)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

wall() {  # wall seconds of a command, its output discarded
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

theirs=()
ours=()
for ((i = 0; i < repeats; i++)); do
  theirs+=("$(wall xvfb-run -a mujoco-record "$scene" "$seconds" 30 "$work/mujoco.rgb")")
  ours+=("$(wall "$bin" run --scene "$scene" --duration "$seconds" --video --size 1280x720 --fps 30 --quality nice \
    --camera free --no-hud --no-ghost --out "$work/ours")")
done
frames=$(stat -c %s "$work/mujoco.rgb")
frames=$((frames / (1280 * 720 * 3)))
t_theirs=$(printf '%s\n' "${theirs[@]}" | median)
t_ours=$(printf '%s\n' "${ours[@]}" | median)
printf 'mujoco-record:          %s s of sim time, %d frames 1280x720 (raw RGB): median %.2f s wall (%s)\n' \
  "$seconds" "$frames" "$t_theirs" "${theirs[*]}"
printf 'teleopbench run --video: the same, H.264 MP4:              median %.2f s wall (%s)\n' "$t_ours" "${ours[*]}"
printf 'ratio (mujoco-record / teleopbench): %.2f\n' "$(echo "$t_theirs / $t_ours" | bc -l)"
