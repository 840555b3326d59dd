"""The outputs of one frame: copies by default (each frame's arrays are new, as upstream's retargeters make them),
read-only views of the engine's buffers with copy=False, and views that outlive their pipeline without dangling.

The lifetime tests are the ones AddressSanitizer is for: in the ASan build (scripts/test.sh) the module is
sanitized and a view reading freed memory fails the test.

Run by ctest (python_output_views) with PYTHONPATH=<build>/python and TB_SOURCE_DIR=<repository>.
"""

import gc
import unittest
import weakref

import numpy as np

import teleopbench
from so101_joint_pipeline_test import SO101_JOINTS, build_so101_joint_pipeline, leader_frame

FIRST = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
SECOND = [-0.6, -0.5, -0.4, -0.3, -0.2, -0.1]


def as_action(positions):
    return np.array(positions, dtype=np.float32)


class CopiesTest(unittest.TestCase):
    def test_each_frame_returns_new_arrays_that_later_frames_leave_alone(self):
        pipeline = build_so101_joint_pipeline()
        first = pipeline(leader_frame(FIRST))["action"][0]
        second = pipeline(leader_frame(SECOND))["action"][0]
        np.testing.assert_array_equal(first, as_action(FIRST))
        np.testing.assert_array_equal(second, as_action(SECOND))
        self.assertTrue(first.flags.owndata)
        self.assertTrue(first.flags.writeable)  # the caller's own array

    def test_writing_to_a_copy_does_not_reach_the_engine(self):
        pipeline = build_so101_joint_pipeline()
        first = pipeline(leader_frame(FIRST))["action"][0]
        first[:] = 9
        view = pipeline(None, copy=False)["action"]  # a frame without input: the reorderer holds its last action
        np.testing.assert_array_equal(view[0], as_action(FIRST))


class ViewsTest(unittest.TestCase):
    def test_a_view_holds_the_same_values_as_a_copy(self):
        pipeline = build_so101_joint_pipeline()
        view = pipeline(leader_frame(FIRST), copy=False)["action"][0]
        self.assertEqual(view.dtype, np.float32)
        self.assertEqual(view.shape, (len(SO101_JOINTS),))
        np.testing.assert_array_equal(view, as_action(FIRST))

    def test_a_view_is_read_only(self):
        pipeline = build_so101_joint_pipeline()
        view = pipeline(leader_frame(FIRST), copy=False)["action"][0]
        with self.assertRaises(ValueError) as raised:
            view[0] = 1.0
        self.assertIn("read-only", str(raised.exception))

    def test_the_next_compute_overwrites_a_view(self):
        # Documented: a view is valid until the next compute, which writes the same buffer.
        pipeline = build_so101_joint_pipeline()
        view = pipeline(leader_frame(FIRST), copy=False)["action"][0]
        again = pipeline(leader_frame(SECOND), copy=False)["action"][0]
        np.testing.assert_array_equal(view, as_action(SECOND))
        self.assertTrue(np.shares_memory(view, again))


class LifetimeTest(unittest.TestCase):
    def test_a_view_keeps_the_graph_alive_after_the_pipeline_is_gone(self):
        pipeline = build_so101_joint_pipeline()
        view = pipeline(leader_frame(FIRST), copy=False)["action"][0]
        pipeline_ref = weakref.ref(pipeline)
        del pipeline
        gc.collect()
        self.assertIsNone(pipeline_ref())  # the Python object is gone ...
        # ... and the buffer the view reads is still the graph's, alive (ASan would report a use after free).
        np.testing.assert_array_equal(view, as_action(FIRST))
        self.assertEqual(float(view.sum()), float(as_action(FIRST).sum()))

    def test_a_view_taken_from_a_group_outlives_the_group_and_the_pipeline(self):
        group = build_so101_joint_pipeline()(leader_frame(SECOND), copy=False)["action"]
        view = group[0]
        del group
        gc.collect()
        np.testing.assert_array_equal(view, as_action(SECOND))

    def test_a_copy_outlives_its_pipeline(self):
        action = build_so101_joint_pipeline()(leader_frame(FIRST))["action"][0]
        gc.collect()
        np.testing.assert_array_equal(action, as_action(FIRST))

    def test_many_pipelines_made_and_dropped_with_their_views_held(self):
        views = []
        for i in range(50):
            positions = [0.01 * i] * len(SO101_JOINTS)
            views.append((positions, build_so101_joint_pipeline()(leader_frame(positions), copy=False)["action"][0]))
        gc.collect()
        for positions, view in views:
            np.testing.assert_array_equal(view, as_action(positions))

    def test_a_parameter_state_outlives_its_pipeline(self):
        from franka_stack_pipeline_test import build_franka_stack_pipeline
        state = build_franka_stack_pipeline().parameter_state("ee_pose")
        gc.collect()
        self.assertEqual(state.get_all_values()["rotation_offset_rpy"], [90.0, 0.0, 0.0])


class LeafInputErrorsTest(unittest.TestCase):
    def test_an_unknown_leaf_is_refused_naming_the_leaves(self):
        pipeline = build_so101_joint_pipeline()
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline({"leadr": {"deviceio_joint_state": None}})
        self.assertEqual(str(raised.exception), "leaf 'leadr' is not a leaf node of this pipeline; the leaf nodes are "
                                                "[leader]")

    def test_an_unknown_input_is_refused_with_the_engines_message(self):
        pipeline = build_so101_joint_pipeline()
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline({"leader": {"joint_state": None}})
        self.assertEqual(str(raised.exception), "Graph::FindLeafInput(): 'leader.joint_state' is not an external "
                                                "input; the external inputs are [leader.deviceio_joint_state]")

    def test_a_bad_joint_value_names_the_joint_and_key(self):
        pipeline = build_so101_joint_pipeline()
        frame = leader_frame(FIRST)
        frame["leader"]["deviceio_joint_state"]["joints"][2]["position"] = "0.3"
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline(frame)
        self.assertEqual(str(raised.exception), "leaf 'leader' input 'deviceio_joint_state' slot "
                                                "'joint_state' joints[2] key 'position': expected a float, "
                                                "got str")

    def test_an_unknown_joint_key_is_refused(self):
        pipeline = build_so101_joint_pipeline()
        frame = leader_frame(FIRST)
        frame["leader"]["deviceio_joint_state"]["joints"][0]["pos"] = 0.1
        with self.assertRaises(teleopbench.Error) as raised:
            pipeline(frame)
        self.assertEqual(str(raised.exception), "leaf 'leader' input 'deviceio_joint_state' slot "
                                                "'joint_state' joints[0]: key 'pos' is unknown; expected "
                                                "[name, position, velocity, effort, valid]")

    def test_numpy_scalars_and_ints_are_positions_too(self):
        pipeline = build_so101_joint_pipeline()
        frame = leader_frame(FIRST)
        joints = frame["leader"]["deviceio_joint_state"]["joints"]
        joints[0]["position"] = np.float64(0.1)
        joints[1]["position"] = np.float32(0.25)
        joints[2]["position"] = 1
        action = pipeline(frame)["action"][0]
        np.testing.assert_array_equal(action[:3], np.array([0.1, 0.25, 1.0], dtype=np.float32))


if __name__ == "__main__":
    unittest.main()
