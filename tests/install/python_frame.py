"""The installed teleopbench Python module imports from where it was installed and computes one frame.

Run by tests/install/embed_test.sh (cmake --install) and deb_package_test.sh (the .deb) with PYTHONPATH naming the
installed site-packages folder (or none, when the package is installed under /usr):

    python3 tests/install/python_frame.py <the folder the module must come from>

Prints "python: <module file>; action: ..." and exits 0, or names what is wrong and exits 1.
"""

import os
import sys

import numpy as np

import teleopbench

JOINTS = ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper"]
POSITIONS = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6]

expected_folder = os.path.realpath(sys.argv[1])
module_file = os.path.realpath(teleopbench.__file__)
if os.path.dirname(module_file) != expected_folder:
    sys.exit(f"python_frame.py: teleopbench was imported from {module_file}, not from {expected_folder}")

# The SO-101 joint pipeline (source -> retargeter -> reorderer), one frame: joint mode mirrors the leader.
source = teleopbench.JointStateSource(name="leader", collection_id="so101_leader", joint_names=JOINTS)
retargeter = teleopbench.JointStateRetargeter(
    name="mirror", mode="joint",
    config=teleopbench.JointStateRetargeterConfig(device_joints=JOINTS, target_joints=JOINTS))
head = retargeter.connect({teleopbench.JointStateRetargeter.JOINTS: source.output(teleopbench.JointStateSource.JOINTS)})
reorderer = teleopbench.TensorReorderer(input_config={"joint_targets": JOINTS}, output_order=JOINTS,
                                        name="action_reorderer", input_types={"joint_targets": "scalar"})
pipeline = teleopbench.OutputCombiner({"action": reorderer.connect({"joint_targets": head.output("joint_targets")})
                                       .output("output")})
joints = [{"name": name, "position": p} for name, p in zip(JOINTS, POSITIONS)]
outputs = pipeline({"leader": {"deviceio_joint_state": {"device_id": "so101_leader", "joints": joints}}},
                   teleopbench.ComputeContext(execution_state="running"))
action = np.asarray(outputs["action"][0])
if action.dtype != np.float32 or not np.allclose(action, POSITIONS, atol=1e-6):
    sys.exit(f"python_frame.py: the action is {action!r}, expected {POSITIONS} as float32")
print(f"python: {module_file}; action: {' '.join(f'{a:.4f}' for a in action)}")
