#include "sim/loop/xr_stream.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/rotations.h"

namespace tb::loop {
namespace {

bool Inside(const std::vector<TimeWindow>& windows, double t_s) {
  return std::any_of(windows.begin(), windows.end(),
                     [t_s](const TimeWindow& w) { return t_s >= w.first && t_s < w.second; });
}

void CheckWindows(const std::vector<TimeWindow>& windows, std::string_view what) {
  for (const TimeWindow& w : windows) {
    TB_THROW_UNLESS(std::isfinite(w.first) && std::isfinite(w.second) && w.second > w.first,
                    "FigureEightController(): a ", what, " window must have end > begin, got [", w.first, ", ",
                    w.second, ")");
  }
}

}  // namespace

retarget::LeafInputId BindXrLeaf(const retarget::Graph& graph, std::string_view stream, const std::string& node,
                                 const std::string& input, const retarget::GroupType& expected,
                                 std::string_view what) {
  const std::vector<retarget::Graph::LeafInput>& leaves = graph.leaf_inputs();
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (leaves[i].node != node || leaves[i].input != input) continue;
    const retarget::GroupType& type = leaves[i].spec->type;
    TB_THROW_UNLESS(!retarget::CheckCompatibility({"", expected, false}, {"", type, false}).has_value(), stream,
                    ": leaf input '", node, ".", input, "' is ", type.Describe(), "; expected ", what);
    return retarget::LeafInputId{i};
  }
  std::vector<std::string> names;
  for (const retarget::Graph::LeafInput& leaf : leaves) names.push_back(leaf.node + "." + leaf.input);
  TB_THROW(stream, ": the pipeline has no leaf input '", node, ".", input, "' to write ", what,
           " into; its leaf inputs are ", FormatNameList(names), " (give --pipeline one made for ", stream, ")");
}

FigureEightController::FigureEightController(FigureEightControllerConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(std::isfinite(config_.period_s) && config_.period_s > 0,
                  "FigureEightController(): period_s must be > 0, got ", config_.period_s);
  TB_THROW_UNLESS(std::isfinite(config_.half_width_m) && config_.half_width_m > 0,
                  "FigureEightController(): half_width_m must be > 0, got ", config_.half_width_m);
  TB_THROW_UNLESS(std::isfinite(config_.trigger_ramp_s) && config_.trigger_ramp_s > 0,
                  "FigureEightController(): trigger_ramp_s must be > 0, got ", config_.trigger_ramp_s);
  CheckWindows(config_.squeezed, "squeeze");
  CheckWindows(config_.triggered, "trigger");
}

void FigureEightController::Bind(retarget::Graph& graph) {
  leaf_ = BindXrLeaf(graph, "xr:figure8", config_.node, config_.input, retarget::ControllerInput(), kControllerLeaf);
  bound_ = true;
}

Eigen::Vector3d FigureEightController::GripPosition(double t_s) const {
  const double phase = 2.0 * std::numbers::pi * t_s / config_.period_s;
  // Gerono's lemniscate: x = a sin(phase), z = a sin(phase) cos(phase) -- smooth, through the centre at t = 0.
  return config_.center + Eigen::Vector3d(config_.half_width_m * std::sin(phase), 0.0,
                                          config_.half_width_m * std::sin(phase) * std::cos(phase));
}

double FigureEightController::Squeeze(double t_s) const { return Inside(config_.squeezed, t_s) ? 1.0 : 0.0; }

double FigureEightController::Trigger(double t_s) const {
  for (const TimeWindow& w : config_.triggered) {
    if (t_s < w.first || t_s >= w.second) continue;
    return std::clamp(std::min(t_s - w.first, w.second - t_s) / config_.trigger_ramp_s, 0.0, 1.0);
  }
  return 0.0;
}

devices::ControllerSample FigureEightController::Sample(std::int64_t t_ns) const {
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  const Eigen::Vector3d p = GripPosition(t_s);
  const double pitch = config_.pitch_wobble_deg * std::numbers::pi / 180.0 *
                       std::sin(2.0 * std::numbers::pi * t_s / config_.period_s);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
  devices::ControllerSample sample;
  sample.present = true;
  sample.timestamp = {t_ns, t_ns, t_ns};
  devices::XrPose pose;
  for (int k = 0; k < 3; ++k) pose.position[static_cast<std::size_t>(k)] = static_cast<float>(p[k]);
  pose.orientation_xyzw = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                           static_cast<float>(q.w())};
  pose.valid = true;
  sample.grip = pose;
  sample.aim = pose;
  sample.squeeze = static_cast<float>(Squeeze(t_s));
  sample.trigger = static_cast<float>(Trigger(t_s));
  return sample;
}

