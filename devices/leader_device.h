#pragma once

// The leader-device interface (ros2_control style, design guide §5): a device has a lifecycle, and once active it
// is read once per control tick. read() fills a timestamped joint-state frame and returns a status; an expected
// per-read problem (a timeout, a bad checksum, a servo that did not answer) is a status, never an exception.
//
//   Open() -> Activate() -> Read(...) ... -> Deactivate() -> Close()
//
// Implementations: the SO-101 serial leader (devices/feetech), MCAP/CSV replay (devices/replay), the synthetic
// leader. The closed loop (sim/) cannot tell them apart. Units at this interface are SI: radians (metres for
// prismatic joints), seconds, nanoseconds; raw servo ticks never leave devices/feetech.

#include <cstdint>
#include <string>
#include <string_view>

#include "retarget/core/joint_state.h"

namespace tb::devices {

enum class LifecycleState : std::uint8_t { kUnconfigured, kInactive, kActive, kFinalized };
std::string_view LifecycleStateName(LifecycleState state);

/// The outcome of one Read.
enum class ReadStatus : std::uint8_t {
  kOk,           ///< every joint read; the frame is fresh
  kPartial,      ///< some joints could not be read: they are flagged invalid and hold their last value
  kNoData,       ///< nothing new this tick (e.g. a replay between samples, or every servo silent); frame unchanged
  kEndOfStream,  ///< a replay ran out of samples
  kDisconnected  ///< the device went away (e.g. the serial port closed); the caller may Close and Open again
};
std::string_view ReadStatusName(ReadStatus status);

/// Counters a device keeps over its lifetime (reported by the loop and by `teleopbench record`).
struct DeviceCounters {
  std::int64_t reads = 0;
  std::int64_t ok_reads = 0;
  std::int64_t partial_reads = 0;
  std::int64_t failed_reads = 0;  ///< kNoData or kDisconnected
  std::int64_t timeouts = 0;
  std::int64_t checksum_errors = 0;
  std::int64_t reconnects = 0;
};

class LeaderDevice {
 public:
  virtual ~LeaderDevice() = default;
  LeaderDevice() = default;
  LeaderDevice(const LeaderDevice&) = delete;
  LeaderDevice& operator=(const LeaderDevice&) = delete;

  /// The device id written into every frame ("so101_leader").
  virtual const std::string& device_id() const = 0;
  LifecycleState state() const { return state_; }

  /// Unconfigured -> Inactive: open the port or file, check the device answers. @throws std::exception with a
  /// message naming the port or file on failure.
  virtual void Open() = 0;
  /// Inactive -> Active: e.g. torque off so a human can move the leader. @throws std::exception on failure.
  virtual void Activate() = 0;
  /// Reads one frame into `frame` (reusing its storage: no allocation once warmed up). `now_ns` is the loop's
  /// clock (sim time in replay and tests, the monotonic clock live); the device does not read its own clock for
  /// the frame's arrival time. Never throws for per-read problems. @pre state() == kActive.
  virtual ReadStatus Read(std::int64_t now_ns, JointStateFrame& frame) = 0;
  /// Active -> Inactive.
  virtual void Deactivate() = 0;
  /// -> Finalized (or back to Unconfigured for devices that can be re-opened).
  virtual void Close() = 0;

  const DeviceCounters& counters() const { return counters_; }

 protected:
  void set_state(LifecycleState state) { state_ = state; }
  DeviceCounters& mutable_counters() { return counters_; }

 private:
  LifecycleState state_ = LifecycleState::kUnconfigured;
  DeviceCounters counters_;
};

}  // namespace tb::devices
