"""Upstream's SO-101 joint pipeline, in Python, on the teleopbench module.

build_so101_joint_pipeline below is Isaac Teleop's own example (NVIDIA/IsaacTeleop@eb2cbd57
docs/source/references/retargeting/joint_space.rst, "Use it from Python") with only its import line changed. Its outputs
are checked against the C++ engine's on the same frames: the fixture tests/data/so101_mirror.frames.jsonl, whose
outputs FramesJsonlTest.RunsTheCliFixture (tests/pipeline/frames_jsonl_test.cc) and tests/cli/cli_smoke_test.sh
assert for `teleopbench retarget`.

Run by ctest (python_so101_joint_pipeline) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import json
import os
import unittest

import numpy as np

from teleopbench import JointStateSource, OutputCombiner, JointStateRetargeter, JointStateRetargeterConfig, TensorReorderer
import teleopbench

SO101_JOINTS = ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper"]

def build_so101_joint_pipeline():
    source = JointStateSource(name="leader", collection_id="so101_leader", joint_names=SO101_JOINTS)
    retargeter = JointStateRetargeter(
        name="leader",
        mode="joint",
        config=JointStateRetargeterConfig(device_joints=SO101_JOINTS, target_joints=SO101_JOINTS),
    )
    head = retargeter.connect({JointStateRetargeter.JOINTS: source.output(JointStateSource.JOINTS)})
    reorderer = TensorReorderer(
        input_config={"joint_targets": SO101_JOINTS},
        output_order=SO101_JOINTS,
        name="action_reorderer",
        input_types={"joint_targets": "scalar"},
    )
    connected = reorderer.connect({"joint_targets": head.output("joint_targets")})
    return OutputCombiner({"action": connected.output("output")})

# ---- end of upstream's example ----

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
FIXTURE = os.path.join(SOURCE_DIR, "tests", "data", "so101_mirror.frames.jsonl")

# The C++ engine's actions on the fixture's four frames (FramesJsonlTest.RunsTheCliFixture; the first line is
# cli_smoke_test.sh's first_action): positions, a null frame (the retargeter holds), a reset without input (the
# hold buffer cleared), a paused frame (joint mode mirrors whatever the state).
ENGINE_ACTIONS = [
    [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    [0, 0, 0, 0, 0, 0],
    [-0.5, 0.25, 1.5, -1, 0, 0.75],
]

RANDOM_SEED = 20261217
RANDOM_FRAMES = 200


def frame_of(line):
    """One input line of the JSON-lines frame format (retarget/pipeline/frames_jsonl.h) as the module's call."""
    frame = json.loads(line)
    context = teleopbench.ComputeContext(
        graph_time=teleopbench.GraphTime(frame["t_ns"], frame["t_ns"]),
        reset=frame.get("reset", False),
        execution_state=frame.get("state", "running"),
    )
    return frame.get("inputs", {}), context


def leader_frame(positions):
    return {"leader": {"deviceio_joint_state": {
        "device_id": "so101_leader",
        "joints": [{"name": name, "position": float(p)} for name, p in zip(SO101_JOINTS, positions)],
    }}}


