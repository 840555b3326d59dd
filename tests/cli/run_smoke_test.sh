#!/usr/bin/env bash
# Smoke test of `teleopbench run` (issue 4): the closed loop on its defaults, in task mode and on a recorded trace
# writes report.json and timeseries.csv and exits 0; a missing trace and a malformed flag exit 1 with one line.
#
#   bash tests/cli/run_smoke_test.sh <teleopbench binary> <source dir>
set -euo pipefail

bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$src"  # the defaults (scene, pipelines) are paths relative to the repository

fail() {
  echo "run_smoke: FAIL: $*" >&2
  exit 1
}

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

# The defaults: synthetic upstream leader, kp998, joint action; 2 s at 100 Hz = 201 ticks.
"$bin" run --duration 2 --out "$work/joint" >"$work/joint.out" 2>"$work/joint.err" ||
  fail "run on the defaults exited with $?: $(cat "$work/joint.err")"
check_outputs "$work/joint" 201

# Task space: the ee_pose pipeline and differential IK.
"$bin" run --duration 2 --action task --out "$work/task" >/dev/null 2>"$work/task.err" ||
  fail "--action task exited with $?: $(cat "$work/task.err")"
# Task mode reports the IK residual of every tick.
[[ $(head -n 1 "$work/task/timeseries.csv") == *,ik_residual_mm,ik_residual_deg ]] ||
  fail "task-mode timeseries.csv lacks the IK residual columns: $(head -n 1 "$work/task/timeseries.csv")"
check_outputs "$work/task" 201

# A recorded leader trace.
"$bin" run --duration 2 --stream recordings/so101_bipu_startled.csv --out "$work/trace" >/dev/null \
  2>"$work/trace.err" || fail "--stream recordings/so101_bipu_startled.csv exited with $?: $(cat "$work/trace.err")"
check_outputs "$work/trace" 201

# expect_error NAME TEXT ARGS...: exits 1 with exactly one stderr line that contains TEXT.
expect_error() {
  local name=$1 text=$2
  shift 2
  local rc=0
  "$bin" run "$@" >/dev/null 2>"$work/$name.err" || rc=$?
  [[ $rc -eq 1 ]] || fail "$name: expected exit 1, got $rc: $(cat "$work/$name.err")"
  [[ $(wc -l <"$work/$name.err") -eq 1 ]] || fail "$name: expected one stderr line, got: $(cat "$work/$name.err")"
  grep -qF -- "$text" "$work/$name.err" || fail "$name: stderr does not name '$text': $(cat "$work/$name.err")"
}

expect_error missing_trace nope.csv --duration 2 --stream nope.csv --out "$work/missing"
expect_error bad_offset --device-offset --duration 2 --device-offset bogus --out "$work/bad_offset"
[[ ! -e $work/missing && ! -e $work/bad_offset ]] || fail "a failed run left an output directory"

echo "run_smoke: OK"
