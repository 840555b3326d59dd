#include "sim/loop/xr_base_streams.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <span>
#include <string_view>
#include <tuple>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

namespace tb::loop {
namespace {

// Checks a schedule: a positive ramp, phases in order, none overlapping, each at least two ramps long.
template <typename Phase>
void CheckSchedule(std::string_view stream, double ramp_s, const std::vector<Phase>& phases) {
  TB_THROW_UNLESS(std::isfinite(ramp_s) && ramp_s > 0, stream, ": ramp_s must be > 0, got ", ramp_s);
  double previous_end = -std::numeric_limits<double>::infinity();
  for (const Phase& phase : phases) {
    TB_THROW_UNLESS(std::isfinite(phase.begin_s) && std::isfinite(phase.end_s) &&
                        phase.end_s - phase.begin_s >= 2 * ramp_s,
                    stream, ": a phase must last at least two ramps (", 2 * ramp_s, " s), got [", phase.begin_s, ", ",
                    phase.end_s, ")");
    TB_THROW_UNLESS(phase.begin_s >= previous_end, stream, ": phases must be in order and not overlap; [",
                    phase.begin_s, ", ", phase.end_s, ") starts before ", previous_end);
    previous_end = phase.end_s;
  }
}

void CheckValue(std::string_view stream, std::string_view axis, double value, double lower, double upper) {
  TB_THROW_UNLESS(std::isfinite(value) && value >= lower && value <= upper, stream, ": ", axis, " must be in [",
                  lower, ", ", upper, "], got ", value);
}

// The leaf input `node`.`input`, which must be a `group` (`expected`); `stream` names the stream in messages.
retarget::LeafInputId BindLeaf(retarget::Graph& graph, std::string_view stream, const std::string& node,
                               const std::string& input, const retarget::GroupType& expected, std::string_view what) {
  const retarget::LeafInputId leaf = graph.FindLeafInput(node, input);  // throws listing the leaf inputs
  const retarget::GroupType& type = graph.leaf_input(leaf).type();
  TB_THROW_UNLESS(!retarget::CheckCompatibility({"", expected, false}, {"", type, false}).has_value(), stream,
                  ": leaf input '", node, ".", input, "' is ", type.Describe(), "; expected ", what);
  return leaf;
}

double Smoothstep(double f) { return f * f * (3.0 - 2.0 * f); }

// The sum of each phase's envelope times its value of one axis: phases do not overlap, so at most one is non-zero.
template <typename Phase, typename Axis>
double AxisAt(const std::vector<Phase>& phases, double ramp_s, double t_s, Axis axis) {
  for (const Phase& phase : phases) {
    if (t_s >= phase.begin_s && t_s < phase.end_s) {
      return axis(phase) * PhaseEnvelope(t_s, phase.begin_s, phase.end_s, ramp_s);
    }
  }
  return 0.0;
}

}  // namespace

double PhaseEnvelope(double t_s, double begin_s, double end_s, double ramp_s) {
  if (t_s < begin_s || t_s >= end_s) return 0.0;
  const double rise = std::min((t_s - begin_s) / ramp_s, 1.0);
  const double fall = std::min((end_s - t_s) / ramp_s, 1.0);
  return Smoothstep(std::min(rise, fall));
}

// ---- PedalStream ----

PedalStream::PedalStream(PedalStreamConfig config) : config_(std::move(config)) {
  CheckSchedule("xr:pedals", config_.ramp_s, config_.phases);
  for (const PedalPhase& phase : config_.phases) {
    CheckValue("xr:pedals", "left pedal", phase.left, 0.0, 1.0);
    CheckValue("xr:pedals", "right pedal", phase.right, 0.0, 1.0);
    CheckValue("xr:pedals", "rudder", phase.rudder, -1.0, 1.0);
  }
}

void PedalStream::Bind(retarget::Graph& graph) {
  leaf_ = BindLeaf(graph, "xr:pedals", config_.node, config_.input, retarget::Generic3AxisPedalInput(),
                   "a Generic3AxisPedalInput (a Generic3AxisPedalSource's deviceio_pedals)");
  bound_ = true;
}

std::array<double, 3> PedalStream::Pedals(double t_s) const {
  const auto& phases = config_.phases;
  const double ramp = config_.ramp_s;
  return {AxisAt(phases, ramp, t_s, [](const PedalPhase& p) { return p.left; }),
          AxisAt(phases, ramp, t_s, [](const PedalPhase& p) { return p.right; }),
          AxisAt(phases, ramp, t_s, [](const PedalPhase& p) { return p.rudder; })};
}

bool PedalStream::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "PedalStream::Write(): Bind() first");
  const std::array<double, 3> pedals = Pedals(static_cast<double>(t_ns) * 1e-9);
  retarget::GroupBuffer& group = graph.leaf_input(leaf_);
  group.set_float(retarget::kPedalLeftPedal, pedals[0]);
  group.set_float(retarget::kPedalRightPedal, pedals[1]);
  group.set_float(retarget::kPedalRudder, pedals[2]);
  return true;
}

