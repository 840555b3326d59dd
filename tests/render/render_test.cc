// Offscreen rendering (sim/render): the size asked for, rows top-down, a picture that shows the state, bit-exact
// repeats, a golden image, the same bytes from OSMesa and EGL, and clear errors.
//
// CTest runs every test in its own process, so each starts with no GL library loaded: one backend per process.

#include "sim/render/renderer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stb_image.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "retarget/core/error.h"
#include "sim/mujoco/actuators.h"
#include "sim/mujoco/model.h"
#include "sim/render/png.h"
#include "tests/support/repo.h"
#include "tests/support/scratch_dir.h"

namespace tb::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::Repo;

// A red box above the camera's axis and a blue one below it: the top half of a top-down image is red.
constexpr const char* kTwoBoxes = R"(<mujoco>
  <visual><headlight ambient="0.6 0.6 0.6" diffuse="0.4 0.4 0.4"/></visual>
  <worldbody>
    <camera name="ahead" pos="0 0 0" xyaxes="0 -1 0 0 0 1" fovy="60"/>
    <geom type="box" pos="2 0 0.6" size="0.05 1.5 0.5" rgba="1 0 0 1"/>
    <geom type="box" pos="2 0 -0.6" size="0.05 1.5 0.5" rgba="0 0 1 1"/>
  </worldbody></mujoco>)";

struct Channels {
  double red = 0, green = 0, blue = 0;
};

// Mean colour of rows [first, last).
Channels MeanOfRows(const std::vector<std::uint8_t>& rgb, int width, int first, int last) {
  Channels mean;
  const double n = static_cast<double>(width) * (last - first);
  for (int y = first; y < last; ++y) {
    for (int x = 0; x < width; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
      mean.red += rgb[i] / n;
      mean.green += rgb[i + 1] / n;
      mean.blue += rgb[i + 2] / n;
    }
  }
  return mean;
}

// Fraction of bytes that differ by more than `threshold` between two frames.
double FractionDiffering(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b, int threshold) {
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differing += std::abs(int{a[i]} - int{b[i]}) > threshold ? 1 : 0;
  return static_cast<double>(differing) / static_cast<double>(a.size());
}

void SetJoint(const Model& model, Data& data, const char* joint, double value) {
  data.qpos(ActuatorMap(model).Get(joint).qpos_address) = value;
  Forward(model, data);
}

std::vector<std::uint8_t> RenderSo101(GlBackend backend, int width, int height, double shoulder_pan) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene), {.gain_preset = "kp998_kv"});
  Data data(model);
  Reset(model, data, "home");
  SetJoint(model, data, "shoulder_pan", shoulder_pan);
  OffscreenRenderer renderer(model, {.width = width, .height = height, .cameras = {ParseCamera("front")},
                                     .backend = backend});
  std::vector<std::uint8_t> rgb(renderer.frame_bytes());
  renderer.Render(data, rgb);
  return rgb;
}

TEST(RenderTest, RendersTheSizeAskedForWithTheTopRowFirst) {
  const Model model = Model::FromString(kTwoBoxes, "two_boxes.xml");
  Data data(model);
  // Not the model's offwidth/offheight (640x480 by default): the buffer is sized from the request.
  OffscreenRenderer renderer(model, {.width = 200, .height = 150, .cameras = {ParseCamera("ahead")}});
  ASSERT_EQ(renderer.frame_bytes(), 200u * 150u * 3u);
  std::vector<std::uint8_t> rgb(renderer.frame_bytes());
  renderer.Render(data, rgb);
  const Channels top = MeanOfRows(rgb, 200, 0, 50);
  const Channels bottom = MeanOfRows(rgb, 200, 100, 150);
  EXPECT_GT(top.red, 150.0);
  EXPECT_LT(top.blue, 20.0);
  EXPECT_GT(bottom.blue, 150.0);
  EXPECT_LT(bottom.red, 20.0);
}

TEST(RenderTest, TheFollowerMovesInThePictureAndRepeatsAreBitExact) {
  const std::vector<std::uint8_t> home = RenderSo101(GlBackend::kOsmesa, 160, 120, 0.0);
  const std::vector<std::uint8_t> again = RenderSo101(GlBackend::kOsmesa, 160, 120, 0.0);
  const std::vector<std::uint8_t> turned = RenderSo101(GlBackend::kOsmesa, 160, 120, 1.0);
  EXPECT_EQ(home, again) << "the same state rendered twice differs";
  // A 1 rad turn of the base swings the arm across the front view: 1.8 % of the bytes change (measured at
  // 160x120, where the arm is small); an unchanged picture would give 0.
  constexpr double kMinChangedFraction = 0.01;
  EXPECT_GT(FractionDiffering(home, turned, 16), kMinChangedFraction);
  // Not blank: the picture has structure.
  const Channels mean = MeanOfRows(home, 160, 0, 120);
  EXPECT_GT(mean.red + mean.green + mean.blue, 30.0);
  EXPECT_GT(FractionDiffering(home, std::vector<std::uint8_t>(home.size(), home[0]), 16), 0.1);
}

