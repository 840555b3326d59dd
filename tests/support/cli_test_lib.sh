# shellcheck shell=bash
# The preamble the shell tests share (tests/cli, tests/devices, tests/interop). A test begins with
#
#   source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" NAME "$@"
#
# and then has:
#   - bash's strict mode (set -euo pipefail);
#   - bin and src: the test's first two arguments, by convention the teleopbench binary and the source folder
#     (empty when not given; the test's own $1, $2, ... are unchanged after the source);
#   - work: a fresh scratch folder, removed when the test exits, however it exits;
#   - fail MESSAGE...: prints "NAME: FAIL: MESSAGE..." on stderr and exits 1;
#   - on_exit COMMAND...: runs COMMAND (eval'd) when the test exits, before work is removed, the last registered
#     first; for what the test starts in the background. A command that fails there does not change the exit status.

set -euo pipefail

cli_test_name=${1:?"cli_test_lib.sh: the test's name comes first"}
bin=${2-}
src=${3-}
work=$(mktemp -d)
_cli_test_scratch=$work  # what the exit removes, even if the test reuses the name work
_cli_test_on_exit=()

on_exit() { _cli_test_on_exit+=("$*"); }

_cli_test_exit() {
  local i
  for ((i = ${#_cli_test_on_exit[@]} - 1; i >= 0; i--)); do
    eval "${_cli_test_on_exit[i]}" || true
  done
  rm -rf "$_cli_test_scratch"
}
trap _cli_test_exit EXIT

fail() {
  echo "$cli_test_name: FAIL: $*" >&2
  exit 1
}
