#!/usr/bin/env bash
# MCAP interop test: teleopbench's files are read by @mcap/core (stream and indexed readers, uncompressed, zstd and
# lz4 chunks), and a file written by @mcap/core's McapWriter is read back by teleopbench, bit-identical.
# Usage: interop_test.sh TELEOPBENCH SOURCE_DIR WORK_DIR. Exits 77 (CTest: skipped) when node or npm is missing.
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" mcap_interop "$@"
teleopbench=$bin
source_dir=$src
work=$3  # kept in the build tree (node_modules, and the files for a look after a failure), not the scratch folder

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "interop_test.sh: node/npm not found, skipping"
  exit 77
fi
mkdir -p "$work"
# npm ci into the build tree, only when the lock file changed (package-lock.json pins every version).
if ! cmp -s "$source_dir/tests/interop/package-lock.json" "$work/package-lock.json" || [ ! -d "$work/node_modules" ]; then
  cp "$source_dir/tests/interop/package.json" "$source_dir/tests/interop/package-lock.json" "$work/"
  (cd "$work" && npm ci --no-audit --no-fund --loglevel=error)
fi
cp "$source_dir/tests/interop/interop.mjs" "$work/"

csv="$source_dir/recordings/so101_bipu_startled.csv"
for compression in none zstd lz4; do
  "$teleopbench" convert "$csv" "$work/ours_$compression.mcap" --compression "$compression"
  node "$work/interop.mjs" read "$work/ours_$compression.mcap" 1132
done
node "$work/interop.mjs" copy "$work/ours_none.mcap" "$work/theirs.mcap"
"$teleopbench" inspect "$work/theirs.mcap" | grep -q "status:   complete, indexed"
"$teleopbench" convert "$work/theirs.mcap" "$work/theirs.csv"
cmp "$work/theirs.csv" "$csv"

# An XR recording (Isaac Teleop's controller record layout): 101 samples of the synthetic controller on the plain and
# the tracked topic, read by both @mcap/core readers; copied by @mcap/core's writer and replayed by teleopbench into
# the SO-101 clutch pipeline.
"$teleopbench" record --device xr:figure8 --rate 100 --duration 1 --out "$work/ours_xr.mcap" 2>/dev/null
node "$work/interop.mjs" read "$work/ours_xr.mcap" 202 core.ControllerSnapshotRecord
node "$work/interop.mjs" copy "$work/ours_xr.mcap" "$work/theirs_xr.mcap"
"$teleopbench" run --stream "xr:$work/theirs_xr.mcap" --scene so101_follower --action task \
  --pipeline "$source_dir/scenes/pipelines/so101_xr_clutch.yaml" --duration 1 --quiet --out "$work/theirs_xr_run"
grep -q '"frames_to_graph": 101' "$work/theirs_xr_run/report.json"
echo "interop_test.sh: ok"
