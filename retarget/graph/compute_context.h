#pragma once

// The per-frame context every node of a graph sees (upstream's ComputeContext, GraphTime and ExecutionEvents in
// NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeting_engine/interface/): one object per frame, shared.

#include <cstdint>
#include <optional>
#include <string_view>

namespace tb::retarget {

/// Graph time of a frame. Upstream fills both from the monotonic clock; teleopbench's loop passes sim time
/// (the master clock in replay and tests) and the wall clock it observed.
struct GraphTime {
  std::int64_t sim_time_ns = 0;
  std::int64_t real_time_ns = 0;
  friend bool operator==(const GraphTime&, const GraphTime&) = default;
};

enum class ExecutionState : std::uint8_t { kUnknown, kStopped, kPaused, kRunning };

/// "unknown", "stopped", "paused" or "running" (upstream's string values).
std::string_view ExecutionStateName(ExecutionState state);
std::optional<ExecutionState> ParseExecutionState(std::string_view name);

struct ComputeContext {
  GraphTime graph_time;
  /// A one-frame pulse: stateful nodes clear their state, then still process this frame.
  bool reset = false;
  ExecutionState execution_state = ExecutionState::kUnknown;
};

}  // namespace tb::retarget
