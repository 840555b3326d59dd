#!/usr/bin/env bash
# Smoke test of `teleopbench run` (issue 4): the closed loop on its defaults, in task mode and on a recorded trace
# writes report.json and timeseries.csv and exits 0; a missing trace and a malformed flag exit 1 with one line.
#
#   bash tests/cli/run_smoke_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" run_smoke "$@"
cd "$src"  # the defaults (scene, pipelines) are paths relative to the repository

# check_outputs DIR ROWS: report.json parses and holds the keys below; timeseries.csv has a t_s header and ROWS
# data rows (the loop runs floor(duration * rate) + 1 ticks: t = 0 is a tick).
check_outputs() {
  local dir=$1 rows=$2
  [[ -f $dir/report.json ]] || fail "$dir/report.json missing"
  python3 -c '
import json, math, sys
report = json.load(open(sys.argv[1]))
rmse = report["scores"]["aggregate_command_vs_follower"]["error"]["rmse"]
assert isinstance(rmse, (int, float)) and math.isfinite(rmse) and rmse >= 0, f"rmse is {rmse!r}"
mujoco = report["versions"]["mujoco"]
assert mujoco == 222, f"versions.mujoco is {mujoco!r}"
' "$dir/report.json" || fail "$dir/report.json: keys or values wrong"
  [[ -f $dir/timeseries.csv ]] || fail "$dir/timeseries.csv missing"
  [[ $(head -n 1 "$dir/timeseries.csv") == t_s,* ]] || fail "timeseries.csv header: $(head -n 1 "$dir/timeseries.csv")"
  local data_rows=$(($(wc -l <"$dir/timeseries.csv") - 1))
  [[ $data_rows -eq $rows ]] || fail "$dir/timeseries.csv: expected $rows data rows, got $data_rows"
  [[ $(ls -A "$dir" | grep -c '\.tmp$' || true) -eq 0 ]] || fail "a temporary file was left in $dir"
}

# The defaults: synthetic upstream leader, kp998_kv, joint action, the follower placed at the leader, scored from
# the first tick; 2 s at 100 Hz = 201 ticks.
"$bin" run --duration 2 --out "$work/joint" >"$work/joint.out" 2>"$work/joint.err" ||
  fail "run on the defaults exited with $?: $(cat "$work/joint.err")"
check_outputs "$work/joint" 201
grep -qF "initial pose leader (placed at tick 0); scored from 0 s (201 of 201 ticks)" "$work/joint.out" ||
  fail "the summary does not state the start and the settle window: $(head -n 1 "$work/joint.out")"
for key in '"preset": "kp998_kv"' '"initial_pose": "leader"' '"limit_excess"' '"world_contact_ticks": 0'; do
  grep -qF -- "$key" "$work/joint/report.json" || fail "report.json lacks $key"
done

# Progress (sim/cli/progress_line.h): on a terminal, one line on stderr rewritten in place (a carriage return, the
# line, erase to its end), at most about 10 times a second, and erased before the summary; to a pipe, nothing.
! grep -qF 'teleopbench run: t ' "$work/joint.err" || fail "progress went to a pipe: $(cat -A "$work/joint.err")"
! grep -q $'[\r\033]' "$work/joint.err" || fail "control characters went to a pipe: $(cat -A "$work/joint.err")"
# on_a_terminal OUT COMMAND...: COMMAND with stdin, stdout and stderr on a pseudo-terminal (util-linux script, else
# Python's pty module); what it printed there goes to OUT, and its exit status is the command's.
on_a_terminal() {
  local out=$1
  shift
  if command -v script >/dev/null; then
    script -qec "$(printf '%q ' "$@")" /dev/null </dev/null >"$out"
  else
    python3 -c 'import os, pty, sys; sys.exit(os.waitstatus_to_exitcode(pty.spawn(sys.argv[1:])))' "$@" \
      </dev/null >"$out"
  fi
}
on_a_terminal "$work/tty.out" "$bin" run --duration 4 --video=false --plots=false --out "$work/tty" ||
  fail "run on a terminal exited with $?: $(cat -A "$work/tty.out")"
