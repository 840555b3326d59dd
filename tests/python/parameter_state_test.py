"""ParameterState from Python (upstream's methods: set, get, get_all_values, get_all_parameter_specs,
reset_to_defaults, save_to_file, load_from_file) on the Se3AbsRetargeter of upstream's Franka stack pipeline, the
file format the CLI's --params reads (retarget/pipeline/parameter_file.h), and the deviations the README lists
(a set is all-or-nothing; a loaded file is checked).

Run by ctest (python_parameter_state) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import json
import os
import tempfile
import unittest

import numpy as np

import teleopbench
from franka_stack_pipeline_test import build_franka_stack_pipeline, random_frames

DEFAULTS = {"rotation_offset_rpy": [90.0, 0.0, 0.0], "position_offset_xyz": [0.0, 0.0, 0.0],
            "zero_out_xy_rotation": True, "use_wrist_rotation": False, "use_wrist_position": True}


class ParameterStateTest(unittest.TestCase):
    def setUp(self):
        self.pipeline = build_franka_stack_pipeline()
        self.state = self.pipeline.parameter_state("ee_pose")
        self.folder = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.folder.cleanup()

    def path(self, name):
        return os.path.join(self.folder.name, name)

    def test_values_start_at_the_configs(self):
        self.assertEqual(self.state.name, "ee_pose")
        self.assertEqual(self.state.get_all_values(), DEFAULTS)
        self.assertEqual(self.state.get(["use_wrist_rotation"]), {"use_wrist_rotation": False})

    def test_specs_describe_each_parameter(self):
        specs = self.state.get_all_parameter_specs()
        self.assertEqual(sorted(specs), sorted(DEFAULTS))
        rpy = specs["rotation_offset_rpy"]
        self.assertEqual(rpy["kind"], "vector")
        self.assertEqual(rpy["element_names"], ["roll", "pitch", "yaw"])
        self.assertEqual(specs["use_wrist_rotation"]["kind"], "bool")

    def test_a_set_reaches_the_next_frame(self):
        inputs, context = next(random_frames())
        before = self.pipeline(inputs, context)["action"][0]
        self.state.set({"position_offset_xyz": np.array([0.5, 0.0, 0.0])})
        after = self.pipeline(inputs, context)["action"][0]
        self.assertFalse(np.array_equal(before[:3], after[:3]))
        np.testing.assert_array_equal(after[3:], before[3:])  # a position offset leaves the orientation alone

    def test_a_set_with_one_invalid_value_changes_nothing(self):
        with self.assertRaises(teleopbench.Error) as raised:
            self.state.set({"use_wrist_rotation": True, "position_offset_xyz": [1.0]})
        self.assertEqual(str(raised.exception),
                         "ParameterState::Set(): node 'ee_pose': invalid value for parameter 'position_offset_xyz': "
                         "expected 3 numbers [x, y, z], got [1]")
        self.assertEqual(self.state.get_all_values(), DEFAULTS)

    def test_save_then_load_round_trips_through_the_clis_file_format(self):
        self.state.set({"rotation_offset_rpy": [0.0, 10.0, 20.0], "use_wrist_rotation": True})
        self.assertTrue(self.state.save_to_file(self.path("ee_pose.json")))
        with open(self.path("ee_pose.json")) as saved:
            self.assertEqual(json.load(saved)["rotation_offset_rpy"], [0.0, 10.0, 20.0])
        self.state.reset_to_defaults()
        self.assertEqual(self.state.get_all_values(), DEFAULTS)
        self.assertTrue(self.state.load_from_file(self.path("ee_pose.json")))
        self.assertEqual(self.state.get(["rotation_offset_rpy", "use_wrist_rotation"]),
                         {"rotation_offset_rpy": [0.0, 10.0, 20.0], "use_wrist_rotation": True})

    def test_a_missing_file_is_an_error_naming_it(self):
        # Deviation (README): upstream's load_from_file returns False for a missing file.
        with self.assertRaises(teleopbench.Error) as raised:
            self.state.load_from_file(self.path("missing.json"))
        self.assertIn("missing.json", str(raised.exception))

    def test_a_file_with_an_invalid_value_loads_nothing(self):
        with open(self.path("bad.json"), "w") as bad:
            json.dump({"use_wrist_rotation": True, "rotation_offset_rpy": "sideways"}, bad)
        with self.assertRaises(teleopbench.Error) as raised:
            self.state.load_from_file(self.path("bad.json"))
        self.assertIn("rotation_offset_rpy", str(raised.exception))
        self.assertEqual(self.state.get_all_values(), DEFAULTS)

    def test_a_node_without_parameters_is_refused(self):
        with self.assertRaises(teleopbench.Error) as raised:
            self.pipeline.parameter_state("gripper")
        self.assertEqual(str(raised.exception), "node 'gripper' has no tunable parameters")


if __name__ == "__main__":
    unittest.main()
