#include "sim/cli/stream_spec.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>

#include "devices/feetech/calibration.h"
#include "devices/feetech/emulated_leader.h"
#include "devices/replay/xr_trace.h"
#include "sim/cli/xr_frames.h"
#include "devices/feetech/so101_leader.h"
#include "devices/replay/csv_trace.h"
#include "devices/replay/joint_trace.h"
#include "devices/replay/trace_replay.h"
#include "retarget/core/error.h"
#include "sim/cli/usage.h"
#include "sim/loop/xr_base_streams.h"

namespace tb::cli {
namespace {

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// The gestures of xr:hand:G,G,... (`list`, after the second ':'), each named, none empty.
std::vector<loop::HandGesture> ParseHandProgram(std::string_view text, std::string_view flag, std::string_view list) {
  std::vector<loop::HandGesture> gestures;
  const std::string context = internal::Concat(flag, " '", text, "'");
  while (true) {
    const std::size_t comma = list.find(',');
    const std::string_view item = list.substr(0, comma);
    TB_USAGE_UNLESS(!item.empty(), context, ": an empty gesture in the program; expected xr:hand:GESTURE[,GESTURE...] ",
                    "with gestures open, fist, pinch_index, pinch_middle, pinch_ring, pinch_little, wave");
    gestures.push_back(ParseFlagValue(context, [&] { return loop::ParseHandGesture(item); }));
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return gestures;
}

}  // namespace

void AddLeaderCalibrationOptions(CLI::App* command, std::string& calibration, std::string& calibration_id,
                                 std::string& angle_convention, std::string_view scope) {
  const std::string prefix(scope);
  command->add_option("--calibration", calibration,
                      prefix + "calibration file, LeRobot JSON (.json) or Isaac Teleop's plain text (other names: "
                               "'name servo_id sign home_ticks [range_min range_max]' lines)");
  command->add_option("--id", calibration_id,
                      prefix + "LeRobot calibration id: $HF_LEROBOT_CALIBRATION/teleoperators/so_leader/ID.json (or "
                               "so101_leader/; default root ~/.cache/huggingface/lerobot/calibration)");
  command
      ->add_option("--angle-convention", angle_convention,
                   prefix + "ticks -> radians as Isaac Teleop (isaac: clamped, 2pi/4096, drive_mode sign) or LeRobot "
                            "(lerobot: its DEGREES and gripper RANGE_0_100, in radians)")
      ->check(CLI::IsMember({"isaac", "lerobot"}))
      ->capture_default_str();
}

void SetLeaderCalibration(StreamOptions& options, const std::string& calibration, const std::string& calibration_id,
                          const std::string& angle_convention) {
  TB_USAGE_UNLESS(calibration.empty() || calibration_id.empty(), "--id '", calibration_id, "' and --calibration '",
                  calibration, "' exclude each other: --id names the file in LeRobot's calibration folder");
  if (!calibration_id.empty()) ParseFlagValue("--id", [&] { feetech::LeRobotCalibrationCandidates(calibration_id); });
  options.calibration = calibration;
  options.calibration_id = calibration_id;
  options.angle_convention =
      ParseFlagValue("--angle-convention", [&] { return feetech::ParseAngleConvention(angle_convention); });
}

std::optional<feetech::Calibration> LoadLeaderCalibration(const StreamOptions& options) {
  TB_USAGE_UNLESS(options.angle_convention == feetech::AngleConvention::kIsaac ||
                      !options.calibration_id.empty() || feetech::IsJsonCalibrationPath(options.calibration),
                  "--angle-convention lerobot needs a LeRobot calibration (--calibration FILE.json or --id ID)",
                  options.calibration.empty() ? ": LeRobot reads no arm without one"
                                              : ", not Isaac Teleop's plain text, whose home_ticks and signs it has no "
                                                "meaning for");
  if (options.calibration.empty() && options.calibration_id.empty()) return std::nullopt;
  // A missing file is an error like a missing --calibration file (exit 1); a malformed id was refused as a usage
  // error by SetLeaderCalibration.
  const std::string path =
      options.calibration.empty() ? feetech::FindLeRobotCalibration(options.calibration_id) : options.calibration;
  feetech::Calibration calibration = feetech::LoadCalibrationFile(path);
  for (const std::string& warning : calibration.warnings) {
    std::fprintf(stderr, "teleopbench: warning: %s\n", warning.c_str());
  }
  return calibration;
}

void WarnIfRecovered(const devices::JointTrace& trace) {
  if (trace.recovery_note.empty()) return;
  std::fprintf(stderr, "teleopbench: warning: %s; using what was kept (--strict refuses such a file)\n",
               trace.recovery_note.c_str());
}

StreamSpec ParseStreamSpec(std::string_view text, std::string_view flag) {
  StreamSpec spec;
  const std::size_t colon = text.find(':');
  const std::string_view kind = text.substr(0, colon);
  const std::string_view argument = colon == std::string_view::npos ? std::string_view() : text.substr(colon + 1);
  auto need_argument = [&](std::string_view what) {
    TB_USAGE_UNLESS(!argument.empty(), flag, " '", text, "': ", kind, ": needs ", what, "; expected ", kStreamSyntax);
  };
  if (kind == "synthetic") {
    spec.kind = StreamKind::kSynthetic;
    if (colon != std::string_view::npos) {
      spec.profile = ParseFlagValue(flag, [&] { return devices::ParseLeaderProfile(argument); });
    }
  } else if (kind == "csv") {
    need_argument("a file");
    spec.kind = StreamKind::kCsv;
    spec.path = std::string(argument);
  } else if (kind == "mcap") {
    need_argument("a file");
    spec.kind = StreamKind::kMcap;
    const std::size_t hash = argument.find('#');
    spec.path = std::string(argument.substr(0, hash));
    if (hash != std::string_view::npos) spec.topic = std::string(argument.substr(hash + 1));
  } else if (kind == "so101") {
    need_argument("a serial port");
    spec.kind = StreamKind::kSo101;
    spec.path = std::string(argument);
  } else if (text == "emulated" || kind == "emulated") {
    spec.kind = StreamKind::kEmulated;
    spec.path = std::string(argument);  // a CSV recording the bus's servos replay; empty: the synthetic leader
  } else if (kind == "xr") {
    need_argument("a stream name (figure8, pedals, thumbsticks, hand or hands) or a recording (FILE.mcap, "
                  "FILE.jsonl)");
    spec.kind = StreamKind::kXr;
    const std::size_t program_colon = argument.find(':');
    const std::string_view name = argument.substr(0, program_colon);
    if (EndsWith(argument, ".mcap") || EndsWith(argument, ".jsonl")) {
      spec.xr = EndsWith(argument, ".mcap") ? "mcap" : "frames";
      spec.path = std::string(argument);
    } else if (name == "hand" || name == "hands") {
      spec.xr = std::string(name);
      if (program_colon != std::string_view::npos) {
        spec.hand_program = ParseHandProgram(text, flag, argument.substr(program_colon + 1));
      }
    } else {
      TB_USAGE_UNLESS(argument == "figure8" || argument == "pedals" || argument == "thumbsticks", flag, " '", text,
                      "': unknown XR stream '", argument,
                      "'; expected xr:figure8, xr:pedals, xr:thumbsticks, xr:hand[:GESTURE,...], "
                      "xr:hands[:GESTURE,...], xr:FILE.mcap or xr:FILE.jsonl");
      spec.xr = std::string(argument);
    }
  } else if (EndsWith(text, ".csv")) {
    spec.kind = StreamKind::kCsv;
    spec.path = std::string(text);
  } else if (EndsWith(text, ".mcap")) {
    spec.kind = StreamKind::kMcap;
    spec.path = std::string(text);
  } else {
    throw UsageError(internal::Concat(flag, " '", text, "': not a stream; expected ", kStreamSyntax));
  }
  return spec;
}

std::unique_ptr<devices::LeaderDevice> MakeLeaderDevice(const StreamSpec& spec, const StreamOptions& options) {
  TB_USAGE_UNLESS(spec.kind == StreamKind::kSo101 || spec.kind == StreamKind::kEmulated ||
                      (options.calibration.empty() && options.calibration_id.empty() &&
                       options.angle_convention == feetech::AngleConvention::kIsaac),
                  "--calibration, --id and --angle-convention are for a leader arm (so101:PORT or emulated[:FILE.csv]), "
                  "not this stream: it gives joint values, not servo ticks");
  switch (spec.kind) {
    case StreamKind::kSynthetic: {
      devices::ProfileLeaderConfig config = options.profile;
      config.profile = spec.profile;
      return std::make_unique<devices::ProfileLeader>(config);
    }
    case StreamKind::kCsv: {
      devices::CsvTraceOptions csv;
      csv.gripper_scale = options.gripper_scale;
      return std::make_unique<devices::TraceReplay>(devices::LoadCsvTrace(spec.path, csv));
    }
    case StreamKind::kMcap: {
      devices::JointTrace trace =
          devices::LoadMcapTrace(spec.path, devices::McapTraceOptions{.topic = spec.topic, .strict = options.strict});
      WarnIfRecovered(trace);
      return std::make_unique<devices::TraceReplay>(std::move(trace));
    }
    case StreamKind::kSo101: {
      feetech::So101LeaderConfig config;
      config.port = spec.path;
      config.calibration = LoadLeaderCalibration(options);
      config.angle_convention = options.angle_convention;
      return std::make_unique<feetech::So101Leader>(config);
    }
    case StreamKind::kEmulated: {
      // The real driver reading an in-process emulator over a pty: six servos following upstream's synthetic leader.
      feetech::EmulatedSo101LeaderConfig config;
      config.bus.faults = options.bus_faults;
      // The servos replay the recording as read from its file, every joint in radians.
      if (!spec.path.empty()) config.bus.trace = devices::LoadCsvTrace(spec.path);
      // The emulated servos invert the driver's calibration and convention (EmulatedSo101Leader), so the recording
      // comes back out of the driver within a tick under either.
      config.leader.calibration = LoadLeaderCalibration(options);
      config.leader.angle_convention = options.angle_convention;
      return std::make_unique<feetech::EmulatedSo101Leader>(config);
    }
    case StreamKind::kXr:
      throw UsageError(internal::Concat("xr:", spec.xr, " is an XR stream (tracked controllers), not a leader arm: ",
                                        "only teleopbench run takes it"));
  }
  TB_THROW("MakeLeaderDevice(): unknown stream kind");
}

std::unique_ptr<loop::XrStream> MakeXrStream(const StreamSpec& spec, bool strict) {
  TB_THROW_UNLESS(spec.kind == StreamKind::kXr, "MakeXrStream(): not an xr: stream");
  if (spec.xr == "mcap") {
    devices::XrTrace trace = devices::LoadXrTrace(spec.path, devices::XrTraceOptions{.strict = strict});
    if (!trace.recovery_note.empty()) {
      std::fprintf(stderr, "teleopbench: warning: %s; using what was kept (--strict refuses such a file)\n",
                   trace.recovery_note.c_str());
    }
    return std::make_unique<loop::XrReplay>(std::move(trace), "xr:" + spec.path);
  }
  if (spec.xr == "frames") return std::make_unique<XrFramesReplay>(spec.path);
  if (spec.xr == "pedals") return std::make_unique<loop::PedalStream>();
  if (spec.xr == "thumbsticks") return std::make_unique<loop::ThumbstickStream>();
  if (spec.xr == "hand" || spec.xr == "hands") {
    loop::SyntheticHandsConfig config;
    config.hands = spec.xr == "hands" ? loop::TrackedHands::kBoth : loop::TrackedHands::kRight;
    config.description = "xr:" + spec.xr;
    if (!spec.hand_program.empty()) {
      config.program = loop::HandProgram(spec.hand_program);
      std::string names;
      for (loop::HandGesture gesture : spec.hand_program) {
        names += (names.empty() ? ":" : ",") + std::string(loop::HandGestureName(gesture));
      }
      config.description += names;
    }
    return std::make_unique<loop::SyntheticHands>(std::move(config));
  }
  TB_THROW_UNLESS(spec.xr == "figure8", "MakeXrStream(): unknown XR stream '", spec.xr,
                  "'; expected figure8, pedals, thumbsticks, hand or hands");
  return std::make_unique<loop::FigureEightController>();
}

}  // namespace tb::cli
