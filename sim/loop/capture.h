#pragma once

// Video and frames of a closed-loop run: a TickObserver that renders the follower offscreen (sim/render) at a fixed
// rate of sim time and encodes the frames to MP4 and/or writes them as PNG, with a HUD of the run's state.
//
//   loop::RunCapture capture(model, {.video = "out/video.mp4", .fps = 30});
//   closed_loop.SetObserver(&capture);
//   closed_loop.Run();                   // frames at 0, 1/30, 2/30 ... s of sim time; the MP4 is complete after
//
// Pacing: frame k shows the state at the end of the first tick that reaches k / fps s of sim time, so frames never
// drift from sim time whatever the control rate or physics step; a run of T s of ticks has floor(T * fps) + 1
// frames. The HUD shows sim time, each scored joint's tracking error (target - follower), the end-effector error
// (the site at the joint targets, or the commanded pose in task mode, against the site now: position and angle) and
// the events so far (dropped samples, clamped targets, invalid samples, IK misses), each marked '!' in the frames
// where it grew. The ghost leader is in the picture when the loop poses it (ClosedLoopConfig::pose_ghost); in task
// mode the commanded end-effector pose is drawn too, as an axis triad.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/loop/closed_loop.h"
#include "sim/mujoco/ik.h"
#include "sim/mujoco/model.h"
#include "sim/render/renderer.h"
#include "sim/render/video_writer.h"

namespace tb::loop {

struct CaptureConfig {
  std::filesystem::path video;       ///< the MP4 to write; empty: none
  std::filesystem::path frames_dir;  ///< PNG frames frame_000000.png ... go here; empty: none
  sim::RenderConfig render;          ///< size, camera, quality, GL backend
  int fps = 30;
  bool hud = true;
};

class RunCapture final : public TickObserver {
 public:
  /// Creates the renderer (and so the GL context, current on this thread: run the loop here).
  /// @throws std::exception naming what is wrong: nothing to capture, an fps outside [1, 240], an odd video size, a
  ///         camera or GL backend (see OffscreenRenderer).
  RunCapture(const sim::Model& model, CaptureConfig config);
  ~RunCapture() override;

  void OnRunStart(const ClosedLoop& loop) override;
  void OnTick(const ClosedLoop& loop, sim::Data& data, std::int64_t end_ns) override;
  void OnRunEnd(const ClosedLoop& loop) override;

  /// Frames captured in the last run.
  std::int64_t frames() const { return next_frame_; }
  /// The HUD of the last frame: its label column and its value column, line for line (empty with the HUD off).
  std::string_view hud_labels() const { return labels_.data(); }
  std::string_view hud_values() const { return values_.data(); }
  const CaptureConfig& config() const { return config_; }

 private:
  void ComposeHud(const ClosedLoop& loop, const sim::Data& data, std::int64_t end_ns);
  // The end-effector error now: position (m) and angle (rad) of the target against the site.
  std::pair<double, double> EndEffectorError(const ClosedLoop& loop, const sim::Data& data);

  CaptureConfig config_;
  sim::OffscreenRenderer renderer_;
  const sim::Model* model_;
  std::optional<sim::VideoWriter> video_;
  std::vector<std::uint8_t> rgb_;
  std::int64_t next_frame_ = 0;
  // HUD: the end-effector site's kinematics with its joints' targets and positions (sized in OnRunStart), the
  // text buffers and the event counts of the last frame (a count that grew is marked).
  std::optional<sim::DifferentialIk> site_;
  std::vector<int> chain_scored_;  // per chain joint: index into the loop's scored joints, or -1
  std::vector<double> q_target_, q_now_;
  std::array<char, 4096> labels_{};
  std::array<char, 4096> values_{};
  std::array<std::int64_t, 4> last_events_{};
};

}  // namespace tb::loop
