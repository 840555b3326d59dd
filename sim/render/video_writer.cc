#include "sim/render/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <array>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string_view>
#include <thread>
#include <vector>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"

namespace tb::sim {
namespace {

constexpr const char* kEncoder = "libx264";
constexpr const char* kContainer = "mp4";
// x264's speed presets, fastest first (x264 --help).
constexpr std::array<std::string_view, 10> kPresets = {"ultrafast", "superfast", "veryfast", "faster", "fast",
                                                       "medium",    "slow",      "slower",   "veryslow", "placebo"};

std::string AvError(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof(text));
  return text;
}

}  // namespace

// libav's objects, each freed by its own function; the order of the members is the order of set-up.
struct VideoWriter::Impl {
  explicit Impl(const std::filesystem::path& path) : file(path, "VideoWriter") {}
  ~Impl() {
    av_packet_free(&packet);
    av_frame_free(&frame);
    sws_freeContext(scaler);
    avcodec_free_context(&encoder);
    if (format != nullptr && format->pb != nullptr) avio_closep(&format->pb);
    avformat_free_context(format);
  }

  PendingFile file;  // first in, last out: the temporary is removed after libav has closed it
  std::string where;  // "VideoWriter: 'out.mp4'", for messages
  AVFormatContext* format = nullptr;
  AVStream* stream = nullptr;
  AVCodecContext* encoder = nullptr;
  SwsContext* scaler = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  std::int64_t next_pts = 0;

  // The queue: a ring of frame buffers, filled by Push, drained by the encoding thread.
  std::vector<std::vector<std::uint8_t>> ring;
  std::size_t head = 0;   // next slot to encode
  std::size_t count = 0;  // slots waiting
  bool closing = false;   // Finish or the destructor: encode what is queued (Finish) or stop (abandon)
  bool abandon = false;
  std::optional<std::string> error;  // the encoding thread's failure, reported by the next Push or Finish
  std::mutex mutex;
  std::condition_variable not_empty;
  std::condition_variable not_full;
  std::thread worker;

  // Sends one frame (or nullptr: the end) and writes every packet the encoder has ready. Returns "" or a message.
  std::string Encode(const AVFrame* input) {
    int status = avcodec_send_frame(encoder, input);
    if (status < 0) return "avcodec_send_frame: " + AvError(status);
    while (true) {
      status = avcodec_receive_packet(encoder, packet);
      if (status == AVERROR(EAGAIN) || status == AVERROR_EOF) return {};
      if (status < 0) return "avcodec_receive_packet: " + AvError(status);
      packet->duration = 1;  // one frame: without it the last frame has no length and the rate reads high
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      status = av_interleaved_write_frame(format, packet);  // takes the packet's data and unreferences it
      if (status < 0) return "av_interleaved_write_frame: " + AvError(status);
    }
  }

  std::string EncodeRgb(const std::vector<std::uint8_t>& rgb) {
    const int writable = av_frame_make_writable(frame);
    if (writable < 0) return "av_frame_make_writable: " + AvError(writable);
    const std::uint8_t* source[1] = {rgb.data()};
    const int stride[1] = {encoder->width * 3};
    sws_scale(scaler, source, stride, 0, encoder->height, frame->data, frame->linesize);
    frame->pts = next_pts++;
    return Encode(frame);
  }

  void Run() {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      not_empty.wait(lock, [this] { return count > 0 || closing; });
      if (abandon || (count == 0 && closing)) return;
      std::vector<std::uint8_t>& slot = ring[head];
      lock.unlock();
      std::string failure = EncodeRgb(slot);  // the slot stays ours until count is decremented
      lock.lock();
      head = (head + 1) % ring.size();
      --count;
      not_full.notify_one();
      if (!failure.empty()) {
        error = where + ": " + failure;
        return;
      }
    }
  }
};

