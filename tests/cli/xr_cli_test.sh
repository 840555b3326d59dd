#!/usr/bin/env bash
# The XR kinds through the CLI: `teleopbench retarget` on a pipeline of every XR kind (tests/data/xr/), and XR runs
# of the closed loop from the synthetic controller, a frames file and an MCAP recording of it, and of the LEAP Hand
# from the synthetic hand, live and from its recording.
#
#   bash tests/cli/xr_cli_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" xr_cli "$@"

# Every XR kind constructible from a pipeline file and computed by `retarget`, with upstream's numbers on the last of
# three frames (tests/data/xr/all_xr_kinds.frames.jsonl).
"$bin" retarget --pipeline "$src/tests/data/xr/all_xr_kinds.yaml" --frames "$src/tests/data/xr/all_xr_kinds.frames.jsonl" \
  --out "$work/all.jsonl" 2>"$work/all.err" || fail "retarget exited with $?: $(cat "$work/all.err")"
python3 - "$work/all.jsonl" <<'PY' || fail "the XR kinds' outputs are wrong"
import json, math, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 3, len(lines)
out = lines[-1]["outputs"]
def near(a, b, tol=1e-6):
    assert all(math.isclose(x, y, abs_tol=tol) for x, y in zip(a, b)) and len(a) == len(b), (a, b)
near(out["ee_pose"]["pose"], [0.3, 0, 0, 1, 0, 0, 0])             # Se3Abs: heading kept, pointing down
assert out["gripper"]["command"] == -1                              # trigger 1 > 0.5: closed
near([out["walk"]["command"][i] for i in range(4)], [0.5, -0.25, -0.4, 0.72 + 3 * 0.35 / 60])
near(out["stand"]["command"], [0, 0, 0, 0.65])
near(out["pedal"]["command"], [0.5, 0, 0, 0.72])                    # right pedal 0.5: forward
near(out["clutch"]["pose"], [0.4, 0, 0.1, 0, 0, 0, 1])              # engaged at x = 0.1, now at 0.3
assert out["jaw"]["gripper_value"] == 1                             # trigger 1: closed
near([out["trihand"][k] for k in ("thumb_rotation", "thumb_proximal", "index_proximal")], [-0.2, 0.24, -0.6])
near([out["trihands"]["l_index_proximal"], out["trihands"]["r_index_proximal"]], [-0.6, 1.0])
assert out["head"]["head_is_tracked"] is True
PY

# XR runs of the loop. The synthetic controller through the SO-101 clutch pipeline, and the same controller recorded
# to MCAP at the loop's rate and replayed: the same run, tick for tick.
clutch="$src/scenes/pipelines/so101_xr_clutch.yaml"
common=(--scene so101_follower --pipeline "$clutch" --action task --duration 6 --quiet)
"$bin" run --stream xr:figure8 "${common[@]}" --out "$work/live" || fail "run --stream xr:figure8 exited with $?"
"$bin" record --device xr:figure8 --rate 100 --duration 6 --out "$work/figure8.mcap" 2>"$work/record.err" ||
  fail "record --device xr:figure8 exited with $?: $(cat "$work/record.err")"
"$bin" inspect "$work/figure8.mcap" >"$work/inspect.txt" || fail "inspect of the XR recording exited with $?"
grep -q "controllers/right_controller_tracked" "$work/inspect.txt" || fail "no controller topic: $(cat "$work/inspect.txt")"
"$bin" run --stream "xr:$work/figure8.mcap" "${common[@]}" --out "$work/replayed" ||
  fail "run --stream xr:FILE.mcap exited with $?"
cmp -s "$work/live/timeseries.csv" "$work/replayed/timeseries.csv" || fail "the replayed recording differs from the live run"

# The LEAP Hand from the synthetic hand, live and recorded to MCAP (Isaac Teleop's hand layout) and replayed: the
# same run, tick for tick, scored on its fingertips; and filmed (the HUD has no end effector for a hand).
hand=(--scene "$src/scenes/hands/leap_hand/leap_hand_right.xml"
      --pipeline "$src/scenes/pipelines/leap_hand_right_dexpilot_follower.yaml" --duration 4 --quiet)
"$bin" run --stream xr:hand:open,pinch_index "${hand[@]}" --video --size 64x48 --fps 10 --out "$work/hand_live" ||
  fail "run --stream xr:hand exited with $?"
[[ -s "$work/hand_live/video.mp4" && -s "$work/hand_live/plot_ee.png" ]] || fail "the hand run wrote no video or plot"
"$bin" record --device xr:hand:open,pinch_index --rate 100 --duration 4 --out "$work/hand.mcap" \
  2>"$work/record_hand.err" || fail "record --device xr:hand exited with $?: $(cat "$work/record_hand.err")"
