#include "devices/replay/trace_replay.h"

#include <chrono>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "retarget/core/error.h"

namespace tb::devices {

TraceReplay::TraceReplay(std::string path, TraceReplayConfig config)
    : path_(std::move(path)), config_(std::move(config)), device_id_(config_.device_id) {}

TraceReplay::TraceReplay(JointTrace trace, TraceReplayConfig config)
    : config_(std::move(config)), trace_(std::move(trace)), device_id_(config_.device_id) {}

void TraceReplay::OnOpen() {
  if (!path_.empty()) trace_ = LoadTrace(path_);
  TB_THROW_UNLESS(!trace_.frames.empty(), "TraceReplay::Open(): '", path_.empty() ? "<memory>" : path_,
                  "' holds no samples");
  if (config_.device_id.empty()) device_id_ = trace_.frames.front().device_id;
  // A joint counts if every frame names it: one frame without it would be a dropped frame for whoever needs it.
  std::unordered_map<std::string_view, std::size_t> frames_naming;
  for (const JointStateFrame& frame : trace_.frames) {
    for (const JointSample& joint : frame.joints) ++frames_naming[joint.name];
  }
  joint_names_.clear();
  for (const JointSample& joint : trace_.frames.front().joints) {
    if (frames_naming[joint.name] == trace_.frames.size()) joint_names_.push_back(joint.name);
  }
}

void TraceReplay::OnActivate() {
  started_ = false;
  next_ = 0;
}

std::int64_t TraceReplay::Clock(std::int64_t now_ns) const {
  if (config_.clock == ReplayClock::kSimTime) return now_ns;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

ReadStatus TraceReplay::OnRead(std::int64_t now_ns, JointStateFrame& frame) {
  const std::int64_t clock = Clock(now_ns);
  if (!started_) {
    started_ = true;
    origin_ns_ = clock;
  }
  const std::vector<JointStateFrame>& frames = trace_.frames;
  const std::int64_t t0 = frames.front().sample_time_ns;
  if (next_ >= frames.size()) {
    if (!config_.loop) return ReadStatus::kEndOfStream;
    const std::int64_t span = frames.back().sample_time_ns - t0;
    const std::int64_t period = frames.size() > 1 ? span / static_cast<std::int64_t>(frames.size() - 1) : 1;
    origin_ns_ += span + period;
    next_ = 0;
  }
  // The newest sample due at or before the clock, searching forward from the first one not yet returned.
  std::size_t due = next_;
  if (origin_ns_ + (frames[due].sample_time_ns - t0) > clock) return ReadStatus::kNoData;
  while (due + 1 < frames.size() && origin_ns_ + (frames[due + 1].sample_time_ns - t0) <= clock) ++due;
  skipped_ += static_cast<std::int64_t>(due - next_);
  next_ = due + 1;

  const JointStateFrame& sample = frames[due];
  frame.device_id.assign(device_id_);
  frame.joints.resize(sample.joints.size());
  for (std::size_t i = 0; i < sample.joints.size(); ++i) frame.joints[i] = sample.joints[i];
  frame.sample_time_ns = origin_ns_ + (sample.sample_time_ns - t0);
  frame.arrival_time_ns = now_ns;
  return ReadStatus::kOk;
}

}  // namespace tb::devices
