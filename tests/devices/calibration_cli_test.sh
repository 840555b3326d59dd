#!/usr/bin/env bash
# The leader calibration flags end to end: --angle-convention's values, --id in LeRobot's calibration folder (set by
# HF_LEROBOT_CALIBRATION), --id with --calibration, Isaac Teleop's plain-text files (read, refused with file:line,
# written by calibrate), and a recording replayed through the emulated arm that comes back within a tick under the
# lerobot convention.
#
#   bash tests/devices/calibration_cli_test.sh <teleopbench binary>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" calibration_cli "$@"
teleopbench=$bin
dir=$work
emulator_pid=""
on_exit 'if [[ -n "$emulator_pid" ]] && kill -0 "$emulator_pid" 2>/dev/null; then kill -KILL "$emulator_pid"; fi'
# This test's failures may name a log to show: fail MESSAGE [LOG] (the library's fail takes the message alone).
fail() {
  echo "calibration_cli: FAIL: $1" >&2
  if [[ -n "${2:-}" ]]; then cat "$2" >&2; fi
  exit 1
}

# Runs the command; the exit code must be $1 and stderr must hold $2.
expect_error() {
  local code="$1" message="$2"
  shift 2
  set +e
  "$@" 2>"$dir/err.log" >/dev/null
  local got=$?
  set -e
  [[ $got -eq $code ]] || fail "exit code $got (expected $code): $*" "$dir/err.log"
  grep -qF -- "$message" "$dir/err.log" || fail "no '$message' from: $*" "$dir/err.log"
}

export HF_LEROBOT_CALIBRATION="$dir/lerobot"
calib_dir="$HF_LEROBOT_CALIBRATION/teleoperators/so_leader"
mkdir -p "$calib_dir"
# LeRobot's fixture calibration, shoulder_lift inverted.
cat >"$calib_dir/arm.json" <<'EOF'
{
    "shoulder_pan": {"id": 1, "drive_mode": 0, "homing_offset": -33, "range_min": 743, "range_max": 3458},
    "shoulder_lift": {"id": 2, "drive_mode": 1, "homing_offset": -36, "range_min": 915, "range_max": 3273},
    "elbow_flex": {"id": 3, "drive_mode": 0, "homing_offset": 667, "range_min": 154, "range_max": 2334},
    "wrist_flex": {"id": 4, "drive_mode": 0, "homing_offset": -69, "range_min": 805, "range_max": 3142},
    "wrist_roll": {"id": 5, "drive_mode": 0, "homing_offset": 81, "range_min": 66, "range_max": 3894},
    "gripper": {"id": 6, "drive_mode": 0, "homing_offset": 63, "range_min": 1456, "range_max": 2901}
}
EOF
# A recording that holds one pose (so the wall-clock replay reads it whatever the timing), inside every range.
printf 't_s,shoulder_pan,shoulder_lift,elbow_flex,wrist_flex,wrist_roll,gripper\n' >"$dir/pose.csv"
printf '%s,0.400000,-0.300000,-0.500000,0.250000,1.000000,0.350000\n' 0.000000 1.000000 >>"$dir/pose.csv"

# Usage errors (exit 2): a convention that does not exist (both valid names listed), --id with --calibration, the
# lerobot convention without a LeRobot calibration, the flags on a stream that is not a leader arm.
expect_error 2 "--angle-convention: LeRobot not in {isaac,lerobot}" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --angle-convention LeRobot
expect_error 2 "--angle-convention: degrees not in {isaac,lerobot}" \
  "$teleopbench" run --stream emulated --realtime --angle-convention degrees
expect_error 2 "--id 'arm' and --calibration '$calib_dir/arm.json' exclude each other" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --id arm --calibration "$calib_dir/arm.json"
expect_error 2 "--angle-convention lerobot needs a LeRobot calibration (--calibration FILE.json or --id ID)" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --angle-convention lerobot
expect_error 2 "--calibration, --id and --angle-convention are for a leader arm" \
  "$teleopbench" record --device synthetic --out "$dir/x.mcap" --id arm
[[ ! -e "$dir/x.mcap" ]] || fail "a refused command wrote its output"

# --id that LeRobot's folder does not hold: both folders named (exit 1).
expect_error 1 "no LeRobot calibration for id 'nobody': tried [$calib_dir/nobody.json, $HF_LEROBOT_CALIBRATION/teleoperators/so101_leader/nobody.json]" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --id nobody

# expect_pose NAME: recording NAME.mcap, converted to CSV, holds pose.csv's pose within a tick (2pi/4095 rad) on every
# row. The gripper column is compared when the CSV says it holds radians (a header "gripper[rad]").
expect_pose() {
  local name=$1
  "$teleopbench" convert "$dir/$name.mcap" "$dir/$name.csv" 2>"$dir/convert.log" || fail "convert $name" "$dir/convert.log"
  awk -F, -v tick=0.0015343 'NR == 1 { last = ($7 ~ /\[rad\]/) ? 7 : 6; next }
    { split("0.4 -0.3 -0.5 0.25 1.0 0.35", want, " ")
      for (i = 2; i <= last; ++i) { d = $i - want[i - 1]; if (d < 0) d = -d; if (d > tick) { print "row " NR " column " i ": " $i; bad = 1 } }
      ++rows }
    END { if (rows == 0) { print "no rows"; bad = 1 } exit bad }' "$dir/$name.csv" >"$dir/compare.log" ||
    fail "the $name recording is not the pose within a tick" "$dir/compare.log"
}

