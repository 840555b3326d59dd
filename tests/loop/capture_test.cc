// RunCapture (sim/loop/capture.h): frames paced on sim time, the MP4 a run implies, the ghost leader in the picture
// only when it is posed, the HUD, and bit-identical frames from identical runs.

#include "sim/loop/capture.h"

extern "C" {
#include <libavformat/avformat.h>
}

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stb_image.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "devices/profile_leader.h"
#include "retarget/core/error.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/mujoco/ghost.h"
#include "sim/mujoco/model.h"
#include "tests/support/repo.h"
#include "tests/support/scratch_dir.h"

namespace tb::loop {
namespace {

using tb::testing::Repo;

class CaptureTest : public ::testing::Test {
 protected:
  // Runs the SO-101 joint (or task) pipeline on upstream's synthetic leader for `duration_s`, capturing with
  // `capture`; the ghost arm is drawn when `pose_ghost` unless `show_ghost_arm` is false. Keeps the HUD's last text.
  std::int64_t Run(CaptureConfig capture, bool pose_ghost, double duration_s, ActionMode mode = ActionMode::kJoint,
                   bool show_ghost_arm = true) {
    const sim::Model model = sim::Model::FromFile(Repo(tb::testing::kSo101Scene), {.gain_preset = "kp998_kv"});
    retarget::Graph graph = pipeline::LoadPipelineFile(Repo(
        mode == ActionMode::kJoint ? tb::testing::kSo101JointPipeline : tb::testing::kSo101TaskPipeline));
    devices::ProfileLeaderConfig leader_config;
    leader_config.center = SyntheticLeaderCenter(model, leader_config);
    devices::ProfileLeader leader(leader_config);
    ClosedLoopConfig config;
    config.duration_s = duration_s;
    config.pose_ghost = pose_ghost;
    config.action_mode = mode;
    if (pose_ghost && show_ghost_arm) capture.render.extra_geom_groups = {sim::kGhostGeomGroup};
    ClosedLoop loop(config, leader, graph, model);
    RunCapture recorder(model, capture);
    loop.SetObserver(&recorder);
    loop.Run();
    hud_labels_ = recorder.hud_labels();
    hud_values_ = recorder.hud_values();
    return recorder.frames();
  }

  // The HUD value on the line labelled `label` in the last run's last frame; empty if there is none.
  std::string HudValue(std::string_view label) const {
    std::istringstream labels(hud_labels_), values(hud_values_);
    for (std::string l, v; std::getline(labels, l) && std::getline(values, v);) {
      if (l == label) return v;
    }
    return {};
  }

  static std::vector<std::uint8_t> ReadPng(const std::filesystem::path& path) {
    int width = 0, height = 0, channels = 0;
    stbi_uc* pixels = stbi_load(path.c_str(), &width, &height, &channels, 3);
    EXPECT_NE(pixels, nullptr) << path;
    if (pixels == nullptr) return {};
    std::vector<std::uint8_t> rgb(pixels, pixels + static_cast<std::size_t>(width) * height * 3);
    stbi_image_free(pixels);
    return rgb;
  }

  static double FractionDiffering(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    EXPECT_EQ(a.size(), b.size());
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) differing += std::abs(int{a[i]} - int{b[i]}) > 16;
    return static_cast<double>(differing) / static_cast<double>(a.size());
  }

  tb::testing::ScratchDir dir_;
  std::string hud_labels_, hud_values_;
};

CaptureConfig Small(int fps) {
  CaptureConfig config;
  config.render.width = 160;
  config.render.height = 120;
  config.render.cameras = {sim::ParseCamera("front")};
  config.fps = fps;
  return config;
}

TEST_F(CaptureTest, TheVideoHasTheFramesTheRunImplies) {
  CaptureConfig capture = Small(30);
  capture.video = dir_ / "run.mp4";
  // 2 s at 100 Hz: 201 ticks, the last ending at 2.01 s of sim time: frames at k / 30 s for k = 0 .. 60.
  const std::int64_t frames = Run(capture, /*pose_ghost=*/true, 2.0);
  EXPECT_EQ(frames, 61);

  AVFormatContext* format = nullptr;
  ASSERT_GE(avformat_open_input(&format, capture.video.c_str(), nullptr, nullptr), 0);
  ASSERT_GE(avformat_find_stream_info(format, nullptr), 0);
  const AVStream* stream = format->streams[0];
  EXPECT_EQ(stream->codecpar->width, 160);
  EXPECT_EQ(stream->codecpar->height, 120);
  EXPECT_DOUBLE_EQ(av_q2d(stream->avg_frame_rate), 30.0);
  EXPECT_EQ(stream->nb_frames, 61);
  EXPECT_NEAR(static_cast<double>(stream->duration) * av_q2d(stream->time_base), 61.0 / 30.0, 1e-6);
  avformat_close_input(&format);
}

TEST_F(CaptureTest, FramesArePacedOnSimTimeNotOnTicks) {
  CaptureConfig capture = Small(7);  // no whole number of 10 ms ticks per frame
  capture.frames_dir = dir_.path();
  // 1 s: 101 ticks ending at 1.01 s; frames at k / 7 s for k = 0 .. 7.
  EXPECT_EQ(Run(capture, false, 1.0), 8);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "frame_000007.png"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "frame_000008.png"));
}

