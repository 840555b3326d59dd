#include "devices/leader_device.h"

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

}  // namespace tb::devices
