// VideoWriter (sim/render/video_writer.h): an MP4 that libav decodes back with the frame count, size, rate and
// duration written; nothing under the final name unless Finish completed; clear errors.

#include "sim/render/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "tests/support/scratch_dir.h"

namespace tb::sim {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

class VideoTest : public ::testing::Test {
 protected:
  // A frame whose colour changes with k, so that the encoder has something to encode.
  static std::vector<std::uint8_t> Frame(int width, int height, int k) {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
    for (std::size_t i = 0; i < rgb.size(); i += 3) {
      rgb[i] = static_cast<std::uint8_t>(4 * k);
      rgb[i + 1] = static_cast<std::uint8_t>(i / 3 % 256);
      rgb[i + 2] = 128;
    }
    return rgb;
  }

  tb::testing::ScratchDir dir_;
};

// What libav reads back from a video file.
struct Decoded {
  int width = 0;
  int height = 0;
  double fps = 0;
  double duration_s = 0;
  int frames = 0;
  std::string codec;
};

Decoded Decode(const std::filesystem::path& path) {
  Decoded out;
  AVFormatContext* format = nullptr;
  if (avformat_open_input(&format, path.c_str(), nullptr, nullptr) < 0) return out;
  avformat_find_stream_info(format, nullptr);
  const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (index >= 0) {
    const AVStream* stream = format->streams[index];
    out.width = stream->codecpar->width;
    out.height = stream->codecpar->height;
    out.fps = av_q2d(stream->avg_frame_rate);
    out.duration_s = static_cast<double>(stream->duration) * av_q2d(stream->time_base);
    out.codec = avcodec_get_name(stream->codecpar->codec_id);
    const AVCodec* codec = avcodec_find_decoder(stream->codecpar->codec_id);
    AVCodecContext* decoder = avcodec_alloc_context3(codec);
    avcodec_parameters_to_context(decoder, stream->codecpar);
    avcodec_open2(decoder, codec, nullptr);
    AVPacket* packet = av_packet_alloc();
    AVFrame* frame = av_frame_alloc();
    const auto drain = [&] {
      while (avcodec_receive_frame(decoder, frame) == 0) ++out.frames;
    };
    while (av_read_frame(format, packet) >= 0) {
      if (packet->stream_index == index) avcodec_send_packet(decoder, packet);
      av_packet_unref(packet);
      drain();
    }
    avcodec_send_packet(decoder, nullptr);
    drain();
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&decoder);
  }
  avformat_close_input(&format);
  return out;
}

TEST_F(VideoTest, AnMp4DecodesWithTheFramesSizeAndRateWritten) {
  const std::filesystem::path path = dir_ / "clip.mp4";
  constexpr int kFrames = 45;
  {
    VideoWriter video(path, {.width = 64, .height = 48, .fps = 30, .queue_frames = 2});  // a short queue: it blocks
    for (int k = 0; k < kFrames; ++k) video.Push(Frame(64, 48, k));
    EXPECT_FALSE(std::filesystem::exists(path)) << "the final name exists before Finish";
    video.Finish();
    EXPECT_EQ(video.frames_pushed(), kFrames);
  }
  const Decoded decoded = Decode(path);
  EXPECT_EQ(decoded.codec, "h264");
  EXPECT_EQ(decoded.width, 64);
  EXPECT_EQ(decoded.height, 48);
  EXPECT_DOUBLE_EQ(decoded.fps, 30.0);
  EXPECT_EQ(decoded.frames, kFrames);
  EXPECT_NEAR(decoded.duration_s, kFrames / 30.0, 1.0 / 30.0);
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    EXPECT_FALSE(IsTemporaryName(entry.path().filename().string())) << entry.path();
  }
}

TEST_F(VideoTest, WithoutFinishNothingIsLeftAndAKilledWriterLeavesNoFinalFile) {
  const std::filesystem::path path = dir_ / "abandoned.mp4";
  {
    VideoWriter video(path, {.width = 64, .height = 48});
    for (int k = 0; k < 10; ++k) video.Push(Frame(64, 48, k));
  }  // an exception unwinding would do the same
  EXPECT_TRUE(std::filesystem::is_empty(dir_.path()));

  // SIGKILL mid-video: no handler runs, so only the final name's absence can be promised (the next write to the
  // folder sweeps the temporary, see atomic_file.h).
  const pid_t child = ::fork();
  if (child == 0) {
    VideoWriter video(dir_ / "killed.mp4", {.width = 64, .height = 48});
    for (int k = 0; k < 10; ++k) video.Push(Frame(64, 48, k));
    ::raise(SIGKILL);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "killed.mp4"));
}

TEST_F(VideoTest, ErrorsNameTheFileAndWhatIsWrong) {
  EXPECT_THAT([&] { VideoWriter(dir_ / "odd.mp4", {.width = 65, .height = 48}); },
              ThrowsMessage<tb::Error>(HasSubstr("odd.mp4': size 65x48 must be positive and even")));
  EXPECT_THAT([&] { VideoWriter(dir_ / "fast.mp4", {.fps = 1000}); },
              ThrowsMessage<tb::Error>(HasSubstr("fps 1000 is outside [1, 240]")));
  EXPECT_THAT([&] { VideoWriter(dir_ / "preset.mp4", {.preset = "warp"}); },
              ThrowsMessage<tb::Error>(HasSubstr("x264 has no preset 'warp'")));
  EXPECT_TRUE(std::filesystem::is_empty(dir_.path())) << "a refused video left a file";
}

}  // namespace
}  // namespace tb::sim