bool FigureEightController::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "FigureEightController::Write(): Bind() first");
  WriteControllerGroup(Sample(t_ns), graph.leaf_input(leaf_));
  return true;
}

// ---- XrAnchorFeeder ----

XrAnchorFeeder::XrAnchorFeeder(XrAnchorConfig config) : config_(std::move(config)) {}

void XrAnchorFeeder::Bind(const retarget::Graph& graph) {
  leaf_.reset();
  for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) {
    const retarget::Graph::LeafInput& leaf = graph.leaf_inputs()[i];
    if (leaf.node != config_.node) continue;
    TB_THROW_UNLESS(!retarget::CheckCompatibility({"", retarget::TransformMatrix(), false}, *leaf.spec).has_value(),
                    "XR anchor: leaf '", leaf.node, ".", leaf.input, "' is ", leaf.spec->type.Describe(),
                    "; expected a TransformMatrix ValueInput (world_T_anchor)");
    leaf_ = retarget::LeafInputId{i};
  }
}

void XrAnchorFeeder::Write(retarget::Graph& graph) const {
  if (!leaf_) return;
  retarget::GroupBuffer& leaf = graph.leaf_input(*leaf_);
  if (leaf.present()) return;  // the stream fed it
  retarget::WriteTransform(config_.world_T_anchor, leaf.mutable_array<float>(0));
}

// ---- samples -> standard groups ----

namespace {

void WritePose(const devices::XrPose& pose, std::span<float> position, std::span<float> orientation) {
  std::copy(pose.position.begin(), pose.position.end(), position.begin());
  std::copy(pose.orientation_xyzw.begin(), pose.orientation_xyzw.end(), orientation.begin());
}

double AsFloat(bool pressed) { return pressed ? 1.0 : 0.0; }

}  // namespace

void WriteControllerGroup(const devices::ControllerSample& s, retarget::GroupBuffer& group) {
  using namespace retarget;  // NOLINT: the slot indices only
  if (!s.present) {
    group.set_absent();
    return;
  }
  WritePose(s.grip, group.mutable_array<float>(kControllerGripPosition),
            group.mutable_array<float>(kControllerGripOrientation));
  group.set_bool(kControllerGripIsValid, s.grip.valid);
  WritePose(s.aim, group.mutable_array<float>(kControllerAimPosition),
            group.mutable_array<float>(kControllerAimOrientation));
  group.set_bool(kControllerAimIsValid, s.aim.valid);
  group.set_float(kControllerPrimaryClick, AsFloat(s.primary_click));
  group.set_float(kControllerSecondaryClick, AsFloat(s.secondary_click));
  group.set_float(kControllerThumbstickX, static_cast<double>(s.thumbstick_x));
  group.set_float(kControllerThumbstickY, static_cast<double>(s.thumbstick_y));
  group.set_float(kControllerThumbstickClick, AsFloat(s.thumbstick_click));
  group.set_float(kControllerMenuClick, AsFloat(s.menu_click));
  group.set_float(kControllerSqueezeValue, static_cast<double>(s.squeeze));
  group.set_float(kControllerTriggerValue, static_cast<double>(s.trigger));
}

void WriteHandGroup(const devices::HandSample& s, retarget::GroupBuffer& group) {
  using namespace retarget;  // NOLINT: the slot indices only
  if (!s.present) {
    group.set_absent();
    return;
  }
  std::span<float> positions = group.mutable_array<float>(kHandJointPositions);
  std::span<float> orientations = group.mutable_array<float>(kHandJointOrientations);
  std::span<float> radii = group.mutable_array<float>(kHandJointRadii);
  std::span<std::uint8_t> valid = group.mutable_array<std::uint8_t>(kHandJointValid);
  for (std::size_t j = 0; j < devices::kHandJointCount; ++j) {
    WritePose(s.joints[j].pose, positions.subspan(3 * j, 3), orientations.subspan(4 * j, 4));
    radii[j] = s.joints[j].radius;
    valid[j] = s.joints[j].pose.valid ? 1 : 0;
  }
}