"$bin" inspect "$work/hand.mcap" >"$work/inspect_hand.txt" || fail "inspect of the hand recording exited with $?"
grep -q "hands/right_hand_tracked" "$work/inspect_hand.txt" || fail "no hand topic: $(cat "$work/inspect_hand.txt")"
"$bin" run --stream "xr:$work/hand.mcap" "${hand[@]}" --out "$work/hand_replayed" ||
  fail "run --stream xr:hand.mcap exited with $?"
cmp -s "$work/hand_live/timeseries.csv" "$work/hand_replayed/timeseries.csv" ||
  fail "the replayed hand recording differs from the live run"
python3 - "$work/hand_live/report.json" <<'PY' || fail "the hand run's scores are wrong"
import json, sys
hand = json.load(open(sys.argv[1]))["scores"]["hands"]["right"]
assert hand["unsolved_ticks"] == 0, hand
assert set(hand["fingertips"]) == {"thumb", "index", "middle", "ring"}, hand["fingertips"].keys()
assert hand["pinch"]["index"]["success_rate"] > 0.85, hand["pinch"]
PY

# A frames file (the retarget format) replayed into the same pipeline: a controller squeezed from 0.5 s and carried
# 5 cm along x in 1 s, then released.
python3 - "$work/frames.jsonl" <<'PY'
import json, sys
with open(sys.argv[1], "w") as out:
    for k in range(301):
        t = k * 0.01
        x = 0.05 * min(max(t - 1.0, 0.0), 1.0)
        c = {"controller_grip_position": [x, 0, 0], "controller_grip_orientation": [0, 0, 0, 1],
             "controller_grip_is_valid": True, "controller_aim_position": [x, 0, 0],
             "controller_aim_orientation": [0, 0, 0, 1], "controller_aim_is_valid": True,
             "controller_primary_click": 0, "controller_secondary_click": 0, "controller_thumbstick_x": 0,
             "controller_thumbstick_y": 0, "controller_thumbstick_click": 0, "controller_menu_click": 0,
             "controller_squeeze_value": 1 if 0.5 <= t < 2.5 else 0, "controller_trigger_value": 0}
        out.write(json.dumps({"t_ns": k * 10_000_000,
                              "inputs": {"controllers": {"deviceio_controller_right": c}}}) + "\n")
PY
"$bin" run --stream "xr:$work/frames.jsonl" --scene so101_follower --pipeline "$clutch" --action task --duration 3 \
  --quiet --out "$work/frames_run" || fail "run --stream xr:FILE.jsonl exited with $?"
python3 - "$work/frames_run/report.json" <<'PY' || fail "the frames run's scores are wrong"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["stats"]["ik_not_converged"] == 0, r["stats"]
assert r["scores"]["ee"]["target_max_step_mm"] < 1.0, r["scores"]["ee"]   # 5 cm in 1 s: 0.5 mm per tick
assert r["scores"]["ee"]["position_mm"]["p95_abs"] < 2.0, r["scores"]["ee"]
PY

# A mobile-base run is filmed too (its HUD has the base's channels, no end effector).
"$bin" run "$src/tests/scenarios/mobile_base_foot_pedal.yaml" --duration 2 --video --size 64x48 --fps 10 --quiet \
  --out "$work/base_video" || fail "a base run with --video exited with $?"
[[ -s "$work/base_video/video.mp4" ]] || fail "the base run wrote no video"

# Bad XR streams: one line each, naming the file or the line.
status=0
"$bin" run --stream "xr:$work/missing.mcap" "${common[@]}" --out "$work/missing" 2>"$work/missing.err" || status=$?
[[ $status -ne 0 ]] || fail "a missing recording exited with 0"
grep -qF "missing.mcap" "$work/missing.err" || fail "missing recording: $(cat "$work/missing.err")"
sed '2s/controllers/hands/' "$work/frames.jsonl" >"$work/bad.jsonl"
status=0
"$bin" run --stream "xr:$work/bad.jsonl" "${common[@]}" --out "$work/bad" 2>"$work/bad.err" || status=$?
[[ $status -ne 0 && ! -e "$work/bad" ]] || fail "a bad frames file exited with $status"
grep -qF "bad.jsonl:2:" "$work/bad.err" || fail "bad frames file: $(cat "$work/bad.err")"
status=0
"$bin" run --stream xr:joystick "${common[@]}" --out "$work/joystick" 2>"$work/joystick.err" || status=$?
[[ $status -eq 2 ]] || fail "an unknown XR stream exited with $status"
grep -qF "unknown XR stream 'joystick'" "$work/joystick.err" || fail "unknown XR stream: $(cat "$work/joystick.err")"

echo "xr_cli: OK"
