#pragma once

// The leader-device interface (in the style of ros2_control's hardware interfaces): a device has a lifecycle, and
// once active it is read once per control tick. read() fills a timestamped joint-state frame and returns a status;
// an expected per-read problem (a timeout, a bad checksum, a servo that did not answer) is a status, never an
// exception.
//
//   Open() -> Activate() -> Read(...) ... -> Deactivate() -> Close()
//
// Implementations: the SO-101 serial leader (devices/feetech), MCAP/CSV replay (devices/replay), the synthetic
// leader. The closed loop (sim/) cannot tell them apart. Units at this interface are SI: radians (metres for
// prismatic joints), seconds, nanoseconds; raw servo ticks never leave devices/feetech.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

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
  std::int64_t reads = 0;           ///< Read() calls on the active device (counted by LeaderDevice)
  std::int64_t ok_reads = 0;        ///< ... that returned kOk
  std::int64_t partial_reads = 0;   ///< ... kPartial
  std::int64_t failed_reads = 0;    ///< ... kNoData or kDisconnected
  std::int64_t inactive_reads = 0;  ///< Read() calls while the device was not active (answered kNoData)
  std::int64_t timeouts = 0;        ///< device-specific from here on: kept by the device itself
  std::int64_t checksum_errors = 0;
  std::int64_t reconnects = 0;
};

/// A leader device. The lifecycle is enforced here, once for every device (ros2_control's LifecycleNode idea):
/// the public transitions check the current state, throw naming the device and both states when the transition is
/// not allowed, and call the device's protected hook; Read counts every read and its status. A device implements
/// the hooks only.
///
///   unconfigured --Open--> inactive --Activate--> active --Deactivate--> inactive --Close--> unconfigured
///   any state --Finalize--> finalized (closing first); nothing is allowed after it
///
/// Close() from active deactivates first; Close() when unconfigured does nothing, so teardown is always safe.
/// Read() on a device that is not active is not a per-frame problem but a caller's mistake that must not stop a
/// control loop: it answers kNoData without touching the device and is counted in inactive_reads.
class LeaderDevice {
 public:
  virtual ~LeaderDevice() = default;
  LeaderDevice() = default;
  LeaderDevice(const LeaderDevice&) = delete;
  LeaderDevice& operator=(const LeaderDevice&) = delete;

  /// The device id written into every frame ("so101_leader").
  virtual const std::string& device_id() const = 0;
  /// The joints every frame of this device names (a trace: those in every one of its frames). Known once opened;
  /// empty before. A consumer checks it covers what it needs before it reads, so that a missing joint is refused
  /// at start instead of showing up as dropped frames.
  virtual std::vector<std::string> joint_names() const = 0;
  LifecycleState state() const { return state_; }

  /// Unconfigured -> Inactive: open the port or file, check the device answers. @throws std::exception naming the
  /// port or file on failure (the device stays unconfigured), or naming the state if it is not unconfigured.
  void Open();
  /// Inactive -> Active: e.g. torque off so a human can move the leader. @throws std::exception on failure or from
  /// another state.
  void Activate();
  /// Reads one frame into `frame` (reusing its storage: no allocation once warmed up). `now_ns` is the loop's
  /// clock (sim time in replay and tests, the monotonic clock live); the device does not read its own clock for
  /// the frame's arrival time. Never throws for per-read problems.
  ReadStatus Read(std::int64_t now_ns, JointStateFrame& frame);
  /// Active -> Inactive. @throws std::exception from another state.
  void Deactivate();
  /// Inactive (or active, deactivating first) -> Unconfigured; the device can be opened again. A no-op when
  /// unconfigured. @throws std::exception when finalized.
  void Close();
  /// Closes if needed, then -> Finalized.
  void Finalize();

  const DeviceCounters& counters() const { return counters_; }

 protected:
  /// The hooks: called by the transitions above in the right state only. OnOpen/OnActivate may throw (the state
  /// is then left unchanged); OnRead must not throw for per-read problems; OnDeactivate and OnClose must not throw.
  virtual void OnOpen() = 0;
  virtual void OnActivate() {}
  virtual ReadStatus OnRead(std::int64_t now_ns, JointStateFrame& frame) = 0;
  virtual void OnDeactivate() {}
  virtual void OnClose() {}

  /// The device-specific counters (timeouts, checksum errors, reconnects). The read counts are LeaderDevice's.
  DeviceCounters& mutable_counters() { return counters_; }

 private:
  void Expect(LifecycleState expected, std::string_view transition) const;

  LifecycleState state_ = LifecycleState::kUnconfigured;
  DeviceCounters counters_;
};

}  // namespace tb::devices
