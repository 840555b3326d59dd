#include "devices/leader_device.h"

#include "retarget/core/error.h"

namespace tb::devices {

std::string_view LifecycleStateName(LifecycleState state) {
  switch (state) {
    case LifecycleState::kUnconfigured: return "unconfigured";
    case LifecycleState::kInactive: return "inactive";
    case LifecycleState::kActive: return "active";
    case LifecycleState::kFinalized: return "finalized";
  }
  return "unknown";
}

std::string_view ReadStatusName(ReadStatus status) {
  switch (status) {
    case ReadStatus::kOk: return "ok";
    case ReadStatus::kPartial: return "partial";
    case ReadStatus::kNoData: return "no_data";
    case ReadStatus::kEndOfStream: return "end_of_stream";
    case ReadStatus::kDisconnected: return "disconnected";
  }
  return "unknown";
}

void LeaderDevice::Expect(LifecycleState expected, std::string_view transition) const {
  TB_THROW_UNLESS(state_ == expected, "leader device '", device_id(), "': ", transition, "() in state ",
                  LifecycleStateName(state_), "; expected ", LifecycleStateName(expected));
}

void LeaderDevice::Open() {
  Expect(LifecycleState::kUnconfigured, "Open");
  OnOpen();
  state_ = LifecycleState::kInactive;
}

void LeaderDevice::Activate() {
  Expect(LifecycleState::kInactive, "Activate");
  OnActivate();
  state_ = LifecycleState::kActive;
}

ReadStatus LeaderDevice::Read(std::int64_t now_ns, JointStateFrame& frame) {
  if (state_ != LifecycleState::kActive) {
    ++counters_.inactive_reads;
    return ReadStatus::kNoData;
  }
  const ReadStatus status = OnRead(now_ns, frame);
  ++counters_.reads;
  switch (status) {
    case ReadStatus::kOk: ++counters_.ok_reads; break;
    case ReadStatus::kPartial: ++counters_.partial_reads; break;
    case ReadStatus::kNoData:
    case ReadStatus::kDisconnected: ++counters_.failed_reads; break;
    case ReadStatus::kEndOfStream: break;
  }
  return status;
}

void LeaderDevice::Deactivate() {
  Expect(LifecycleState::kActive, "Deactivate");
  OnDeactivate();
  state_ = LifecycleState::kInactive;
}

void LeaderDevice::Close() {
  TB_THROW_UNLESS(state_ != LifecycleState::kFinalized, "leader device '", device_id(),
                  "': Close() after Finalize()");
  if (state_ == LifecycleState::kUnconfigured) return;
  if (state_ == LifecycleState::kActive) Deactivate();
  OnClose();
  state_ = LifecycleState::kUnconfigured;
}

void LeaderDevice::Finalize() {
  if (state_ == LifecycleState::kFinalized) return;
  Close();
  state_ = LifecycleState::kFinalized;
}

}  // namespace tb::devices