class So101JointPipelineTest(unittest.TestCase):
    def test_outputs_equal_the_engine_on_the_cli_fixture(self):
        pipeline = build_so101_joint_pipeline()
        with open(FIXTURE) as lines:
            frames = [frame_of(line) for line in lines]
        self.assertEqual(len(frames), len(ENGINE_ACTIONS))
        for (inputs, context), expected in zip(frames, ENGINE_ACTIONS):
            outputs = pipeline(inputs, context)
            self.assertEqual(list(outputs), ["action"])
            action = outputs["action"][0]
            self.assertEqual(action.dtype, np.float32)
            self.assertEqual(action.shape, (6,))
            # Exact: the engine's action is float32, and so is each expected decimal.
            np.testing.assert_array_equal(action, np.array(expected, dtype=np.float32))

    def test_random_frames_mirror_in_float32(self):
        # Joint mode is the identity map here, so the engine's action is each position rounded to float32.
        pipeline = build_so101_joint_pipeline()
        rng = np.random.default_rng(RANDOM_SEED)
        for i in range(RANDOM_FRAMES):
            positions = rng.uniform(-np.pi, np.pi, size=len(SO101_JOINTS))
            context = teleopbench.ComputeContext(graph_time=teleopbench.GraphTime(i * 10_000_000),
                                                 execution_state=teleopbench.ExecutionState.RUNNING)
            action = pipeline(leader_frame(positions), context)["action"][0]
            np.testing.assert_array_equal(action, positions.astype(np.float32))

    def test_the_output_group_reads_like_upstreams(self):
        action = build_so101_joint_pipeline()(leader_frame([0.1] * 6))["action"]
        self.assertFalse(action.is_none)
        self.assertEqual(len(action), 1)
        np.testing.assert_array_equal(action["action_flat"], action[0])
        # Iterable, as upstream's group (a class whose __getitem__ indexes a list) is: unpacking and for loops.
        (flat,) = action
        self.assertIs(flat, action[0])
        self.assertEqual([id(value) for value in action], [id(action[0])])
        with self.assertRaises(IndexError):
            action[1]

    def test_a_joint_name_mismatch_is_rejected_at_connect_with_the_engines_message(self):
        source = JointStateSource(name="leader", collection_id="so101_leader", joint_names=SO101_JOINTS)
        swapped = SO101_JOINTS[1::-1] + SO101_JOINTS[2:]
        retargeter = JointStateRetargeter(name="leader", mode="joint",
                                          config=JointStateRetargeterConfig(device_joints=swapped))
        with self.assertRaises(teleopbench.Error) as raised:
            retargeter.connect({JointStateRetargeter.JOINTS: source.output(JointStateSource.JOINTS)})
        self.assertEqual(str(raised.exception), CONNECT_MISMATCH_MESSAGE)
        self.assertIsInstance(raised.exception, ValueError)  # as upstream's connect-time errors

    def test_an_unknown_config_field_is_rejected_with_the_registrys_message(self):
        with self.assertRaises(teleopbench.Error) as raised:
            JointStateRetargeter(name="leader", mode="joint",
                                 config=JointStateRetargeterConfig(device_joint=SO101_JOINTS))
        self.assertEqual(str(raised.exception), UNKNOWN_KEY_MESSAGE)

    def test_a_float64_array_in_a_float32_slot_is_refused(self):
        anchor = teleopbench.ValueInput("anchor", teleopbench.TransformMatrix())
        pipeline = OutputCombiner({"anchor": anchor.output(teleopbench.ValueInput.VALUE)})
        np.testing.assert_array_equal(
            pipeline({"anchor": {"value": np.eye(4, dtype=np.float32)}})["anchor"][0], np.eye(4))
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline({"anchor": {"value": np.eye(4)}})
        self.assertEqual(str(raised.exception), "leaf 'anchor' input 'value' slot 'transform_matrix': expected "
                                                "float32[4,4], got a float64[4,4] array")


# The engine's messages, unchanged. The retargeter is "leader (JointStateRetargeter)" in the graph because its source
# is also named "leader" (README, "Python module (preview)").
CONNECT_MISMATCH_MESSAGE = (
    "GraphBuilder::Connect(): node 'leader (JointStateRetargeter)' (JointStateRetargeter): input 'joints' cannot take "
    "output 'joints' of node 'leader': names differ: expected [shoulder_lift, shoulder_pan, elbow_flex, wrist_flex, "
    "wrist_roll, gripper], given [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper] (names "
    "are matched in order)")
UNKNOWN_KEY_MESSAGE = (
    "teleopbench.JointStateRetargeter: node 'leader': config key 'device_joint' is unknown; expected one of [mode, "
    "device_joints, target_joints, joint_map, scale, offset, sign, urdf_path, ee_link, gripper_joint, gripper_open, "
    "gripper_close, clutch]")

if __name__ == "__main__":
    unittest.main()
