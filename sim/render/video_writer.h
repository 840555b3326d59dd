#pragma once

// MP4 video of rendered frames: H.264 (libx264) through libavcodec/libavformat in-process, no shell-out.
//
//   sim::VideoWriter video("out/run.mp4", {.width = 640, .height = 480, .fps = 30});
//   for (...) video.Push(rgb);   // copies the frame into a bounded queue; blocks while the queue is full
//   video.Finish();              // drains, writes the trailer, renames the file into place
//
// Encoding runs on its own thread, so that the simulation and the renderer do not wait for x264; the queue is a
// fixed ring of frame buffers allocated at construction (back-pressure, never unbounded memory, no allocation per
// frame on the caller's side; libav allocates its packets internally). The file is written under a temporary name
// (tb::PendingFile) and renamed by Finish: an interrupted run never leaves a truncated MP4 under the final name.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

namespace tb::sim {

struct VideoConfig {
  int width = 640;   ///< pixels, even (H.264's 4:2:0 chroma)
  int height = 480;
  int fps = 30;      ///< frames per second of video (and of sim time: a frame at each k / fps s)
  int crf = 23;      ///< x264 constant rate factor: 0 lossless .. 51 worst; 23 is x264's default
  std::string preset = "veryfast";  ///< x264 speed preset
  std::size_t queue_frames = 8;     ///< frames the queue holds before Push blocks
};

class VideoWriter {
 public:
  /// Opens the encoder and the MP4 muxer on a temporary file beside `path`, and starts the encoding thread.
  /// @throws std::exception naming the file, or the codec or container libav lacks, or an odd size.
  VideoWriter(const std::filesystem::path& path, VideoConfig config);
  /// Without Finish (an exception unwinding): stops the thread and removes the temporary file.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Queues one 8-bit RGB frame (rows top-down, width x height x 3 bytes), copying it; blocks while the queue is full.
  /// @throws std::exception if the encoder failed on an earlier frame (with libav's message).
  void Push(std::span<const std::uint8_t> rgb);

  /// Encodes what is queued, flushes the encoder, writes the MP4 trailer and renames the file into place.
  /// @throws std::exception on an encoder or I/O error (the temporary is then removed).
  void Finish();

  const VideoConfig& config() const { return config_; }
  /// Frames pushed so far.
  std::int64_t frames_pushed() const { return frames_pushed_; }

 private:
  struct Impl;
  VideoConfig config_;
  std::int64_t frames_pushed_ = 0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tb::sim
