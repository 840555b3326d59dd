#pragma once

// One syntax for a leader stream, shared by `run --stream`, `record --device` and `convert`'s input:
//
//   synthetic[:PROFILE]   a devices::ProfileLeader (upstream, step, chirp, sweep; default upstream)
//   csv:FILE              a CSV joint trace
//   mcap:FILE[#TOPIC]     an MCAP joint trace (the topic: the only */joint_state one unless given)
//   so101:PORT            the SO-101 leader on a serial port
//   emulated[:FILE.csv]   the real SO-101 driver on an in-process emulated bus (a pseudo-terminal) whose servos
//                         follow upstream's synthetic leader, or replay a CSV recording
//   FILE.csv | FILE.mcap  a bare path, its extension saying which
//   xr:NAME               an XR stream, not a leader arm (run only), for XR pipelines:
//     xr:figure8          the right controller tracing a figure eight with clutch squeezes and trigger pulls
//                         (loop::FigureEightController)
//     xr:pedals           a 3-axis foot pedal: forward, backward, strafe, yaw, forward (loop::PedalStream; a
//                         Generic3AxisPedalSource "pedals")
//     xr:thumbsticks      both controllers' thumbsticks: forward, strafe, yaw, hip down and up, forward
//                         (loop::ThumbstickStream; a ControllersSource "controllers")
//     xr:hand[:G,G,...]   a synthetic right hand, full OpenXR hand tracking (loop::SyntheticHands; a HandsSource
//                         "hands"): the default program (open, fist, open, pinch_index, open, ..., pinch_little,
//                         open, wave) or the gestures listed (open, fist, pinch_index, pinch_middle, pinch_ring,
//                         pinch_little, wave; each a 0.5 s blend and a hold), e.g. xr:hand:open,fist
//     xr:hands[:G,G,...]  both hands (the left the right's mirror image), the same program
//     xr:FILE.mcap        an XR recording in Isaac Teleop's layouts, replayed into the XR sources it has
//                         (loop::XrReplay)
//     xr:FILE.jsonl       a frames file (the `retarget` format) replayed into the graph's leaves (XrFramesReplay)
//
// Anything else is an error naming the flag and this syntax: a file with another extension is not guessed at.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "devices/leader_device.h"
#include "devices/profile_leader.h"
#include "devices/feetech/angle_convention.h"
#include "devices/feetech/emulated_bus.h"
#include "devices/replay/joint_trace.h"
#include "sim/loop/xr_hand_stream.h"
#include "sim/loop/xr_stream.h"

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

enum class StreamKind { kSynthetic, kCsv, kMcap, kSo101, kEmulated, kXr };

struct StreamSpec {
  StreamKind kind = StreamKind::kSynthetic;
  devices::LeaderProfile profile = devices::LeaderProfile::kUpstream;  ///< synthetic
  std::string path;   ///< csv, mcap: the file; so101: the port
  std::string topic;  ///< mcap: the topic after '#', or empty
  std::string xr;     ///< xr: the stream's name ("figure8", "pedals", "thumbsticks", "hand", "hands"), or "mcap" /
                      ///< "frames" (path)
  std::vector<loop::HandGesture> hand_program;  ///< xr:hand, xr:hands: the gestures listed; empty: the default

  bool is_file() const {
    return kind == StreamKind::kCsv || kind == StreamKind::kMcap || (kind == StreamKind::kXr && !path.empty());
  }
};

/// The syntax above, for messages and help.
inline constexpr std::string_view kStreamSyntax =
    "synthetic[:upstream|step|chirp|sweep], csv:FILE, mcap:FILE[#TOPIC], so101:PORT, emulated[:FILE.csv], or FILE.csv / "
    "FILE.mcap, or xr:figure8|pedals|thumbsticks|hand[:GESTURE,...]|hands[:GESTURE,...]|FILE.mcap|FILE.jsonl (run "
    "only)";

/// Parses `text`. @throws std::exception naming `flag` and the syntax when it is none of the forms above.
StreamSpec ParseStreamSpec(std::string_view text, std::string_view flag);

/// How to make the device a spec names.
struct StreamOptions {
  double gripper_scale = 1.0;          ///< csv: multiplies the gripper column on import
  /// so101, emulated: a calibration file (LeRobot JSON if it ends in .json, else Isaac Teleop's plain text), or empty
  std::string calibration;
  std::string calibration_id;          ///< so101, emulated: a LeRobot calibration id, found in LeRobot's folder
  feetech::AngleConvention angle_convention = feetech::AngleConvention::kIsaac;  ///< so101, emulated
  devices::ProfileLeaderConfig profile;  ///< synthetic: the rate, duration and centre (the profile is the spec's)
  bool strict = false;                 ///< mcap: a file cut short is an error (otherwise: a warning on stderr)
  feetech::EmulatedFaults bus_faults;  ///< emulated: the bus's seeded reply faults
};

/// A leader command's calibration flags, into the strings its options hold:
///   --calibration FILE         LeRobot JSON (.json) or Isaac Teleop's plain text (any other name)
///   --id ID                    LeRobot's calibration id: <root>/teleoperators/so_leader/ID.json (or so101_leader/)
///   --angle-convention NAME    isaac (default) or lerobot; another name is a usage error listing both
/// `scope` begins each help line: the streams the flags apply to, or whose calibration they are.
void AddLeaderCalibrationOptions(CLI::App* command, std::string& calibration, std::string& calibration_id,
                                 std::string& angle_convention, std::string_view scope = "so101, emulated: ");

/// The StreamOptions fields of those flags. @throws UsageError for --id with --calibration.
void SetLeaderCalibration(StreamOptions& options, const std::string& calibration, const std::string& calibration_id,
                          const std::string& angle_convention);

/// The calibration those fields name, read (nullopt: none), each line it skipped warned about on stderr.
/// @throws UsageError for --angle-convention lerobot without a LeRobot calibration; std::exception naming a file
/// that is missing or malformed.
std::optional<feetech::Calibration> LoadLeaderCalibration(const StreamOptions& options);

/// Prints one warning line on stderr if `trace` was recovered from a file cut short.
void WarnIfRecovered(const devices::JointTrace& trace);

/// The leader device `spec` names, unopened. Trace files are loaded here, so a bad file fails before anything is
/// written; a recording cut short is used as far as it goes, with a warning on stderr naming the byte offset and
/// the frames kept (options.strict: refused). @throws std::exception naming the file or the calibration on a read
/// error.
/// @throws UsageError for an XR stream (it drives no leader arm; see MakeXrStream).
std::unique_ptr<devices::LeaderDevice> MakeLeaderDevice(const StreamSpec& spec, const StreamOptions& options);

/// The XR stream an `xr:` spec names; recordings are loaded here (`strict`: an MCAP file cut short is refused rather
/// than used as far as it goes, with a warning). @throws std::exception for another kind, or naming the file.
std::unique_ptr<loop::XrStream> MakeXrStream(const StreamSpec& spec, bool strict);

}  // namespace tb::cli