grep -qE $'\rteleopbench run: t [0-9]+\\.[0-9]/4\\.0 s +[0-9]+ %  ETA [0-9]+ s\033\\[K' "$work/tty.out" ||
  fail "no progress line on a terminal: $(head -c 600 "$work/tty.out" | cat -A)"
grep -qF $'\033[K\r\033[Kinitial pose leader' "$work/tty.out" ||
  fail "the progress line was not erased before the summary: $(head -c 2000 "$work/tty.out" | cat -A)"
python3 - "$work/tty.out" "$work/tty/report.json" <<'PY' || fail "progress lines came faster than 10 a second"
import json, sys
lines = open(sys.argv[1], "rb").read().count(b"\rteleopbench run: t ")
wall_s = json.load(open(sys.argv[2]))["performance"]["wall_time_s"]
assert 1 <= lines <= 10 * wall_s + 2, (lines, wall_s)
PY

# --preset's help lists every gain preset the bundled scene declares.
help=$("$bin" run --help)
for preset in $(grep -o 'gain_preset:[A-Za-z0-9_.]*' scenes/so101_follower.xml | cut -d: -f2); do
  [[ $help == *"$preset"* ]] || fail "run --help does not list the scene's preset $preset"
done

# The default preset (kp998_kv) applies only to a scene that declares it: the Panda, which declares none, runs on its
# own gains without --preset, the same run as with --preset "", and report.json says no preset was applied.
panda=(--scene scenes/panda_follower.xml --action task --gripper-joint finger_joint1 --x-fl 0.3 0 0.2 0 0 0 1
       --workspace-scale 1.5 --ik-orientation-weight 0 --stream recordings/so101_bipu_startled.csv --duration 1
       --video=false --plots=false --quiet)
"$bin" run "${panda[@]}" --out "$work/panda" 2>"$work/panda.err" ||
  fail "the Panda without --preset exited with $?: $(cat "$work/panda.err")"
grep -qF '"preset": ""' "$work/panda/report.json" || fail "the Panda's report.json does not say no preset was applied"
"$bin" run "${panda[@]}" --preset "" --out "$work/panda_own" 2>"$work/panda_own.err" ||
  fail "the Panda with --preset \"\" exited with $?: $(cat "$work/panda_own.err")"
cmp -s "$work/panda/timeseries.csv" "$work/panda_own/timeseries.csv" ||
  fail "the Panda without --preset is not the run with --preset \"\""
# A preset given for a scene that does not declare it is an error naming the scene and its presets: on the command
# line, in a scenario, and on the SO-101 (which lists the presets it has).
expect_preset_error() {
  local name=$1 message=$2
  shift 2
  local rc=0
  "$bin" run "$@" --out "$work/$name" >/dev/null 2>"$work/$name.err" || rc=$?
  [[ $rc -eq 1 ]] || fail "$name: expected exit 1, got $rc: $(cat "$work/$name.err")"
  grep -qF -- "$message" "$work/$name.err" || fail "$name: expected '$message', got: $(cat "$work/$name.err")"
  [[ $(wc -l <"$work/$name.err") -eq 1 ]] || fail "$name: not one line: $(cat "$work/$name.err")"
}
expect_preset_error panda_kp998_kv \
  "panda_follower.xml' declares no gain preset 'kp998_kv'; it declares none (it runs on its own gains" \
  "${panda[@]}" --preset kp998_kv
printf 'scene: %s/scenes/panda_follower.xml\npreset: menagerie\n' "$src" >"$work/panda_preset.yaml"
expect_preset_error panda_scenario "panda_follower.xml' declares no gain preset 'menagerie'; it declares none" \
  "$work/panda_preset.yaml" "${panda[@]:2}"
