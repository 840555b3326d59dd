"""OutputCombiner.compute_batch: N frames in one call equal N one-frame calls, bit for bit, for the SO-101 joint
pipeline (a joint-state record) and upstream's Franka stack pipeline (array, float and bool slots, an optional hand
absent in some frames, two outputs' worth of groups); a bad input is refused before any frame runs.

Run by ctest (python_compute_batch) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import unittest

import numpy as np

import gil_probe
import teleopbench
from franka_stack_pipeline_test import (FRAME_NS, NUM_HAND_JOINTS, build_franka_stack_pipeline, controller, hand)
from so101_joint_pipeline_test import SO101_JOINTS, build_so101_joint_pipeline, leader_frame

RANDOM_SEED = 20261218
NUM_FRAMES = 500
FRAME_PERIOD_NS = 10_000_000
GIL_BATCH_FRAMES = 2_000_000  # about 0.2 s of frames


def running(t_ns, reset=False):
    return teleopbench.ComputeContext(graph_time=teleopbench.GraphTime(int(t_ns)), reset=reset,
                                      execution_state=teleopbench.ExecutionState.RUNNING)


def so101_batch(positions):
    return {"leader": {"deviceio_joint_state": {"device_id": "so101_leader", "joint_names": SO101_JOINTS,
                                                "positions": positions}}}


class So101BatchTest(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(RANDOM_SEED)
        self.positions = rng.uniform(-np.pi, np.pi, size=(NUM_FRAMES, len(SO101_JOINTS)))
        self.times = np.arange(NUM_FRAMES, dtype=np.int64) * FRAME_PERIOD_NS

    def test_a_batch_equals_one_frame_calls(self):
        batch = build_so101_joint_pipeline().compute_batch(so101_batch(self.positions), self.times)
        self.assertEqual(list(batch), ["action"])
        actions = batch["action"][0]
        self.assertEqual(actions.dtype, np.float32)
        self.assertEqual(actions.shape, (NUM_FRAMES, len(SO101_JOINTS)))
        self.assertTrue(batch["action"].frames_present.all())
        one_frame = build_so101_joint_pipeline()
        for i in range(NUM_FRAMES):
            expected = one_frame(leader_frame(self.positions[i]), running(self.times[i]))["action"][0]
            np.testing.assert_array_equal(actions[i], expected)

    def test_a_mask_makes_frames_absent_and_the_retargeter_holds_as_in_one_frame_calls(self):
        present = np.ones(NUM_FRAMES, dtype=bool)
        present[100:120] = False
        resets = np.zeros(NUM_FRAMES, dtype=bool)
        resets[300] = True
        pipeline = build_so101_joint_pipeline()
        actions = pipeline.compute_batch(so101_batch(self.positions), self.times, reset=resets,
                                         present={"leader": {"deviceio_joint_state": present}})["action"][0]
        one_frame = build_so101_joint_pipeline()
        for i in range(NUM_FRAMES):
            inputs = leader_frame(self.positions[i]) if present[i] else None
            expected = one_frame(inputs, running(self.times[i], bool(resets[i])))["action"][0]
            np.testing.assert_array_equal(actions[i], expected, err_msg=f"frame {i}")
        np.testing.assert_array_equal(actions[110], actions[99])  # held through the gap

    def test_an_empty_batch_returns_empty_columns(self):
        batch = build_so101_joint_pipeline().compute_batch(so101_batch(np.zeros((0, 6))), np.zeros(0, np.int64))
        self.assertEqual(batch["action"][0].shape, (0, 6))


    def test_the_frames_run_without_the_gil(self):
        pipeline = build_so101_joint_pipeline()
        positions = np.zeros((GIL_BATCH_FRAMES, len(SO101_JOINTS)))
        inputs, times = so101_batch(positions), np.arange(GIL_BATCH_FRAMES, dtype=np.int64)
        self.assertGreater(gil_probe.counts_during(lambda: pipeline.compute_batch(inputs, times)), 0)


class FrankaBatchTest(unittest.TestCase):
    def test_a_batch_of_xr_frames_equals_one_frame_calls(self):
        rng = np.random.default_rng(RANDOM_SEED)
        frames = [(controller(rng), hand(rng)) for _ in range(NUM_FRAMES)]
        # Columns: each slot's values over the frames (an absent input's rows hold anything; its mask says absent).
        blank_controller = controller(np.random.default_rng(0)) or controller(np.random.default_rng(1))
        controllers = [c or blank_controller for c, _ in frames]
        right = {name: np.array([c[name] for c in controllers]) for name in blank_controller}
        blank_hand = [np.zeros((NUM_HAND_JOINTS, 3), np.float32), np.tile(np.float32([0, 0, 0, 1]), (NUM_HAND_JOINTS, 1)),
                      np.zeros(NUM_HAND_JOINTS, np.float32), np.zeros(NUM_HAND_JOINTS, np.uint8)]
        hands = [h or blank_hand for _, h in frames]
        right_hand = [np.stack([h[slot] for h in hands]) for slot in range(4)]
        anchor = np.tile(np.eye(4, dtype=np.float32), (NUM_FRAMES, 1, 1))
        times = np.arange(NUM_FRAMES, dtype=np.int64) * FRAME_NS
        inputs = {"controllers": {"deviceio_controller_right": right},
                  "hands": {"deviceio_hand_right": right_hand},
                  "world_T_anchor": {"value": anchor}}
        present = {"controllers": {"deviceio_controller_right": np.array([c is not None for c, _ in frames])},
                   "hands": {"deviceio_hand_right": np.array([h is not None for _, h in frames])}}
        batch = build_franka_stack_pipeline().compute_batch(inputs, times, present=present)
        actions = batch["action"][0]
        self.assertEqual(actions.shape, (NUM_FRAMES, 8))

        one_frame = build_franka_stack_pipeline()
        for i, (c, h) in enumerate(frames):
            expected = one_frame({"controllers": {"deviceio_controller_right": c}, "hands": {"deviceio_hand_right": h},
                                  "world_T_anchor": {"value": np.eye(4, dtype=np.float32)}},
                                 running(times[i]))["action"]
            self.assertEqual(bool(batch["action"].frames_present[i]), not expected.is_none, f"frame {i}")
            if not expected.is_none:
                np.testing.assert_array_equal(actions[i], expected[0], err_msg=f"frame {i}")


class BatchErrorsTest(unittest.TestCase):
    def setUp(self):
        self.pipeline = build_so101_joint_pipeline()
        self.times = np.arange(4, dtype=np.int64)

    def error_of(self, inputs, times=None, **kwargs):
        with self.assertRaises(teleopbench.Error) as raised:
            self.pipeline.compute_batch(inputs, self.times if times is None else times, **kwargs)
        return str(raised.exception)

    def test_positions_of_the_wrong_shape(self):
        self.assertEqual(self.error_of(so101_batch(np.zeros((3, 6)))),
                         "leaf 'leader' input 'deviceio_joint_state' slot 'joint_state' key 'positions': "
                         "expected float64[4,6], got shape [3,6]")

    def test_missing_joint_names(self):
        inputs = {"leader": {"deviceio_joint_state": {"positions": np.zeros((4, 6))}}}
        self.assertEqual(self.error_of(inputs), "leaf 'leader' input 'deviceio_joint_state' slot "
                                                "'joint_state' key 'joint_names' is missing; expected a "
                                                "list of str")

    def test_an_unknown_record_key(self):
        inputs = so101_batch(np.zeros((4, 6)))
        inputs["leader"]["deviceio_joint_state"]["joints"] = []
        self.assertEqual(self.error_of(inputs), "leaf 'leader' input 'deviceio_joint_state' slot "
                                                "'joint_state': key 'joints' is unknown; expected "
                                                "[device_id, joint_names, positions, velocities, efforts, valid, "
                                                "sample_time_ns]")

    def test_float_times(self):
        self.assertEqual(self.error_of(so101_batch(np.zeros((4, 6))), times=np.zeros(4)),
                         "compute_batch: times_ns: expected an integer array [N] of graph times in ns, got a "
                         "float64 array of shape (4,)")

    def test_a_mask_for_an_input_without_values(self):
        self.assertEqual(self.error_of({}, present={"leader": {"deviceio_joint_state": np.ones(4, bool)}}),
                         "compute_batch: present: leaf 'leader' input 'deviceio_joint_state': leaf_inputs gives no "
                         "values for it")

    def test_a_mask_of_the_wrong_length(self):
        self.assertEqual(self.error_of(so101_batch(np.zeros((4, 6))),
                                       present={"leader": {"deviceio_joint_state": np.ones(3, bool)}}),
                         "compute_batch: present: leaf 'leader' input 'deviceio_joint_state': expected 4 bool values "
                         "(an array [4]), got a bool array of shape (3,)")


if __name__ == "__main__":
    unittest.main()
