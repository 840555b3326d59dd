#!/usr/bin/env bash
# `run --realtime` (sim/loop/closed_loop.h, sim/cli/live_parameters.h): the real SO-101 driver on the emulated bus,
# paced on the wall clock; a `set` line on stdin and a watched parameter file change the pipeline mid-run, at a frame
# boundary, and are logged in report.json; a bad line is refused and logged; the live forms need --realtime.
#
#   bash tests/cli/realtime_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" realtime "$@"
cd "$src"

# started NAME: waits (up to 60 s) until the run writing into $work/NAME has made its pending output folder, which it
# does just before its first tick (after loading everything: seconds under the sanitizers on a busy machine).
started() {
  for _ in $(seq 600); do
    compgen -G "$work/.$1.teleopbench-*.tmp" >/dev/null && return 0
    sleep 0.1
  done
  return 1
}

# stdin: an offset of 0.1 rad on elbow_flex about 1 s into the run, then a line that is not a command.
(started stdin; sleep 1; echo "set leader_joints.offset.elbow_flex 0.1"; echo "make it faster"; sleep 4) |
  timeout 60 "$bin" run --stream emulated --realtime --stdin-params --duration 4 --video=false --plots=false \
    --quiet --out "$work/stdin" 2>"$work/stdin.err" || fail "the realtime run failed: $(cat "$work/stdin.err")"
grep -qF "make it faster: expected 'set NODE.PARAM VALUE'" "$work/stdin.err" || fail "no refusal: $(cat "$work/stdin.err")"
python3 - "$work/stdin" <<'PY' || fail "the stdin change is not in the run"
import csv, json, os, sys
report = json.load(open(os.path.join(sys.argv[1], "report.json")))
# Paced: 401 ticks of 10 ms take about 4 s (not the tenth of a second the same run takes in sim time).
assert report["performance"]["wall_time_s"] >= 3.9, report["performance"]
assert "missed_deadlines" in report["stats"] and report["stats"]["device"]["ok_reads"] > 300, report["stats"]
changes = report["parameter_changes"]
assert [(c["change"], c["applied"]) for c in changes] == [
    ("leader_joints.offset.elbow_flex=0.1", True), ("make it faster", False)], changes
t_change = changes[0]["t_s"]
assert 0.5 < t_change < 3.0, t_change
rows = list(csv.DictReader(open(os.path.join(sys.argv[1], "timeseries.csv"))))
gap = lambda row: float(row["command_elbow_flex"]) - float(row["leader_elbow_flex"])
# A tick whose read lost a servo's reply (events bit 4: invalid sample; a busy machine can make the emulated bus miss
# a deadline) gives the graph no complete frame, so the follower holds its last command while the leader column
# takes the joints that were read: there the gap is the leader's motion since, not the offset. Those ticks are left
# out (also bit 1, a dropped sample).
complete = [r for r in rows if int(r["events"]) & (1 | 4) == 0]
before = [gap(r) for r in complete if float(r["t_s"]) < t_change - 0.1]
after = [gap(r) for r in complete if float(r["t_s"]) > t_change + 0.1]
assert len(before) > 30 and len(after) > 30, (len(before), len(after))
# The leader column is the leader through the pipeline as loaded, so the command leads it by the offset exactly.
assert all(abs(g) < 1e-6 for g in before), max(map(abs, before))
assert all(abs(g - 0.1) < 1e-6 for g in after), (min(after), max(after))
PY

# A watched parameter file: rewritten mid-run, loaded at once.
printf '{"offset.elbow_flex": 0.0}\n' >"$work/params.json"
(started watch; sleep 1; printf '{"offset.elbow_flex": -0.05}\n' >"$work/params.new" &&
  mv "$work/params.new" "$work/params.json") &
timeout 60 "$bin" run --stream emulated --realtime --watch-params "leader_joints=$work/params.json" --duration 2 \
  --video=false --plots=false --quiet --out "$work/watch" 2>"$work/watch.err" || fail "watch run: $(cat "$work/watch.err")"
wait
python3 - "$work/watch/report.json" <<'PY' || fail "the watched file's change is not in the run"
import json, sys
changes = json.load(open(sys.argv[1]))["parameter_changes"]
assert len(changes) == 1 and changes[0]["applied"] and changes[0]["change"].startswith("leader_joints <- "), changes
PY

# The live forms need --realtime.
status=0
"$bin" run --stdin-params --duration 1 --out "$work/x" 2>"$work/x.err" || status=$?
[[ $status -eq 2 ]] && grep -qF -- "--stdin-params and --watch-params need --realtime" "$work/x.err" ||
  fail "--stdin-params without --realtime: $status $(cat "$work/x.err")"
status=0
"$bin" run --stream emulated --duration 1 --out "$work/y" 2>"$work/y.err" || status=$?
[[ $status -eq 2 ]] && grep -qF "a live device needs --realtime" "$work/y.err" ||
  fail "a live stream without --realtime: $status $(cat "$work/y.err")"
echo "realtime: OK"