expect_preset_error so101_kp9000 \
  "so101_follower.xml' declares no gain preset 'kp9000'; it declares [kp998_kv, menagerie, kp998, kp17.8]" \
  --duration 1 --preset kp9000 --video=false --plots=false --quiet

# A start away from the leader gets a 1 s settle window unless --score-from says otherwise.
"$bin" run --duration 2 --initial-pose home --out "$work/home" >"$work/home.out" 2>/dev/null ||
  fail "--initial-pose home failed"
grep -qF "initial pose home; scored from 1 s (101 of 201 ticks)" "$work/home.out" ||
  fail "--initial-pose home: $(head -n 1 "$work/home.out")"
"$bin" run --duration 2 --initial-pose zero --score-from 0.5 --out "$work/zero" >"$work/zero.out" 2>/dev/null ||
  fail "--initial-pose zero --score-from 0.5 failed"
grep -qF "scored from 0.5 s (151 of 201 ticks)" "$work/zero.out" || fail "--score-from 0.5: $(head -n 1 "$work/zero.out")"
grep -qF '"score_from_s": 0.5' "$work/zero/report.json" || fail "report.json does not echo score_from_s"

# A run shorter than the jerk metric's 0.1 s fit (6 ticks) is scored; its jerk is null, not an error after the run.
"$bin" run --duration 0.05 --video=false --plots=false --out "$work/short" >/dev/null 2>"$work/short.err" ||
  fail "a 0.05 s run exited with $?: $(cat "$work/short.err")"
check_outputs "$work/short" 6
grep -qF '"command_ldj": null' "$work/short/report.json" || fail "the 0.05 s run's report.json has a jerk value"

# Task space: the ee_pose pipeline and differential IK.
"$bin" run --duration 2 --action task --out "$work/task" >/dev/null 2>"$work/task.err" ||
  fail "--action task exited with $?: $(cat "$work/task.err")"
# Task mode reports the IK residual of every tick.
[[ $(head -n 1 "$work/task/timeseries.csv") == *,ik_residual_mm,ik_residual_deg,events ]] ||
  fail "task-mode timeseries.csv lacks the IK residual columns: $(head -n 1 "$work/task/timeseries.csv")"
check_outputs "$work/task" 201

# Plots: four PNGs beside report.json, drawn by gnuplot from the run's timeseries.csv.
"$bin" run --duration 1 --plots --out "$work/plots" >/dev/null 2>"$work/plots.err" ||
  fail "--plots exited with $?: $(cat "$work/plots.err")"
