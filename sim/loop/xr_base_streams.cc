#include "sim/loop/xr_base_streams.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>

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
  leaf_ = BindXrLeaf(graph, "xr:pedals", config_.node, config_.input, retarget::Generic3AxisPedalInput(),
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

devices::PedalSample PedalStream::Sample(std::int64_t t_ns) const {
  const std::array<double, 3> pedals = Pedals(static_cast<double>(t_ns) * 1e-9);
  devices::PedalSample sample;
  sample.present = true;
  sample.timestamp = {t_ns, t_ns, t_ns};
  sample.left_pedal = static_cast<float>(pedals[0]);
  sample.right_pedal = static_cast<float>(pedals[1]);
  sample.rudder = static_cast<float>(pedals[2]);
  return sample;
}

bool PedalStream::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "PedalStream::Write(): Bind() first");
  WritePedalGroup(Sample(t_ns), graph.leaf_input(leaf_));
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
  left_ = BindXrLeaf(graph, "xr:thumbsticks", config_.node, config_.left_input, retarget::ControllerInput(),
                     kControllerLeaf);
  right_ = BindXrLeaf(graph, "xr:thumbsticks", config_.node, config_.right_input, retarget::ControllerInput(),
                      kControllerLeaf);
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

devices::ControllerSample ThumbstickStream::Sample(std::int64_t t_ns, devices::Side side) const {
  const std::array<double, 4> sticks = Sticks(static_cast<double>(t_ns) * 1e-9);
  const std::size_t x = side == devices::Side::kLeft ? 0 : 2;  // then y
  devices::ControllerSample sample;
  sample.present = true;
  sample.timestamp = {t_ns, t_ns, t_ns};
  sample.grip.valid = true;  // XrPose's defaults otherwise: the origin, the identity orientation
  sample.aim.valid = true;
  sample.thumbstick_x = static_cast<float>(sticks[x]);
  sample.thumbstick_y = static_cast<float>(sticks[x + 1]);
  return sample;
}

bool ThumbstickStream::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "ThumbstickStream::Write(): Bind() first");
  WriteControllerGroup(Sample(t_ns, devices::Side::kLeft), graph.leaf_input(left_));
  WriteControllerGroup(Sample(t_ns, devices::Side::kRight), graph.leaf_input(right_));
  return true;
}

}  // namespace tb::loop