// ---- ThumbstickStream ----

ThumbstickStream::ThumbstickStream(ThumbstickStreamConfig config) : config_(std::move(config)) {
  CheckSchedule("xr:thumbsticks", config_.ramp_s, config_.phases);
  for (const ThumbstickPhase& phase : config_.phases) {
    CheckValue("xr:thumbsticks", "left_x", phase.left_x, -1.0, 1.0);
    CheckValue("xr:thumbsticks", "left_y", phase.left_y, -1.0, 1.0);
    CheckValue("xr:thumbsticks", "right_x", phase.right_x, -1.0, 1.0);
    CheckValue("xr:thumbsticks", "right_y", phase.right_y, -1.0, 1.0);
  }
}

void ThumbstickStream::Bind(retarget::Graph& graph) {
  constexpr std::string_view kWhat = "a ControllerInput (a ControllersSource's deviceio_controller_left/right)";
  left_ = BindLeaf(graph, "xr:thumbsticks", config_.node, config_.left_input, retarget::ControllerInput(), kWhat);
  right_ = BindLeaf(graph, "xr:thumbsticks", config_.node, config_.right_input, retarget::ControllerInput(), kWhat);
  bound_ = true;
}

std::array<double, 4> ThumbstickStream::Sticks(double t_s) const {
  const auto& phases = config_.phases;
  const double ramp = config_.ramp_s;
  return {AxisAt(phases, ramp, t_s, [](const ThumbstickPhase& p) { return p.left_x; }),
          AxisAt(phases, ramp, t_s, [](const ThumbstickPhase& p) { return p.left_y; }),
          AxisAt(phases, ramp, t_s, [](const ThumbstickPhase& p) { return p.right_x; }),
          AxisAt(phases, ramp, t_s, [](const ThumbstickPhase& p) { return p.right_y; })};
}

bool ThumbstickStream::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "ThumbstickStream::Write(): Bind() first");
  using namespace retarget;  // NOLINT: the slot indices only
  const std::array<double, 4> sticks = Sticks(static_cast<double>(t_ns) * 1e-9);
  for (const auto& [leaf, x, y] : {std::tuple{left_, sticks[0], sticks[1]}, std::tuple{right_, sticks[2], sticks[3]}}) {
    GroupBuffer& controller = graph.leaf_input(leaf);
    // Every slot, every tick: the controllers are tracked (grip and aim valid) at the tracking origin with the
    // identity orientation; only the thumbsticks move, no button is pressed.
    for (const std::size_t position_slot : {kControllerGripPosition, kControllerAimPosition}) {
      std::span<float> out = controller.mutable_array<float>(position_slot);
      std::fill(out.begin(), out.end(), 0.0f);
    }
    for (const std::size_t rotation_slot : {kControllerGripOrientation, kControllerAimOrientation}) {
      std::span<float> out = controller.mutable_array<float>(rotation_slot);
      out[0] = 0.0f;  // x, y, z, w
      out[1] = 0.0f;
      out[2] = 0.0f;
      out[3] = 1.0f;
    }
    controller.set_bool(kControllerGripIsValid, true);
    controller.set_bool(kControllerAimIsValid, true);
    for (const std::size_t slot : {kControllerPrimaryClick, kControllerSecondaryClick, kControllerThumbstickClick,
                                   kControllerMenuClick, kControllerSqueezeValue, kControllerTriggerValue}) {
      controller.set_float(slot, 0.0);
    }
    controller.set_float(kControllerThumbstickX, x);
    controller.set_float(kControllerThumbstickY, y);
  }
  return true;
}

}  // namespace tb::loop