# --id found; the emulated arm replays the pose; under lerobot it comes back within a tick.
for convention in isaac lerobot; do
  "$teleopbench" record --device "emulated:$dir/pose.csv" --id arm --angle-convention "$convention" --duration 0.3 \
    --out "$dir/$convention.mcap" 2>"$dir/record.log" || fail "record --id arm --angle-convention $convention" "$dir/record.log"
  expect_pose "$convention"
done

# Plain text: a bad line is an error naming file:line; lerobot refuses the format; an unknown joint is a warning.
printf 'shoulder_pan 1 1 2048\ngripper 6 1\n' >"$dir/bad.calib"
expect_error 1 "$dir/bad.calib:2: expected 'name servo_id sign home_ticks [range_min range_max]', got 3 columns" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --calibration "$dir/bad.calib"
printf 'shoulder_pan 1 -1 2100 800 3300\nelbow 3 1 2048\n' >"$dir/arm.calib"
expect_error 2 "not Isaac Teleop's plain text" \
  "$teleopbench" record --device emulated --out "$dir/x.mcap" --calibration "$dir/arm.calib" --angle-convention lerobot
"$teleopbench" record --device emulated --calibration "$dir/arm.calib" --duration 0.2 --out "$dir/text.mcap" \
  2>"$dir/text.log" || fail "record --calibration arm.calib" "$dir/text.log"
grep -qF "warning: $dir/arm.calib:2: unknown joint 'elbow' skipped" "$dir/text.log" || fail "no warning" "$dir/text.log"

# calibrate --out FILE.calib writes the plain text (upstream's calibrate does for a path not ending in .json), which
# then drives a recording.
"$teleopbench" emulate so101 --link "$dir/so101" --synthetic 2>"$dir/emulate.log" &
emulator_pid=$!
for _ in $(seq 100); do [[ -e "$dir/so101" ]] && break; sleep 0.05; done
[[ -e "$dir/so101" ]] || fail "the emulator did not create $dir/so101" "$dir/emulate.log"
"$teleopbench" calibrate --port "$dir/so101" --out "$dir/swept.calib" --yes --sweep-seconds 1.1 </dev/null \
  2>"$dir/calibrate.log" || fail "calibrate --out swept.calib" "$dir/calibrate.log"
for joint in shoulder_pan shoulder_lift elbow_flex wrist_flex wrist_roll gripper; do
  grep -qE "^$joint +[1-6]  1  2047  [0-9]+  [0-9]+$" "$dir/swept.calib" || fail "no $joint line" "$dir/swept.calib"
done
"$teleopbench" record --device "so101:$dir/so101" --calibration "$dir/swept.calib" --duration 0.2 \
  --out "$dir/swept.mcap" 2>"$dir/swept.log" || fail "record with the written .calib" "$dir/swept.log"
kill -TERM "$emulator_pid"
wait "$emulator_pid" || true
emulator_pid=""

# emulate with the reading driver's calibration: its servos hold the ticks that driver reads as the recording's
# angles (each starts with the file's Homing_Offset), so recording the out-of-process emulator through the real
# serial driver gives the pose back under either convention. Its flags are checked as record's are.
expect_error 2 "--angle-convention lerobot needs a LeRobot calibration" \
  "$teleopbench" emulate so101 --link "$dir/refused" --calibration "$dir/arm.calib" --angle-convention lerobot
[[ ! -e "$dir/refused" ]] || fail "a refused emulate made its link"
for convention in isaac lerobot; do
  link="$dir/so101_$convention"
  "$teleopbench" emulate so101 --link "$link" --trace "$dir/pose.csv" --id arm --angle-convention "$convention" \
    2>"$dir/emulate.log" &
  emulator_pid=$!
  for _ in $(seq 100); do [[ -e "$link" ]] && break; sleep 0.05; done
  [[ -e "$link" ]] || fail "the emulator did not create $link" "$dir/emulate.log"
  "$teleopbench" record --device "so101:$link" --id arm --angle-convention "$convention" --duration 0.3 \
    --out "$dir/across_$convention.mcap" 2>"$dir/record.log" || fail "record from emulate --id arm" "$dir/record.log"
  kill -TERM "$emulator_pid"
  wait "$emulator_pid" || true
  emulator_pid=""
  grep -qF "for a driver calibrated with $calib_dir/arm.json, $convention convention" "$dir/emulate.log" ||
    fail "emulate does not say which calibration its servos hold" "$dir/emulate.log"
  expect_pose "across_$convention"
done

echo "calibration cli: ok"
