#pragma once

// XR streams: tracked XR devices (controllers, hands, head, pedals) that drive a closed loop in place of a leader
// arm. Each tick the loop asks the stream to write the graph's XR source leaves (ControllersSource's
// deviceio_controller_right, ...) for that tick's sim time; a tick without a sample leaves them absent, which the
// retargeters treat as a dropped frame.
//
// FigureEightController is the synthetic stream for tests and examples: the right controller traces a figure eight
// (a Gerono lemniscate) in the vertical x-z plane with a small pitch wobble about y -- a path a 5-DoF arm such as
// the SO-101 can follow in full pose when the controller frame is its base frame -- squeezed and released on a schedule (a clutch
// engages and disengages mid-run) and with trigger pulls (a gripper closes and opens).
//
// XrAnchorFeeder feeds Isaac Teleop's world_T_anchor -- the TransformMatrix ValueInput a ControllerTransform,
// HandTransform or HeadTransform requires every frame -- with a fixed transform. The closed loop binds one next to
// whichever XR stream drives it, so every stream kind runs a pipeline that has that leaf.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "devices/replay/xr_trace.h"
#include "devices/xr_samples.h"
#include "retarget/graph/graph.h"

namespace tb::loop {

class XrStream {
 public:
  virtual ~XrStream() = default;
  /// What the stream is, for messages and report.json ("xr:figure8").
  virtual std::string description() const = 0;
  /// Resolves the leaf inputs the stream writes. @throws std::exception naming a leaf the graph does not have.
  virtual void Bind(retarget::Graph& graph) = 0;
  /// Back to the start of the stream (every run replays it from the beginning).
  virtual void Restart() = 0;
  /// Writes the bound leaves for sim time `t_ns`; returns whether a sample was written. Must not allocate.
  virtual bool Write(std::int64_t t_ns, retarget::Graph& graph) = 0;
};

/// What a controller stream's leaf must be, for BindXrLeaf's messages.
inline constexpr std::string_view kControllerLeaf =
    "a ControllerInput (a ControllersSource's deviceio_controller_left/right)";

/// The leaf input `node`.`input` an XR stream writes, which must be a `expected` group (`what` says which, for
/// messages: kControllerLeaf).
/// @throws std::exception starting with `stream` ("xr:figure8") if the pipeline has no such leaf (listing the leaves
///         it has: a pipeline made for another stream) or it has another type.
retarget::LeafInputId BindXrLeaf(const retarget::Graph& graph, std::string_view stream, const std::string& node,
                                 const std::string& input, const retarget::GroupType& expected, std::string_view what);

/// Write a device sample into its standard group (retarget/graph/standard_groups.h), every slot: ControllerInput
/// (booleans as 0.0 / 1.0, as upstream's ControllersSource), HandInput, HeadInput, Generic3AxisPedalInput. An absent
/// sample (present == false) leaves the group absent.
void WriteControllerGroup(const devices::ControllerSample& sample, retarget::GroupBuffer& group);
void WriteHandGroup(const devices::HandSample& sample, retarget::GroupBuffer& group);
void WriteHeadGroup(const devices::HeadSample& sample, retarget::GroupBuffer& group);
void WritePedalGroup(const devices::PedalSample& sample, retarget::GroupBuffer& group);

/// A recorded XR trace (devices::LoadXrTrace: Isaac Teleop's MCAP record layouts) replayed into the graph. Each XR
/// source leaf of the graph -- an input named deviceio_controller_left/right, deviceio_hand_left/right,
/// deviceio_head or deviceio_pedals -- is fed its device's series: at tick time t the latest sample at or before
/// first + t, where `first` is the trace's earliest sample (so the recording's clock, CLOCK_MONOTONIC, maps onto sim
/// time 0). Before a device's first sample, and while it is recorded inactive, its leaf is absent.
class XrReplay final : public XrStream {
 public:
  /// `description` names the stream in messages ("xr:rec.mcap"). The trace is kept.
  XrReplay(devices::XrTrace trace, std::string description);

