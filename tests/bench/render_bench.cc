// teleopbench_bench: offscreen capture speed, render only against render + H.264 encode, in the same run.
//
//   BM_CaptureFrame/encode:E/nice:N  one frame of the SO-101 follower from the front camera: a joint moved and
//                                    mj_forward, then OffscreenRenderer::Render (mjv_updateScene, mjr_render,
//                                    mjr_readPixels, the row flip); with E = 1 also VideoWriter::Push (a copy into
//                                    the bounded queue; x264 encodes on its own thread). N = 0: 640x480 fast (no
//                                    MSAA, shadows or reflections), N = 1: 1280x720 nice.
// Reports frames_per_s (wall clock) and the allocations per frame in the whole process (Mesa's llvmpipe allocates
// while it renders; teleopbench's render and push paths do not). Target: encode:1 >= 0.9 x encode:0 at the same
// quality; the README takes the ratio of the medians of --benchmark_repetitions=5.

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "sim/mujoco/actuators.h"
#include "sim/mujoco/model.h"
#include "sim/render/renderer.h"
#include "sim/render/video_writer.h"
#include "tests/bench/bench_support.h"
#include "tests/support/repo.h"

namespace tb::sim {
namespace {

void BM_CaptureFrame(benchmark::State& state) {
  const bool encode = state.range(0) != 0;
  const bool nice = state.range(1) != 0;
  const Model model = Model::FromFile(tb::testing::Repo("scenes/so101_follower.xml"), {.gain_preset = "kp998_kv"});
  Data data(model);
  Reset(model, data, "home");
  const QposAddress pan = ActuatorMap(model).Get("shoulder_pan").qpos_address;
  RenderConfig config{.width = nice ? 1280 : 640, .height = nice ? 720 : 480, .cameras = {ParseCamera("front")}};
  config.quality = nice ? RenderQuality::kNice : RenderQuality::kFast;
  OffscreenRenderer renderer(model, config);
  std::vector<std::uint8_t> rgb(renderer.frame_bytes());
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("tb_bench_" + std::to_string(::getpid()) + ".mp4");
  std::optional<VideoWriter> video;
  if (encode) video.emplace(path, VideoConfig{.width = config.width, .height = config.height, .fps = 30});
  std::int64_t frame = 0;
  {
    tb::testing::AllocationCounter allocations(state);
    for (auto _ : state) {
      data.qpos(pan) = 0.5 * std::sin(0.05 * static_cast<double>(frame++));  // the picture changes every frame
      Forward(model, data);
      renderer.Render(data, rgb);
      if (video) video->Push(rgb);
    }
  }
  if (video) video->Finish();
  std::filesystem::remove(path);
  state.counters["frames_per_s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CaptureFrame)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"encode", "nice"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()  // llvmpipe renders on its own threads: the caller's CPU time would understate a frame
    ->MinTime(2.0);

}  // namespace
}  // namespace tb::sim
