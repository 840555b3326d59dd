#!/usr/bin/env bash
# Runs a scenario suite as a Slurm job array: each array task runs one deterministic shard of the suite, and a
# last job, started when every shard has ended, merges their JUnit files.
#
#   scripts/slurm_scenarios.sh SUITE_DIR SHARDS [OUT_DIR]       e.g. scripts/slurm_scenarios.sh tests/scenarios 8
#
# Each shard writes OUT_DIR/shard-I/ (every scenario's outputs and log) and OUT_DIR/shard-I.xml; the merged report is
# OUT_DIR/scenarios.xml. TELEOPBENCH (default: build/sim/teleopbench) is the binary; the jobs inherit this
# environment (sbatch --export=ALL), so set TELEOPBENCH_DATA_DIR here if the nodes see the data elsewhere.
set -euo pipefail

suite=${1:?usage: slurm_scenarios.sh SUITE_DIR SHARDS [OUT_DIR]}
shards=${2:?usage: slurm_scenarios.sh SUITE_DIR SHARDS [OUT_DIR]}
out=${3:-teleopbench-out/slurm}
teleopbench=$(realpath "${TELEOPBENCH:-build/sim/teleopbench}")
suite=$(realpath "$suite")
mkdir -p "$out"
out=$(realpath "$out")

# One array task per shard; Slurm numbers tasks from 1 here, as --shard I/N does.
array=$(sbatch --parsable --export=ALL --array="1-$shards" --job-name=teleopbench-shards \
  --output="$out/shard-%a.slurm.log" --cpus-per-task=2 \
  --wrap="\"$teleopbench\" test \"$suite\" --jobs 2 --shard \$SLURM_ARRAY_TASK_ID/$shards \
          --out \"$out/shard-\$SLURM_ARRAY_TASK_ID\" --junit \"$out/shard-\$SLURM_ARRAY_TASK_ID.xml\"")

# afterany: merge even when a shard failed (a failing scenario is what the report is for).
inputs=""
for ((i = 1; i <= shards; ++i)); do inputs+=" \"$out/shard-$i.xml\""; done
sbatch --parsable --export=ALL --dependency="afterany:$array" --job-name=teleopbench-merge \
  --output="$out/merge.slurm.log" \
  --wrap="\"$teleopbench\" test --merge-junit \"$out/scenarios.xml\"$inputs"
echo "submitted: shards as job $array; the merged report will be $out/scenarios.xml"
