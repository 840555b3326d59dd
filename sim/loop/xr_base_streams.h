#pragma once

// Synthetic XR streams for the locomotion retargeters (retarget/nodes/locomotion_retargeters.h), which drive a mobile
// base through a root command [vel_x, vel_y, rot_vel_z, hip_height]:
//
//   PedalStream ("xr:pedals")            a 3-axis foot pedal (Generic3AxisPedalSource's deviceio_pedals) pressed
//                                        through forward, backward, strafe, yaw and forward again
//   ThumbstickStream ("xr:thumbsticks")  both controllers (ControllersSource's deviceio_controller_left/right): the
//                                        left stick forward and strafe, the right stick yaw and hip height
//
// Both follow a schedule of phases; inside a phase every axis rises from 0 to its value over ramp_s, holds, and falls
// back over ramp_s before the phase ends (a smoothstep, 3 f^2 - 2 f^3: no step in the input nor in its rate at
// either end), and between phases everything rests at 0. Each phase holds long enough (2 s) for the base to settle
// and be scored on the plateau. Deterministic, allocation-free per tick. Each tick is a device sample
// (devices/xr_samples.h: float32, as a recorded one), written by the converters the replay uses (xr_stream.h).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "devices/xr_samples.h"
#include "retarget/graph/graph.h"
#include "sim/loop/xr_stream.h"

namespace tb::loop {

/// One pedal phase: [begin_s, end_s) with the pedals' values on its plateau (each in [0, 1]; the rudder in [-1, 1]).
struct PedalPhase {
  double begin_s = 0.0;
  double end_s = 0.0;
  double left = 0.0;
  double right = 0.0;
  double rudder = 0.0;
};

struct PedalStreamConfig {
  std::string node = "pedals";          ///< the Generic3AxisPedalSource leaf
  std::string input = "deviceio_pedals";
  double ramp_s = 0.2;                  ///< rise and fall time of every axis
  /// With FootPedalRootCmdRetargeter's defaults in horizontal mode (max 1 m/s, 1 rad/s; deadzone 0.05; strafe when a
  /// pedal > 0.1 and |rudder| > 0.2; yaw on the rudder alone beyond 0.1): forward 0.5 m/s (right pedal 0.5),
  /// backward 0.5 m/s (left 0.5), strafe left 0.5 m/s (right 0.5 with rudder 1: vel_y = rudder · 1 · 0.5, vel_x 0),
  /// yaw 0.6 rad/s (rudder 0.6 alone: about 1.1 rad in all), forward 0.5 m/s again along the turned heading.
  /// The strafe's rudder is twice its pedal so that both cross their strafe thresholds (0.2, 0.1) at the same instant
  /// of the ramp: the retargeter goes almost straight into strafing (for two ticks before, past the deadzone and the
  /// yaw threshold, it asks under 0.1 m/s forward and 0.2 rad/s yaw) instead of driving or turning on the way in.
  std::vector<PedalPhase> phases = {{0.5, 2.5, 0.0, 0.5, 0.0},
                                    {3.0, 5.0, 0.5, 0.0, 0.0},
                                    {5.5, 7.5, 0.0, 0.5, 1.0},
                                    {8.0, 10.0, 0.0, 0.0, 0.6},
                                    {10.5, 12.5, 0.0, 0.5, 0.0}};
};

class PedalStream final : public XrStream {
 public:
  /// @throws std::exception for a ramp that is not > 0, a phase shorter than two ramps, phases that overlap or are
  ///         out of order, or a value out of its range.
  explicit PedalStream(PedalStreamConfig config = {});

  std::string description() const override { return "xr:pedals"; }
  void Bind(retarget::Graph& graph) override;
  void Restart() override {}
  bool Write(std::int64_t t_ns, retarget::Graph& graph) override;

  /// The pedal's sample at sim time t_ns (what Write writes; a recorder can store it).
  devices::PedalSample Sample(std::int64_t t_ns) const;
  /// The pedals at time t (s): [left, right, rudder], for tests.
  std::array<double, 3> Pedals(double t_s) const;
  const PedalStreamConfig& config() const { return config_; }

 private:
  PedalStreamConfig config_;
  retarget::LeafInputId leaf_{};
  bool bound_ = false;
};

/// One thumbstick phase: [begin_s, end_s) with both sticks' values on its plateau (each in [-1, 1]; OpenXR's
/// thumbstick convention, y up / forward positive, x right positive).
struct ThumbstickPhase {
  double begin_s = 0.0;
  double end_s = 0.0;
  double left_x = 0.0;
  double left_y = 0.0;
  double right_x = 0.0;
  double right_y = 0.0;
};

struct ThumbstickStreamConfig {
  std::string node = "controllers";  ///< the ControllersSource leaf
  std::string left_input = "deviceio_controller_left";
  std::string right_input = "deviceio_controller_right";
  double ramp_s = 0.2;
  /// With LocomotionRootCmdRetargeter (movement_scale 0.5; yaw = -right_x; hip rate right_y · rotation_scale
  /// 0.35 m/s at dt = the control period): forward 0.5 m/s (left_y 1), strafe right 0.5 m/s (left_x 1:
  /// vel_y = -0.5), yaw left 0.8 rad/s (right_x -0.8), hip down then up by 0.28 m (right_y -1, +1 for 1 s each:
  /// 0.72 -> 0.44 -> 0.72, inside the [0.4, 1.0] clamp), forward again along the turned heading.
  std::vector<ThumbstickPhase> phases = {{0.5, 2.5, 0.0, 1.0, 0.0, 0.0},
                                         {3.0, 5.0, 1.0, 0.0, 0.0, 0.0},
                                         {5.5, 7.5, 0.0, 0.0, -0.8, 0.0},
                                         {8.0, 9.0, 0.0, 0.0, 0.0, -1.0},
                                         {9.5, 10.5, 0.0, 0.0, 0.0, 1.0},
                                         {11.0, 13.0, 0.0, 1.0, 0.0, 0.0}};
};

class ThumbstickStream final : public XrStream {
 public:
  /// @throws std::exception as PedalStream's.
  explicit ThumbstickStream(ThumbstickStreamConfig config = {});

  std::string description() const override { return "xr:thumbsticks"; }
  void Bind(retarget::Graph& graph) override;
  void Restart() override {}
  bool Write(std::int64_t t_ns, retarget::Graph& graph) override;

  /// One controller's sample at sim time t_ns (what Write writes; a recorder can store it): tracked, grip and aim
  /// at the tracking origin with the identity orientation, no button pressed, its stick at Sticks().
  devices::ControllerSample Sample(std::int64_t t_ns, devices::Side side) const;
  /// The sticks at time t (s): [left_x, left_y, right_x, right_y], for tests.
  std::array<double, 4> Sticks(double t_s) const;
  const ThumbstickStreamConfig& config() const { return config_; }

 private:
  ThumbstickStreamConfig config_;
  retarget::LeafInputId left_{};
  retarget::LeafInputId right_{};
  bool bound_ = false;
};

/// The envelope of a phase [begin_s, end_s) at t: 0 outside, a smoothstep from 0 to 1 over the first ramp_s, 1 on
/// the plateau, back to 0 over the last ramp_s.
double PhaseEnvelope(double t_s, double begin_s, double end_s, double ramp_s);

}  // namespace tb::loop
