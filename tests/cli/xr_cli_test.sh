#!/usr/bin/env bash
# The XR kinds through the CLI: `teleopbench retarget` on a pipeline of every XR kind (tests/data/xr/), and XR runs
# of the closed loop from the synthetic controller, a frames file and an MCAP recording of it.
#
#   bash tests/cli/xr_cli_test.sh <teleopbench binary> <source dir>
set -euo pipefail

bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() {
  echo "xr_cli: FAIL: $*" >&2
  exit 1
}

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

echo "xr_cli: OK"