// The golden image was made by this renderer (OSMesa, Mesa 22.3.6 llvmpipe, MuJoCo 2.2.2) from the scene at its
// home keyframe; it catches changes to the scene, the camera, the row order and the rendering settings. A small
// tolerance leaves room for another CPU or Mesa build.
TEST(RenderTest, MatchesTheGoldenImage) {
  const std::vector<std::uint8_t> rgb = RenderSo101(GlBackend::kOsmesa, 160, 120, 0.0);
  const std::string golden_path = Repo("tests/data/render/so101_front_home_160x120.png");
  if (std::getenv("TB_UPDATE_GOLDEN") != nullptr) WritePng(golden_path, 160, 120, rgb, "golden");
  int width = 0, height = 0, channels = 0;
  stbi_uc* golden = stbi_load(golden_path.c_str(), &width, &height, &channels, 3);
  ASSERT_NE(golden, nullptr) << golden_path << ": " << stbi_failure_reason();
  const std::vector<std::uint8_t> expected(golden, golden + static_cast<std::size_t>(width) * height * 3);
  stbi_image_free(golden);
  ASSERT_EQ(width, 160);
  ASSERT_EQ(height, 120);
  constexpr double kMaxDifferingFraction = 0.01;  // bytes off by more than 8 levels
  EXPECT_LT(FractionDiffering(rgb, expected, 8), kMaxDifferingFraction);
}