  std::string description() const override { return description_; }
  /// @throws std::exception if the graph reads none of the devices the trace has (listing both).
  void Bind(retarget::Graph& graph) override;
  void Restart() override {}
  bool Write(std::int64_t t_ns, retarget::Graph& graph) override;

 private:
  enum class Device { kLeftController, kRightController, kLeftHand, kRightHand, kHead, kPedals };
  struct Binding {
    Device device;
    retarget::LeafInputId leaf;
  };
  devices::XrTrace trace_;
  std::string description_;
  std::int64_t first_ns_ = 0;
  std::vector<Binding> bindings_;
};

/// A time window [begin_s, end_s).
using TimeWindow = std::pair<double, double>;

struct FigureEightControllerConfig {
  std::string node = "controllers";               ///< the ControllersSource leaf
  std::string input = "deviceio_controller_right";
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< the figure's centre in the tracking frame (m)
  double half_width_m = 0.04;  ///< x extent: +-half_width; z extent: +-half_width / 2
  double period_s = 4.0;       ///< one full figure eight
  double pitch_wobble_deg = 10.0;  ///< the grip turns about y by +-this, once per period
  std::vector<TimeWindow> squeezed = {{0.5, 4.5}, {5.5, 10.0}};  ///< squeeze 1 inside, 0 outside
  std::vector<TimeWindow> triggered = {{1.5, 2.5}, {6.5, 7.5}};  ///< the trigger ramps to 1 and back inside
  double trigger_ramp_s = 0.25;  ///< the time the trigger takes from 0 to 1
};

class FigureEightController final : public XrStream {
 public:
  /// @throws std::exception for a non-positive period or size, or a window with end <= begin.
  explicit FigureEightController(FigureEightControllerConfig config = {});

  std::string description() const override { return "xr:figure8"; }
  void Bind(retarget::Graph& graph) override;
  void Restart() override {}
  bool Write(std::int64_t t_ns, retarget::Graph& graph) override;

  /// The controller's sample at sim time t_ns (what Write writes; a recorder can store it).
  devices::ControllerSample Sample(std::int64_t t_ns) const;
  /// The grip position at time t (s), for tests.
  Eigen::Vector3d GripPosition(double t_s) const;
  double Squeeze(double t_s) const;
  double Trigger(double t_s) const;
  const FigureEightControllerConfig& config() const { return config_; }

 private:
  FigureEightControllerConfig config_;
  retarget::LeafInputId leaf_{};
  bool bound_ = false;
};

struct XrAnchorConfig {
  std::string node = "world_T_anchor";  ///< fed when the graph has a TransformMatrix ValueInput leaf of this name
  Eigen::Matrix4d world_T_anchor = Eigen::Matrix4d::Identity();  ///< the tracking frame in the world
};

/// Feeds a fixed world_T_anchor (see the file comment) to the graph's leaf input of node `config.node`, when the
/// graph has one; a graph without it is fed nothing. Writing follows the stream's: a stream that writes the leaf
/// itself (a frames file whose lines carry world_T_anchor) keeps its value, and a tick it leaves the leaf absent on
/// gets the fixed transform.
class XrAnchorFeeder {
 public:
  explicit XrAnchorFeeder(XrAnchorConfig config = {});

  /// Finds the leaf. @throws std::exception if node `config.node` has a leaf input that is not a TransformMatrix.
  void Bind(const retarget::Graph& graph);
  /// Writes the transform into the leaf if it is bound and absent. Never allocates.
  void Write(retarget::Graph& graph) const;
  /// Whether Bind found the leaf.
  bool bound() const { return leaf_.has_value(); }
  const XrAnchorConfig& config() const { return config_; }

 private:
  XrAnchorConfig config_;
  std::optional<retarget::LeafInputId> leaf_;
};

}  // namespace tb::loop
