#!/usr/bin/env bash
# DexHandRetargeter through the CLI: `teleopbench retarget` on the bundled scenes/pipelines/leap_hand_right_dex.yaml
# with an OpenXR hand built from known keypoints under an arbitrary wrist pose (the end-to-end case of
# tests/retarget/dex_hand_retargeter_test.cc): four identical frames give upstream's joint "1" sequence through the
# filter, an absent hand gives zeros, and a bad pipeline fails naming the file, line and node.
#
#   bash tests/cli/dex_cli_test.sh <teleopbench binary> <source dir>
set -euo pipefail

bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fail() {
  echo "dex_cli: FAIL: $*" >&2
  exit 1
}

# Keypoints k in the LEAP base frame (wrist 0; tips 4, 8, 12, 16), wrist p_w, q_w = 30 deg about (1, 2, 3)/sqrt(14),
# T = (0,-1,0, -1,0,0, 0,0,-1): OpenXR joint j = p_w + R_w T k(mp(j)). Frames 0-3 hold the hand, frame 4 none.
python3 - "$work/frames.jsonl" <<'PY'
import json, math, sys
tips = {4: (0.0827541, 0.0384987, 0.0451110), 8: (0.0652754, 0.0285001, 0.0254565),
        12: (0.0652754, 0.0001251, 0.0253940), 16: (0.0652703, -0.0282499, 0.0254039)}
openxr_of_keypoint = [1, 2, 3, 4, 5, 7, 8, 9, 10, 12, 13, 14, 15, 17, 18, 19, 20, 22, 23, 24, 25]
p_w = (0.10, 1.20, -0.30)
axis = [c / math.sqrt(14) for c in (1, 2, 3)]
s, c = math.sin(math.pi / 12), math.cos(math.pi / 12)
x, y, z, w = axis[0] * s, axis[1] * s, axis[2] * s, c
R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
T = [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
def mul(A, v):
    return [sum(A[r][k] * v[k] for k in range(3)) for r in range(3)]
positions = [list(p_w) for _ in range(26)]
for i, j in enumerate(openxr_of_keypoint):
    k = tips.get(i, (0.0, 0.0, 0.0))
    positions[j] = [p_w[r] + v for r, v in enumerate(mul(R, mul(T, k)))]
hand = {"hand_joint_positions": positions, "hand_joint_orientations": [[x, y, z, w]] * 26,
        "hand_joint_radii": [0.01] * 26, "hand_joint_valid": [1] * 26}
with open(sys.argv[1], "w") as out:
    for frame in range(5):
        value = hand if frame < 4 else None
        out.write(json.dumps({"t_ns": frame * 11_111_111,
                              "inputs": {"hands": {"deviceio_hand_left": None, "deviceio_hand_right": value}}}) + "\n")
PY

pipeline="$src/scenes/pipelines/leap_hand_right_dex.yaml"
"$bin" retarget --pipeline "$pipeline" --frames "$work/frames.jsonl" --out "$work/out.jsonl" 2>"$work/err" ||
  fail "retarget exited with $?: $(cat "$work/err")"
python3 - "$work/out.jsonl" <<'PY' || fail "the LEAP joints are wrong"
import json, sys
lines = [json.loads(l)["outputs"]["hand_joints"] for l in open(sys.argv[1])]
assert len(lines) == 5, len(lines)
order = ["1", "0", "2", "3", "12", "13", "14", "15", "5", "4", "6", "7", "9", "8", "10", "11"]
assert list(lines[0].keys()) == order, list(lines[0].keys())
upstream = [1.22243, 1.22546, 1.22820, 1.23050]  # joint "1" over four identical frames, through the filter
for frame, expected in enumerate(upstream):
    assert abs(lines[frame]["1"] - expected) < 2e-5, (frame, lines[frame]["1"], expected)
assert all(v == 0 for v in lines[4].values()), lines[4]  # absent hand: zeros, as upstream
PY

# A bad config fails with the pipeline file, the line and the node.
sed 's/hand_side: right/hand_side: middle/' "$pipeline" >"$work/bad.yaml"
sed -i "s|\.\./hands|$src/scenes/hands|g" "$work/bad.yaml"
status=0
"$bin" retarget --pipeline "$work/bad.yaml" --frames "$work/frames.jsonl" --out "$work/bad.jsonl" 2>"$work/bad.err" ||
  status=$?
[ "$status" -ne 0 ] || fail "a bad hand_side was accepted"
grep -q "bad.yaml:12: node 'leap_right'.*hand_side must be 'left' or 'right', got 'middle'" "$work/bad.err" ||
  fail "unexpected message: $(cat "$work/bad.err")"
echo "dex_cli: ok"
