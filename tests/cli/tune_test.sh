#!/usr/bin/env bash
# `teleopbench tune` (sim/cli/tune_command.h) against sim: a mis-calibrated elbow (readings 0.9 x angle + 0.2 rad)
# is undone to within 0.01 of the truth, the lead of a JointLeadCompensator tuned against 80 ms of injected latency
# lands within 20 ms of 80 ms and lowers the RMSE it was tuned on, the LEAP Hand's scaling factor halves its
# fingertip error, the same seed gives the same bits, Ctrl-C keeps
# the best so far, and the best parameters load back into a run. Bad flags: tune_flags_test.sh.
#
#   bash tests/cli/tune_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" tune "$@"
cd "$work"

# The mis-calibration, recovered (BOBYQA, 2 workers x 40 evaluations).
"$bin" tune "$src/tests/tune/miscalibrated_elbow.yaml" --param leader_joints.scale.elbow_flex=0.8:1.4 \
  --param leader_joints.offset.elbow_flex=-0.5:0.5 --objective scores.joints.elbow_flex.leader_vs_follower.error.rmse \
  --budget 80 --workers 2 --out calibration >calibration.out 2>&1 || fail "tune exited with $?: $(cat calibration.out)"
python3 - calibration <<'PY' || fail "the mis-calibration was not recovered: $(cat calibration.out)"
import csv, json, os, sys
out = sys.argv[1]
tune = json.load(open(os.path.join(out, "tune.json")))
scale, offset = tune["best"]["leader_joints.scale.elbow_flex"], tune["best"]["leader_joints.offset.elbow_flex"]
assert abs(scale - 1 / 0.9) < 0.01, scale
assert abs(offset - (-0.2 / 0.9)) < 0.01, offset
assert tune["after"] < tune["before"] / 10, (tune["before"], tune["after"])
assert tune["evaluations"] == 80 and tune["stopped"] is False, tune
best = json.load(open(os.path.join(out, "best.json")))
assert best == {"offset.elbow_flex": offset, "scale.elbow_flex": scale}, best
rows = list(csv.DictReader(open(os.path.join(out, "history.csv"))))
assert len(rows) == 80 and {r["worker"] for r in rows} == {"0", "1"}, len(rows)
# The after/ run repeats the best evaluation: deterministic, so the same objective to the bit.
assert min(float(r["objective"]) for r in rows) == tune["after"], tune["after"]
for name in ("before", "after"):
    report = json.load(open(os.path.join(out, name, "report.json")))
    assert os.path.exists(os.path.join(out, name, "plot_summary.png")), name
PY
# best.json is a parameter file a run loads as it is: the same objective as the tuned run's.
"$bin" run "$src/tests/tune/miscalibrated_elbow.yaml" --params leader_joints=calibration/best.json --quiet \
  --out with_best >/dev/null 2>&1 || fail "run --params best.json failed"
python3 - with_best/report.json calibration/tune.json <<'PY' || fail "best.json does not reproduce the tuned run"
import json, sys
rmse = json.load(open(sys.argv[1]))["scores"]["joints"]
rmse = next(j for j in rmse if j["name"] == "elbow_flex")["leader_vs_follower"]["error"]["rmse"]
assert rmse == json.load(open(sys.argv[2]))["after"], rmse
PY

# The LEAP Hand's scaling factor against its fingertip error: dex-retargeting's 1.6 asks for fingertips beyond the
# LEAP's reach for this hand; about 1.0 halves the error.
"$bin" tune "$src/tests/tune/leap_scaling.yaml" --param leap_right.scaling_factor=0.8:1.8 \
  --objective scores.hands.right.all_fingertips_mm.rmse --budget 16 --workers 2 --out hand >hand.out 2>&1 ||
  fail "tune of the hand's scaling exited with $?: $(cat hand.out)"
python3 - hand/tune.json <<'PY' || fail "the hand's scaling was not found: $(cat hand.out)"
import json, sys
tune = json.load(open(sys.argv[1]))
scaling = tune["best"]["leap_right.scaling_factor"]
assert 0.9 < scaling < 1.1, scaling
assert tune["after"] < tune["before"] / 1.5, (tune["before"], tune["after"])
PY

# The lead against 80 ms of latency; and the same seed twice gives the same bits.
for run in lead lead_again; do
  "$bin" tune "$src/tests/tune/latency_80ms.yaml" --param lead.lead_s=0:0.2 --budget 16 --workers 2 --seed 3 \
    --out $run >$run.out 2>&1 || fail "tune of the lead exited with $?: $(cat $run.out)"
done
python3 - lead/tune.json <<'PY' || fail "the lead is not 80 ms: $(cat lead.out)"
import json, sys
tune = json.load(open(sys.argv[1]))
lead = tune["best"]["lead.lead_s"]
assert abs(lead - 0.080) < 0.020, lead
assert tune["after"] < tune["before"], (tune["before"], tune["after"])
PY
# Every column but wall_s (the fifth).
diff <(cut -d, -f1-4,6- lead/history.csv) <(cut -d, -f1-4,6- lead_again/history.csv) >/dev/null ||
  fail "the same seed gave other points or objectives"
cmp -s lead/best_args.txt lead_again/best_args.txt || fail "the same seed gave another best"

# Ctrl-C: the evaluations stop, and the outputs are written for the best so far.
"$bin" tune "$src/tests/tune/latency_80ms.yaml" --param lead.lead_s=0:0.2 --budget 1000 --workers 2 \
  --out stopped >stopped.out 2>&1 &
pid=$!
# Into the evaluations (past the before/ run): they happen in the pending output folder's evals/.
for _ in $(seq 600); do
  compgen -G '.stopped.teleopbench-*.tmp/evals/*' >/dev/null && break
  sleep 0.1
done
sleep 1
kill -INT $pid
status=0
wait $pid || status=$?
[[ $status -eq 0 ]] || fail "a stopped tune exited with $status: $(cat stopped.out)"
python3 - stopped/tune.json <<'PY' || fail "a stopped tune's outputs: $(cat stopped.out)"
import json, sys
tune = json.load(open(sys.argv[1]))
assert tune["stopped"] is True and 0 < tune["evaluations"] < 1000, tune
PY

echo "tune: OK"
