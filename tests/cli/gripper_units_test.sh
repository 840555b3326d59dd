#!/usr/bin/env bash
# One gripper unit end to end (issue 12): a recording made by `record`, converted to CSV by `convert`, replayed by
# `run` and converted back keeps the gripper's value and says its unit (radians) in the MCAP channel metadata and in
# the CSV header at every step; and LeRobot's Isaac Teleop bridge, run on the bundled recording's first frame, reads
# the nearly closed gripper its recorder meant.
#
#   bash tests/cli/gripper_units_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" gripper_units "$@"
cd "$work"

recording=$src/recordings/so101_bipu_startled.csv

# 1. record: the real recording replayed as a leader device (its own clock), to MCAP.
"$bin" record --device "csv:$recording" --out rec/leader.mcap --duration 2 --sim-clock 2>/dev/null ||
  fail "record exited $?"
"$bin" inspect rec/leader.mcap >inspect.txt || fail "inspect exited $?"
grep -q "position_unit=rad" inspect.txt || fail "inspect does not show the channels' unit: $(cat inspect.txt)"

# 2. convert: MCAP -> CSV. Every column says radians; the gripper keeps its value.
"$bin" convert rec/leader.mcap rec/leader.csv 2>/dev/null || fail "convert MCAP -> CSV exited $?"
header=$(head -n 1 rec/leader.csv)
[[ $header == "t_s,shoulder_pan[rad],shoulder_lift[rad],elbow_flex[rad],wrist_flex[rad],wrist_roll[rad],gripper[rad]" ]] ||
  fail "CSV header: $header"

# The gripper column of the source and of the round trip (float32 in the MCAP: within 1e-6 rad).
python3 - "$recording" rec/leader.csv <<'EOF' || fail "the gripper changed between the recording and its CSV"
import csv, sys
source = list(csv.DictReader(open(sys.argv[1])))
copy = list(csv.DictReader(open(sys.argv[2])))
assert len(copy) > 50, len(copy)
for row in copy:
    t = float(row["t_s"])
    # the source sample the recorder saw at t: the newest at or before it
    seen = [r for r in source if float(r["t_s"]) <= t + 1e-9][-1]
    assert abs(float(row["gripper[rad]"]) - float(seen["gripper[rad]"])) <= 1e-6, (t, row, seen)
EOF

# 3. run: the CSV replayed in the loop through the identity joint mirror (upstream's SO-101 joint pipeline), so the
#    leader's gripper and its command in timeseries.csv are the CSV's radians.
"$bin" run --stream rec/leader.csv --pipeline "$src/scenes/pipelines/so101_joint_mirror.yaml" --duration 1 --out run \
  --quiet >/dev/null 2>&1 || fail "run exited $?"
python3 - rec/leader.csv run/timeseries.csv <<'EOF' || fail "run's leader gripper is not the CSV's"
import csv, sys
trace = list(csv.DictReader(open(sys.argv[1])))
series = list(csv.DictReader(open(sys.argv[2])))
first = float(trace[0]["gripper[rad]"])
for column in ("leader_gripper", "command_gripper"):
    assert abs(float(series[0][column]) - first) <= 1e-6, (column, series[0][column], first)
EOF

# 4. convert back: CSV -> MCAP -> CSV gives the same text.
"$bin" convert rec/leader.csv rec/again.mcap 2>/dev/null || fail "convert CSV -> MCAP exited $?"
"$bin" convert rec/again.mcap rec/again.csv 2>/dev/null || fail "convert MCAP -> CSV (2) exited $?"
cmp -s rec/leader.csv rec/again.csv || fail "CSV -> MCAP -> CSV changed the file: $(diff rec/leader.csv rec/again.csv | head -5)"

# 5. LeRobot's Isaac Teleop bridge (huggingface/lerobot examples/isaac_teleop_to_so101) maps the radian stream to its
#    follower's gripper percent as (1 - closedness) * 100, closedness = clamp((rad - open) / (close - open), 0, 1)
#    with its defaults open = -0.074, close = 1.460. On the bundled recording's first frame it must give back the
#    LeRobot percent the recording was made with (0.082237 %: nearly closed), within the defaults' rounding.
python3 - "$recording" <<'EOF' || fail "LeRobot's bridge misreads the bundled gripper"
import csv, sys
first = next(csv.DictReader(open(sys.argv[1])))
rad = float(first["gripper[rad]"])
closedness = min(max((rad - (-0.074)) / (1.460 - (-0.074)), 0.0), 1.0)
percent = (1.0 - closedness) * 100.0
assert abs(percent - 0.082237) < 0.1, percent
EOF

# A CSV whose column names another unit is refused with the column named.
printf 't_s,gripper[percent]\n0.0,50\n' >bad.csv
if "$bin" convert bad.csv bad.mcap 2>err.txt; then fail "a percent column was accepted"; fi
grep -q "column 2 'gripper\[percent\]': unknown unit 'percent'" err.txt || fail "message: $(cat err.txt)"
[[ ! -e bad.mcap ]] || fail "a refused conversion left bad.mcap behind"

echo "gripper_units: OK"
