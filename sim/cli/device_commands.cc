#include "sim/cli/device_commands.h"

#include <poll.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string_view>

#include "devices/replay/csv_trace.h"
#include "devices/feetech/angle_convention.h"
#include "devices/feetech/bus.h"
#include "devices/feetech/calibration.h"
#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/serial_port.h"
#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "sim/cli/stream_spec.h"
#include "sim/cli/usage.h"

namespace tb::cli {
namespace {

using Clock = std::chrono::steady_clock;

// Bounds of the numeric flags. Baud: the STS3215's slowest and fastest settings (38 400 .. 1 000 000) with margin.
constexpr double kMinBaud = 9600;
constexpr double kMaxBaud = 1'000'000;
constexpr double kMaxReturnDelayUs = 510;  // the servo's Return_Delay_Time register: 255 x 2 us
constexpr double kMaxServoId = 253;        // 254 is the broadcast id
constexpr double kMaxSeconds = 7 * 24 * 3600.0;
constexpr double kMaxUnsignedSeed = 4'294'967'295.0;

// Consumes one line of stdin without keeping it, so an endless line costs no memory.
void SkipLine() { std::cin.ignore(std::numeric_limits<std::streamsize>::max(), '\n'); }

// True once a line (Enter) can be read from stdin without blocking; consumes it.
bool EnterPressed() {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  SkipLine();
  return true;
}

}  // namespace

void RunCalibrate(const CalibrateOptions& options) {
  TB_USAGE_UNLESS(!options.out.empty(), "calibrate: --out is required");
  CheckOutputIsNotAnInput("calibrate", {"--out", options.out}, {{"--port", options.port}});
  // The output's temporary is made before any servo is written: a folder that cannot take the file is found now,
  // with the OS's reason, not after the arm was re-homed.
  PendingFile out(options.out, "calibrate: --out");
  feetech::SerialPort port(feetech::SerialPortConfig{options.port, options.baud_rate, true});
  feetech::FeetechBus bus(port, feetech::BusTiming{});
  feetech::CalibrationUser user;
  user.wait_until_ready = [&](std::string_view message) {
    std::cerr << message << (options.yes ? " (--yes: not waiting)" : "") << std::endl;
    if (!options.yes) SkipLine();
  };
  Clock::time_point sweep_start;
  user.begin_sweep = [&](std::string_view message) {
    if (options.sweep_seconds > 0) {
      std::cerr << message << " (sweeping for " << options.sweep_seconds << " s)" << std::endl;
    } else {
      std::cerr << message << std::endl;
    }
    sweep_start = Clock::now();
  };
  user.sweep_done = [&] {
    if (options.sweep_seconds > 0) {
      return Clock::now() - sweep_start >= std::chrono::duration<double>(options.sweep_seconds);
    }
    return EnterPressed();
  };
  feetech::Calibration calibration = feetech::RunCalibrationFlow(bus, feetech::CalibrationFlowConfig{}, user,
                                                                 std::cerr);
  if (feetech::IsJsonCalibrationPath(options.out)) {
    out.Write(feetech::CalibrationToJson(calibration));
  } else {
    // Isaac Teleop's plain text, as its own calibrate writes it for a path not ending in .json: home_ticks is the
    // held middle pose (which reads 2047 once the flow has written the homing offsets), the ranges the swept ones.
    for (feetech::MotorCalibration& motor : calibration.motors) motor.home_ticks = feetech::kHomedMiddleTicks;
    out.Write(feetech::CalibrationToText(calibration));
  }
  out.Commit();
  std::cerr << "calibrate: wrote " << options.out << std::endl;
}

void RunEmulate(const EmulateOptions& options) {
  TB_USAGE_UNLESS(options.model == "so101", "emulate: unknown model '", options.model, "'; valid: [so101]");
  TB_USAGE_UNLESS(!(options.synthetic && !options.trace.empty()), "emulate: --trace and --synthetic exclude each other");
  CheckOutputIsNotAnInput("emulate", {"--link", options.link}, {{"--trace", options.trace}});
  feetech::EmulatedBusConfig config;
  config.link_path = options.link;
  config.baud_rate = options.baud_rate;
  config.return_delay_us = options.return_delay_us;
  config.model_wire_time = !options.no_wire_time;
  if (!options.trace.empty()) config.trace = devices::LoadCsvTrace(options.trace);
  StreamOptions driver;  // the reading driver's calibration flags, checked as record and run check them
  SetLeaderCalibration(driver, options.calibration, options.calibration_id, options.angle_convention);
  config.calibration = LoadLeaderCalibration(driver);
  config.angle_convention = driver.angle_convention;
  config.faults = {.seed = options.seed,
                   .drop_probability = options.drop,
                   .truncate_probability = options.truncate,
                   .wrong_id_probability = options.wrong_id,
                   .corrupt_probability = options.corrupt,
                   .silent_servo_id = options.silent_id};

  // Block the stop signals before the emulator thread starts, so that only sigtimedwait below receives them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  feetech::EmulatedBus bus(config);
  bus.Start();
  std::cerr << "emulate: so101 on " << bus.slave_path() << " linked at " << bus.link_path() << " ("
            << (options.trace.empty() ? std::string("synthetic leader") : options.trace);
  if (config.calibration) {
    std::cerr << "; for a driver calibrated with " << config.calibration->source << ", "
              << feetech::AngleConventionName(config.angle_convention) << " convention";
  }
  std::cerr << ")" << std::endl;
  const Clock::time_point start = Clock::now();
  auto elapsed_s = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  bool unplugged = false;
  bool replugged = false;
  double unplugged_at = 0;
  while (true) {
    timespec tick{0, 10'000'000};  // 10 ms: the resolution of the timed faults
    const int signal = sigtimedwait(&signals, nullptr, &tick);
    if (signal == SIGINT || signal == SIGTERM) {
      std::cerr << "emulate: stopping (signal " << signal << ")" << std::endl;
      break;
    }
    const double t = elapsed_s();
    if (options.duration_s > 0 && t >= options.duration_s) break;
    if (options.unplug_after_s > 0 && !unplugged && t >= options.unplug_after_s) {
      bus.Unplug();
      unplugged = true;
      unplugged_at = t;
      std::cerr << "emulate: unplugged at " << t << " s" << std::endl;
    }
    if (unplugged && !replugged && options.replug_after_s > 0 && t >= unplugged_at + options.replug_after_s) {
      bus.Replug();
      replugged = true;
      std::cerr << "emulate: replugged at " << t << " s on " << bus.slave_path() << std::endl;
    }
  }
  bus.Stop();
  const auto& c = bus.counters();
  std::cerr << "emulate: " << c.requests.load() << " requests, " << c.replies.load() << " replies; faults: dropped "
            << c.dropped.load() << ", truncated " << c.truncated.load() << ", wrong id " << c.wrong_id.load()
            << ", corrupted " << c.corrupted.load() << ", silent " << c.silent.load() << std::endl;
}

void AddDeviceCommands(CLI::App& app) {
  auto calibrate_options = std::make_shared<CalibrateOptions>();
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Calibrate an SO-101 leader (LeRobot flow: middle pose -> homing offsets, sweep -> ranges)");
  calibrate->add_option("--port", calibrate_options->port, "Serial port of the arm")->required();
  calibrate
      ->add_option("--out", calibrate_options->out,
                   "Calibration file to write: LeRobot JSON (.json) or Isaac Teleop's plain text (any other name)")
      ->required();
  calibrate->add_option("--baud", calibrate_options->baud_rate, "Baud rate")
      ->capture_default_str()
      ->check(InRange(kMinBaud, kMaxBaud));
  calibrate->add_flag("--yes,-y", calibrate_options->yes, "Do not wait for Enter at the middle pose");
  calibrate
      ->add_option("--sweep-seconds", calibrate_options->sweep_seconds,
                   "Sweep for this many seconds instead of until Enter (every joint must move at least 200 ticks)")
      ->check(InRange(0, kMaxSeconds));
  calibrate->callback([calibrate_options] { RunCalibrate(*calibrate_options); });

  auto emulate_options = std::make_shared<EmulateOptions>();
  CLI::App* emulate = app.add_subcommand("emulate", "Emulate a Feetech servo bus on a pseudo-terminal");
  emulate->add_option("model", emulate_options->model, "What to emulate: so101")->required();
  emulate->add_option("--link", emulate_options->link, "Path to symlink the pty at (e.g. /tmp/so101)")->required();
  emulate->add_option("--trace", emulate_options->trace, "Trace CSV (t_s + joints in radians, gripper included)");
  emulate->add_flag("--synthetic", emulate_options->synthetic, "IsaacTeleop's synthetic leader (the default)");
  emulate->add_option("--baud", emulate_options->baud_rate, "Baud rate of the wire-time model")
      ->capture_default_str()
      ->check(InRange(kMinBaud, kMaxBaud));
  emulate->add_option("--return-delay-us", emulate_options->return_delay_us, "Servo return delay (us)")
      ->check(InRange(0, kMaxReturnDelayUs));
  emulate->add_flag("--no-wire-time", emulate_options->no_wire_time, "Answer at once instead of at wire speed");
  emulate->add_option("--seed", emulate_options->seed, "Fault seed")
      ->capture_default_str()
      ->check(InRange(0, kMaxUnsignedSeed));
  emulate->add_option("--drop", emulate_options->drop, "Probability a reply is dropped")->check(InRange(0, 1));
  emulate->add_option("--truncate", emulate_options->truncate, "Probability a reply is truncated")
      ->check(InRange(0, 1));
  emulate->add_option("--wrong-id", emulate_options->wrong_id, "Probability a reply carries a wrong id")
      ->check(InRange(0, 1));
  emulate->add_option("--corrupt", emulate_options->corrupt, "Probability a reply has a bad checksum")
      ->check(InRange(0, 1));
  emulate->add_option("--silent-id", emulate_options->silent_id, "Servo id that never answers (0: none)")
      ->check(InRange(0, kMaxServoId));
  emulate->add_option("--unplug-after", emulate_options->unplug_after_s, "Unplug (close the pty) after S seconds")
      ->check(InRange(0, kMaxSeconds));
  emulate->add_option("--replug-after", emulate_options->replug_after_s, "Replug S seconds after the unplug")
      ->check(InRange(0, kMaxSeconds));
  AddLeaderCalibrationOptions(emulate, emulate_options->calibration, emulate_options->calibration_id,
                              emulate_options->angle_convention, "The reading driver's ");
  emulate->add_option("--duration", emulate_options->duration_s, "Stop after S seconds (default: until a signal)")
      ->check(InRange(0, kMaxSeconds));
  emulate->callback([emulate_options] { RunEmulate(*emulate_options); });
}

}  // namespace tb::cli
