"""teleopbench.run(): the closed loop of `teleopbench run`, from Python.

run() calls the same library function as the CLI (tb::cli::ExecuteRun, sim/cli/run_command.h), so its report must
equal the CLI's report.json for the same arguments, field for field but `performance` (wall time), and its time series
the CLI's timeseries.csv, value for value.

Run by ctest (python_run) with PYTHONPATH=<build>/python, TB_SOURCE_DIR=<repository> and TB_CLI=<the teleopbench
binary>.
"""

import csv
import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

import gil_probe
import teleopbench

SOURCE_DIR = os.environ.get("TB_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("TB_CLI", "")

# Short runs of the default scenario (so101_joint_mirror: the bipu recording through the joint mirror).
DURATION_S = 1.0
SEED = 7
# The default control rate (sim/loop/closed_loop.h): a run of DURATION_S has a tick at t = 0 and one at the end of
# every control period, DURATION_S * DEFAULT_CONTROL_RATE_HZ + 1 in all.
DEFAULT_CONTROL_RATE_HZ = 100
# t_s is sim time in ns, printed in s: exact to well below a nanosecond.
SIM_TIME_TOLERANCE_S = 1e-12
# The GIL test's run: 0.2-1 s of wall time.
GIL_RUN_DURATION_S = 10.0


def without_performance(report):
    """The report but its wall-clock figures, the only part that differs from run to run."""
    return {key: value for key, value in report.items() if key != "performance"}


def read_timeseries_csv(path):
    """timeseries.csv as {column: float64 array}, an empty cell as NaN (as run() gives it)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(row[c]) if row[c] != "" else math.nan for row in body], dtype=np.float64)
            for c, name in enumerate(header)}


class RunTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.result = teleopbench.run(duration=DURATION_S, seed=SEED)

    def test_equals_the_cli_for_the_same_arguments(self):
        self.assertTrue(CLI, "TB_CLI must name the teleopbench binary (tests/CMakeLists.txt sets it)")
        with tempfile.TemporaryDirectory() as work:
            out = os.path.join(work, "cli")
            # The default scenario films and plots; the CLI does, run() (no out=) does not: the scores must not care.
            completed = subprocess.run([CLI, "run", "--duration", str(DURATION_S), "--seed", str(SEED), "--quiet",
                                        "--out", out], capture_output=True, text=True)
            self.assertEqual(completed.returncode, 0, completed.stderr)
            with open(os.path.join(out, "report.json")) as f:
                cli_report = json.load(f)
            cli_timeseries = read_timeseries_csv(os.path.join(out, "timeseries.csv"))
        report = self.result["report"]
        self.assertEqual(report["scores"], cli_report["scores"])
        self.assertEqual(without_performance(report), without_performance(cli_report))
        self.assertEqual(list(self.result["timeseries"]), list(cli_timeseries))
        for name, values in cli_timeseries.items():
            np.testing.assert_array_equal(self.result["timeseries"][name], values, err_msg=name)

    def test_is_deterministic(self):
        again = teleopbench.run(duration=DURATION_S, seed=SEED)
        self.assertEqual(without_performance(again["report"]), without_performance(self.result["report"]))
        self.assertEqual(list(again["timeseries"]), list(self.result["timeseries"]))
        for name, values in self.result["timeseries"].items():
            np.testing.assert_array_equal(again["timeseries"][name], values, err_msg=name)

    def test_timeseries_has_one_float64_row_per_tick(self):
        ticks = self.result["report"]["stats"]["ticks"]
        self.assertEqual(ticks, round(DURATION_S * DEFAULT_CONTROL_RATE_HZ) + 1)
        timeseries = self.result["timeseries"]
        self.assertEqual(list(timeseries)[0], "t_s")
        self.assertEqual(list(timeseries)[-1], "events")
        for joint in self.result["report"]["configuration"]["scored_joints"]:
            for role in ("leader", "command", "follower"):
                self.assertIn(f"{role}_{joint}", timeseries)
        for name, values in timeseries.items():
            self.assertEqual(values.dtype, np.float64, name)
            self.assertEqual(values.shape, (ticks,), name)
        np.testing.assert_allclose(timeseries["t_s"], np.arange(ticks) / DEFAULT_CONTROL_RATE_HZ, rtol=0,
                                   atol=SIM_TIME_TOLERANCE_S)

    def test_reports_the_keywords_as_the_cli_flags(self):
        configuration = self.result["report"]["configuration"]
        self.assertEqual(configuration["duration_s"], DURATION_S)
        self.assertEqual(configuration["scenario"], "so101_joint_mirror")
        self.assertEqual(configuration["device_faults"]["seed"], SEED)
        self.assertNotIn("passed", self.result)  # the default scenario states no criteria
        self.assertIn("aggregate", self.result["summary"])

    def test_scenario_with_criteria_has_a_verdict(self):
        scenario = os.path.join(SOURCE_DIR, "tests", "scenarios", "mirror_cute.yaml")
        result = teleopbench.run(scenario, duration=DURATION_S)
        self.assertIsInstance(result["passed"], bool)
        self.assertEqual(result["passed"], result["report"]["passed"])
        self.assertEqual(result["passed"], all(c["passed"] for c in result["report"]["criteria"]))
        self.assertEqual(result["report"]["configuration"]["scenario"], "mirror_cute")

    def test_out_writes_what_the_cli_writes(self):
        with tempfile.TemporaryDirectory() as work:
            out = os.path.join(work, "run")
            result = teleopbench.run(duration=DURATION_S, seed=SEED, out=out, plots=False, video=False)
            self.assertEqual(sorted(os.listdir(out)), ["report.html", "report.json", "timeseries.csv"])
            with open(os.path.join(out, "report.json")) as f:
                self.assertEqual(without_performance(json.load(f)), without_performance(result["report"]))

    def test_no_files_without_out(self):
        with tempfile.TemporaryDirectory() as work:
            cwd = os.getcwd()
            os.chdir(work)
            try:
                teleopbench.run(duration=DURATION_S)
            finally:
                os.chdir(cwd)
            self.assertEqual(os.listdir(work), [])

    def test_releases_the_gil(self):
        self.assertGreater(gil_probe.counts_during(lambda: teleopbench.run(duration=GIL_RUN_DURATION_S)), 0)

    def test_lists_and_bools_become_flags(self):
        result = teleopbench.run(duration=DURATION_S, device_offset=["elbow_flex=0.1"], strict=True)
        offsets = result["report"]["configuration"]["device_faults"]["offsets"]
        self.assertEqual(offsets, {"elbow_flex": 0.1})

    def test_unknown_keyword_is_refused_with_the_accepted_ones(self):
        with self.assertRaisesRegex(teleopbench.Error,
                                    r"^teleopbench\.run\(\): unknown keyword 'durations'; expected one of "
                                    r"\[scenario, scene, .*, duration, .*, device_offset, .*\]"):
            teleopbench.run(durations=1)

    def test_bad_scenario_name_is_refused(self):
        with self.assertRaisesRegex(teleopbench.Error, r"SCENARIO: .*no_such_scenario\.yaml': no such file"):
            teleopbench.run("no_such_scenario", duration=DURATION_S)

    def test_bad_flag_value_names_the_flag(self):
        with self.assertRaisesRegex(teleopbench.Error, r"^teleopbench run: --duration: must be in \(0, 86400\], got -1"):
            teleopbench.run(duration=-1)

    def test_capture_without_out_is_refused(self):
        with self.assertRaisesRegex(teleopbench.Error,
                                    r"^teleopbench\.run\(\): video=True writes into the output folder.*out=DIR"):
            teleopbench.run(duration=DURATION_S, video=True)


if __name__ == "__main__":
    unittest.main()