TEST_F(CaptureTest, TheGhostIsInThePictureOnlyWhenPosed) {
  CaptureConfig capture = Small(2);
  capture.hud = false;
  capture.frames_dir = dir_ / "ghost";
  Run(capture, /*pose_ghost=*/true, 1.0);
  capture.frames_dir = dir_ / "plain";
  Run(capture, /*pose_ghost=*/false, 1.0);
  capture.frames_dir = dir_ / "again";
  Run(capture, /*pose_ghost=*/false, 1.0);
  const std::vector<std::uint8_t> ghost = ReadPng(dir_ / "ghost" / "frame_000001.png");
  const std::vector<std::uint8_t> plain = ReadPng(dir_ / "plain" / "frame_000001.png");
  const std::vector<std::uint8_t> again = ReadPng(dir_ / "again" / "frame_000001.png");
  // The translucent ghost over and beside the follower changes part of the arm's pixels (measured 1.3 % of the
  // bytes at 160x120); without it the frame is the follower alone, bit for bit the same run after run.
  constexpr double kMinGhostFraction = 0.005;
  const double ghost_fraction = FractionDiffering(ghost, plain);
  RecordProperty("ghost_fraction", std::to_string(ghost_fraction));
  EXPECT_GT(ghost_fraction, kMinGhostFraction);
  EXPECT_EQ(plain, again);
}

TEST_F(CaptureTest, TheHudIsDrawnAndCanBeTurnedOff) {
  CaptureConfig capture = Small(2);
  capture.frames_dir = dir_ / "hud";
  Run(capture, false, 1.0);
  capture.hud = false;
  capture.frames_dir = dir_ / "bare";
  Run(capture, false, 1.0);
  const std::vector<std::uint8_t> hud = ReadPng(dir_ / "hud" / "frame_000001.png");
  const std::vector<std::uint8_t> bare = ReadPng(dir_ / "bare" / "frame_000001.png");
  // The HUD's text and its shaded panel cover the top-left corner (measured 53 % of the bytes at 160x120).
  constexpr double kMinHudFraction = 0.05;
  const double hud_fraction = FractionDiffering(hud, bare);
  RecordProperty("hud_fraction", std::to_string(hud_fraction));
  EXPECT_GT(hud_fraction, kMinHudFraction);
}

// The HUD's end-effector line: the site at the joint targets (joint mode) or the commanded pose (task mode) against
// the site now. Upstream's synthetic leader keeps the kp998_kv follower within a few centimetres of its target.
TEST_F(CaptureTest, TheHudShowsTheEndEffectorError) {
  constexpr double kMaxEeErrorMm = 50.0;
  for (const ActionMode mode : {ActionMode::kJoint, ActionMode::kTask}) {
    CaptureConfig capture = Small(2);
    capture.frames_dir = dir_ / (mode == ActionMode::kJoint ? "joint" : "task");
    Run(capture, false, 1.0, mode);
    const std::string value = HudValue("end effector");
    double mm = -1.0, deg = -1.0;
    ASSERT_EQ(std::sscanf(value.c_str(), "%lf mm %lf deg", &mm, &deg), 2) << "HUD value: '" << value << "'";
    EXPECT_GT(mm, 0.0);  // the follower lags a moving target
    EXPECT_LT(mm, kMaxEeErrorMm);
    EXPECT_GE(deg, 0.0);
    EXPECT_LE(deg, 180.0);
  }
}

// Task mode: the commanded end-effector pose is drawn (an axis triad) when the ghost is on, and only then.
TEST_F(CaptureTest, TaskModeDrawsTheCommandedPose) {
  CaptureConfig capture = Small(2);
  capture.hud = false;
  // A free camera that frames the whole arm at upstream's synthetic poses (the triad is at the gripper).
  capture.render.cameras = {
      sim::CameraSpec{.lookat = std::array<double, 3>{0.0, 0.0, 0.3}, .distance = 1.1, .azimuth = 135, .elevation = -15}};
  capture.frames_dir = dir_ / "marked";
  Run(capture, /*pose_ghost=*/true, 1.0, ActionMode::kTask, /*show_ghost_arm=*/false);
  capture.frames_dir = dir_ / "plain";
  Run(capture, /*pose_ghost=*/false, 1.0, ActionMode::kTask);
  const std::vector<std::uint8_t> marked = ReadPng(dir_ / "marked" / "frame_000001.png");
  const std::vector<std::uint8_t> plain = ReadPng(dir_ / "plain" / "frame_000001.png");
  // The triad at the gripper is small at 160x120 (measured 0.1 % of the bytes); nothing else differs.
  constexpr double kMinMarkerFraction = 0.0005;
  const double marker_fraction = FractionDiffering(marked, plain);
  RecordProperty("marker_fraction", std::to_string(marker_fraction));
  EXPECT_GT(marker_fraction, kMinMarkerFraction);
}

TEST_F(CaptureTest, NothingToCaptureAndABadSizeAreRefused) {
  const sim::Model model = sim::Model::FromFile(Repo(tb::testing::kSo101Scene));
  EXPECT_THROW(RunCapture(model, Small(30)), tb::Error);
  CaptureConfig odd = Small(30);
  odd.video = dir_ / "odd.mp4";
  odd.render.width = 161;
  EXPECT_THROW(RunCapture(model, odd), tb::Error);
}

}  // namespace
}  // namespace tb::loop
