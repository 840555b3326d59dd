#include "sim/loop/xr_stream.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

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
  leaf_ = graph.FindLeafInput(config_.node, config_.input);  // throws listing the leaf inputs
  const retarget::GroupType& type = graph.leaf_input(leaf_).type();
  const retarget::GroupType expected = retarget::ControllerInput();
  TB_THROW_UNLESS(!retarget::CheckCompatibility({"", expected, false}, {"", type, false}).has_value(),
                  "xr:figure8: leaf input '", config_.node, ".", config_.input, "' is ", type.Describe(),
                  "; expected a ControllerInput (a ControllersSource's deviceio_controller_left/right)");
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

bool FigureEightController::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "FigureEightController::Write(): Bind() first");
  using namespace retarget;  // NOLINT: the slot indices only
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  const Eigen::Vector3d p = GripPosition(t_s);
  const double pitch = config_.pitch_wobble_deg * std::numbers::pi / 180.0 *
                       std::sin(2.0 * std::numbers::pi * t_s / config_.period_s);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
  GroupBuffer& controller = graph.leaf_input(leaf_);
  for (const std::size_t position_slot : {kControllerGripPosition, kControllerAimPosition}) {
    std::span<float> out = controller.mutable_array<float>(position_slot);
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(k)] = static_cast<float>(p[k]);
  }
  for (const std::size_t rotation_slot : {kControllerGripOrientation, kControllerAimOrientation}) {
    std::span<float> out = controller.mutable_array<float>(rotation_slot);
    out[0] = static_cast<float>(q.x());
    out[1] = static_cast<float>(q.y());
    out[2] = static_cast<float>(q.z());
    out[3] = static_cast<float>(q.w());
  }
  controller.set_bool(kControllerGripIsValid, true);
  controller.set_bool(kControllerAimIsValid, true);
  for (const std::size_t slot : {kControllerPrimaryClick, kControllerSecondaryClick, kControllerThumbstickX,
                                 kControllerThumbstickY, kControllerThumbstickClick, kControllerMenuClick}) {
    controller.set_float(slot, 0.0);
  }
  controller.set_float(kControllerSqueezeValue, Squeeze(t_s));
  controller.set_float(kControllerTriggerValue, Trigger(t_s));
  return true;
}

}  // namespace tb::loop