// Each backend in its own process (one GL library per process): the images are byte-identical on Mesa.
TEST(RenderTest, OsmesaAndEglGiveTheSameImage) {
  const tb::testing::ScratchDir dir;
  const auto render_in_child = [&](GlBackend backend) {
    const std::filesystem::path path = dir / (std::string(ToString(backend)) + ".rgb");
    const pid_t child = ::fork();
    if (child == 0) {
      int status = 0;
      try {  // a test may catch: the child reports by exit status
        const std::vector<std::uint8_t> rgb = RenderSo101(backend, 160, 120, 0.5);
        std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(rgb.data()),
                                                    static_cast<std::streamsize>(rgb.size()));
      } catch (const std::exception& error) {
        std::fprintf(stderr, "%s: %s\n", std::string(ToString(backend)).c_str(), error.what());
        status = 1;
      }
      std::_Exit(status);
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << ToString(backend) << " failed";
    std::ifstream in(path, std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::vector<std::uint8_t> osmesa = render_in_child(GlBackend::kOsmesa);
  const std::vector<std::uint8_t> egl = render_in_child(GlBackend::kEgl);
  ASSERT_EQ(osmesa.size(), 160u * 120u * 3u);
  EXPECT_EQ(osmesa, egl);
}

// Two cameras tile the frame: each half of a 400x150 frame is exactly the 200x150 frame of its camera alone.
TEST(RenderTest, TwoCamerasAreTwoViewsSideBySide) {
  const Model model = Model::FromString(kTwoBoxes, "two_boxes.xml");
  Data data(model);
  const auto render = [&](int width, std::string_view cameras) {
    OffscreenRenderer renderer(model, {.width = width, .height = 150, .cameras = ParseCameras(cameras)});
    std::vector<std::uint8_t> rgb(renderer.frame_bytes());
    renderer.Render(data, rgb);
    return rgb;
  };
  const std::vector<std::uint8_t> ahead = render(200, "ahead");
  const std::vector<std::uint8_t> free = render(200, "free");
  const std::vector<std::uint8_t> both = render(400, "ahead,free");
  ASSERT_NE(ahead, free) << "the two cameras see the same picture: the test would prove nothing";
  std::vector<std::uint8_t> left, right;
  for (int y = 0; y < 150; ++y) {
    const auto row = both.begin() + static_cast<std::ptrdiff_t>(y) * 400 * 3;
    left.insert(left.end(), row, row + 200 * 3);
    right.insert(right.end(), row + 200 * 3, row + 400 * 3);
  }
  EXPECT_EQ(left, ahead);
  EXPECT_EQ(right, free);
}

// A marker is drawn at its pose with its orientation, in that frame only.
TEST(RenderTest, MarkersDrawAPoseAsAnAxisTriad) {
  const Model model = Model::FromString(kTwoBoxes, "two_boxes.xml");
  Data data(model);
  OffscreenRenderer renderer(model, {.width = 200, .height = 150, .cameras = {ParseCamera("ahead")}});
  const auto render = [&](std::span<const Pose> markers) {
    std::vector<std::uint8_t> rgb(renderer.frame_bytes());
    renderer.Render(data, rgb, {.markers = markers});
    return rgb;
  };
  const Pose straight = {1.0, 0, 0, 0, 0, 0, 1};
  const Pose turned = {1.0, 0, 0, std::sqrt(0.5), 0, 0, std::sqrt(0.5)};  // 90 deg about x: z to -y, y to z
  const std::vector<std::uint8_t> none = render({});
  const std::vector<std::uint8_t> marked = render({&straight, 1});
  const std::vector<std::uint8_t> rotated = render({&turned, 1});
  // A 6 cm triad 1 m ahead of a 60 deg camera covers a few hundred of the 30 000 pixels.
  constexpr double kMinMarkerFraction = 0.001;
  EXPECT_GT(FractionDiffering(none, marked, 16), kMinMarkerFraction);
  EXPECT_GT(FractionDiffering(marked, rotated, 16), kMinMarkerFraction) << "the orientation is not drawn";
  EXPECT_EQ(render({}), none) << "a marker stayed in the next frame";
  // The z axis points up: the picture above the centre gains blue where the triad is.
  const Channels above_none = MeanOfRows(none, 200, 50, 75);
  const Channels above_marked = MeanOfRows(marked, 200, 50, 75);
  EXPECT_GT(above_marked.blue - above_marked.red, above_none.blue - above_none.red);
}

TEST(RenderTest, CameraListsAreParsedAndBounded) {
  const std::vector<CameraSpec> cameras = ParseCameras("front,track:gripper,free");
  ASSERT_EQ(cameras.size(), 3u);
  EXPECT_EQ(cameras[0].kind, CameraSpec::Kind::kNamed);
  EXPECT_EQ(cameras[1].kind, CameraSpec::Kind::kTrack);
  EXPECT_EQ(cameras[1].name, "gripper");
  EXPECT_EQ(cameras[2].kind, CameraSpec::Kind::kFree);
  EXPECT_THAT([] { (void)ParseCameras("front,,top"); },
              ThrowsMessage<tb::Error>(HasSubstr("cameras 'front,,top': an empty camera name")));
  EXPECT_THAT([] { (void)ParseCameras("a,b,c,d,e"); },
              ThrowsMessage<tb::Error>(HasSubstr("5 cameras; a frame holds at most 4 views")));
  const Model model = Model::FromString(kTwoBoxes, "two_boxes.xml");
  EXPECT_THAT([&] { OffscreenRenderer(model, {.width = 40, .cameras = ParseCameras("ahead,ahead,ahead")}); },
              ThrowsMessage<tb::Error>(HasSubstr("3 views in 40 pixels are narrower than 16 each")));
}

TEST(RenderTest, ErrorsNameTheCameraTheSizeAndTheBackend) {
  const Model model = Model::FromFile(Repo(testing::kSo101Scene));
  EXPECT_THAT([&] { OffscreenRenderer(model, {.cameras = {ParseCamera("behind")}}); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("has no camera 'behind'"),
                                             HasSubstr("its cameras are [front, side, top]"))));
  EXPECT_THAT([&] { OffscreenRenderer(model, {.width = 8000}); },
              ThrowsMessage<tb::Error>(HasSubstr("size 8000x480 is outside [16, 4096] per side")));
  EXPECT_THAT([&] { OffscreenRenderer(model, {.cameras = {ParseCamera("track:nose")}}); },
              ThrowsMessage<tb::Error>(HasSubstr("has no body 'nose' to track")));
  // OSMesa is loaded now (by the renderers above): EGL cannot join it in this process.
  EXPECT_THAT([] { GlContext context(GlBackend::kEgl); },
              ThrowsMessage<tb::Error>(HasSubstr("this process already renders with osmesa; egl cannot be loaded")));
  EXPECT_THAT([] { (void)ParseGlBackend("vulkan"); }, ThrowsMessage<tb::Error>(HasSubstr("[osmesa, egl]")));
  EXPECT_THAT([] { (void)ParseRenderQuality("ultra"); }, ThrowsMessage<tb::Error>(HasSubstr("[fast, nice]")));
}

}  // namespace
}  // namespace tb::sim