void WriteHeadGroup(const devices::HeadSample& s, retarget::GroupBuffer& group) {
  using namespace retarget;  // NOLINT: the slot indices only
  if (!s.present) {
    group.set_absent();
    return;
  }
  WritePose(s.pose, group.mutable_array<float>(kHeadPosition), group.mutable_array<float>(kHeadOrientation));
  group.set_bool(kHeadIsValid, s.pose.valid);
  group.set_bool(kHeadIsTracked, s.is_tracked);
}

void WritePedalGroup(const devices::PedalSample& s, retarget::GroupBuffer& group) {
  using namespace retarget;  // NOLINT: the slot indices only
  if (!s.present) {
    group.set_absent();
    return;
  }
  group.set_float(kPedalLeftPedal, static_cast<double>(s.left_pedal));
  group.set_float(kPedalRightPedal, static_cast<double>(s.right_pedal));
  group.set_float(kPedalRudder, static_cast<double>(s.rudder));
}

// ---- XrReplay ----

XrReplay::XrReplay(devices::XrTrace trace, std::string description)
    : trace_(std::move(trace)), description_(std::move(description)) {
  std::optional<std::int64_t> first;
  auto earliest = [&first](const auto& series) {
    if (!series.samples.empty()) first = std::min(first.value_or(series.samples.front().time_ns), series.samples.front().time_ns);
  };
  earliest(trace_.left_controller);
  earliest(trace_.right_controller);
  earliest(trace_.left_hand);
  earliest(trace_.right_hand);
  earliest(trace_.head);
  earliest(trace_.pedals);
  TB_THROW_UNLESS(first.has_value(), description_, ": the recording has no XR samples");
  first_ns_ = *first;
}

void XrReplay::Bind(retarget::Graph& graph) {
  struct Candidate {
    std::string_view input;
    Device device;
    bool recorded;
  };
  const Candidate candidates[] = {
      {"deviceio_controller_left", Device::kLeftController, !trace_.left_controller.samples.empty()},
      {"deviceio_controller_right", Device::kRightController, !trace_.right_controller.samples.empty()},
      {"deviceio_hand_left", Device::kLeftHand, !trace_.left_hand.samples.empty()},
      {"deviceio_hand_right", Device::kRightHand, !trace_.right_hand.samples.empty()},
      {"deviceio_head", Device::kHead, !trace_.head.samples.empty()},
      {"deviceio_pedals", Device::kPedals, !trace_.pedals.samples.empty()},
  };
  bindings_.clear();
  std::vector<std::string> leaves;
  std::vector<std::string> recorded;
  for (const Candidate& c : candidates) {
    if (c.recorded) recorded.emplace_back(c.input.substr(std::string_view("deviceio_").size()));
  }
  for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) {
    const retarget::Graph::LeafInput& leaf = graph.leaf_inputs()[i];
    leaves.push_back(leaf.node + "." + leaf.input);
    for (const Candidate& c : candidates) {
      if (leaf.input == c.input && c.recorded) bindings_.push_back({c.device, retarget::LeafInputId{i}});
    }
  }
  TB_THROW_UNLESS(!bindings_.empty(), description_, ": the pipeline reads none of the recorded XR devices ",
                  FormatNameList(recorded), "; its leaf inputs are ", FormatNameList(leaves),
                  " (an XR source's input is deviceio_<device>)");
}

bool XrReplay::Write(std::int64_t t_ns, retarget::Graph& graph) {
  const std::int64_t at = first_ns_ + t_ns;
  bool wrote = false;
  for (const Binding& b : bindings_) {
    retarget::GroupBuffer& leaf = graph.leaf_input(b.leaf);
    auto feed = [&](const auto& series, auto write) {
      if (const auto* sample = series.SampleAt(at)) {
        write(*sample, leaf);
        wrote = wrote || sample->present;
      }
    };
    switch (b.device) {
      case Device::kLeftController: feed(trace_.left_controller, WriteControllerGroup); break;
      case Device::kRightController: feed(trace_.right_controller, WriteControllerGroup); break;
      case Device::kLeftHand: feed(trace_.left_hand, WriteHandGroup); break;
      case Device::kRightHand: feed(trace_.right_hand, WriteHandGroup); break;
      case Device::kHead: feed(trace_.head, WriteHeadGroup); break;
      case Device::kPedals: feed(trace_.pedals, WritePedalGroup); break;
    }
  }
  return wrote;
}

}  // namespace tb::loop
