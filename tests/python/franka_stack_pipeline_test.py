"""Upstream's Franka stack pipeline, in Python, on the teleopbench module: the XR kinds, transformed(), ValueInput,
an array TensorReorderer input, and ParameterState get/set.

build_franka_stack_pipeline below is Isaac Teleop's own example (NVIDIA/IsaacTeleop@eb2cbd57
docs/source/references/retargeting/retargeters.rst, "Build a Retargeting Pipeline", from stack_ik_abs_env_cfg.py) with
only its import lines changed (to one). Its actions are checked, bit for bit, against the C++ engine running the same
graph from its pipeline file, scenes/pipelines/franka_stack_xr.yaml (which FrankaStackPipelineTest checks against the
C++ builder BuildFrankaStackPipeline), on the same random frames.

Run by ctest (python_franka_stack_pipeline) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import os
import unittest

import numpy as np

from teleopbench import (ControllersSource, HandsSource, OutputCombiner, ValueInput, GripperRetargeter,
                         GripperRetargeterConfig, Se3AbsRetargeter, Se3RetargeterConfig, TensorReorderer,
                         TransformMatrix)
import teleopbench

def build_franka_stack_pipeline():

    # 1. Create input sources
    controllers = ControllersSource(name="controllers")
    hands = HandsSource(name="hands")

    # 2. Apply coordinate-frame transform (world_T_anchor provided by IsaacTeleopDevice)
    transform_input = ValueInput("world_T_anchor", TransformMatrix())
    transformed_controllers = controllers.transformed(
        transform_input.output(ValueInput.VALUE)
    )

    # 3. Create and connect retargeters
    se3_cfg = Se3RetargeterConfig(
        input_device=ControllersSource.RIGHT,
        target_offset_roll=90.0,
    )
    se3 = Se3AbsRetargeter(se3_cfg, name="ee_pose")
    connected_se3 = se3.connect({
        ControllersSource.RIGHT: transformed_controllers.output(ControllersSource.RIGHT),
    })

    gripper_cfg = GripperRetargeterConfig(hand_side="right")
    gripper = GripperRetargeter(gripper_cfg, name="gripper")
    connected_gripper = gripper.connect({
        ControllersSource.RIGHT: transformed_controllers.output(ControllersSource.RIGHT),
        HandsSource.RIGHT: hands.output(HandsSource.RIGHT),
    })

    # 4. Flatten into a single action tensor with TensorReorderer
    ee_elements = ["pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"]
    reorderer = TensorReorderer(
        input_config={
            "ee_pose": ee_elements,
            "gripper_command": ["gripper_value"],
        },
        output_order=ee_elements + ["gripper_value"],
        name="action_reorderer",
        input_types={"ee_pose": "array", "gripper_command": "scalar"},
    )
    connected_reorderer = reorderer.connect({
        "ee_pose": connected_se3.output("ee_pose"),
        "gripper_command": connected_gripper.output("gripper_command"),
    })

    # 5. Return OutputCombiner with "action" key
    return OutputCombiner({"action": connected_reorderer.output("output")})

# ---- end of upstream's example ----

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PIPELINE_FILE = os.path.join(SOURCE_DIR, "scenes", "pipelines", "franka_stack_xr.yaml")

RANDOM_SEED = 20261217
RANDOM_FRAMES = 100
FRAME_NS = 11_111_111  # 90 Hz
NUM_HAND_JOINTS = 26


def unit_quaternion(rng):
    q = rng.normal(size=4)
    return (q / np.linalg.norm(q)).astype(np.float32)


def controller(rng):
    """A random ControllerInput (upstream's slot order and names), or None for an untracked controller."""
    if rng.uniform() < 0.1:
        return None
    return {
        "controller_grip_position": rng.uniform(-1, 1, size=3).astype(np.float32),
        "controller_grip_orientation": unit_quaternion(rng),
        "controller_grip_is_valid": bool(rng.uniform() < 0.9),
        "controller_aim_position": rng.uniform(-1, 1, size=3).astype(np.float32),
        "controller_aim_orientation": unit_quaternion(rng),
        "controller_aim_is_valid": True,
        "controller_primary_click": 0.0,
        "controller_secondary_click": 0.0,
        "controller_thumbstick_x": float(rng.uniform(-1, 1)),
        "controller_thumbstick_y": float(rng.uniform(-1, 1)),
        "controller_thumbstick_click": 0.0,
        "controller_menu_click": 0.0,
        "controller_squeeze_value": float(rng.uniform()),
        "controller_trigger_value": float(rng.uniform()),
    }


def hand(rng):
    """A random HandInput; None half the time, so that the gripper runs on the trigger alone too."""
    if rng.uniform() < 0.5:
        return None
    return [
        rng.uniform(-0.2, 0.2, size=(NUM_HAND_JOINTS, 3)).astype(np.float32),
        np.stack([unit_quaternion(rng) for _ in range(NUM_HAND_JOINTS)]),
        np.full(NUM_HAND_JOINTS, 0.01, dtype=np.float32),
        np.ones(NUM_HAND_JOINTS, dtype=np.uint8),
    ]


def world_T_anchor(rng):
    q = unit_quaternion(rng).astype(np.float64)
    x, y, z, w = q
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = rng.uniform(-1, 1, size=3)
    return matrix.astype(np.float32)


def random_frames():
    rng = np.random.default_rng(RANDOM_SEED)
    for i in range(RANDOM_FRAMES):
        inputs = {
            "controllers": {"deviceio_controller_left": controller(rng), "deviceio_controller_right": controller(rng)},
            "hands": {"deviceio_hand_left": None, "deviceio_hand_right": hand(rng)},
            "world_T_anchor": {"value": world_T_anchor(rng)},
        }
        context = teleopbench.ComputeContext(graph_time=teleopbench.GraphTime(i * FRAME_NS),
                                             reset=(i == RANDOM_FRAMES // 2),
                                             execution_state=teleopbench.ExecutionState.RUNNING)
        yield inputs, context


class FrankaStackPipelineTest(unittest.TestCase):
    def test_actions_equal_the_engines_from_the_pipeline_file(self):
        pipeline = build_franka_stack_pipeline()
        engine = teleopbench.load_pipeline(PIPELINE_FILE)
        self.assertEqual(sorted(pipeline.leaf_inputs()), sorted(engine.leaf_inputs()))
        moved = 0
        for inputs, context in random_frames():
            action = pipeline(inputs, context)["action"][0]
            expected = engine(inputs, context)["action"][0]
            self.assertEqual(action.shape, (8,))
            np.testing.assert_array_equal(action, expected)
            moved += int(np.any(action[:3] != 0))
        self.assertGreater(moved, RANDOM_FRAMES // 2)  # the frames did drive the pose

    def test_a_parameter_set_from_python_changes_the_next_frame(self):
        pipeline = build_franka_stack_pipeline()
        self.assertEqual(pipeline.get_parameter("ee_pose", "rotation_offset_rpy"), [90.0, 0.0, 0.0])
        inputs, context = next(random_frames())
        before = pipeline(inputs, context)["action"][0]
        pipeline.set_parameters("ee_pose", {"rotation_offset_rpy": [0.0, 0.0, 45.0]})
        self.assertEqual(pipeline.get_parameter("ee_pose", "rotation_offset_rpy"), [0.0, 0.0, 45.0])
        after = pipeline(inputs, context)["action"][0]
        np.testing.assert_array_equal(after[:3], before[:3])  # a rotation offset leaves the position alone
        self.assertFalse(np.array_equal(after[3:7], before[3:7]))
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline.set_parameters("ee_pose", {"rotation_offset_rpy": [1.0]})
        self.assertEqual(str(raised.exception),
                         "ParameterState::Set(): node 'ee_pose': invalid value for parameter 'rotation_offset_rpy': "
                         "expected 3 numbers [roll, pitch, yaw], got [1]")

    def test_a_required_value_input_left_unfed_is_the_engines_error(self):
        pipeline = build_franka_stack_pipeline()
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline({})
        self.assertEqual(str(raised.exception),
                         "Graph::Compute(): required input 'value' of leaf node 'world_T_anchor' was not provided for "
                         "this frame (expected transform {float32[4,4] transform_matrix})")

    def test_an_absent_group_refuses_to_be_read_or_iterated(self):
        hands = HandsSource(name="hands")
        pipeline = OutputCombiner({"right": hands.output(HandsSource.RIGHT)})
        right = pipeline({"hands": {"deviceio_hand_left": None, "deviceio_hand_right": None}})["right"]
        self.assertTrue(right.is_none)
        self.assertEqual(len(right), 4)
        for read in (lambda: right[0], lambda: list(right)):
            with self.assertRaises(teleopbench.Error) as raised:
                read()
            self.assertEqual(str(raised.exception), "cannot read from absent group 'hand'")


if __name__ == "__main__":
    unittest.main()
