#!/usr/bin/env bash
# `teleopbench test` (sim/cli/test_command.h): the repository's scenario suite passes through --junit (and the JUnit
# file is read by Python's XML parser, a reader that is not ours), --shard slices cover the suite exactly once,
# shards' JUnit files merge, and a failing scenario fails the suite with its metric and both numbers in the report.
#
#   bash tests/cli/test_command_test.sh <teleopbench binary> <source dir> <output dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" test_command "$@"
out=$3

# The suite, as CI runs it; its outputs and JUnit file stay in the build tree for the CI artefacts.
rm -rf "$out/scenarios"
"$bin" test "$src/tests/scenarios" --jobs 2 --out "$out/scenarios" --junit "$out/scenarios.xml" \
  >"$work/suite.out" 2>"$work/suite.err" || fail "the scenario suite failed: $(cat "$work/suite.out" "$work/suite.err")"
cat "$work/suite.out"
python3 - "$out/scenarios.xml" "$src/tests/scenarios" <<'PY' || fail "the JUnit file is wrong"
import glob, os, sys, xml.etree.ElementTree as ET
suite = ET.parse(sys.argv[1]).getroot().find("testsuite")
names = sorted(case.get("name") for case in suite.iter("testcase"))
expected = sorted(os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(sys.argv[2], "*.yaml")))
assert names == expected, (names, expected)
assert suite.get("tests") == str(len(expected)) and suite.get("failures") == "0", suite.attrib
for case in suite.iter("testcase"):
    properties = {p.get("name"): p.get("value") for p in case.iter("property")}
    assert properties["expect"] in ("pass", "fail"), properties
    assert len(properties) >= 2, (case.get("name"), properties)  # expect, and at least one criterion
    assert case.find("failure") is None, case.get("name")
PY

# Shards: the union of 1/3, 2/3 and 3/3 is the whole suite, each scenario exactly once.
"$bin" test "$src/tests/scenarios" --list >"$work/all.txt"
for i in 1 2 3; do "$bin" test "$src/tests/scenarios" --list --shard "$i/3"; done | sort >"$work/shards.txt"
sort "$work/all.txt" | diff - "$work/shards.txt" >/dev/null || fail "the shards are not the suite: $(cat "$work/shards.txt")"
[[ $(wc -l <"$work/all.txt") -ge 8 ]] || fail "the suite lists only $(wc -l <"$work/all.txt") scenarios"

# Two shards of a filtered selection, run and merged.
for i in 1 2; do
  "$bin" test "$src/tests/scenarios" --filter 'mis*' --shard "$i/2" --out "$work/shard$i" --junit "$work/shard$i.xml" \
    >/dev/null 2>&1 || fail "shard $i/2 failed"
done
"$bin" test --merge-junit "$work/merged.xml" "$work/shard1.xml" "$work/shard2.xml" 2>/dev/null || fail "merge failed"
python3 - "$work/merged.xml" <<'PY' || fail "the merged JUnit file is wrong"
import sys, xml.etree.ElementTree as ET
suite = ET.parse(sys.argv[1]).getroot().find("testsuite")
assert sorted(c.get("name") for c in suite.iter("testcase")) == ["miscalibrated_flip", "miscalibrated_offset"]
assert suite.get("tests") == "2" and suite.get("failures") == "0", suite.attrib
PY

# scripts/slurm_scenarios.sh, with a stand-in sbatch that runs each job at once (array tasks one by one): the shards'
# commands and the merge are the script's own.
mkdir -p "$work/fakebin" "$work/small"
cat >"$work/fakebin/sbatch" <<'SH'
#!/usr/bin/env bash
array="" wrap=""
for arg in "$@"; do
  case $arg in --array=*) array=${arg#--array=} ;; --wrap=*) wrap=${arg#--wrap=} ;; esac
done
if [[ -n $array ]]; then
  for ((i = ${array%-*}; i <= ${array#*-}; ++i)); do SLURM_ARRAY_TASK_ID=$i bash -c "$wrap" >/dev/null 2>&1 || true; done
  echo 101
else
  bash -c "$wrap" >/dev/null 2>&1
  echo 102
fi
SH
chmod +x "$work/fakebin/sbatch"
for name in one two three; do
  printf 'stream: synthetic:upstream\nduration: 0.5\npass:\n  - stats.clamped_targets == 0\n' >"$work/small/$name.yaml"
done
PATH="$work/fakebin:$PATH" TELEOPBENCH=$bin bash "$src/scripts/slurm_scenarios.sh" "$work/small" 2 "$work/slurm" \
  >/dev/null || fail "slurm_scenarios.sh failed"
python3 - "$work/slurm/scenarios.xml" <<'PY' || fail "the Slurm shards' merged report is wrong"
import sys, xml.etree.ElementTree as ET
suite = ET.parse(sys.argv[1]).getroot().find("testsuite")
assert sorted(c.get("name") for c in suite.iter("testcase")) == ["one", "three", "two"], suite.attrib
PY

# A failing scenario fails the suite (exit 3); the JUnit failure names the metric and both numbers.
mkdir "$work/bad"
printf 'stream: synthetic:upstream\nduration: 1\npass:\n  - scores.aggregate_command_vs_follower.error.rmse < 1e-9\n' \
  >"$work/bad/too_strict.yaml"
status=0
"$bin" test "$work/bad" --out "$work/bad_out" --junit "$work/bad.xml" >"$work/bad.out" 2>"$work/bad.err" || status=$?
[[ $status -eq 3 ]] || fail "a failing suite exited with $status: $(cat "$work/bad.err")"
grep -q "too_strict  FAIL" "$work/bad.out" || fail "the summary does not show the failure: $(cat "$work/bad.out")"
python3 - "$work/bad.xml" <<'PY' || fail "the JUnit failure message is wrong"
import re, sys, xml.etree.ElementTree as ET
failure = ET.parse(sys.argv[1]).getroot().find("testsuite/testcase/failure")
message = failure.get("message")
assert re.fullmatch(r"scores\.aggregate_command_vs_follower\.error\.rmse = [0-9.e-]+ \(< 1e-09 required\)", message), message
PY
echo "test_command: OK"