for plot in joints errors ee summary; do
  [[ $(head -c 8 "$work/plots/plot_$plot.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] ||
    fail "--plots: plot_$plot.png is not a PNG: $(ls -A "$work/plots")"
done

# A gnuplot that fails: one that floods stderr (1 MiB) without reading its script and exits 1 must neither hang the
# run (a full stderr pipe) nor kill it (SIGPIPE on the script); the run fails with gnuplot's first line and keeps
# the previous outputs.
mkdir -p "$work/fakebin"
printf '#!/bin/sh\nexec 0<&-\necho "line 1: fake gnuplot refuses" >&2\nhead -c 1048576 /dev/zero | tr "\\0" x >&2\nexit 1\n' \
  >"$work/fakebin/gnuplot"
chmod +x "$work/fakebin/gnuplot"
rc=0
PATH="$work/fakebin:$PATH" timeout 60 "$bin" run --duration 1 --plots --out "$work/plots" >/dev/null \
  2>"$work/fake.err" || rc=$?
[[ $rc -eq 1 ]] || fail "a failing gnuplot: expected exit 1, got $rc: $(head -c 300 "$work/fake.err")"
grep -qF "gnuplot exited with 1: line 1: fake gnuplot refuses" "$work/fake.err" ||
  fail "a failing gnuplot: $(head -c 300 "$work/fake.err")"
[[ -f $work/plots/plot_summary.png ]] || fail "a failing gnuplot lost the previous run's outputs"

# The events column marks the ticks with faults: a device dropout run has dropped-sample ticks (bit 1). Without the
# default scenario's video and plots: this checks the events column only. (Under ASan, scripts/test.sh keeps
# llvmpipe single-threaded, since LeakSanitizer's exit-time tracer crashed among its threads after a capture.)
"$bin" run --duration 2 --device-dropout 0.2 --video=false --plots=false --out "$work/events" >/dev/null \
  2>"$work/events.err" || fail "--device-dropout failed: $(tail -n 5 "$work/events.err")"
awk -F, 'NR > 1 && $NF % 2 == 1 { n++ } END { exit !(n > 0) }' "$work/events/timeseries.csv" ||
  fail "no tick is marked with a dropped sample"

# A recorded leader trace.
"$bin" run --duration 2 --stream recordings/so101_bipu_startled.csv --out "$work/trace" >/dev/null \
  2>"$work/trace.err" || fail "--stream recordings/so101_bipu_startled.csv exited with $?: $(cat "$work/trace.err")"
check_outputs "$work/trace" 201

# Capture: video.mp4 beside report.json, with the frames the run implies (1 s at 100 Hz ends at 1.01 s: 31 frames
# at 30 fps), and the summary line saying so.
"$bin" run --duration 1 --video --size 160x120 --out "$work/video" >/dev/null 2>"$work/video.err" ||
  fail "--video exited with $?: $(cat "$work/video.err")"
[[ -s "$work/video/video.mp4" && -s "$work/video/report.json" ]] || fail "--video: $(ls -A "$work/video")"
grep -qF "report.json, timeseries.csv, report.html, plot_*.png, video.mp4 (31 frames)" "$work/video.err" || fail "--video: $(cat "$work/video.err")"
[[ $(head -c 8 "$work/video/video.mp4" | tail -c 4) == ftyp ]] || fail "video.mp4 is not an MP4"

# expect_error NAME CODE TEXT ARGS...: exits CODE (2: a usage error, 1: any other) with exactly one stderr line that
# contains TEXT.
expect_error() {
  local name=$1 code=$2 text=$3
  shift 3
  local rc=0
  "$bin" run "$@" >/dev/null 2>"$work/$name.err" || rc=$?
  [[ $rc -eq $code ]] || fail "$name: expected exit $code, got $rc: $(cat "$work/$name.err")"
  [[ $(wc -l <"$work/$name.err") -eq 1 ]] || fail "$name: expected one stderr line, got: $(cat "$work/$name.err")"
  grep -qF -- "$text" "$work/$name.err" || fail "$name: stderr does not name '$text': $(cat "$work/$name.err")"
}

expect_error missing_trace 1 nope.csv --duration 2 --stream nope.csv --out "$work/missing"
expect_error bad_offset 2 --device-offset --duration 2 --device-offset bogus --out "$work/bad_offset"
expect_error txt_stream 2 "--stream 'trace.txt': not a stream; expected" --duration 2 --stream trace.txt \
  --out "$work/txt_stream"
expect_error live_stream 2 "a live device needs --realtime" --duration 2 --stream emulated \
  --out "$work/live_stream"
expect_error bad_pose 2 "--initial-pose: initial pose 'sofa' is not one of [leader, zero, home, rest]" --duration 2 \
  --initial-pose sofa --out "$work/bad_pose"
expect_error odd_video 2 "--size '161x120': a video needs even sides" --duration 1 --video --size 161x120 \
  --out "$work/odd_video"
expect_error bad_camera 1 "has no camera 'behind'; its cameras are [front, side, top]" --duration 1 --video \
  --camera behind --out "$work/bad_camera"
expect_error bad_window 2 "--score-from must be in [0, --duration = 2)" --duration 2 --score-from 2 --out "$work/bad_window"
[[ ! -e $work/missing && ! -e $work/bad_offset && ! -e $work/bad_pose && ! -e $work/bad_window &&
   ! -e $work/odd_video && ! -e $work/bad_camera ]] ||
  fail "a failed run left an output directory"

echo "run_smoke: OK"
