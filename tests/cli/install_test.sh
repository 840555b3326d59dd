#!/usr/bin/env bash
# `cmake --install` gives a teleopbench that runs from an empty folder: the binary finds the scenes, pipelines,
# recordings and scenarios installed under share/teleopbench relative to itself (sim/cli/data_files.h), and
# $TELEOPBENCH_DATA_DIR overrides that.
#
#   bash tests/cli/install_test.sh <build dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" install
build=$1

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" || fail "cmake --install: $(tail -3 "$work/install.log")"
installed=$work/prefix/bin/teleopbench
share=$work/prefix/share/teleopbench
for file in scenes/so101_follower.xml scenes/pipelines/so101_follower_joint.yaml recordings/so101_bipu_startled.csv \
  scenarios/so101_joint_mirror.yaml; do
  [[ -f $share/$file ]] || fail "not installed: share/teleopbench/$file"
done

mkdir "$work/empty" && cd "$work/empty"
env -u TELEOPBENCH_DATA_DIR "$installed" run --duration 0.5 --video=false --plots=false >/dev/null 2>"$work/run.err" ||
  fail "the installed teleopbench run failed: $(cat "$work/run.err")"
python3 - teleopbench-out/so101_joint_mirror/report.json "$share" <<'PY' || fail "the run did not use the installed data"
import json, os, sys
configuration = json.load(open(sys.argv[1]))["configuration"]
share = os.path.realpath(sys.argv[2])
for key in ("scene", "stream", "pipeline"):
    assert os.path.realpath(configuration[key]).startswith(share), (key, configuration[key], share)
PY

# A data folder that holds nothing is refused by name, not silently replaced by another.
status=0
TELEOPBENCH_DATA_DIR=$work/empty "$installed" run --duration 0.5 >/dev/null 2>"$work/bad.err" || status=$?
[[ $status -ne 0 ]] || fail "a wrong \$TELEOPBENCH_DATA_DIR was accepted"
grep -qF "\$TELEOPBENCH_DATA_DIR = '$work/empty' holds no teleopbench data" "$work/bad.err" ||
  fail "wrong data folder: $(cat "$work/bad.err")"
echo "install: OK"
