#pragma once

// A LeaderDevice that replays a joint trace (MCAP or CSV, see joint_trace.h). The trace's own sample times set the
// pace, measured from the first Read:
//   - sim time: against the loop's now_ns, so a replay runs exactly as fast as the loop's clock advances
//     (deterministic; a test loop can step as fast as it likes);
//   - real time: against the monotonic clock, for live demos.
// Each Read returns the newest sample due at or before the clock (kOk); samples the loop stepped over are counted
// in skipped_samples(); between samples it returns kNoData and leaves the frame unchanged; after the last sample
// kEndOfStream (or, with loop, starts over). No allocation per Read once the frame has grown to the trace's size.

#include <cstdint>
#include <string>

#include "devices/leader_device.h"
#include "devices/replay/joint_trace.h"

namespace tb::devices {

enum class ReplayClock : std::uint8_t { kSimTime, kRealTime };

struct TraceReplayConfig {
  ReplayClock clock = ReplayClock::kSimTime;
  bool loop = false;      ///< start over after the last sample (one mean sample period later)
  std::string device_id;  ///< empty: the trace's own device id
};

class TraceReplay final : public LeaderDevice {
 public:
  /// Replays the file at `path` (loaded in Open(): .mcap, else CSV).
  explicit TraceReplay(std::string path, TraceReplayConfig config = {});
  /// Replays an in-memory trace (Open() only checks it).
  explicit TraceReplay(JointTrace trace, TraceReplayConfig config = {});

  const std::string& device_id() const override { return device_id_; }
  /// The joints named in every frame of the trace (in the first frame's order); empty before Open.
  std::vector<std::string> joint_names() const override { return joint_names_; }

  const JointTrace& trace() const { return trace_; }
  std::int64_t skipped_samples() const { return skipped_; }

 protected:
  /// Loads the file (if any). @throws std::exception naming the file if it cannot be read or holds no samples.
  void OnOpen() override;
  /// Restarts the replay from its first sample.
  void OnActivate() override;
  ReadStatus OnRead(std::int64_t now_ns, JointStateFrame& frame) override;

 private:
  std::int64_t Clock(std::int64_t now_ns) const;

  std::string path_;
  TraceReplayConfig config_;
  JointTrace trace_;
  std::string device_id_;
  std::vector<std::string> joint_names_;
  bool started_ = false;
  std::int64_t origin_ns_ = 0;  // clock value at which the current pass's first sample is due
  std::size_t next_ = 0;        // the first sample not yet returned
  std::int64_t skipped_ = 0;
};

}  // namespace tb::devices
