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

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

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

}  // namespace tb::loop
