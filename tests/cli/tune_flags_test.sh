#!/usr/bin/env bash
# `teleopbench tune` (sim/cli/tune_command.h) refuses bad flags, naming the flag and what was expected, before it
# evaluates anything. Apart from tune_test.sh, which runs the optimisations: this part reads the command line and the
# scenario and runs in seconds, so it also runs under the sanitizers, where tune_test.sh does not (label
# release_only, tests/CMakeLists.txt).
#
#   bash tests/cli/tune_flags_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" tune_flags "$@"
cd "$work"

# Errors name the flag.
expect() {
  local name=$1 text=$2
  shift 2
  local rc=0
  "$bin" tune "$@" >$name.out 2>&1 || rc=$?
  [[ $rc -eq 2 ]] || fail "$name: expected exit 2, got $rc: $(cat $name.out)"
  grep -qF -- "$text" $name.out || fail "$name: does not say '$text': $(cat $name.out)"
}
scenario=$src/tests/tune/latency_80ms.yaml
expect no_range "--param 'lead.lead_s': expected NAME=LO:HI" "$scenario" --param lead.lead_s
expect empty_box "LO must be below HI" "$scenario" --param lead.lead_s=0.2:0.1
expect not_a_parameter "'leadtime' is neither a run flag nor a pipeline parameter" "$scenario" --param leadtime=0:1
expect method "--method must be one of [bobyqa, neldermead, crs2, mlsl]" "$scenario" --param lead.lead_s=0:1 --method sgd
expect objective "tune: --objective" "$scenario" --param lead.lead_s=0:1 --objective "a b"
echo "tune_flags: OK"
