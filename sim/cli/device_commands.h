#pragma once

// `teleopbench calibrate` (LeRobot-style SO-101 leader calibration) and `teleopbench emulate so101` (the emulated
// Feetech bus on a pseudo-terminal).

#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct CalibrateOptions {
  std::string port;
  std::string out;            ///< calibration file (JSON if it ends in .json, else plain text), written atomically
  int baud_rate = 1'000'000;
  bool yes = false;           ///< skip the "press Enter" prompts (scripted runs)
  double sweep_seconds = 0;   ///< > 0: sweep for this long instead of until Enter
};

struct EmulateOptions {
  std::string model = "so101";
  std::string link;
  std::string trace;          ///< CSV; empty: the synthetic leader
  bool synthetic = false;
  int baud_rate = 1'000'000;
  int return_delay_us = 0;
  bool no_wire_time = false;
  unsigned seed = 1;
  double drop = 0, truncate = 0, wrong_id = 0, corrupt = 0;
  int silent_id = 0;
  double unplug_after_s = 0;  ///< > 0: unplug this long after start
  double replug_after_s = 0;  ///< > 0: replug this long after the unplug
  double duration_s = 0;      ///< > 0: stop after this long; otherwise run until SIGINT/SIGTERM
  /// The calibration of the driver that will read the bus (a file, or a LeRobot id) and its convention: the servos
  /// then hold the ticks that driver reads as the trace's angles. Empty: the fixed, uncalibrated mapping.
  std::string calibration;
  std::string calibration_id;
  std::string angle_convention = "isaac";
};

/// Adds `calibrate` and `emulate` to `app`.
void AddDeviceCommands(CLI::App& app);

/// Runs the calibration flow on the port and writes the JSON. @throws std::exception naming the port or file.
void RunCalibrate(const CalibrateOptions& options);
/// Runs the emulator until SIGINT/SIGTERM (or the duration). @throws std::exception on a bad option or pty error.
void RunEmulate(const EmulateOptions& options);

}  // namespace tb::cli
