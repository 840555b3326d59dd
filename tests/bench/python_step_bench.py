"""Benchmark: one pipeline step called from Python, and a batch of frames in one call (README, "Python module").

    PYTHONPATH=build/python /usr/bin/python3 tests/bench/python_step_bench.py [--repeats 15] [--json OUT.json]

Cases (medians over repeats of timeit loops; the machine is shared and noisy, so read the ratios to the baselines
measured in the same run, not the absolute times alone):
  so101_step        upstream's SO-101 joint pipeline (tests/python/so101_joint_pipeline_test.py), one frame: a
                    prepared input dict in, {"action": TensorGroup} out with a new float32[6] array
  so101_step_view   the same with copy=False (read-only views of the output buffer)
  so101_batch       compute_batch over 10 000 frames, per frame
  franka_step       upstream's Franka stack pipeline (XR controller + hand + anchor), one frame
  baseline_dict     building the SO-101 input dict in Python (what a caller does before each step)
  baseline_empty    one np.empty(6, np.float32): a numpy call, to scale the figures by the machine's speed
Upstream's Python engine takes 27 us for the SO-101 step on these machines (Isaac Teleop eb2cbd57 run unmodified);
that figure is not from this run, so the report gives both the ratio to it and the same-run baselines.
"""

import argparse
import json
import os
import statistics
import sys
import timeit

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "python"))

from franka_stack_pipeline_test import build_franka_stack_pipeline, random_frames  # noqa: E402
from so101_joint_pipeline_test import SO101_JOINTS, build_so101_joint_pipeline, leader_frame  # noqa: E402
import teleopbench  # noqa: E402

UPSTREAM_SO101_STEP_US = 27.0
BATCH_FRAMES = 10_000


def per_call_us(function, number, repeats):
    return statistics.median(timeit.repeat(function, number=number, repeat=repeats)) / number * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()

    so101 = build_so101_joint_pipeline()
    frame = leader_frame([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    context = teleopbench.ComputeContext(graph_time=teleopbench.GraphTime(0),
                                         execution_state=teleopbench.ExecutionState.RUNNING)
    positions = np.random.default_rng(20261218).uniform(-np.pi, np.pi, size=(BATCH_FRAMES, len(SO101_JOINTS)))
    times = np.arange(BATCH_FRAMES, dtype=np.int64) * 10_000_000
    batch = {"leader": {"deviceio_joint_state": {"device_id": "so101_leader", "joint_names": SO101_JOINTS,
                                                 "positions": positions}}}
    franka = build_franka_stack_pipeline()
    franka_inputs, franka_context = next(random_frames())

    figures = {
        "so101_step": per_call_us(lambda: so101(frame, context), 20_000, args.repeats),
        "so101_step_view": per_call_us(lambda: so101(frame, context, copy=False), 20_000, args.repeats),
        "so101_batch": per_call_us(lambda: so101.compute_batch(batch, times), 1, args.repeats) / BATCH_FRAMES,
        "franka_step": per_call_us(lambda: franka(franka_inputs, franka_context), 5_000, args.repeats),
        "baseline_dict": per_call_us(lambda: leader_frame([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), 20_000, args.repeats),
        "baseline_empty": per_call_us(lambda: np.empty(6, np.float32), 20_000, args.repeats),
    }
    print(f"{'case':18s} {'per frame':>12s} {'vs upstream 27 us':>18s} {'/ np.empty':>11s}")
    for name, us in figures.items():
        speedup = f"{UPSTREAM_SO101_STEP_US / us:.0f}x" if name.startswith("so101") else ""
        print(f"{name:18s} {us * 1000:9.0f} ns {speedup:>18s} {us / figures['baseline_empty']:10.1f}x")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({name: us * 1000 for name, us in figures.items()}, out, indent=2)


if __name__ == "__main__":
    main()