VideoWriter::VideoWriter(const std::filesystem::path& path, VideoConfig config)
    : config_(std::move(config)), impl_(std::make_unique<Impl>(path)) {
  Impl& v = *impl_;
  v.where = "VideoWriter: '" + path.string() + "'";
  TB_THROW_UNLESS(config_.width > 0 && config_.height > 0 && config_.width % 2 == 0 && config_.height % 2 == 0,
                  v.where, ": size ", config_.width, "x", config_.height, " must be positive and even (H.264 4:2:0)");
  TB_THROW_UNLESS(config_.fps >= 1 && config_.fps <= 240, v.where, ": fps ", config_.fps, " is outside [1, 240]");
  TB_THROW_UNLESS(config_.crf >= 0 && config_.crf <= 51, v.where, ": crf ", config_.crf, " is outside [0, 51]");
  TB_THROW_UNLESS(config_.queue_frames >= 1, v.where, ": the queue needs at least one frame");
  TB_THROW_UNLESS(std::find(kPresets.begin(), kPresets.end(), config_.preset) != kPresets.end(), v.where,
                  ": x264 has no preset '", config_.preset, "'; its presets are ", FormatNameList(kPresets));
  av_log_set_level(AV_LOG_ERROR);  // libx264 reports at INFO level on stderr otherwise

  const std::string temporary = v.file.temporary().string();
  int status = avformat_alloc_output_context2(&v.format, nullptr, kContainer, temporary.c_str());
  TB_THROW_UNLESS(status >= 0 && v.format != nullptr, v.where, ": libavformat has no ", kContainer,
                  " muxer: ", AvError(status));
  const AVCodec* codec = avcodec_find_encoder_by_name(kEncoder);
  TB_THROW_UNLESS(codec != nullptr, v.where, ": libavcodec has no ", kEncoder,
                  " encoder (Debian's libavcodec59 has it; a build without x264 does not)");
  v.stream = avformat_new_stream(v.format, nullptr);
  v.encoder = avcodec_alloc_context3(codec);
  TB_THROW_UNLESS(v.stream != nullptr && v.encoder != nullptr, v.where, ": out of memory setting up the encoder");
  v.encoder->width = config_.width;
  v.encoder->height = config_.height;
  v.encoder->time_base = AVRational{1, config_.fps};
  v.encoder->framerate = AVRational{config_.fps, 1};
  v.encoder->pix_fmt = AV_PIX_FMT_YUV420P;
  // One encoder thread: the other core runs the simulation and the renderer. One thread also keeps x264's output
  // independent of how the machine schedules it.
  v.encoder->thread_count = 1;
  if (v.format->oformat->flags & AVFMT_GLOBALHEADER) v.encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(v.encoder->priv_data, "preset", config_.preset.c_str(), 0);
  av_opt_set_int(v.encoder->priv_data, "crf", config_.crf, 0);
  status = avcodec_open2(v.encoder, codec, nullptr);
  TB_THROW_UNLESS(status >= 0, v.where, ": cannot open ", kEncoder, ": ", AvError(status));
  status = avcodec_parameters_from_context(v.stream->codecpar, v.encoder);
  TB_THROW_UNLESS(status >= 0, v.where, ": ", AvError(status));
  v.stream->time_base = v.encoder->time_base;
  v.stream->avg_frame_rate = v.encoder->framerate;
  status = avio_open(&v.format->pb, temporary.c_str(), AVIO_FLAG_WRITE);
  TB_THROW_UNLESS(status >= 0, v.where, ": cannot open '", temporary, "': ", AvError(status));
  status = avformat_write_header(v.format, nullptr);
  TB_THROW_UNLESS(status >= 0, v.where, ": cannot write the MP4 header: ", AvError(status));

  v.frame = av_frame_alloc();
  v.packet = av_packet_alloc();
  TB_THROW_UNLESS(v.frame != nullptr && v.packet != nullptr, v.where, ": out of memory allocating a frame");
  v.frame->format = v.encoder->pix_fmt;
  v.frame->width = config_.width;
  v.frame->height = config_.height;
  status = av_frame_get_buffer(v.frame, 0);
  TB_THROW_UNLESS(status >= 0, v.where, ": ", AvError(status));
  v.scaler = sws_getContext(config_.width, config_.height, AV_PIX_FMT_RGB24, config_.width, config_.height,
                            AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
  TB_THROW_UNLESS(v.scaler != nullptr, v.where, ": cannot convert RGB to YUV 4:2:0 at this size");

  const std::size_t frame_bytes = static_cast<std::size_t>(config_.width) * config_.height * 3;
  v.ring.assign(config_.queue_frames, std::vector<std::uint8_t>(frame_bytes));
  v.worker = std::thread([&v] { v.Run(); });
}

VideoWriter::~VideoWriter() {
  if (impl_ == nullptr) return;
  Impl& v = *impl_;
  if (v.worker.joinable()) {
    {
      const std::lock_guard<std::mutex> lock(v.mutex);
      v.closing = true;
      v.abandon = true;
    }
    v.not_empty.notify_one();
    v.worker.join();
  }
}  // impl_ closes libav, then its PendingFile removes the unfinished file

void VideoWriter::Push(std::span<const std::uint8_t> rgb) {
  Impl& v = *impl_;
  TB_DEMAND(rgb.size() == v.ring.front().size());
  std::unique_lock<std::mutex> lock(v.mutex);
  TB_DEMAND(!v.closing);
  v.not_full.wait(lock, [&v] { return v.count < v.ring.size() || v.error.has_value(); });
  if (v.error) TB_THROW(*v.error);
  std::vector<std::uint8_t>& slot = v.ring[(v.head + v.count) % v.ring.size()];
  std::copy(rgb.begin(), rgb.end(), slot.begin());
  ++v.count;
  ++frames_pushed_;
  lock.unlock();
  v.not_empty.notify_one();
}

void VideoWriter::Finish() {
  Impl& v = *impl_;
  {
    const std::lock_guard<std::mutex> lock(v.mutex);
    v.closing = true;
  }
  v.not_empty.notify_one();
  v.worker.join();
  if (v.error) TB_THROW(*v.error);
  const std::string failure = v.Encode(nullptr);  // flush the frames x264 still holds
  TB_THROW_UNLESS(failure.empty(), v.where, ": ", failure);
  const int status = av_write_trailer(v.format);
  TB_THROW_UNLESS(status >= 0, v.where, ": cannot write the MP4 trailer: ", AvError(status));
  avio_closep(&v.format->pb);
  v.file.Commit();
}

}  // namespace tb::sim
