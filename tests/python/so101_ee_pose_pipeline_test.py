"""Upstream's SO-101 pipeline in ee_pose mode, in Python, on the teleopbench module.

Isaac Teleop's joint-space docs (NVIDIA/IsaacTeleop@eb2cbd57 docs/source/references/retargeting/joint_space.rst, "Use
it from Python") give the joint-mode builder and say: "For ee_pose mode, build the retargeter with mode="ee_pose" + a
urdf_path / ee_link and flatten ee_pose + gripper_command into the env's task-space action layout."
build_so101_ee_pose_pipeline below is that: upstream's builder with those changes. Its actions, on a real leader
recording read with load_mcap, equal the C++ engine's running scenes/pipelines/so101_follower_task.yaml (the same
graph as a pipeline file), frame by frame and as one batch.

Run by ctest (python_so101_ee_pose_pipeline) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import os
import unittest

import numpy as np

from teleopbench import JointStateSource, OutputCombiner, JointStateRetargeter, JointStateRetargeterConfig, TensorReorderer
import teleopbench

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
URDF = os.path.join(SOURCE_DIR, "scenes", "so101_leader.urdf")
PIPELINE_FILE = os.path.join(SOURCE_DIR, "scenes", "pipelines", "so101_follower_task.yaml")
RECORDING = os.path.join(SOURCE_DIR, "recordings", "so101_bipu_startled.mcap")

SO101_JOINTS = ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper"]
EE_ELEMENTS = ["pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"]
# The leader's gripper range, as the pipeline file gives it: (2000 - 2048) and (3000 - 2048) ticks of 2*pi/4096.
GRIPPER_OPEN = -0.0736311
GRIPPER_CLOSE = 1.4603497


def build_so101_ee_pose_pipeline():
    source = JointStateSource(name="leader", collection_id="so101_leader", joint_names=SO101_JOINTS)
    retargeter = JointStateRetargeter(
        name="leader_ee",
        mode="ee_pose",
        config=JointStateRetargeterConfig(device_joints=SO101_JOINTS, urdf_path=URDF, ee_link="gripper_frame_link",
                                          gripper_joint="gripper", gripper_open=GRIPPER_OPEN,
                                          gripper_close=GRIPPER_CLOSE),
    )
    head = retargeter.connect({JointStateRetargeter.JOINTS: source.output(JointStateSource.JOINTS)})
    reorderer = TensorReorderer(
        input_config={"ee_pose": EE_ELEMENTS, "gripper_command": ["gripper_value"]},
        output_order=EE_ELEMENTS + ["gripper_value"],
        name="action_reorderer",
        input_types={"ee_pose": "array", "gripper_command": "scalar"},
    )
    connected = reorderer.connect({"ee_pose": head.output(JointStateRetargeter.EE_POSE),
                                   "gripper_command": head.output(JointStateRetargeter.GRIPPER_COMMAND)})
    return OutputCombiner({"action": connected.output("output")})


def record(names, positions):
    return {"leader": {"deviceio_joint_state": {
        "device_id": "so101_leader",
        "joints": [{"name": name, "position": float(p)} for name, p in zip(names, positions)],
    }}}


def running(t_ns):
    return teleopbench.ComputeContext(graph_time=teleopbench.GraphTime(int(t_ns)),
                                      execution_state=teleopbench.ExecutionState.RUNNING)


class So101EePosePipelineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.trace = teleopbench.load_mcap(RECORDING)

    def test_actions_equal_the_engines_from_the_pipeline_file_on_a_real_recording(self):
        pipeline = build_so101_ee_pose_pipeline()
        engine = teleopbench.load_pipeline(PIPELINE_FILE)
        names, positions, times = self.trace["joint_names"], self.trace["positions"], self.trace["sample_time_ns"]
        for i in range(len(times)):
            action = pipeline(record(names, positions[i]), running(times[i]))["action"][0]
            expected = engine(record(names, positions[i]), running(times[i]))["action"][0]
            self.assertEqual(action.shape, (8,))
            np.testing.assert_array_equal(action, expected, err_msg=f"frame {i}")
        self.assertAlmostEqual(float(np.linalg.norm(action[3:7])), 1.0, places=6)  # a unit quaternion

    def test_a_batch_of_the_recording_equals_its_frames(self):
        names, positions, times = self.trace["joint_names"], self.trace["positions"], self.trace["sample_time_ns"]
        batch = build_so101_ee_pose_pipeline().compute_batch(
            {"leader": {"deviceio_joint_state": {"device_id": "so101_leader", "joint_names": names,
                                                 "positions": positions}}}, times)
        one_frame = build_so101_ee_pose_pipeline()
        for i in range(len(times)):
            expected = one_frame(record(names, positions[i]), running(times[i]))["action"][0]
            np.testing.assert_array_equal(batch["action"][0][i], expected, err_msg=f"frame {i}")

    def test_the_gripper_is_closedness_between_open_and_closed(self):
        pipeline = build_so101_ee_pose_pipeline()
        for gripper, closedness in ((GRIPPER_OPEN, 0.0), (GRIPPER_CLOSE, 1.0)):
            action = pipeline(record(SO101_JOINTS, [0, 0, 0, 0, 0, gripper]), running(0))["action"][0]
            self.assertAlmostEqual(float(action[7]), closedness, places=6)

    def test_a_chain_joint_missing_from_device_joints_is_refused(self):
        with self.assertRaises(teleopbench.Error) as raised:
            JointStateRetargeter(name="leader_ee", mode="ee_pose",
                                 config=JointStateRetargeterConfig(device_joints=SO101_JOINTS[1:], urdf_path=URDF,
                                                                   ee_link="gripper_frame_link"))
        self.assertEqual(str(raised.exception),
                         "teleopbench.JointStateRetargeter: node 'leader_ee': JointStateRetargeter(): node 'leader_ee': "
                         "URDF joints [shoulder_pan] on the chain to 'gripper_frame_link' are not device joints; "
                         "device_joints is [shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]")


if __name__ == "__main__":
    unittest.main()
