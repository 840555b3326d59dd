"""teleopbench.load_mcap(): a joint-state MCAP recording as numpy arrays.

The bundled recordings/so101_*.mcap were made from the CSVs beside them (`teleopbench convert`, recordings/README.md):
sample and log times are the CSV's t_s in ns, positions the CSV's radians narrowed to float32 (the schema's type).
So the arrays must equal the CSV exactly, once the CSV's values are narrowed the same way.

Run by ctest (python_load_mcap) with PYTHONPATH=<build>/python, TB_SOURCE_DIR=<repository> and TB_CLI=<the
teleopbench binary> (which records the XR file of the non-joint-state case).
"""

import csv
import os
import subprocess
import tempfile
import unittest

import numpy as np

import teleopbench

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("TB_CLI", "")
RECORDINGS = os.path.join(SOURCE_DIR, "recordings")
TRACKED_TOPIC = "leader/joint_state_tracked"
ALL_SAMPLES_TOPIC = "leader/joint_state"
DEVICE_ID = "so101_leader"


def read_recording_csv(path):
    """A recordings/*.csv as (joint names without their unit, t_s float64[N], positions float64[N, J])."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=np.float64)
    names = [column.removesuffix("[rad]") for column in header[1:]]
    return names, body[:, 0], body[:, 1:]


class LoadMcapTest(unittest.TestCase):
    def check_equals_csv(self, stem, expected_frames):
        recording = teleopbench.load_mcap(os.path.join(RECORDINGS, stem + ".mcap"))
        names, t_s, positions = read_recording_csv(os.path.join(RECORDINGS, stem + ".csv"))
        self.assertEqual(len(t_s), expected_frames)
        self.assertEqual(recording["topic"], TRACKED_TOPIC)
        self.assertEqual(recording["device_id"], DEVICE_ID)
        self.assertEqual(recording["joint_names"], names)
        self.assertEqual(recording["recovery_note"], "")
        # The CSV's times are whole microseconds (6 decimals): round(t_s * 1e9) is exact.
        expected_ns = np.round(t_s * 1e9).astype(np.int64)
        self.assertEqual(recording["sample_time_ns"].dtype, np.int64)
        self.assertEqual(recording["log_time_ns"].dtype, np.int64)
        np.testing.assert_array_equal(recording["sample_time_ns"], expected_ns)
        np.testing.assert_array_equal(recording["log_time_ns"], expected_ns)
        self.assertEqual(recording["positions"].dtype, np.float64)
        self.assertEqual(recording["positions"].shape, (expected_frames, len(names)))
        np.testing.assert_array_equal(recording["positions"], positions.astype(np.float32).astype(np.float64))
        self.assertEqual(recording["valid"].dtype, np.bool_)
        self.assertTrue(recording["valid"].all())
        # Converted from a CSV of positions only: the records say they carry no velocity or effort.
        self.assertNotIn("velocities", recording)
        self.assertNotIn("efforts", recording)
        return recording

    def test_bipu_equals_its_csv(self):
        self.check_equals_csv("so101_bipu_startled", expected_frames=566)

    def test_cute_equals_its_csv(self):
        self.check_equals_csv("so101_cute_tapochek_ahe", expected_frames=592)

    def test_a_topic_can_be_chosen(self):
        path = os.path.join(RECORDINGS, "so101_bipu_startled.mcap")
        tracked = teleopbench.load_mcap(path)
        every_sample = teleopbench.load_mcap(path, topic=ALL_SAMPLES_TOPIC)
        self.assertEqual(every_sample["topic"], ALL_SAMPLES_TOPIC)
        np.testing.assert_array_equal(every_sample["positions"], tracked["positions"])
        np.testing.assert_array_equal(every_sample["sample_time_ns"], tracked["sample_time_ns"])

    def test_unknown_topic_lists_the_topics(self):
        path = os.path.join(RECORDINGS, "so101_bipu_startled.mcap")
        with self.assertRaisesRegex(teleopbench.Error,
                                    r"has no topic 'leader/nothing'; topics: \[leader/joint_state, leader/joint_state_tracked\]"):
            teleopbench.load_mcap(path, topic="leader/nothing")

    def test_missing_file_is_named(self):
        path = os.path.join(RECORDINGS, "no_such_recording.mcap")
        with self.assertRaisesRegex(teleopbench.Error, r"no_such_recording\.mcap"):
            teleopbench.load_mcap(path)

    def test_a_file_that_is_not_mcap_is_refused(self):
        path = os.path.join(RECORDINGS, "so101_bipu_startled.csv")
        with self.assertRaisesRegex(teleopbench.Error, r"so101_bipu_startled\.csv.*MCAP"):
            teleopbench.load_mcap(path)

    def test_an_mcap_without_joint_states_is_refused(self):
        self.assertTrue(CLI, "TB_CLI must name the teleopbench binary (tests/CMakeLists.txt sets it)")
        with tempfile.TemporaryDirectory() as work:
            path = os.path.join(work, "figure8.mcap")
            completed = subprocess.run([CLI, "record", "--device", "xr:figure8", "--duration", "0.1", "--out", path],
                                       capture_output=True, text=True)
            self.assertEqual(completed.returncode, 0, completed.stderr)
            with self.assertRaisesRegex(teleopbench.Error, r"figure8\.mcap' has no '\*/joint_state' topic; topics: \["):
                teleopbench.load_mcap(path)


if __name__ == "__main__":
    unittest.main()
