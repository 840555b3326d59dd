#!/usr/bin/env bash
# Scenario files (sim/cli/scenario.h): `teleopbench run SCENARIO` from a folder that is not the repository, paths
# relative to the scenario, pass criteria (exit 3 and the verdicts in report.json), the command line overriding the
# file, an inline pipeline, the built-in default, and errors that name the file, the line and the key.
#
#   bash tests/cli/scenario_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" scenario "$@"
cd "$work"  # not the repository: everything must be found from the scenario or the data folder

# expect NAME CODE TEXT ARGS...: `teleopbench ARGS` exits CODE and its stderr contains TEXT.
expect() {
  local name=$1 code=$2 text=$3
  shift 3
  local rc=0
  timeout 120 "$bin" "$@" >"$work/$name.out" 2>"$work/$name.err" || rc=$?
  [[ $rc -eq $code ]] || fail "$name: expected exit $code, got $rc: $(cat "$work/$name.err")"
  grep -qF -- "$text" "$work/$name.err" || fail "$name: stderr does not say '$text': $(cat "$work/$name.err")"
}

mkdir -p suite/data
cp "$src/recordings/so101_cute_tapochek_ahe.csv" suite/data/leader.csv
cat >suite/mirror.yaml <<'YAML'
name: cute_mirror
stream: data/leader.csv          # relative to this file
duration: 2
pass:
  - scores.aggregate_command_vs_follower.error.rmse < 0.02
  - stats.world_contact_ticks == 0
YAML
expect passes 0 "wrote teleopbench-out/cute_mirror" run suite/mirror.yaml
grep -qF "pass  scores.aggregate_command_vs_follower.error.rmse = " passes.out || fail "no verdict: $(cat passes.out)"
python3 - teleopbench-out/cute_mirror/report.json <<'PY' || fail "report.json lacks the verdicts"
import json, sys
report = json.load(open(sys.argv[1]))
assert report["passed"] is True, report.get("passed")
assert [c["criterion"] for c in report["criteria"]] == [
    "scores.aggregate_command_vs_follower.error.rmse < 0.02", "stats.world_contact_ticks == 0"]
assert all(c["passed"] and isinstance(c["measured"], (int, float)) for c in report["criteria"])
assert report["configuration"]["stream"].endswith("suite/data/leader.csv"), report["configuration"]["stream"]
assert report["configuration"]["duration_s"] == 2
PY

# The command line overrides the file: 1 s instead of 2 (101 ticks), and a criterion that cannot hold fails the run
# with exit 3 after writing every output.
sed 's/rmse < 0.02/rmse < 0.0000001/' suite/mirror.yaml >suite/strict.yaml
expect fails 3 "teleopbench: FAIL: scenario 'cute_mirror': 1 of 2 pass criteria failed; first: scores.aggregate_command_vs_follower.error.rmse = " \
  run suite/strict.yaml --duration 1 --out "$work/strict"
[[ $(($(wc -l <strict/timeseries.csv) - 1)) -eq 101 ]] || fail "--duration 1 did not override the file's 2 s"
grep -q '"passed": false' strict/report.json || fail "a failed run's report.json does not say passed: false"
grep -qF "FAIL  scores.aggregate_command_vs_follower.error.rmse" fails.out || fail "no FAIL verdict: $(cat fails.out)"

# An inline pipeline: the joint mirror written into the scenario.
{
  echo "stream: synthetic:upstream"
  echo "duration: 1"
  echo "pipeline:"
  sed -n '/^nodes:/,$p' "$src/scenes/pipelines/so101_follower_joint.yaml" | sed 's/^/  /'
} >suite/inline.yaml
expect inline 0 "wrote teleopbench-out/inline" run suite/inline.yaml
grep -qF '"pipeline": "' teleopbench-out/inline/report.json || fail "report.json does not name the pipeline"
grep -qF 'inline.yaml (inline pipeline)' teleopbench-out/inline/report.json || fail "the inline pipeline is not named"

# The built-in default, from this folder that holds no data.
expect default 0 "wrote teleopbench-out/so101_joint_mirror" run --duration 0.5 --video=false --plots=false
grep -qF "so101_bipu_startled.csv" teleopbench-out/so101_joint_mirror/report.json || fail "the default is not the recording"

# Errors name the file, the line and the key.
printf 'stream: synthetic\nduraton: 2\n' >suite/typo.yaml
expect unknown_key 2 "suite/typo.yaml:2: key 'duraton' is not a scenario key; did you mean 'duration'?" run suite/typo.yaml
printf 'stream: synthetic\n\nduration: -1\n' >suite/negative.yaml
expect bad_value 2 "suite/negative.yaml:3: key 'duration': --duration: must be in" run suite/negative.yaml
printf 'pass:\n  - stats.clamped_targets == 0\n  - scores.rmse small\n' >suite/criterion.yaml
expect bad_criterion 2 "suite/criterion.yaml:1: key 'pass': criterion 'scores.rmse small': no comparison" run suite/criterion.yaml
printf 'stream: [a, b]\n' >suite/list.yaml
expect list_for_one 2 "suite/list.yaml:1: key 'stream'" run suite/list.yaml
printf 'name: a b\n' >suite/name.yaml
expect bad_name 2 "suite/name.yaml:1: key 'name': 'a b' is not a name" run suite/name.yaml
expect missing 2 "cannot read" run suite/none.yaml
[[ ! -e teleopbench-out/typo && ! -e teleopbench-out/negative ]] || fail "a refused scenario left outputs"

echo "scenario: OK"
